// Rotations: Euler angles in any axis order (as BVH channels list them) <-> quaternions,
// and the one axis change between BVH's Y-up and Blender's Z-up world.
//
// Quaternions are Eigen::Quaterniond (storage x, y, z, w). Angles are radians.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <string>

namespace mimic {

// An ordered product of up to three rotations about coordinate axes: axes[i] in {0,1,2} = {X,Y,Z}.
// R = R_axes[0](a0) * R_axes[1](a1) * R_axes[2](a2), i.e. the order BVH channels are listed in
// ("Zrotation Xrotation Yrotation" -> axes {2,0,1}). A vector in the child frame is rotated by
// the last-listed axis first.
struct EulerOrder {
  std::array<int, 3> axes{2, 0, 1};
  int count = 3;  // 1..3; BVH allows fewer than three rotation channels

  // "ZXY", "XYZ", ... (case-insensitive); returns false on anything else.
  static bool Parse(const std::string& letters, EulerOrder* out);
  std::string Name() const;
  // True when the three axes are distinct (the only orders QuatToEuler decomposes into).
  bool IsTaitBryan() const;
};

// Compose; angles[i] belongs to order.axes[i] (unused entries ignored).
Eigen::Quaterniond EulerToQuat(const Eigen::Vector3d& angles_rad, const EulerOrder& order);

// Decompose q into Tait-Bryan angles for `order` (must satisfy IsTaitBryan()).
// Middle angle in [-pi/2, pi/2], others in (-pi, pi]; at gimbal lock the last angle is 0.
Eigen::Vector3d QuatToEuler(const Eigen::Quaterniond& q, const EulerOrder& order);

// Like QuatToEuler, but picks among the two equivalent solutions and 2*pi wraps the one
// closest to `previous_rad`, so angle curves written frame by frame do not jump.
Eigen::Vector3d QuatToEulerNear(const Eigen::Quaterniond& q, const EulerOrder& order,
                                const Eigen::Vector3d& previous_rad);

// BVH (Y up) -> Blender (Z up): (x, y, z) -> (x, -z, y), as Blender's own BVH importer does.
Eigen::Matrix3d YUpToZUp();
// Rotation matrix R given in Y-up coordinates, expressed in Z-up coordinates: C R C^T.
Eigen::Quaterniond YUpToZUp(const Eigen::Quaterniond& q_yup);
Eigen::Quaterniond ZUpToYUp(const Eigen::Quaterniond& q_zup);

// q or -q, whichever lies in the same hemisphere as `reference` (keeps curves continuous).
inline Eigen::Quaterniond SameHemisphere(const Eigen::Quaterniond& q, const Eigen::Quaterniond& reference) {
  return q.dot(reference) < 0.0 ? Eigen::Quaterniond(-q.w(), -q.x(), -q.y(), -q.z()) : q;
}

// A quaternion that can stand for a rotation once normalised: finite and not (near) zero.
inline bool IsUsableRotation(const Eigen::Quaterniond& q) { return q.coeffs().allFinite() && q.squaredNorm() > 1e-12; }

}  // namespace mimic
