#include "mimic/abstraction/tags.h"

#include "mimic/base/enum_names.h"

#include <cmath>
#include <set>

namespace mimic {
namespace {

constexpr double kUnitQuatTol = 1e-3;  // same tolerance Motion::Validate uses

bool UnitQuat(const Eigen::Quaterniond& q) {
  return q.coeffs().allFinite() && std::abs(q.norm() - 1.0) <= kUnitQuatTol;
}

}  // namespace

constexpr EnumNames<TagType, 3> kTagTypeNames = {
    {{TagType::kSelf, "SELF"}, {TagType::kFixed, "FIXED"}, {TagType::kMobile, "MOBILE"}}};
constexpr EnumNames<MobileStatus, 2> kMobileStatusNames = {
    {{MobileStatus::kFree, "FREE"}, {MobileStatus::kConstrained, "CONSTRAINED"}}};

const char* TagTypeName(TagType type) { return EnumName(kTagTypeNames, type); }
std::vector<std::string> TagTypeNames() { return EnumNameList(kTagTypeNames); }
std::vector<std::string> MobileStatusNames() { return EnumNameList(kMobileStatusNames); }

Status ParseTagType(const std::string& name, TagType* out) { return ParseEnum(kTagTypeNames, name, "type", out); }

const char* MobileStatusName(MobileStatus status) { return EnumName(kMobileStatusNames, status); }

Status ParseMobileStatus(const std::string& name, MobileStatus* out) {
  return ParseEnum(kMobileStatusNames, name, "status", out);
}

Status ValidateSensors(const Skeleton& skeleton, const std::vector<Sensor>& sensors) {
  for (size_t i = 0; i < sensors.size(); ++i) {
    const Sensor& s = sensors[i];
    const std::string who = "sensor " + std::to_string(i) + (s.name.empty() ? "" : " '" + s.name + "'");
    if (s.joint < 0 || s.joint >= skeleton.num_joints()) {
      return Status::Invalid(who + ": joint index " + std::to_string(s.joint) + " is not a joint of the skeleton (" +
                             std::to_string(skeleton.num_joints()) + " joints)");
    }
    if (!s.offset_ls.allFinite()) return Status::Invalid(who + ": offset is not finite");
  }
  return Status::Ok();
}

Status ValidateTags(const Skeleton& skeleton, const std::vector<TagSite>& tags, int num_sensors) {
  std::set<std::string> names;
  for (size_t i = 0; i < tags.size(); ++i) {
    const TagSite& t = tags[i];
    if (t.name.empty()) return Status::Invalid("tag " + std::to_string(i) + ": name is empty");
    const std::string who = "tag '" + t.name + "'";
    if (!names.insert(t.name).second) return Status::Invalid(who + ": name used by two tags");
    if (t.type != TagType::kSelf && t.type != TagType::kFixed && t.type != TagType::kMobile) {
      return Status::Invalid(who + ": unknown tag type " + std::to_string(static_cast<int>(t.type)));
    }
    if (t.type == TagType::kSelf) {
      if (t.bone < 0 || t.bone >= skeleton.num_joints()) {
        return Status::Invalid(who + ": SELF site needs a bone of the source skeleton, got joint index " +
                               std::to_string(t.bone));
      }
      if (!t.offset_ls.allFinite()) return Status::Invalid(who + ": offset is not finite");
    } else {
      if (!t.location_ws.allFinite()) return Status::Invalid(who + ": location is not finite");
      if (!UnitQuat(t.rotation_ws)) return Status::Invalid(who + ": rotation is not a unit quaternion");
    }
    if (!t.figure_ss.center.allFinite() || !UnitQuat(t.figure_ss.rotation)) {
      return Status::Invalid(who + ": figure centre or rotation is not valid");
    }
    if (!t.figure_ss.half_extents.allFinite() || (t.figure_ss.half_extents.array() < 0.0).any()) {
      return Status::Invalid(who + ": figure half extents must be finite and >= 0");
    }
    if (!std::isfinite(t.epsilon) || t.epsilon < 0.0) {
      return Status::Invalid(who + ": epsilon must be >= 0 metres (0 = default), got " + std::to_string(t.epsilon));
    }
    if (t.initial_status == MobileStatus::kConstrained) {
      if (t.type != TagType::kMobile) return Status::Invalid(who + ": only MOBILE tags can start CONSTRAINED");
      if (num_sensors <= 0) return Status::Invalid(who + ": starts CONSTRAINED but there are no sensors");
      if (t.initial_carrier < -1 || t.initial_carrier >= num_sensors) {
        return Status::Invalid(who + ": initial carrier " + std::to_string(t.initial_carrier) +
                               " is not a sensor index");
      }
    } else if (t.initial_status != MobileStatus::kFree) {
      return Status::Invalid(who + ": unknown status " + std::to_string(static_cast<int>(t.initial_status)));
    }
  }
  return Status::Ok();
}

Eigen::Vector3d SelfOffsetFromRestAxes(const Skeleton& skeleton, int bone, const Eigen::Vector3d& offset_rest_ws) {
  std::vector<Eigen::Vector3d> heads;
  std::vector<Eigen::Quaterniond> frames;
  RestPose(skeleton, &heads, &frames);
  return frames[bone].conjugate() * offset_rest_ws;
}

void GraspOffset(const PoseTrack& track, const Sensor& sensor, int frame, const Eigen::Vector3d& site_ws,
                 const Eigen::Quaterniond& site_rot_ws, CarryInterval* carry) {
  const Eigen::Quaterniond r = track.rotation(frame, sensor.joint);
  carry->grasp_offset_ls = r.conjugate() * (site_ws - SensorPoint(track, sensor, frame));
  carry->grasp_rotation_ls = (r.conjugate() * site_rot_ws).normalized();
}

void UncarriedSitePose(const PoseTrack& track, const TagSite& tag, int frame, const Eigen::Vector3d& rest_ws,
                       const Eigen::Quaterniond& rest_rot_ws, Eigen::Vector3d* site_ws, Eigen::Quaterniond* rot_ws) {
  if (tag.type == TagType::kSelf) {
    const Eigen::Quaterniond& r = track.rotation(frame, tag.bone);
    *site_ws = track.position(frame, tag.bone) + r * tag.offset_ls;
    *rot_ws = r;
  } else {
    *site_ws = rest_ws;
    *rot_ws = rest_rot_ws;
  }
}

void BuildTagTrack(const PoseTrack& track, const std::vector<Sensor>& sensors, const std::vector<TagSite>& tags,
                   const std::vector<CarryInterval>& carries, TagTrack* out) {
  const int nf = track.num_frames;
  const int nt = static_cast<int>(tags.size());
  out->num_frames = nf;
  out->num_tags = nt;
  const size_t n = static_cast<size_t>(nf) * nt;
  out->sites_ws.resize(n);
  out->rotations_ws.resize(n);
  out->carrier.assign(n, -1);
  for (int t = 0; t < nt; ++t) {
    const TagSite& tag = tags[t];
    Eigen::Vector3d rest_ws = tag.location_ws;
    Eigen::Quaterniond rest_rot = tag.rotation_ws;
    // Carries of this tag, in start order: the list is short (a handful per clip).
    size_t next = 0;
    auto next_carry = [&]() -> const CarryInterval* {
      while (next < carries.size() && carries[next].tag != t) ++next;
      return next < carries.size() ? &carries[next] : nullptr;
    };
    const CarryInterval* c = next_carry();
    for (int f = 0; f < nf; ++f) {
      const size_t i = static_cast<size_t>(f) * nt + t;
      while (c != nullptr && f > c->end) {
        ++next;
        c = next_carry();
      }
      if (c != nullptr && f >= c->start && f <= c->end) {
        const Sensor& s = sensors[c->sensor];
        const Eigen::Quaterniond& r = track.rotation(f, s.joint);
        out->sites_ws[i] = SensorPoint(track, s, f) + r * c->grasp_offset_ls;
        out->rotations_ws[i] = (r * c->grasp_rotation_ls).normalized();
        out->carrier[i] = c->sensor;
        // Put down where it was last carried.
        rest_ws = out->sites_ws[i];
        rest_rot = out->rotations_ws[i];
      } else {
        UncarriedSitePose(track, tag, f, rest_ws, rest_rot, &out->sites_ws[i], &out->rotations_ws[i]);
      }
    }
  }
}

OrientedBox WorldFigure(const TagSite& tag, const TagTrack& track, int frame, int tag_index) {
  return FigureAt(tag, track.site(frame, tag_index), track.rotation(frame, tag_index));
}

OrientedBox FigureAt(const TagSite& tag, const Eigen::Vector3d& site_ws, const Eigen::Quaterniond& rot_ws) {
  OrientedBox b;
  if (tag.figure_ss.empty()) return b;
  b.center = site_ws + rot_ws * tag.figure_ss.center;
  b.rotation = (rot_ws * tag.figure_ss.rotation).normalized();
  b.half_extents = tag.figure_ss.half_extents;
  return b;
}

SurfacePoint NearestSurfacePoint(const OrientedBox& box, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = box.rotation.conjugate() * (p - box.center);  // box axes
  const Eigen::Vector3d& h = box.half_extents;
  const Eigen::Vector3d clamped = q.cwiseMax(-h).cwiseMin(h);
  SurfacePoint out;
  const Eigen::Vector3d out_ls = q - clamped;
  const double outside = out_ls.norm();
  if (outside > 0.0) {
    out.point = box.center + box.rotation * clamped;
    out.normal = box.rotation * (out_ls / outside);
    out.signed_distance = outside;
    return out;
  }
  // Inside or on the surface: up to the nearest face (the first axis on a tie).
  int axis = 0;
  double depth = h[0] - std::abs(q[0]);
  for (int a = 1; a < 3; ++a) {
    const double d = h[a] - std::abs(q[a]);
    if (d < depth) {
      depth = d;
      axis = a;
    }
  }
  const double side = q[axis] < 0.0 ? -1.0 : 1.0;
  Eigen::Vector3d on = q;
  on[axis] = side * h[axis];
  out.point = box.center + box.rotation * on;
  out.normal = box.rotation * (side * Eigen::Vector3d::Unit(axis));
  out.signed_distance = -depth;
  return out;
}

}  // namespace mimic
