#include "mimic/abstraction/constraints.h"

#include "mimic/base/enum_names.h"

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

constexpr EnumNames<ConstraintAction, 3> kActionNames = {{{ConstraintAction::kContact, "CONTACT"},
                                                          {ConstraintAction::kGrasp, "GRASP"},
                                                          {ConstraintAction::kRelease, "RELEASE"}}};

const char* ConstraintActionName(ConstraintAction a) { return EnumName(kActionNames, a); }

Status ParseConstraintAction(const std::string& name, ConstraintAction* out) {
  return ParseEnum(kActionNames, name, "action", out);
}

Status ValidateConstraintSettings(const ConstraintSettings& s) {
  if (!(std::isfinite(s.smoothing_sigma_s) && s.smoothing_sigma_s > 0.0)) {
    return Status::Invalid("constraints: smoothing_sigma_s must be > 0 seconds, got " +
                           std::to_string(s.smoothing_sigma_s));
  }
  if (!(std::isfinite(s.default_epsilon) && s.default_epsilon > 0.0)) {
    return Status::Invalid("constraints: default_epsilon must be > 0 metres, got " + std::to_string(s.default_epsilon));
  }
  if (!(std::isfinite(s.surface_epsilon) && s.surface_epsilon > 0.0)) {
    return Status::Invalid("constraints: surface_epsilon must be > 0 metres, got " + std::to_string(s.surface_epsilon));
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
                           std::to_string(track.rotations_ms.size()) +
                           " rotations, expected frames*joints = " + std::to_string(n));
  }
  for (size_t i = 0; i < n; ++i) {
    if (!track.positions_ms[i].allFinite() || !track.rotations_ms[i].coeffs().allFinite()) {
      return Status::Invalid("pose track: frame " + std::to_string(i / columns) + " joint '" +
                             skeleton.names[track.joint_of_column(static_cast<int>(i % columns))] + "' is not finite");
    }
  }
  return Status::Ok();
}

