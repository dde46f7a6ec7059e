#include "mimic/constraints.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace mimic {
namespace {

// A stop spanning fewer than this many smoothing sigmas has no hold: it is a touch (or a
// turnaround), whose moment is the speed minimum itself; the span's ends there are the
// smoothed approach and departure, both a few frames off the instant of contact.
constexpr double kTouchSpanSigmas = 4.0;

// Tags are visited FIXED first so that putting an object down happens before anything at the
// same stop could pick one up again.
int VisitRank(TagType t) { return t == TagType::kFixed ? 0 : (t == TagType::kSelf ? 1 : 2); }

struct TagState {
  int carrier = -1;  // sensor index, -1 = not carried
  int carry = -1;    // index into carries while carried
  Eigen::Vector3d rest_ws = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rest_rot_ws = Eigen::Quaterniond::Identity();
};

void SitePose(const PoseTrack& track, const std::vector<Sensor>& sensors, const TagSite& tag, const TagState& st,
              const std::vector<CarryInterval>& carries, int frame, Eigen::Vector3d* p, Eigen::Quaterniond* q) {
  if (st.carrier >= 0) {
    const CarryInterval& c = carries[st.carry];
    const Sensor& s = sensors[c.sensor];
    const Eigen::Quaterniond& r = track.rotation(frame, s.joint);
    *p = SensorPoint(track, s, frame) + r * c.grasp_offset_ls;
    *q = (r * c.grasp_rotation_ls).normalized();
  } else {
    UncarriedSitePose(track, tag, frame, st.rest_ws, st.rest_rot_ws, p, q);
  }
}

}  // namespace

Status ValidateConstraintSettings(const ConstraintSettings& s) {
  if (!(std::isfinite(s.smoothing_sigma_s) && s.smoothing_sigma_s > 0.0)) {
    return Status::Invalid("constraints: smoothing_sigma_s must be > 0 seconds, got " +
                           std::to_string(s.smoothing_sigma_s));
  }
  if (!(std::isfinite(s.default_epsilon) && s.default_epsilon > 0.0)) {
    return Status::Invalid("constraints: default_epsilon must be > 0 metres, got " + std::to_string(s.default_epsilon));
  }
  if (!(std::isfinite(s.hold_max_speed) && s.hold_max_speed >= 0.0)) {
    return Status::Invalid("constraints: hold_max_speed must be >= 0 m/s, got " + std::to_string(s.hold_max_speed));
  }
  if (!(std::isfinite(s.max_contact_speed) && s.max_contact_speed > 0.0)) {
    return Status::Invalid("constraints: max_contact_speed must be > 0 m/s, got " +
                           std::to_string(s.max_contact_speed));
  }
  return ValidateZeroCrossingSettings(s.zero_crossings, "constraints zero-crossings");
}

Status ValidateTrack(const Skeleton& skeleton, const PoseTrack& track, double fps) {
  if (Status s = skeleton.Validate(); !s.ok()) return s;
  if (!(std::isfinite(fps) && fps > 0.0)) return Status::Invalid("fps must be > 0, got " + std::to_string(fps));
  if (track.num_frames < 2) {
    return Status::Invalid("pose track needs at least 2 frames, got " + std::to_string(track.num_frames));
  }
  if (track.num_joints != skeleton.num_joints()) {
    return Status::Invalid("pose track has " + std::to_string(track.num_joints) + " joints, skeleton " +
                           std::to_string(skeleton.num_joints()));
  }
  if (!track.column_of.empty()) {
    bool consistent = static_cast<int>(track.column_of.size()) == track.num_joints;
    for (size_t c = 0; consistent && c < track.stored_joints.size(); ++c) {
      const int j = track.stored_joints[c];
      consistent = j >= 0 && j < track.num_joints && track.column_of[j] == static_cast<int>(c);
    }
    if (!consistent) return Status::Invalid("pose track: its joint columns do not match the skeleton");
  }
  const size_t columns = static_cast<size_t>(track.columns());
  const size_t n = static_cast<size_t>(track.num_frames) * columns;
  if (track.positions_ms.size() != n || track.rotations_ms.size() != n) {
    return Status::Invalid("pose track arrays hold " + std::to_string(track.positions_ms.size()) + " positions and " +
                           std::to_string(track.rotations_ms.size()) + " rotations, expected frames*joints = " +
                           std::to_string(n));
  }
  for (size_t i = 0; i < n; ++i) {
    if (!track.positions_ms[i].allFinite() || !track.rotations_ms[i].coeffs().allFinite()) {
      return Status::Invalid("pose track: frame " + std::to_string(i / columns) + " joint '" +
                             skeleton.names[track.joint_of_column(static_cast<int>(i % columns))] + "' is not finite");
    }
  }
  return Status::Ok();
}

