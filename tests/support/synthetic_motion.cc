#include "support/synthetic_motion.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "mimic/base/math.h"

namespace mimic::testing {
namespace {

constexpr double kHipHeight = 1.0;  // metres
const Eigen::Vector3d kRightHome(-0.25, -0.15, 0.95);
const Eigen::Vector3d kLeftHome(0.25, -0.12, 0.95);

struct Rig {
  Skeleton skeleton;
  int head, right, left;
  Eigen::Vector3d right_rest_ws, left_rest_ws;  // hand joint heads in the rest pose
};

Rig MakeRig() {
  Rig r;
  Skeleton& s = r.skeleton;
  const int hips = s.AddJoint("hips", -1, Eigen::Vector3d(0, 0, kHipHeight));
  const int chest = s.AddJoint("chest", hips, Eigen::Vector3d(0, 0, 0.3));
  r.head = s.AddJoint("head", chest, Eigen::Vector3d(0, 0, 0.25));
  s.AddJoint("leftEye", r.head, Eigen::Vector3d(0.03, -0.08, 0.07));
  s.AddJoint("rightEye", r.head, Eigen::Vector3d(-0.03, -0.08, 0.07));
  r.right = s.AddJoint("rHand", chest, Eigen::Vector3d(-0.2, 0, -0.3));
  r.left = s.AddJoint("lHand", chest, Eigen::Vector3d(0.2, 0, -0.3));
  r.right_rest_ws = Eigen::Vector3d(-0.2, 0, kHipHeight);
  r.left_rest_ws = Eigen::Vector3d(0.2, 0, kHipHeight);
  return r;
}

// A piecewise path: minimum-jerk moves between waypoints, holds in between.
struct Segment {
  double t0, t1;
  Eigen::Vector3d p0, p1;
};

Eigen::Vector3d Sample(const std::vector<Segment>& path, double t) {
  for (const Segment& s : path) {
    if (t <= s.t1) {
      const double u = s.t1 > s.t0 ? (t - s.t0) / (s.t1 - s.t0) : 1.0;
      return s.p0 + MinimumJerk(u) * (s.p1 - s.p0);
    }
  }
  return path.back().p1;
}

SyntheticClip Assemble(const Rig& rig, int frames, double fps, const std::vector<Segment>& right_path, double noise_m,
                       uint32_t seed) {
  SyntheticClip c;
  c.skeleton = rig.skeleton;
  c.head = rig.head;
  c.right_hand = rig.right;
  c.left_hand = rig.left;
  c.motion = Motion::Rest(frames, c.skeleton.num_joints(), fps);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_m);
  const int nj = c.skeleton.num_joints();
  for (int f = 0; f < frames; ++f) {
    const double t = f / fps;
    const Eigen::Vector3d right = right_path.empty() ? kRightHome : Sample(right_path, t);
    const Eigen::Vector3d jr(noise(rng), noise(rng), noise(rng));
    const Eigen::Vector3d jl(noise(rng), noise(rng), noise(rng));
    c.motion.translations[static_cast<size_t>(f) * nj + rig.right] = right + jr - rig.right_rest_ws;
    c.motion.translations[static_cast<size_t>(f) * nj + rig.left] = kLeftHome + jl - rig.left_rest_ws;
  }
  Sensor rs, ls;
  rs.name = "rHand";
  rs.joint = rig.right;
  ls.name = "lHand";
  ls.joint = rig.left;
  c.sensors = {rs, ls};
  return c;
}

TagSite FixedTag(const std::string& name, const Eigen::Vector3d& at, double epsilon) {
  TagSite t;
  t.name = name;
  t.type = TagType::kFixed;
  t.location_ws = at;
  t.epsilon = epsilon;
  t.figure_ss.half_extents = Eigen::Vector3d::Constant(0.05);
  return t;
}

}  // namespace

