// The bindings' type casters and the helpers that bind a core struct as a class with named
// fields. Quaternion order is translated here and in conversions.cc only: Python (like Blender)
// writes quaternions (w, x, y, z); Eigen stores (x, y, z, w).
//
// * Eigen::Vector3d: a (3,) numpy array out; any 3 numbers in.
// * Eigen::Quaterniond: a (4,) numpy array (w, x, y, z) out; any 4 numbers in, normalised.
// Arrays out are read-only copies: a field is changed by assigning it whole, never through a
// copy that would change nothing.
// * ContactInterval: a tuple (start, end) of frames, inclusive.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>
#include <vector>

#include "mimic/abstraction/foot_contacts.h"

namespace pybind11::detail {

// `n` doubles of a sequence or array of shape (n,); false (no conversion) otherwise.
inline bool LoadDoubles(handle src, bool convert, pybind11::ssize_t n, double* out) {
  if (!convert && !isinstance<array_t<double>>(src)) return false;
  auto a = array_t<double, array::c_style | array::forcecast>::ensure(src);
  if (!a || a.ndim() != 1 || a.shape(0) != n) {
    PyErr_Clear();
    return false;
  }
  std::copy(a.data(), a.data() + n, out);
  return true;
}

// A new read-only (n,) array of `values`.
inline handle ReadOnlyArray(std::initializer_list<double> values) {
  array_t<double> a(static_cast<pybind11::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), a.mutable_data());
  array_proxy(a.ptr())->flags &= ~npy_api::NPY_ARRAY_WRITEABLE_;
  return a.release();
}

template <>
struct type_caster<Eigen::Vector3d> {
  PYBIND11_TYPE_CASTER(Eigen::Vector3d, const_name("numpy.ndarray[float64[3]]"));

  bool load(handle src, bool convert) { return LoadDoubles(src, convert, 3, value.data()); }

  static handle cast(const Eigen::Vector3d& v, return_value_policy, handle) {
    return ReadOnlyArray({v.x(), v.y(), v.z()});
  }
};

template <>
struct type_caster<Eigen::Quaterniond> {
  PYBIND11_TYPE_CASTER(Eigen::Quaterniond, const_name("numpy.ndarray[float64[4]] (w, x, y, z)"));

  bool load(handle src, bool convert) {
    double p[4];
    if (!LoadDoubles(src, convert, 4, p)) return false;
    const Eigen::Quaterniond q(p[0], p[1], p[2], p[3]);  // (w, x, y, z)
    const double norm = q.norm();
    value = norm > 0.0 ? Eigen::Quaterniond(q.coeffs() / norm) : q;
    return true;
  }

  static handle cast(const Eigen::Quaterniond& q, return_value_policy, handle) {
    return ReadOnlyArray({q.w(), q.x(), q.y(), q.z()});
  }
};

template <>
struct type_caster<mimic::ContactInterval> {
  PYBIND11_TYPE_CASTER(mimic::ContactInterval, const_name("tuple[int, int]"));

  bool load(handle src, bool convert) {
    make_caster<std::pair<int, int>> pair;
    if (!pair.load(src, convert)) return false;
    const auto p = cast_op<std::pair<int, int>>(pair);
    value.start = p.first;
    value.end = p.second;
    return true;
  }

  static handle cast(const mimic::ContactInterval& c, return_value_policy, handle) {
    return make_tuple(c.start, c.end).release();
  }
};

}  // namespace pybind11::detail

namespace mimic::py {

namespace pyb = pybind11;

// A field of a bound struct under its C++ name (the one place it is named).
#define MIMIC_FIELD(cls, Type, name) cls.def_readwrite(#name, &Type::name)
#define MIMIC_FIELD_RO(cls, Type, name) cls.def_readonly(#name, &Type::name)
// A C array field (T name[N]) as a read-only list.
#define MIMIC_ARRAY_FIELD_RO(cls, Type, name)                                                             \
  cls.def_property_readonly(#name, [](const Type& self) {                                                 \
    return std::vector<std::decay_t<decltype(self.name[0])>>(std::begin(self.name), std::end(self.name)); \
  })

// (Needs conversions.h.) An enum field as the core's name of its value, parsed back through the
// core's table (its InputError for a name it does not know).
#define MIMIC_ENUM_FIELD(cls, Type, name, NameOf, Parse)                      \
  cls.def_property(                                                           \
      #name, [](const Type& self) { return std::string(NameOf(self.name)); }, \
      [](Type& self, const std::string& v) { Check(Parse(v, &self.name)); })

// A double field whose NaN means "not set" (the core derives it), as None.
#define MIMIC_UNSET_FIELD(cls, Type, name)                                                                        \
  cls.def_property(                                                                                               \
      #name,                                                                                                      \
      [](const Type& self) -> pyb::object { return std::isnan(self.name) ? pyb::none() : pyb::cast(self.name); }, \
      [](Type& self, const pyb::object& v) {                                                                      \
        self.name = v.is_none() ? std::numeric_limits<double>::quiet_NaN() : v.cast<double>();                    \
      })

// (Needs conversions.h.) Per-frame vectors and quaternions as (F, 3) and (F, 4) arrays.
#define MIMIC_TRACK_FIELD_RO(cls, Type, name, Width, From)                    \
  cls.def_property_readonly(#name, [](const Type& self) {                     \
    Array a = NewArray({static_cast<pyb::ssize_t>(self.name.size()), Width}); \
    From(self.name, a.mutable_data());                                        \
    return a;                                                                 \
  })

// Call after a class's fields: sets `_fields` (the bound properties' names, in definition order:
// what Python's generic conversions walk), a repr listing them, and a keyword constructor:
// T's defaults, then each keyword set as the field of that name. An unknown keyword, or a value
// of the wrong type or shape, raises TypeError naming the class and the field; a name the core
// refuses (an enum field's) its InputError.
template <typename T, typename... Extra>
void Fields(pyb::class_<T, Extra...>& cls) {
  const std::string class_name = pyb::cast<std::string>(cls.attr("__name__"));
  pyb::list names;
  const pyb::object property = pyb::module_::import("builtins").attr("property");
  for (auto item : pyb::dict(cls.attr("__dict__"))) {  // a mappingproxy, copied in definition order
    if (pyb::isinstance(item.second, property)) names.append(item.first);
  }
  const pyb::tuple fields(names);
  cls.attr("_fields") = fields;
  cls.def(pyb::init([class_name, fields](const pyb::kwargs& kwargs) {
            pyb::object self = pyb::cast(T());
            for (auto item : kwargs) {
              const std::string key = pyb::cast<std::string>(item.first);
              if (!fields.contains(item.first)) throw pyb::type_error(class_name + "(): no field '" + key + "'");
              try {
                pyb::setattr(self, item.first, item.second);
              } catch (pyb::error_already_set& e) {
                if (!e.matches(PyExc_TypeError)) throw;  // a ValueError (a name the core refuses) as it is
                throw pyb::type_error(class_name + "(): field '" + key + "' cannot take " +
                                      pyb::cast<std::string>(pyb::repr(item.second)));
              }
            }
            return self.cast<T>();
          }),
          ("A " + class_name + " with the core's defaults, any field set by keyword.").c_str());
  cls.def("__repr__", [class_name, fields](const pyb::object& self) {
    std::string out = class_name + "(";
    for (size_t i = 0; i < fields.size(); ++i) {
      out += (i ? ", " : "") + pyb::cast<std::string>(fields[i]) + "=" +
             pyb::cast<std::string>(pyb::repr(pyb::getattr(self, fields[i])));
    }
    return out + ")";
  });
}

}  // namespace mimic::py