Status FindSpatialConstraints(const Skeleton& skeleton, const PoseTrack& track, double fps,
                              const std::vector<Sensor>& sensors, const std::vector<TagSite>& tags,
                              const ConstraintSettings& settings, ConstraintContext* ctx, ConstraintResult* out) {
  if (Status s = ValidateTrack(skeleton, track, fps); !s.ok()) return s;
  if (Status s = ValidateSensors(skeleton, sensors); !s.ok()) return s;
  if (Status s = ValidateTags(skeleton, tags, static_cast<int>(sensors.size())); !s.ok()) return s;
  if (Status s = ValidateConstraintSettings(settings); !s.ok()) return s;
  for (const Sensor& s : sensors) {
    if (!track.has(s.joint)) return Status::Invalid("sensor '" + skeleton.names[s.joint] + "' is not in the pose track");
  }
  for (const TagSite& t : tags) {
    if (t.type == TagType::kSelf && !track.has(t.bone)) {
      return Status::Invalid("tag '" + t.name + "': bone '" + skeleton.names[t.bone] + "' is not in the pose track");
    }
  }

  const int nf = track.num_frames;
  const int ns = static_cast<int>(sensors.size());
  const int nt = static_cast<int>(tags.size());
  if (ctx->kernels.sigma_s != settings.smoothing_sigma_s || ctx->kernels.fps != fps) {
    if (Status s = MakeGaussianKernels(settings.smoothing_sigma_s, fps, &ctx->kernels); !s.ok()) return s;
  }

  out->constraints.clear();
  out->carries.clear();
  out->sensors.resize(ns);
  ctx->points.resize(nf);
  for (int s = 0; s < ns; ++s) {
    for (int f = 0; f < nf; ++f) ctx->points[f] = SensorPoint(track, sensors[s], f);
    SensorAnalysis& a = out->sensors[s];
    if (Status st = FilterTrajectory(ctx->points.data(), nf, ctx->kernels, &ctx->signal, &a.filtered); !st.ok()) {
      return st;
    }
    if (Status st = FindSpeedExtrema(a.filtered.speed.data(), a.filtered.tangential_acceleration.data(), nf,
                                     settings.zero_crossings, &a.extrema);
        !st.ok()) {
      return st;
    }
  }

  // Stops of all sensors in time order: grasps and releases by different hands interact.
  ctx->stops.clear();
  for (int s = 0; s < ns; ++s) {
    const auto& ex = out->sensors[s].extrema;
    for (int i = 0; i < static_cast<int>(ex.size()); ++i) {
      const SpeedExtremum& e = ex[i];
      if (e.kind == ExtremumKind::kMaximum && !settings.contacts_at_speed_maxima) continue;
      if (e.kind == ExtremumKind::kMinimum && e.speed > settings.max_contact_speed) continue;
      ctx->stops.push_back({s, i});
    }
  }
  std::stable_sort(ctx->stops.begin(), ctx->stops.end(), [&](const ConstraintContext::Stop& a,
                                                              const ConstraintContext::Stop& b) {
    return out->sensors[a.sensor].extrema[a.index].first_frame < out->sensors[b.sensor].extrema[b.index].first_frame;
  });

  std::vector<int> order(nt);
  for (int t = 0; t < nt; ++t) order[t] = t;
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return VisitRank(tags[a].type) < VisitRank(tags[b].type); });

  std::vector<TagState> state(nt);
  std::vector<int> carrying(ns, -1);
  for (int t = 0; t < nt; ++t) {
    state[t].rest_ws = tags[t].location_ws;
    state[t].rest_rot_ws = tags[t].rotation_ws;
    if (tags[t].type != TagType::kMobile || tags[t].initial_status != MobileStatus::kConstrained) continue;
    int c = tags[t].initial_carrier;
    if (c < 0) {
      double best = INFINITY;
      for (int s = 0; s < ns; ++s) {
        const double d = (SensorPoint(track, sensors[s], 0) - tags[t].location_ws).norm();
        if (d < best) { best = d; c = s; }
      }
    }
    CarryInterval carry;
    carry.tag = t;
    carry.sensor = c;
    carry.start = 0;
    carry.end = nf - 1;
    GraspOffset(track, sensors[c], 0, tags[t].location_ws, tags[t].rotation_ws, &carry);
    state[t].carrier = c;
    state[t].carry = static_cast<int>(out->carries.size());
    carrying[c] = t;
    out->carries.push_back(carry);
  }

  const double touch_span = kTouchSpanSigmas * settings.smoothing_sigma_s * fps;
  std::vector<int> last_constraint(static_cast<size_t>(ns) * nt, -1);
  Eigen::Vector3d site;
  Eigen::Quaterniond site_rot;
  for (const ConstraintContext::Stop& stop : ctx->stops) {
    const int s = stop.sensor;
    const SpeedExtremum& e = out->sensors[s].extrema[stop.index];
    const std::vector<Eigen::Vector3d>& p = out->sensors[s].filtered.position;
    int released_here = -1;
    for (int t : order) {
      const TagSite& tag = tags[t];
      // Its own carried object is always at the grasp offset; one just put down at this stop is
      // the same event as the release.
      if (state[t].carrier == s || t == released_here) continue;
      // A site on the sensor's own bone keeps a constant distance to it: never a contact.
      if (tag.type == TagType::kSelf && tag.bone == sensors[s].joint) continue;
      const double eps = tag.epsilon > 0.0 ? tag.epsilon : settings.default_epsilon;
      auto distance = [&](int f) {
        SitePose(track, sensors, tag, state[t], out->carries, f, &site, &site_rot);
        return (p[f] - site).norm();
      };
      int hit = -1;
      double hit_distance = 0.0;
      if (e.last_frame - e.first_frame < touch_span && distance(e.frame) < eps) {
        hit = e.frame;
        hit_distance = distance(e.frame);
      }
      for (int f = e.first_frame; f <= e.last_frame && hit < 0; ++f) {
        const double d = distance(f);
        if (d < eps) { hit = f; hit_distance = d; break; }
      }
      if (hit < 0) continue;
      const std::vector<double>& speed = out->sensors[s].filtered.speed;
      int hold_end = hit;
      while (hold_end + 1 <= e.last_frame && distance(hold_end + 1) < eps) ++hold_end;
      // Past the stop's own zero-crossings the hold goes on while the sensor is nearly still.
      if (hold_end == e.last_frame) {
        while (hold_end + 1 < nf && speed[hold_end + 1] <= settings.hold_max_speed && distance(hold_end + 1) < eps) {
          ++hold_end;
        }
      }
      int hold_start = hit;
      while (hold_start - 1 >= 0 && speed[hold_start - 1] <= settings.hold_max_speed &&
             distance(hold_start - 1) < eps) {
        --hold_start;
      }

      // One lasting contact: the sensor never left epsilon since the previous constraint with
      // this tag, so this stop only extends its hold.
      const int k = last_constraint[static_cast<size_t>(s) * nt + t];
      if (k >= 0) {
        SpatialConstraint& prev = out->constraints[k];
        bool stayed = true;
        for (int f = prev.hold_end + 1; f < hold_start && stayed; ++f) stayed = distance(f) < eps;
        if (stayed) {
          prev.hold_end = std::max(prev.hold_end, hold_end);
          continue;
        }
      }

      SpatialConstraint c;
      c.frame = hit;
      c.hold_start = hold_start;
      c.hold_end = hold_end;
      c.event_frame = e.frame;
      c.sensor = s;
      c.tag = t;
      c.type = tag.type;
      c.distance = hit_distance;
      // Averaged over the hold from arrival on: the smoothed point at arrival still leans a few
      // millimetres back along the approach, and the hold's samples average the noise away.
      Eigen::Vector3d sum_ws = Eigen::Vector3d::Zero(), sum_ls = Eigen::Vector3d::Zero();
      for (int f = hit; f <= hold_end; ++f) {
        sum_ws += p[f];
        if (tag.type == TagType::kSelf) {
          sum_ls += track.rotation(f, tag.bone).conjugate() * (p[f] - track.position(f, tag.bone));
        }
      }
      const double count = hold_end - hit + 1;
      c.location_ws = sum_ws / count;
      if (tag.type == TagType::kSelf) {
        c.bone = tag.bone;
        c.location = sum_ls / count;
      } else {
        c.location = c.location_ws;
      }
      SitePose(track, sensors, tag, state[t], out->carries, hit, &site, &site_rot);
      if (tag.type == TagType::kFixed && carrying[s] >= 0) {
        // Put down: the object rests where the sensor holds it at this frame.
        const int m = carrying[s];
        CarryInterval& carry = out->carries[state[m].carry];
        carry.end = hit;
        SitePose(track, sensors, tags[m], state[m], out->carries, hit, &state[m].rest_ws, &state[m].rest_rot_ws);
        state[m].carrier = -1;
        state[m].carry = -1;
        carrying[s] = -1;
        released_here = m;
        c.action = ConstraintAction::kRelease;
        c.released_tag = m;
      } else if (tag.type == TagType::kMobile && state[t].carrier < 0 && carrying[s] < 0 && t != released_here) {
        CarryInterval carry;
        carry.tag = t;
        carry.sensor = s;
        carry.start = hit;
        carry.end = nf - 1;
        GraspOffset(track, sensors[s], hit, site, site_rot, &carry);
        // The object is still at rest while the hand holds it before lifting: averaging the
        // offset over that hold removes the single grasp frame's sensor noise.
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (int f = hit; f <= hold_end; ++f) {
          SitePose(track, sensors, tag, state[t], out->carries, f, &site, &site_rot);
          sum += track.rotation(f, sensors[s].joint).conjugate() * (site - SensorPoint(track, sensors[s], f));
        }
        carry.grasp_offset_ls = sum / static_cast<double>(hold_end - hit + 1);
        state[t].carrier = s;
        state[t].carry = static_cast<int>(out->carries.size());
        carrying[s] = t;
        out->carries.push_back(carry);
        c.action = ConstraintAction::kGrasp;
      }
      last_constraint[static_cast<size_t>(s) * nt + t] = static_cast<int>(out->constraints.size());
      out->constraints.push_back(c);
    }
  }

  std::stable_sort(out->constraints.begin(), out->constraints.end(),
                   [](const SpatialConstraint& a, const SpatialConstraint& b) { return a.frame < b.frame; });
  for (size_t i = 0; i < out->constraints.size(); ++i) out->constraints[i].id = static_cast<int>(i);
  // BuildTagTrack wants each tag's carries in start order; they were opened chronologically.
  BuildTagTrack(track, sensors, tags, out->carries, &out->tags);
  return Status::Ok();
}

}  // namespace mimic
