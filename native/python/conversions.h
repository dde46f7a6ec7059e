// numpy <-> core conversions: the only place where quaternion order is translated.
// Python side (like Blender): quaternions are (w, x, y, z). Eigen stores (x, y, z, w).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/status.h"

namespace mimic::py {

namespace pyb = pybind11;
using Array = pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>;

// Raised for every refused input (a Status that is not ok). Subclass of ValueError.
void RegisterErrors(pyb::module_& m);
[[noreturn]] void Raise(const Status& status);
inline void Check(const Status& status) {
  if (!status.ok()) Raise(status);
}

// Checks `a` has shape (leading..., last) and returns the count of leading rows.
// `what` names the argument and the expected shape in the ValueError, e.g. "rotations (F, J, 4)".
size_t Rows(const Array& a, int ndim, pyb::ssize_t last, const char* what);
void CheckShape(const Array& a, std::initializer_list<pyb::ssize_t> shape, const char* what);

Array NewArray(std::vector<pyb::ssize_t> shape);

std::vector<Eigen::Vector3d> ToVec3(const Array& a);
std::vector<Eigen::Quaterniond> ToQuat(const Array& a);  // (..., 4) w,x,y,z; normalised
void FromVec3(const std::vector<Eigen::Vector3d>& v, double* out);
void FromQuat(const std::vector<Eigen::Quaterniond>& q, double* out);  // writes w,x,y,z

}  // namespace mimic::py
