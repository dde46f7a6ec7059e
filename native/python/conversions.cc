#include "conversions.h"

namespace mimic::py {
namespace {
pyb::object* g_input_error = nullptr;
}

void RegisterErrors(pyb::module_& m) {
  static pyb::exception<std::runtime_error> exc(m, "InputError", PyExc_ValueError);
  g_input_error = &exc;
  m.attr("InputError").attr("__doc__") =
      "Input refused by the native core (bad file, bad values, unknown name). Subclass of ValueError; "
      "str() is a one-line message naming the culprit.";
}

void Raise(const Status& status) {
  // Decoded leniently: a message quoting a non-UTF-8 file must still reach Python intact.
  PyObject* message =
      PyUnicode_DecodeUTF8(status.message.data(), static_cast<Py_ssize_t>(status.message.size()), "backslashreplace");
  if (message == nullptr) {
    PyErr_Clear();
    PyErr_SetString(g_input_error->ptr(), "(the native error message could not be decoded)");
  } else {
    PyErr_SetObject(g_input_error->ptr(), message);
    Py_DECREF(message);
  }
  throw pyb::error_already_set();
}

size_t Rows(const Array& a, int ndim, pyb::ssize_t last, const char* what) {
  if (a.ndim() != ndim || a.shape(ndim - 1) != last) {
    throw pyb::value_error(std::string("expected ") + what + " array, got ndim " + std::to_string(a.ndim()));
  }
  size_t rows = 1;
  for (int i = 0; i < ndim - 1; ++i) rows *= static_cast<size_t>(a.shape(i));
  return rows;
}

int JointIndex(const Skeleton& s, const pyb::handle& h, const std::string& who) {
  if (pyb::isinstance<pyb::str>(h)) {
    const std::string name = pyb::cast<std::string>(h);
    const int j = s.Find(name);
    if (j < 0) Raise(Status::NotFound(who + ": no joint named '" + name + "'"));
    return j;
  }
  return pyb::cast<int>(h);
}

void CheckShape(const Array& a, std::initializer_list<pyb::ssize_t> shape, const char* what) {
  bool ok = a.ndim() == static_cast<pyb::ssize_t>(shape.size());
  int i = 0;
  for (pyb::ssize_t s : shape) {
    if (!ok) break;
    if (s >= 0 && a.shape(i) != s) ok = false;
    ++i;
  }
  if (!ok) {
    std::string got = "(";
    for (pyb::ssize_t k = 0; k < a.ndim(); ++k) got += (k ? ", " : "") + std::to_string(a.shape(k));
    throw pyb::value_error(std::string("expected ") + what + ", got shape " + got + ")");
  }
}

Array NewArray(std::vector<pyb::ssize_t> shape) { return Array(shape); }

std::vector<Eigen::Vector3d> ToVec3(const Array& a) {
  const size_t n = static_cast<size_t>(a.size() / 3);
  std::vector<Eigen::Vector3d> out(n);
  const double* p = a.data();
  for (size_t i = 0; i < n; ++i) out[i] = Eigen::Vector3d(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
  return out;
}

std::vector<Eigen::Quaterniond> ToQuat(const Array& a) {
  const size_t n = static_cast<size_t>(a.size() / 4);
  std::vector<Eigen::Quaterniond> out(n);
  const double* p = a.data();
  for (size_t i = 0; i < n; ++i) {
    Eigen::Quaterniond q(p[4 * i], p[4 * i + 1], p[4 * i + 2], p[4 * i + 3]);  // (w, x, y, z)
    const double norm = q.norm();
    out[i] = norm > 0.0 ? Eigen::Quaterniond(q.coeffs() / norm) : q;
  }
  return out;
}

Eigen::Vector3d Vec3(const pyb::handle& h, const char* what) {
  Array a = pyb::cast<Array>(h);
  CheckShape(a, {3}, what);
  return Eigen::Vector3d(a.at(0), a.at(1), a.at(2));
}

Eigen::Quaterniond Quat(const pyb::handle& h, const char* what) {
  Array a = pyb::cast<Array>(h);
  CheckShape(a, {4}, what);
  return ToQuat(a)[0];
}

PoseTrack ToPoseTrack(const Skeleton& skeleton, const Array& positions, const Array& rotations) {
  CheckShape(positions, {-1, skeleton.num_joints(), 3}, "positions of shape (F, J, 3) metres, model space");
  CheckShape(rotations, {positions.shape(0), skeleton.num_joints(), 4}, "rotations of shape (F, J, 4) as (w, x, y, z)");
  PoseTrack track;
  track.num_frames = static_cast<int>(positions.shape(0));
  track.num_joints = skeleton.num_joints();
  track.positions_ms = ToVec3(positions);
  track.rotations_ms = ToQuat(rotations);
  return track;
}

void FromVec3(const std::vector<Eigen::Vector3d>& v, double* out) {
  for (size_t i = 0; i < v.size(); ++i) {
    out[3 * i] = v[i].x();
    out[3 * i + 1] = v[i].y();
    out[3 * i + 2] = v[i].z();
  }
}

void FromQuat(const std::vector<Eigen::Quaterniond>& q, double* out) {
  for (size_t i = 0; i < q.size(); ++i) {
    out[4 * i] = q[i].w();
    out[4 * i + 1] = q[i].x();
    out[4 * i + 2] = q[i].y();
    out[4 * i + 3] = q[i].z();
  }
}

}  // namespace mimic::py
