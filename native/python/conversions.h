// numpy <-> core conversions of function arguments and arrays (per-frame tracks); with casters.h
// the only places where quaternion order is translated. Python side (like Blender): quaternions
// are (w, x, y, z). Eigen stores (x, y, z, w).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "mimic/base/status.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/kinematics.h"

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

// The one joint lookup of every binding: a joint given by name (str) or index (int). An
// unknown name raises InputError "<who>: no joint named '<name>'"; indices are range-checked
// by the core.
int JointIndex(const Skeleton& skeleton, const pyb::handle& joint, const std::string& who);

// A {role name: joint name} dict as a bone map (validated), or None = detected from the names;
// `which` ("source", "target") names the rig in errors. Defined in mapping_bindings.cc.
BoneMap MapOrDetect(const Skeleton& skeleton, const pyb::object& map, const char* which);

std::vector<Eigen::Vector3d> ToVec3(const Array& a);
// One vector (3,) or quaternion (4,) as (w, x, y, z), normalised; `what` names it in the ValueError.
Eigen::Vector3d Vec3(const pyb::handle& h, const char* what);
Eigen::Quaterniond Quat(const pyb::handle& h, const char* what);
std::vector<Eigen::Quaterniond> ToQuat(const Array& a);  // (..., 4) w,x,y,z; normalised
// Model-space heads (F, J, 3) and frames (F, J, 4) (w, x, y, z) of `skeleton` as a PoseTrack.
PoseTrack ToPoseTrack(const Skeleton& skeleton, const Array& positions, const Array& rotations);
void FromVec3(const std::vector<Eigen::Vector3d>& v, double* out);
void FromQuat(const std::vector<Eigen::Quaterniond>& q, double* out);  // writes w,x,y,z

}  // namespace mimic::py