double MinimumJerk(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

SyntheticClip MakeReachHoldReturn(const ReachOptions& o) {
  const Rig rig = MakeRig();
  std::mt19937 rng(o.seed * 7919u + 13u);
  std::uniform_real_distribution<double> ux(-0.45, 0.15), uy(-0.55, -0.30), uz(1.0, 1.45), u01(0.0, 1.0);

  // Targets far from home and from each other, so each reach has one right answer.
  std::vector<Eigen::Vector3d> targets;
  while (static_cast<int>(targets.size()) < o.num_reaches) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    bool ok = (p - kRightHome).norm() > 0.3;
    for (const auto& q : targets) ok = ok && (p - q).norm() > 0.2;
    if (ok) targets.push_back(p);
  }
  std::vector<TagSite> tags;
  for (int i = 0; i < o.num_reaches; ++i) {
    // The site is near, not at, the hand: a tag marks the object, the hand stops on it.
    Eigen::Vector3d off(u01(rng) - 0.5, u01(rng) - 0.5, u01(rng) - 0.5);
    off *= 0.05;
    tags.push_back(FixedTag("target" + std::to_string(i), targets[i] + off, o.epsilon));
  }
  // Decoys at mid-reach (full speed) of paths whose midpoint is clear of every stop.
  for (int i = 0, placed = 0; i < o.num_reaches && placed < o.num_decoys; ++i) {
    const Eigen::Vector3d mid = 0.5 * (kRightHome + targets[i]);
    bool ok = (mid - kRightHome).norm() > 2.0 * o.epsilon;
    for (const auto& q : targets) ok = ok && (mid - q).norm() > 2.0 * o.epsilon;
    if (!ok) continue;
    tags.push_back(FixedTag("decoy" + std::to_string(placed++), mid + Eigen::Vector3d(0, 0, 0.02), o.epsilon));
  }

  std::vector<Segment> path;
  std::vector<SyntheticContact> truth;
  double t = 0.5;  // opening rest
  path.push_back({0.0, t, kRightHome, kRightHome});
  for (int i = 0; i < o.num_reaches; ++i) {
    const double reach = 0.6 + 0.5 * u01(rng);
    const bool tap = o.include_tap && i == o.num_reaches / 2;
    const double hold = tap ? 0.0 : 0.4 + 0.6 * u01(rng);
    const double back = 0.6 + 0.5 * u01(rng);
    const double rest = 0.3 + 0.4 * u01(rng);
    path.push_back({t, t + reach, kRightHome, targets[i]});
    SyntheticContact c;
    c.tag = i;
    c.sensor = 0;
    c.arrive = static_cast<int>(std::lround((t + reach) * o.fps));
    c.depart = static_cast<int>(std::lround((t + reach + hold) * o.fps));
    c.location_ws = targets[i];
    truth.push_back(c);
    t += reach;
    path.push_back({t, t + hold, targets[i], targets[i]});
    t += hold;
    path.push_back({t, t + back, targets[i], kRightHome});
    t += back;
    path.push_back({t, t + rest, kRightHome, kRightHome});
    t += rest;
  }
  t += 0.5;
  const int frames = static_cast<int>(std::ceil(t * o.fps)) + 1;
  SyntheticClip c = Assemble(rig, frames, o.fps, path, o.noise_m, o.seed);
  c.tags = tags;
  c.contacts = truth;
  return c;
}

