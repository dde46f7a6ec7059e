#include "mimic/abstraction/gaze.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

#include "mimic/base/math.h"

namespace mimic {
namespace {

constexpr double kMinAxisLength = 1e-6;  // metres: shorter rest vectors give no direction
constexpr double kParallelTol = 1e-12;   // ray direction component treated as parallel to a slab
// Head top above the head joint as a fraction of the head joint's height over the lowest joint
// (an adult's 0.11 of stature, the joint at 0.89 of it); an extent below kShortHeadOfHeight
// of that height is a stub, not the skull.
constexpr double kHeadOfHeight = 0.12;
constexpr double kShortHeadOfHeight = 0.06;
constexpr double kNearestTieRad = 1e-3;    // angular offsets this close are a tie: the nearer wins
constexpr double kMinLookDistance = 0.05;  // metres: the line of sight starts this far from the eyes
constexpr int kSearchSteps = 80;           // ternary-search steps along the line of sight

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool IsBelow(const Skeleton& skeleton, int joint, int ancestor) {
  for (int j = skeleton.parents[joint]; j >= 0; j = skeleton.parents[j]) {
    if (j == ancestor) return true;
  }
  return false;
}

// Names the right-side twin of a left-side joint could have, in the common conventions:
// "LeftArm"/"RightArm" (CMU, Mixamo), "lShldr"/"rShldr" (DAZ), "upper_arm.L"/".R" (Rigify),
// "upperarm_l"/"_r" (Unreal), "l_arm"/"r_arm". `name` is lower case.
std::vector<std::string> RightCounterparts(const std::string& name) {
  std::vector<std::string> out;
  const size_t at = name.find("left");
  if (at != std::string::npos) out.push_back(name.substr(0, at) + "right" + name.substr(at + 4));
  if (name.size() > 1 && name[0] == 'l') out.push_back("r" + name.substr(1));
  const size_t k = name.size();
  if (k > 2 && (name[k - 2] == '.' || name[k - 2] == '_') && name[k - 1] == 'l') {
    out.push_back(name.substr(0, k - 1) + "r");
  }
  return out;
}

}  // namespace

Result<LineOfSight> FindLineOfSight(const Skeleton& skeleton) {
  if (Status s = skeleton.Validate(); !s.ok()) return s;
  const int n = skeleton.num_joints();
  std::vector<std::string> lower(n);
  for (int j = 0; j < n; ++j) lower[j] = Lower(skeleton.names[j]);
  LineOfSight los;
  for (int j = 0; j < n && los.head < 0; ++j) {
    if (lower[j] == "head") los.head = j;
  }
  for (int j = 0; j < n && los.head < 0; ++j) {
    if (lower[j].find("head") != std::string::npos) los.head = j;
  }
  if (los.head < 0) return Status::NotFound("line of sight: no joint named 'head'; give the head joint explicitly");
  for (int j = 0; j < n; ++j) {
    if (lower[j].find("eye") != std::string::npos && IsBelow(skeleton, j, los.head)) los.eyes.push_back(j);
  }

  std::vector<Eigen::Vector3d> heads;
  std::vector<Eigen::Quaterniond> frames;
  RestPose(skeleton, &heads, &frames);
  const Eigen::Vector3d head = heads[los.head];
  Eigen::Vector3d up = head - heads[0];
  up = up.norm() > kMinAxisLength ? up.normalized() : Eigen::Vector3d::UnitZ();
  const Eigen::Quaterniond to_head = frames[los.head].conjugate();

  Eigen::Vector3d forward = Eigen::Vector3d::Zero();
  if (!los.eyes.empty()) {
    Eigen::Vector3d mid = Eigen::Vector3d::Zero();
    for (int e : los.eyes) mid += heads[e];
    mid /= static_cast<double>(los.eyes.size());
    los.origin_ls = to_head * (mid - head);
    forward = mid - head;
  }
  forward -= forward.dot(up) * up;
  if (forward.norm() <= kMinAxisLength) {
    // No usable eyes: the body's left/right axis from the widest named pair.
    double widest = 0.0;
    Eigen::Vector3d left = Eigen::Vector3d::Zero();
    for (int i = 0; i < n; ++i) {
      for (const std::string& other : RightCounterparts(lower[i])) {
        for (int j = 0; j < n; ++j) {
          if (lower[j] != other) continue;
          const Eigen::Vector3d d = heads[i] - heads[j];
          if (d.norm() > widest) {
            widest = d.norm();
            left = d;
          }
        }
      }
    }
    forward = left.cross(up);
    forward -= forward.dot(up) * up;
    if (forward.norm() > kMinAxisLength) {
      los.origin_ls = EstimatedEyeOrigin(skeleton, los.head, up, forward.normalized());
    }
  }
  if (forward.norm() <= kMinAxisLength) {
    return Status::Invalid(
        "line of sight: no eye joints and no left/right joint pair to find the head's forward axis; "
        "give forward explicitly");
  }
  los.forward_ls = (to_head * forward.normalized()).normalized();
  return los;
}

Eigen::Vector3d EstimatedEyeOrigin(const Skeleton& skeleton, int head, const Eigen::Vector3d& up_ms,
                                   const Eigen::Vector3d& forward_ms) {
  std::vector<Eigen::Vector3d> heads;
  std::vector<Eigen::Quaterniond> frames;
  RestPose(skeleton, &heads, &frames);
  // The head's extent: how far its end site or its descendants reach above the joint.
  double extent = 0.0;
  auto reach = [&](int j) {
    extent = std::max(extent, (heads[j] - heads[head]).dot(up_ms));
    if (skeleton.has_end_site[j]) {
      extent = std::max(extent, (heads[j] + frames[j] * skeleton.end_sites_ls[j] - heads[head]).dot(up_ms));
    }
  };
  double lowest = 0.0;
  for (int j = 0; j < skeleton.num_joints(); ++j) {
    lowest = std::min(lowest, (heads[j] - heads[head]).dot(up_ms));
    if (j == head || IsBelow(skeleton, j, head)) reach(j);
  }
  // A head bone that stops short of the skull (or none at all): the rig's height says it.
  const double from_height = kHeadOfHeight * -lowest;
  if (extent < kShortHeadOfHeight * -lowest) extent = from_height;
  const Eigen::Vector3d origin_ms = kEyeHeightOfHead * extent * up_ms + kEyeForwardOfHead * extent * forward_ms;
  return frames[head].conjugate() * origin_ms;
}

Status ValidateGazeSettings(const GazeSettings& s) {
  if (!(std::isfinite(s.smoothing_sigma_s) && s.smoothing_sigma_s > 0.0)) {
    return Status::Invalid("gaze: smoothing_sigma_s must be > 0 seconds, got " + std::to_string(s.smoothing_sigma_s));
  }
  if (!(std::isfinite(s.max_fixation_speed) && s.max_fixation_speed > 0.0)) {
    return Status::Invalid("gaze: max_fixation_speed must be > 0 rad/s, got " + std::to_string(s.max_fixation_speed));
  }
  if (!(s.cone_deg >= 0.0 && s.cone_deg < 90.0)) {
    return Status::Invalid("gaze: cone_deg must be in [0, 90) degrees, got " + std::to_string(s.cone_deg));
  }
  if (!(s.max_distance > 0.0)) {
    return Status::Invalid("gaze: max_distance must be > 0 metres, got " + std::to_string(s.max_distance));
  }
  return ValidateZeroCrossingSettings(s.zero_crossings, "gaze zero-crossings");
}

double RayBoxDistance(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, const OrientedBox& box) {
  if (box.empty()) return -1.0;
  const Eigen::Quaterniond to_box = box.rotation.conjugate();
  const Eigen::Vector3d o = to_box * (origin - box.center);
  const Eigen::Vector3d d = to_box * direction;
  double t_in = -INFINITY, t_out = INFINITY;
  for (int i = 0; i < 3; ++i) {
    const double h = box.half_extents[i];
    if (std::abs(d[i]) < kParallelTol) {
      if (std::abs(o[i]) > h) return -1.0;
      continue;
    }
    double t1 = (-h - o[i]) / d[i], t2 = (h - o[i]) / d[i];
    if (t1 > t2) std::swap(t1, t2);
    t_in = std::max(t_in, t1);
    t_out = std::min(t_out, t2);
  }
  if (t_out < t_in || t_out < 0.0 || t_in < 0.0) return -1.0;
  return t_in;
}

namespace {

// Distance from a point to a box (0 inside).
double PointBoxDistance(const Eigen::Vector3d& p, const OrientedBox& box) {
  const Eigen::Vector3d q = box.rotation.conjugate() * (p - box.center);
  return (q - q.cwiseMax(-box.half_extents).cwiseMin(box.half_extents)).norm();
}

// argmin over t in [lo, hi] of a quasi-convex f.
template <class F>
double TernaryMin(double lo, double hi, const F& f) {
  for (int i = 0; i < kSearchSteps; ++i) {
    const double a = lo + (hi - lo) / 3.0, b = hi - (hi - lo) / 3.0;
    if (f(a) <= f(b))
      hi = b;
    else
      lo = a;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double RayBoxAngle(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, const OrientedBox& box,
                   double max_distance, double* along) {
  if (box.empty() || PointBoxDistance(origin, box) == 0.0) return -1.0;
  const double hit = RayBoxDistance(origin, direction, box);
  if (hit >= 0.0 && hit <= max_distance) {
    if (along != nullptr) *along = hit;
    return 0.0;
  }
  auto distance = [&](double t) { return PointBoxDistance(origin + t * direction, box); };
  // Both are convex or quasi-convex along the ray: the distance itself, and distance over t,
  // whose minimum is the sine of the smallest angle into the box.
  if (along != nullptr) *along = TernaryMin(kMinLookDistance, max_distance, distance);
  const double t = TernaryMin(kMinLookDistance, max_distance, [&](double u) { return distance(u) / u; });
  return std::asin(std::min(1.0, distance(t) / t));
}

namespace {

// True when every point of the box is more than cone_rad off the line of sight, so RayBoxAngle
// would return more than cone_rad: the bounding sphere's angular radius taken from the angle to
// its centre. The search over the ray costs ~300 box distances; this bound costs one.
bool OutsideCone(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, const OrientedBox& box,
                 double cone_rad) {
  constexpr double kMarginRad = 1e-9;         // rounding of the bound itself
  if (!(cone_rad < 0.5 * kPi)) return false;  // offsets are at most 90 degrees
  const Eigen::Vector3d to_centre = box.center - origin;
  const double centre_distance = to_centre.norm();
  const double radius = box.half_extents.norm();
  if (!(centre_distance > radius)) return false;
  const double centre_angle = std::atan2(direction.cross(to_centre).norm(), direction.dot(to_centre));
  return centre_angle - std::asin(radius / centre_distance) > cone_rad + kMarginRad;
}

}  // namespace

int FixatedFigure(const std::vector<TagSite>& tags, const TagTrack& tag_track, int frame,
                  const Eigen::Vector3d& origin_ws, const Eigen::Vector3d& direction_ws, double max_distance,
                  double cone_rad, double* offset_rad, double* along) {
  int best = -1;
  double best_offset = 0.0, best_along = 0.0;
  for (int t = 0; t < static_cast<int>(tags.size()); ++t) {
    if (tags[t].figure_ss.empty()) continue;
    double a = 0.0;
    const OrientedBox figure = WorldFigure(tags[t], tag_track, frame, t);
    if (OutsideCone(origin_ws, direction_ws, figure, cone_rad)) continue;
    const double offset = RayBoxAngle(origin_ws, direction_ws, figure, max_distance, &a);
    if (offset < 0.0 || offset > cone_rad) continue;
    const bool tie = best >= 0 && std::abs(offset - best_offset) <= kNearestTieRad;
    if (best < 0 || (tie ? a < best_along : offset < best_offset)) {
      best = t;
      best_offset = offset;
      best_along = a;
    }
  }
  if (best >= 0) {
    if (offset_rad != nullptr) *offset_rad = best_offset;
    if (along != nullptr) *along = best_along;
  }
  return best;
}

int NearestFigureHit(const std::vector<TagSite>& tags, const TagTrack& tag_track, int frame,
                     const Eigen::Vector3d& origin_ws, const Eigen::Vector3d& direction_ws, double max_distance,
                     double* distance) {
  int best = -1;
  double best_t = max_distance;
  for (int t = 0; t < static_cast<int>(tags.size()); ++t) {
    if (tags[t].figure_ss.empty()) continue;
    const double d = RayBoxDistance(origin_ws, direction_ws, WorldFigure(tags[t], tag_track, frame, t));
    if (d >= 0.0 && d <= best_t) {
      best = t;
      best_t = d;
    }
  }
  if (distance != nullptr) *distance = best_t;
  return best;
}

Status FindGazeConstraints(const Skeleton& skeleton, const PoseTrack& track, double fps, const LineOfSight& sight,
                           const std::vector<TagSite>& tags, const TagTrack& tag_track, const GazeSettings& settings,
                           GazeContext* ctx, GazeResult* out) {
  out->constraints.clear();
  out->extrema.clear();
  if (Status s = ValidateGazeSettings(settings); !s.ok()) return s;
  if (sight.head < 0 || sight.head >= skeleton.num_joints()) {
    return Status::Invalid("gaze: head joint index " + std::to_string(sight.head) + " is not a joint");
  }
  if (!track.has(sight.head))
    return Status::Invalid("gaze: head '" + skeleton.names[sight.head] + "' is not in the pose track");
  if (!sight.origin_ls.allFinite() || !sight.forward_ls.allFinite() || sight.forward_ls.norm() <= kMinAxisLength) {
    return Status::Invalid("gaze: line of sight origin/forward must be finite with a non-zero forward");
  }
  if (tag_track.num_frames != track.num_frames || tag_track.num_tags != static_cast<int>(tags.size()) ||
      tag_track.sites_ws.size() != static_cast<size_t>(track.num_frames) * tags.size()) {
    return Status::Invalid("gaze: tag track covers " + std::to_string(tag_track.num_frames) + " frames x " +
                           std::to_string(tag_track.num_tags) + " tags, expected " + std::to_string(track.num_frames) +
                           " x " + std::to_string(tags.size()));
  }
  const int nf = track.num_frames;
  if (ctx->kernels.sigma_s != settings.smoothing_sigma_s || ctx->kernels.fps != fps) {
    if (Status s = MakeGaussianKernels(settings.smoothing_sigma_s, fps, &ctx->kernels); !s.ok()) return s;
  }
  const Eigen::Vector3d forward = sight.forward_ls.normalized();
  ctx->directions.resize(nf);
  for (int f = 0; f < nf; ++f) ctx->directions[f] = track.rotation(f, sight.head) * forward;
  if (Status s = FilterTrajectory(ctx->directions.data(), nf, ctx->kernels, &ctx->signal, &out->direction); !s.ok()) {
    return s;
  }
  if (Status s = FindSpeedExtrema(out->direction.speed.data(), out->direction.tangential_acceleration.data(), nf,
                                  settings.zero_crossings, &out->extrema);
      !s.ok()) {
    return s;
  }
  auto origin = [&](int f) {
    return Eigen::Vector3d(track.position(f, sight.head) + track.rotation(f, sight.head) * sight.origin_ls);
  };
  const double cone = settings.cone_deg * kPi / 180.0;
  auto fixated = [&](int f, double* offset, double* along) {
    return FixatedFigure(tags, tag_track, f, origin(f), ctx->directions[f], settings.max_distance, cone, offset, along);
  };
  for (const SpeedExtremum& e : out->extrema) {
    if (e.kind != ExtremumKind::kMinimum || e.speed > settings.max_fixation_speed) continue;
    // What is looked at is decided where the head is stillest (the speed minimum); the gaze
    // starts at the fixation's first frame that looks at it.
    double offset = 0.0, along = 0.0;
    int tag = fixated(e.frame, &offset, &along);
    for (int f = e.first_frame; f <= e.last_frame && tag < 0; ++f) tag = fixated(f, &offset, &along);
    if (tag < 0) continue;
    int frame = e.first_frame;
    while (frame < e.last_frame && fixated(frame, nullptr, nullptr) != tag) ++frame;
    if (!out->constraints.empty() && out->constraints.back().tag == tag) {
      // Still looking at the same figure since the previous fixation: the same gaze.
      bool stayed = true;
      for (int f = out->constraints.back().frame + 1; f < frame && stayed; ++f)
        stayed = fixated(f, nullptr, nullptr) == tag;
      if (stayed) continue;
    }
    fixated(frame, &offset, &along);
    GazeConstraint g;
    g.id = static_cast<int>(out->constraints.size());
    g.frame = frame;
    g.event_frame = e.frame;
    g.tag = tag;
    g.distance = along;
    g.offset_rad = offset;
    g.point_ws = origin(frame) + along * ctx->directions[frame];
    out->constraints.push_back(g);
  }
  return Status::Ok();
}

}  // namespace mimic