namespace {

Status CheckInputs(const Skeleton& skeleton, const PoseTrack& track, double fps, const std::vector<Sensor>& sensors,
                   const std::vector<TagSite>& tags, const ConstraintSettings& settings) {
  if (Status s = ValidateTrack(skeleton, track, fps); !s.ok()) return s;
  if (Status s = ValidateSensors(skeleton, sensors); !s.ok()) return s;
  if (Status s = ValidateTags(skeleton, tags, static_cast<int>(sensors.size())); !s.ok()) return s;
  if (Status s = ValidateConstraintSettings(settings); !s.ok()) return s;
  for (const Sensor& s : sensors) {
    if (!track.has(s.joint))
      return Status::Invalid("sensor '" + skeleton.names[s.joint] + "' is not in the pose track");
  }
  for (const TagSite& t : tags) {
    if (t.type == TagType::kSelf && !track.has(t.bone)) {
      return Status::Invalid("tag '" + t.name + "': bone '" + skeleton.names[t.bone] + "' is not in the pose track");
    }
  }
  return Status::Ok();
}

// Each sensor's smoothed trajectory and speed extrema into out->sensors.
Status AnalyseSensors(const PoseTrack& track, double fps, const std::vector<Sensor>& sensors,
                      const ConstraintSettings& settings, ConstraintContext* ctx, ConstraintResult* out) {
  const int nf = track.num_frames;
  const int ns = static_cast<int>(sensors.size());
  if (ctx->kernels.sigma_s != settings.smoothing_sigma_s || ctx->kernels.fps != fps) {
    if (Status s = MakeGaussianKernels(settings.smoothing_sigma_s, fps, &ctx->kernels); !s.ok()) return s;
  }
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
  return Status::Ok();
}

// Stops of all sensors in time order: grasps and releases by different hands interact.
void CollectStops(const ConstraintSettings& settings, const ConstraintResult& out, ConstraintContext* ctx) {
  ctx->stops.clear();
  for (int s = 0; s < static_cast<int>(out.sensors.size()); ++s) {
    const auto& ex = out.sensors[s].extrema;
    for (int i = 0; i < static_cast<int>(ex.size()); ++i) {
      const SpeedExtremum& e = ex[i];
      if (e.kind == ExtremumKind::kMaximum && !settings.contacts_at_speed_maxima) continue;
      if (e.kind == ExtremumKind::kMinimum && e.speed > settings.max_contact_speed) continue;
      ctx->stops.push_back({s, i});
    }
  }
  std::stable_sort(
      ctx->stops.begin(), ctx->stops.end(), [&](const ConstraintContext::Stop& a, const ConstraintContext::Stop& b) {
        return out.sensors[a.sensor].extrema[a.index].first_frame < out.sensors[b.sensor].extrema[b.index].first_frame;
      });
}

// MOBILE tags CONSTRAINED from the start: carried from frame 0 by their carrier (else the
// nearest sensor then).
void StartCarries(const PoseTrack& track, const std::vector<Sensor>& sensors, const std::vector<TagSite>& tags,
                  std::vector<TagState>* state, std::vector<int>* carrying, ConstraintResult* out) {
  const int ns = static_cast<int>(sensors.size());
  for (int t = 0; t < static_cast<int>(tags.size()); ++t) {
    (*state)[t].rest_ws = tags[t].location_ws;
    (*state)[t].rest_rot_ws = tags[t].rotation_ws;
    if (tags[t].type != TagType::kMobile || tags[t].initial_status != MobileStatus::kConstrained) continue;
    int c = tags[t].initial_carrier;
    if (c < 0) {
      double best = INFINITY;
      for (int s = 0; s < ns; ++s) {
        const double d = (SensorPoint(track, sensors[s], 0) - tags[t].location_ws).norm();
        if (d < best) {
          best = d;
          c = s;
        }
      }
    }
    CarryInterval carry;
    carry.tag = t;
    carry.sensor = c;
    carry.start = 0;
    carry.end = track.num_frames - 1;
    GraspOffset(track, sensors[c], 0, tags[t].location_ws, tags[t].rotation_ws, &carry);
    (*state)[t].carrier = c;
    (*state)[t].carry = static_cast<int>(out->carries.size());
    (*carrying)[c] = t;
    out->carries.push_back(carry);
  }
}

// Distance (metres) from a sensor's smoothed point to one tag site, per frame.
struct SiteDistance {
  const PoseTrack& track;
  const std::vector<Sensor>& sensors;
  const TagSite& tag;
  const TagState& state;
  const std::vector<CarryInterval>& carries;
  const std::vector<Eigen::Vector3d>& points;
  bool surface = false;  // to the tag's figure (0 inside) instead of its site
  double operator()(int f) const {
    Eigen::Vector3d site;
    Eigen::Quaterniond site_rot;
    SitePose(track, sensors, tag, state, carries, f, &site, &site_rot);
    if (surface) return std::max(0.0, NearestSurfacePoint(FigureAt(tag, site, site_rot), points[f]).signed_distance);
    return (points[f] - site).norm();
  }
};

// A tag whose figure a sensor not carrying anything can touch anywhere: FIXED, or MOBILE at rest.
bool SurfaceTag(const TagSite& tag, const TagState& st) {
  return !tag.figure_ss.empty() && tag.type != TagType::kSelf && st.carrier < 0;
}

// A contact at stop `e`: its first frame within eps (the stop's own moment for a touch) and the
// hold around it. hit < 0: no contact.
struct Hold {
  int hit = -1;
  double distance = 0.0;
  int start = -1, end = -1;
};
Hold FindHold(const SpeedExtremum& e, const std::vector<double>& speed, int nf, double eps, double touch_span,
              const ConstraintSettings& settings, const SiteDistance& distance) {
  Hold h;
  if (e.last_frame - e.first_frame < touch_span && distance(e.frame) < eps) {
    h.hit = e.frame;
    h.distance = distance(e.frame);
  }
  for (int f = e.first_frame; f <= e.last_frame && h.hit < 0; ++f) {
    const double d = distance(f);
    if (d < eps) {
      h.hit = f;
      h.distance = d;
      break;
    }
  }
  if (h.hit < 0) return h;
  h.end = h.hit;
  while (h.end + 1 <= e.last_frame && distance(h.end + 1) < eps) ++h.end;
  // Past the stop's own zero-crossings the hold goes on while the sensor is nearly still.
  if (h.end == e.last_frame) {
    while (h.end + 1 < nf && speed[h.end + 1] <= settings.hold_max_speed && distance(h.end + 1) < eps) ++h.end;
  }
  h.start = h.hit;
  while (h.start - 1 >= 0 && speed[h.start - 1] <= settings.hold_max_speed && distance(h.start - 1) < eps) --h.start;
  return h;
}

// The constraint's location, averaged over the hold from arrival on: the smoothed point at
// arrival still leans a few millimetres back along the approach, and the hold's samples
// average the noise away.
void AverageLocation(const PoseTrack& track, const TagSite& tag, const std::vector<Eigen::Vector3d>& p, int hit,
                     int hold_end, SpatialConstraint* c) {
  Eigen::Vector3d sum_ws = Eigen::Vector3d::Zero(), sum_ls = Eigen::Vector3d::Zero();
  for (int f = hit; f <= hold_end; ++f) {
    sum_ws += p[f];
    if (tag.type == TagType::kSelf)
      sum_ls += track.rotation(f, tag.bone).conjugate() * (p[f] - track.position(f, tag.bone));
  }
  const double count = hold_end - hit + 1;
  c->location_ws = sum_ws / count;
  if (tag.type == TagType::kSelf) {
    c->bone = tag.bone;
    c->location = sum_ls / count;
  } else {
    c->location = c->location_ws;
  }
}

// A surface contact's location: the held point (averaged as above), on the figure's surface
// if it was inside the figure; the figure is at rest during the hold (not carried).
void SurfaceLocation(const PoseTrack& track, const std::vector<Sensor>& sensors, const TagSite& tag, const TagState& st,
                     const std::vector<CarryInterval>& carries, const std::vector<Eigen::Vector3d>& p, int hit,
                     int hold_end, SpatialConstraint* c) {
  AverageLocation(track, tag, p, hit, hold_end, c);
  Eigen::Vector3d site;
  Eigen::Quaterniond site_rot;
  SitePose(track, sensors, tag, st, carries, hit, &site, &site_rot);
  const SurfacePoint sp = NearestSurfacePoint(FigureAt(tag, site, site_rot), c->location_ws);
  c->on_surface = true;
  c->surface_point = sp.point;
  c->surface_normal = sp.normal;
  c->location = sp.point + std::max(sp.signed_distance, 0.0) * sp.normal;
  c->location_ws = c->location;  // what the goal keeps (constraint_goals.h reads location_ws)
}

// What the contact of sensor s with tag t does to carried objects: a FIXED tag puts down what
// s carries (returns the tag released), a free MOBILE tag is grasped. Returns -1 otherwise.
int PutDownOrGrasp(const PoseTrack& track, const std::vector<Sensor>& sensors, const std::vector<TagSite>& tags, int s,
                   int t, int hit, int hold_end, int released_here, std::vector<TagState>* state,
                   std::vector<int>* carrying, SpatialConstraint* c, ConstraintResult* out) {
  const TagSite& tag = tags[t];
  std::vector<TagState>& st = *state;
  Eigen::Vector3d site;
  Eigen::Quaterniond site_rot;
  SitePose(track, sensors, tag, st[t], out->carries, hit, &site, &site_rot);
  if (tag.type == TagType::kFixed && (*carrying)[s] >= 0) {
    // Put down: the object rests where the sensor holds it at this frame.
    const int m = (*carrying)[s];
    CarryInterval& carry = out->carries[st[m].carry];
    carry.end = hit;
    SitePose(track, sensors, tags[m], st[m], out->carries, hit, &st[m].rest_ws, &st[m].rest_rot_ws);
    st[m].carrier = -1;
    st[m].carry = -1;
    (*carrying)[s] = -1;
    c->action = ConstraintAction::kRelease;
    c->released_tag = m;
    return m;
  }
  if (tag.type == TagType::kMobile && st[t].carrier < 0 && (*carrying)[s] < 0 && t != released_here) {
    CarryInterval carry;
    carry.tag = t;
    carry.sensor = s;
    carry.start = hit;
    carry.end = track.num_frames - 1;
    GraspOffset(track, sensors[s], hit, site, site_rot, &carry);
    // The object is still at rest while the hand holds it before lifting: averaging the
    // offset over that hold removes the single grasp frame's sensor noise.
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int f = hit; f <= hold_end; ++f) {
      SitePose(track, sensors, tag, st[t], out->carries, f, &site, &site_rot);
      sum += track.rotation(f, sensors[s].joint).conjugate() * (site - SensorPoint(track, sensors[s], f));
    }
    carry.grasp_offset_ls = sum / static_cast<double>(hold_end - hit + 1);
    st[t].carrier = s;
    st[t].carry = static_cast<int>(out->carries.size());
    (*carrying)[s] = t;
    out->carries.push_back(carry);
    c->action = ConstraintAction::kGrasp;
  }
  return -1;
}