CarryClip MakeCarryClip(double fps, double noise_m, uint32_t seed) {
  const Rig rig = MakeRig();
  CarryClip out;
  out.head_rotation_ws = Eigen::Quaterniond(Eigen::AngleAxisd(30.0 * kPi / 180.0, Eigen::Vector3d::UnitZ()));
  const Eigen::Vector3d head_ws(0, 0, kHipHeight + 0.55);
  const Eigen::Vector3d mouth_ls(0.0, -0.10, 0.0);  // head frame
  const Eigen::Vector3d mouth_ws = head_ws + out.head_rotation_ws * mouth_ls;
  const Eigen::Vector3d bottle_hand(0.05, -0.45, 1.0), table_hand(-0.35, -0.40, 0.95);
  const Eigen::Vector3d at_mouth = mouth_ws + Eigen::Vector3d(0.0, -0.04, -0.07);  // hand below the lips
  out.bottle_grasp_offset_ws = Eigen::Vector3d(0.0, 0.0, 0.06);                    // bottle site above the hand
  out.mouth_location_ls = out.head_rotation_ws.conjugate() * (at_mouth - head_ws);

  std::vector<Segment> path;
  std::vector<SyntheticContact> truth;
  double t = 0.5;
  path.push_back({0, t, kRightHome, kRightHome});
  const std::vector<std::pair<Eigen::Vector3d, double>> stops = {
      {bottle_hand, 0.5}, {at_mouth, 1.0}, {table_hand, 0.5}};
  Eigen::Vector3d from = kRightHome;
  for (size_t i = 0; i < stops.size(); ++i) {
    const double move = 0.8;
    path.push_back({t, t + move, from, stops[i].first});
    t += move;
    SyntheticContact c;
    c.tag = static_cast<int>(i);
    c.arrive = static_cast<int>(std::lround(t * fps));
    c.depart = static_cast<int>(std::lround((t + stops[i].second) * fps));
    c.location_ws = stops[i].first;
    truth.push_back(c);
    path.push_back({t, t + stops[i].second, stops[i].first, stops[i].first});
    t += stops[i].second;
    from = stops[i].first;
  }
  path.push_back({t, t + 0.8, from, kRightHome});
  t += 0.8 + 0.7;
  const int frames = static_cast<int>(std::ceil(t * fps)) + 1;
  out.clip = Assemble(rig, frames, fps, path, noise_m, seed);
  const int nj = out.clip.skeleton.num_joints();
  for (int f = 0; f < frames; ++f)
    out.clip.motion.rotations[static_cast<size_t>(f) * nj + rig.head] = out.head_rotation_ws;
  TagSite bottle = FixedTag("bottle", bottle_hand + out.bottle_grasp_offset_ws, 0.08);
  bottle.type = TagType::kMobile;
  bottle.figure_ss.half_extents = Eigen::Vector3d(0.035, 0.035, 0.11);
  TagSite mouth;
  mouth.name = "mouth";
  mouth.type = TagType::kSelf;
  mouth.bone = rig.head;
  mouth.offset_ls = mouth_ls;
  mouth.epsilon = 0.12;
  TagSite table = FixedTag("table_spot", table_hand + Eigen::Vector3d(0, 0, -0.04), 0.08);
  out.clip.tags = {bottle, mouth, table};
  out.clip.contacts = truth;
  return out;
}

SyntheticClip MakeRestingClip(double fps, double seconds, double noise_m, uint32_t seed) {
  const Rig rig = MakeRig();
  const int frames = static_cast<int>(std::ceil(seconds * fps));
  return Assemble(rig, frames, fps, {}, noise_m, seed);
}

