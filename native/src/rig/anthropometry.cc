#include "mimic/rig/anthropometry.h"

#include <algorithm>
#include <cmath>

#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

// CDC 2000 growth charts, 50th percentile, mean of girls and boys (metres), ages 2..18.
constexpr double kStature[] = {0.87, 0.95, 1.02, 1.09, 1.15, 1.22, 1.28, 1.33, 1.39,
                               1.44, 1.50, 1.57, 1.63, 1.67, 1.70, 1.71, 1.72};
constexpr int kAges = sizeof(kStature) / sizeof(kStature[0]);

enum Group { kTrunk = 0, kNeck, kHead, kArm, kHand, kLeg, kFoot, kGroups };

// Relative factor per group at t = 1 (age 2) minus 1; linear in t (see header).
constexpr double kYouth[kGroups] = {0.036, -0.107, 0.355, -0.053, -0.036, -0.071, -0.018};

Group GroupOfRole(Role r) {
  if (r == Role::kNeck) return kNeck;
  if (r == Role::kHead || r == Role::kLeftEye || r == Role::kRightEye) return kHead;
  if (r == Role::kLeftUpperArm || r == Role::kLeftForearm || r == Role::kRightUpperArm || r == Role::kRightForearm)
    return kArm;
  if (r == Role::kLeftHand || r == Role::kRightHand || r >= Role::kLeftThumb1) return kHand;
  if (r == Role::kLeftThigh || r == Role::kLeftShin || r == Role::kRightThigh || r == Role::kRightShin) return kLeg;
  if (r == Role::kLeftFoot || r == Role::kLeftToes || r == Role::kRightFoot || r == Role::kRightToes) return kFoot;
  return kTrunk;  // hips, spine, chest, clavicles (shoulder width)
}

}  // namespace

double StatureForAge(double age_years) {
  const double a = std::clamp(age_years, 2.0, 18.0) - 2.0;
  const int i = std::min(static_cast<int>(a), kAges - 2);
  const double u = a - i;
  return kStature[i] * (1.0 - u) + kStature[i + 1] * u;
}

double AgeForStature(double stature_m) {
  if (stature_m <= kStature[0]) return 2.0;
  for (int i = 0; i + 1 < kAges; ++i) {
    if (stature_m <= kStature[i + 1]) return 2.0 + i + (stature_m - kStature[i]) / (kStature[i + 1] - kStature[i]);
  }
  return 18.0;
}

double EstimateStature(const Skeleton& skeleton, const BoneMap& map) {
  std::vector<Eigen::Vector3d> heads;
  std::vector<Eigen::Quaterniond> rots;
  RestPose(skeleton, &heads, &rots);
  double lo = heads[0].z(), hi = heads[0].z();
  int top = 0;
  bool top_is_end = false;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    lo = std::min(lo, heads[j].z());
    if (heads[j].z() > hi) {
      hi = heads[j].z();
      top = j;
      top_is_end = false;
    }
    if (skeleton.has_end_site[j]) {
      const Eigen::Vector3d e = heads[j] + rots[j] * skeleton.end_sites_ls[j];
      lo = std::min(lo, e.z());
      if (e.z() > hi) {
        hi = e.z();
        top = j;
        top_is_end = true;
      }
    }
  }
  const double extent = hi - lo;
  const int head = map[Role::kHead];
  bool in_head = false;
  for (int p = top; p >= 0 && head >= 0; p = skeleton.parents[p]) in_head |= p == head;
  const bool skull_missing = in_head && !(top == head && top_is_end);
  return skull_missing ? extent * 1.075 : extent;
}

Result<BodyScaleResult> DeriveScaledSkeleton(const Skeleton& adult, const BoneMap& map,
                                             const BodyScaleOptions& options) {
  if (Status st = adult.Validate(); !st.ok()) return st;
  if (Status st = map.Validate(adult); !st.ok()) return st;
  for (Role r : {Role::kHips, Role::kHead, Role::kLeftHand, Role::kRightHand, Role::kLeftFoot, Role::kRightFoot}) {
    if (map[r] < 0) return Status::Invalid(std::string("body scaling needs the '") + RoleName(r) + "' role mapped");
  }
  const bool has_age = std::isfinite(options.age_years) && options.age_years >= 0.0;
  const bool has_stature = std::isfinite(options.stature_m) && options.stature_m > 0.0;
  if (!has_age && !has_stature) return Status::Invalid("give an age (years >= 0) or a stature (metres > 0)");
  if (has_stature && (options.stature_m < 0.5 || options.stature_m > 2.5)) {
    return Status::Invalid("stature " + std::to_string(options.stature_m) + " m is outside 0.5..2.5 m");
  }
  BodyScaleResult out;
  out.age_years = has_age ? options.age_years : AgeForStature(options.stature_m);
  const double stature = has_stature ? options.stature_m : StatureForAge(options.age_years);
  const double t = std::clamp((18.0 - out.age_years) / 16.0, 0.0, 1.0);

  const int n = adult.num_joints();
  std::vector<int> group(n, kTrunk);
  std::vector<int> role_group(n, -1);
  for (int r = 0; r < kRoleCount; ++r) {
    if (map.joints[r] >= 0) role_group[map.joints[r]] = GroupOfRole(static_cast<Role>(r));
  }
  for (int j = 0; j < n; ++j)
    group[j] = role_group[j] >= 0 ? role_group[j] : (j == 0 ? kTrunk : group[adult.parents[j]]);

  Skeleton s = adult;
  for (int j = 0; j < n; ++j) {
    const int p = adult.parents[j];
    if (p >= 0) s.rest_offsets_ls[j] *= 1.0 + kYouth[group[p]] * t;
    s.end_sites_ls[j] *= 1.0 + kYouth[group[j]] * t;
  }
  const double base = EstimateStature(s, map);
  if (!(base > 1e-6)) return Status::Invalid("skeleton has no height to scale");
  out.uniform_ratio = stature / base;
  for (int j = 0; j < n; ++j) {
    s.rest_offsets_ls[j] *= out.uniform_ratio;
    s.end_sites_ls[j] *= out.uniform_ratio;
  }
  out.stature_m = EstimateStature(s, map);
  out.skeleton = std::move(s);
  return out;
}

}  // namespace mimic