// Near misses (see constraints.h): for each tag no constraint names, each sensor's closest
// approach, on the frames of its stops (every frame when it has none), by the distance the rule
// measures there: to the figure where a surface contact could be found, else to the site.
void FindNearMisses(const std::vector<Sensor>& sensors, const std::vector<TagSite>& tags,
                    const ConstraintSettings& settings, const ConstraintContext& ctx, ConstraintResult* out) {
  out->near_misses.clear();
  const int nt = static_cast<int>(tags.size()), ns = static_cast<int>(sensors.size());
  const int nf = out->tags.num_frames;
  std::vector<char> touched(nt, 0);
  for (const SpatialConstraint& c : out->constraints) {
    touched[c.tag] = 1;
    if (c.released_tag >= 0) touched[c.released_tag] = 1;
  }
  std::vector<char> in_stop;
  for (int s = 0; s < ns; ++s) {
    in_stop.assign(nf, 0);
    bool stops = false;
    for (const ConstraintContext::Stop& stop : ctx.stops) {
      if (stop.sensor != s) continue;
      const SpeedExtremum& e = out->sensors[s].extrema[stop.index];
      for (int f = std::max(0, e.first_frame); f <= std::min(nf - 1, e.last_frame); ++f) in_stop[f] = 1;
      stops = true;
    }
    const std::vector<Eigen::Vector3d>& p = out->sensors[s].filtered.position;
    for (int t = 0; t < nt; ++t) {
      const TagSite& tag = tags[t];
      if (touched[t] || (tag.type == TagType::kSelf && tag.bone == sensors[s].joint)) continue;
      NearMiss m;
      m.sensor = s;
      m.tag = t;
      m.distance = INFINITY;
      const double eps = tag.epsilon > 0.0 ? tag.epsilon : settings.default_epsilon;
      m.threshold = eps;
      m.stopped = stops;
      for (int f = 0; f < nf; ++f) {
        const int carrier = out->tags.carrier[static_cast<size_t>(f) * nt + t];
        if ((stops && !in_stop[f]) || carrier == s) continue;
        // The margin left to each rule's threshold says which one came closest.
        const double site = (p[f] - out->tags.site(f, t)).norm();
        double d = site, threshold = eps;
        bool to_surface = false;
        if (settings.surface_contacts && !tag.figure_ss.empty() && tag.type != TagType::kSelf && carrier < 0) {
          const double gap =
              std::max(0.0, NearestSurfacePoint(WorldFigure(tag, out->tags, f, t), p[f]).signed_distance);
          const double surface_eps = std::min(eps, settings.surface_epsilon);
          if (gap - surface_eps < site - eps) {
            d = gap;
            threshold = surface_eps;
            to_surface = true;
          }
        }
        if (d - threshold < m.distance - m.threshold) {
          m.distance = d;
          m.threshold = threshold;
          m.to_surface = to_surface;
          m.frame = f;
        }
      }
      if (std::isfinite(m.distance)) out->near_misses.push_back(m);
    }
  }
  std::stable_sort(out->near_misses.begin(), out->near_misses.end(),  // closest first, by distance as asked
                   [](const NearMiss& a, const NearMiss& b) { return a.distance < b.distance; });
}

}  // namespace