GazeClip MakeGazeClip(double fps, double noise_deg, uint32_t seed) {
  const Rig rig = MakeRig();
  struct Look {
    double yaw_deg, pitch_deg;
  };
  // Neutral (looking past everything), three boxes, neutral again.
  const std::vector<Look> looks = {{70, 0}, {-40, 10}, {0, 25}, {35, -5}, {70, 0}};
  const double turn = 0.5, hold = 0.8;
  std::vector<double> t_arrive;
  double t = 0.5;
  for (size_t i = 1; i < looks.size(); ++i) {
    t += turn;
    t_arrive.push_back(t);
    t += hold;
  }
  const double duration = t + 0.5;
  const int frames = static_cast<int>(std::ceil(duration * fps)) + 1;
  GazeClip g;
  g.clip = Assemble(rig, frames, fps, {}, 0.0, seed);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_deg * kPi / 180.0);
  auto rotation = [](double yaw_deg, double pitch_deg) {
    // Positive pitch looks down: forward is -Y and X is the head's right-to-left axis.
    return Eigen::Quaterniond(Eigen::AngleAxisd(yaw_deg * kPi / 180.0, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(pitch_deg * kPi / 180.0, Eigen::Vector3d::UnitX()));
  };
  const int nj = g.clip.skeleton.num_joints();
  for (int f = 0; f < frames; ++f) {
    const double time = f / fps;
    Look now = looks[0];
    double seg_start = 0.5;
    for (size_t i = 1; i < looks.size(); ++i) {
      if (time < seg_start) break;
      const double u = MinimumJerk((time - seg_start) / turn);
      now.yaw_deg = looks[i - 1].yaw_deg + u * (looks[i].yaw_deg - looks[i - 1].yaw_deg);
      now.pitch_deg = looks[i - 1].pitch_deg + u * (looks[i].pitch_deg - looks[i - 1].pitch_deg);
      seg_start += turn + hold;
    }
    const Eigen::Quaterniond jitter(Eigen::AngleAxisd(noise(rng), Eigen::Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(noise(rng), Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(noise(rng), Eigen::Vector3d::UnitZ()));
    g.clip.motion.rotations[static_cast<size_t>(f) * nj + rig.head] =
        (rotation(now.yaw_deg, now.pitch_deg) * jitter).normalized();
  }
  const Eigen::Vector3d head_ws(0, 0, kHipHeight + 0.55);
  const Eigen::Vector3d eyes_ls(0, -0.08, 0.07);
  auto box_at = [&](const Look& l, double dist, const std::string& name) {
    const Eigen::Quaterniond r = rotation(l.yaw_deg, l.pitch_deg);
    const Eigen::Vector3d at = head_ws + r * eyes_ls + dist * (r * Eigen::Vector3d(0, -1, 0));
    TagSite tag = FixedTag(name, at, 0.05);
    tag.figure_ss.half_extents = Eigen::Vector3d(0.15, 0.15, 0.15);
    tag.rotation_ws = Eigen::Quaterniond(Eigen::AngleAxisd(l.yaw_deg * kPi / 180.0, Eigen::Vector3d::UnitZ()));
    return tag;
  };
  g.clip.tags.push_back(box_at(looks[1], 2.0, "box_left"));
  g.clip.tags.push_back(box_at(looks[2], 1.5, "box_low"));
  g.clip.tags.push_back(box_at(looks[3], 2.5, "box_right"));
  // A decoy the line of sight sweeps across mid-turn between the first two boxes.
  g.clip.tags.push_back(box_at({-20, 17.5}, 1.8, "decoy_box"));
  for (int i = 0; i < 3; ++i) {
    g.fixated_tags.push_back(i);
    g.fixation_start.push_back(static_cast<int>(std::lround(t_arrive[i] * fps)));
    g.fixation_end.push_back(static_cast<int>(std::lround((t_arrive[i] + hold) * fps)));
  }
  return g;
}

DetectionScore Score(const SyntheticClip& clip, const std::vector<SpatialConstraint>& detected, double tolerance_s) {
  DetectionScore s;
  const double fps = clip.motion.fps;
  const double tol = tolerance_s * fps;
  std::vector<char> used(detected.size(), 0);
  double sum_err = 0.0;
  for (const SyntheticContact& truth : clip.contacts) {
    int best = -1;
    double best_err = tol + 1e-9;
    for (size_t i = 0; i < detected.size(); ++i) {
      const SpatialConstraint& d = detected[i];
      if (used[i] || d.tag != truth.tag || d.sensor != truth.sensor) continue;
      const double err = std::abs(d.frame - truth.arrive);
      if (err <= best_err) {
        best = static_cast<int>(i);
        best_err = err;
      }
    }
    if (best < 0) {
      ++s.false_negatives;
      continue;
    }
    used[best] = 1;
    ++s.true_positives;
    const SpatialConstraint& d = detected[best];
    sum_err += d.frame - truth.arrive;
    s.max_frame_error = std::max(s.max_frame_error, best_err);
    s.max_location_error_m = std::max(s.max_location_error_m, (d.location_ws - truth.location_ws).norm());
    s.max_hold_end_error = std::max(s.max_hold_end_error, std::abs(double(d.hold_end - truth.depart)));
  }
  for (char u : used) s.false_positives += u ? 0 : 1;
  const int tp = s.true_positives;
  s.precision = tp + s.false_positives > 0 ? double(tp) / (tp + s.false_positives) : 1.0;
  s.recall = tp + s.false_negatives > 0 ? double(tp) / (tp + s.false_negatives) : 1.0;
  s.mean_frame_error = tp > 0 ? sum_err / tp : 0.0;
  return s;
}

std::string Describe(const DetectionScore& s) {
  char buf[320];
  std::snprintf(buf, sizeof(buf),
                "TP %d FP %d FN %d precision %.3f recall %.3f | frame error max %.1f mean %+.2f | "
                "location error max %.2f mm | hold end error max %.0f frames",
                s.true_positives, s.false_positives, s.false_negatives, s.precision, s.recall, s.max_frame_error,
                s.mean_frame_error, 1000.0 * s.max_location_error_m, s.max_hold_end_error);
  return buf;
}

}  // namespace mimic::testing