Status FindSpatialConstraints(const Skeleton& skeleton, const PoseTrack& track, double fps,
                              const std::vector<Sensor>& sensors, const std::vector<TagSite>& tags,
                              const ConstraintSettings& settings, ConstraintContext* ctx, ConstraintResult* out) {
  if (Status s = CheckInputs(skeleton, track, fps, sensors, tags, settings); !s.ok()) return s;
  const int nf = track.num_frames;
  const int ns = static_cast<int>(sensors.size());
  const int nt = static_cast<int>(tags.size());
  out->constraints.clear();
  out->carries.clear();
  if (Status s = AnalyseSensors(track, fps, sensors, settings, ctx, out); !s.ok()) return s;
  CollectStops(settings, *out, ctx);

  std::vector<int> order(nt);
  for (int t = 0; t < nt; ++t) order[t] = t;
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return VisitRank(tags[a].type) < VisitRank(tags[b].type); });
  std::vector<TagState> state(nt);
  std::vector<int> carrying(ns, -1);
  StartCarries(track, sensors, tags, &state, &carrying, out);

  const double touch_span = kTouchSpanSigmas * settings.smoothing_sigma_s * fps;
  std::vector<int> last_constraint(static_cast<size_t>(ns) * nt, -1);
  for (const ConstraintContext::Stop& stop : ctx->stops) {
    const int s = stop.sensor;
    const SpeedExtremum& e = out->sensors[s].extrema[stop.index];
    const std::vector<Eigen::Vector3d>& p = out->sensors[s].filtered.position;
    int released_here = -1;
    // The contact with tag t found at this stop (hold h, distance as measured by `distance`):
    // extends the previous constraint with t when the sensor never left since (for a surface,
    // never left the held place either), else a new constraint.
    auto add = [&](int t, const Hold& h, const SiteDistance& distance, double eps, bool surface) {
      const TagSite& tag = tags[t];
      const int k = last_constraint[static_cast<size_t>(s) * nt + t];
      if (k >= 0) {
        SpatialConstraint& prev = out->constraints[k];
        bool stayed = true;
        for (int f = prev.hold_end + 1; f < h.start && stayed; ++f) {
          stayed = distance(f) < eps && (!surface || (p[f] - prev.location_ws).norm() < eps);
        }
        if (stayed) {
          prev.hold_end = std::max(prev.hold_end, h.end);
          return;
        }
      }
      SpatialConstraint c;
      c.frame = h.hit;
      c.hold_start = h.start;
      c.hold_end = h.end;
      c.event_frame = e.frame;
      c.sensor = s;
      c.tag = t;
      c.type = tag.type;
      c.distance = h.distance;
      if (surface) {
        SurfaceLocation(track, sensors, tag, state[t], out->carries, p, h.hit, h.end, &c);
      } else {
        AverageLocation(track, tag, p, h.hit, h.end, &c);
      }
      const int released =
          PutDownOrGrasp(track, sensors, tags, s, t, h.hit, h.end, released_here, &state, &carrying, &c, out);
      if (released >= 0) released_here = released;
      last_constraint[static_cast<size_t>(s) * nt + t] = static_cast<int>(out->constraints.size());
      out->constraints.push_back(c);
    };
    bool site_contact = false;
    for (int t : order) {
      const TagSite& tag = tags[t];
      // Its own carried object is always at the grasp offset; one just put down at this stop is
      // the same event as the release.
      if (state[t].carrier == s || t == released_here) continue;
      // A site on the sensor's own bone keeps a constant distance to it: never a contact.
      if (tag.type == TagType::kSelf && tag.bone == sensors[s].joint) continue;
      const double eps = tag.epsilon > 0.0 ? tag.epsilon : settings.default_epsilon;
      const SiteDistance distance{track, sensors, tag, state[t], out->carries, p};
      const Hold h = FindHold(e, out->sensors[s].filtered.speed, nf, eps, touch_span, settings, distance);
      if (h.hit < 0) continue;
      site_contact = true;
      add(t, h, distance, eps, false);
    }
    // No site touched here: the nearest figure within its epsilon, touched anywhere.
    if (site_contact || !settings.surface_contacts || carrying[s] >= 0) continue;
    int best = -1;
    Hold best_hold;
    for (int t : order) {
      if (!SurfaceTag(tags[t], state[t])) continue;
      const double eps =
          std::min(tags[t].epsilon > 0.0 ? tags[t].epsilon : settings.default_epsilon, settings.surface_epsilon);
      const SiteDistance distance{track, sensors, tags[t], state[t], out->carries, p, true};
      const Hold h = FindHold(e, out->sensors[s].filtered.speed, nf, eps, touch_span, settings, distance);
      if (h.hit >= 0 && (best < 0 || h.distance < best_hold.distance)) {
        best = t;
        best_hold = h;
      }
    }
    if (best >= 0) {
      const double eps =
          std::min(tags[best].epsilon > 0.0 ? tags[best].epsilon : settings.default_epsilon, settings.surface_epsilon);
      add(best, best_hold, SiteDistance{track, sensors, tags[best], state[best], out->carries, p, true}, eps, true);
    }
  }

  std::stable_sort(out->constraints.begin(), out->constraints.end(),
                   [](const SpatialConstraint& a, const SpatialConstraint& b) { return a.frame < b.frame; });
  for (size_t i = 0; i < out->constraints.size(); ++i) out->constraints[i].id = static_cast<int>(i);
  // BuildTagTrack wants each tag's carries in start order; they were opened chronologically.
  BuildTagTrack(track, sensors, tags, out->carries, &out->tags);
  FindNearMisses(sensors, tags, settings, *ctx, out);
  return Status::Ok();
}

}  // namespace mimic
