#include "support/glance_scenes.h"

#include <cmath>
#include <random>
#include <string>

#include "mimic/base/math.h"

namespace mimic::testing {
namespace {

constexpr double kDeg = kPi / 180.0;

// Positive pitch looks down; forward is -Y, left +X, up +Z.
Eigen::Quaterniond Look(double yaw_deg, double pitch_deg) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pitch_deg * kDeg, Eigen::Vector3d::UnitX()));
}

Eigen::Vector3d Direction(double yaw_deg, double pitch_deg) {
  return Look(yaw_deg, pitch_deg) * Eigen::Vector3d(0, -1, 0);
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDeg;
}

double MinimumJerk(double u) {
  u = std::min(1.0, std::max(0.0, u));
  return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
}

TagSite Box(const std::string& name, const Eigen::Vector3d& at, const Eigen::Vector3d& half, double yaw_deg) {
  TagSite t;
  t.name = name;
  t.type = TagType::kFixed;
  t.location_ws = at;
  t.rotation_ws = Eigen::Quaterniond(Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()));
  t.figure_ss.half_extents = half;
  t.epsilon = 0.05;
  return t;
}

// Yaw and pitch (degrees) of a direction.
void YawPitch(const Eigen::Vector3d& d, double* yaw, double* pitch) {
  *pitch = std::asin(-d.z() / d.norm()) / kDeg;
  *yaw = std::atan2(d.x(), -d.y()) / kDeg;
}

}  // namespace

GlanceScene MakeGlanceScene(const GlanceOptions& o) {
  std::mt19937 rng(o.seed);
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  GlanceScene g;
  Skeleton& s = g.skeleton;
  const double head_top = uniform(0.17, 0.22);
  const Eigen::Vector3d eyes_ls(0.0, -uniform(0.08, 0.11), uniform(0.07, 0.10));  // true eye midpoint
  s.AddJoint("Hips", -1, {0.0, 0.0, 1.0});
  const int spine = s.AddJoint("Spine", 0, {0.0, 0.0, 0.25});
  const int neck = s.AddJoint("Neck", spine, {0.0, 0.0, 0.30});
  const int head = s.AddJoint("Head", neck, {0.0, 0.0, 0.10});
  s.AddJoint("LeftShoulder", spine, {0.18, 0.0, 0.25});
  s.AddJoint("RightShoulder", spine, {-0.18, 0.0, 0.25});
  if (o.eye_joints) {
    s.AddJoint("LeftEye", head, eyes_ls + Eigen::Vector3d(0.032, 0.0, 0.0));
    s.AddJoint("RightEye", head, eyes_ls + Eigen::Vector3d(-0.032, 0.0, 0.0));
  }
  s.end_sites_ls.assign(s.num_joints(), Eigen::Vector3d::Zero());
  s.has_end_site.assign(s.num_joints(), 0);
  s.end_sites_ls[head] = {0.0, 0.0, head_top};
  s.has_end_site[head] = 1;
  const Eigen::Vector3d head_ws(0.0, 0.0, 1.65);

  // Three objects, well apart, each with a distractor beside it; a table to one side.
  struct Target {
    Eigen::Vector3d center;
    double radius_deg;
    double yaw, pitch;
  };
  std::vector<Target> targets;
  std::vector<Eigen::Vector3d> looks;      // the head's line of sight during each hold
  std::vector<Eigen::Vector3d> hold_eyes;  // and where the eyes are then
  const double side = uniform(0.0, 1.0) < 0.5 ? 1.0 : -1.0;
  const Eigen::Vector3d table_center(side * 1.4, -0.5, 0.73);
  const Eigen::Vector3d table_half(0.4, 0.6, 0.02);
  for (int attempt = 0; targets.size() < 3 && attempt < 100000; ++attempt) {
    const double yaw = uniform(-90.0, 90.0), pitch = uniform(-10.0, 40.0);
    const Eigen::Vector3d dir = Direction(yaw, pitch);
    bool apart = AngleDeg(dir, (table_center - head_ws).normalized()) > 55.0;
    for (const Target& t : targets) apart = apart && AngleDeg(dir, Direction(t.yaw, t.pitch)) > 45.0;
    if (!apart) continue;
    const double distance = uniform(0.5, 3.0), size = uniform(0.05, 0.30);
    const Eigen::Vector3d eyes_ws = head_ws + Look(yaw, pitch) * eyes_ls;
    Target t{eyes_ws + distance * dir, std::asin(std::min(1.0, 0.87 * size / distance)) / kDeg, yaw, pitch};
    targets.push_back(t);
    const Eigen::Vector3d half(size / 2, size / 2 * uniform(0.5, 1.5), size / 2 * uniform(0.5, 1.5));
    g.tags.push_back(Box("object" + std::to_string(targets.size() - 1), t.center, half, uniform(-90, 90)));
  }

  // The motion: from a look at the ceiling to each object in turn and back up.
  const int nj = s.num_joints();
  struct Key {
    double yaw, pitch, arrive, leave;
  };
  std::vector<Key> keys;
  double time = 0.5;
  keys.push_back({uniform(-30, 30), -40.0, 0.0, time});
  Eigen::Vector3d previous = Direction(keys[0].yaw, keys[0].pitch);
  for (size_t i = 0; i < targets.size(); ++i) {
    // Aim the true eyes at the object (the eyes move with the head: two fixed-point passes).
    double yaw = targets[i].yaw, pitch = targets[i].pitch;
    for (int pass = 0; pass < 3; ++pass) {
      YawPitch(targets[i].center - (head_ws + Look(yaw, pitch) * eyes_ls), &yaw, &pitch);
    }
    Eigen::Vector3d aim = Direction(yaw, pitch);
    const double short_deg = o.head_and_eyes ? uniform(5.0, 10.0) : uniform(0.0, 2.0);
    // Short of the object, toward where the head came from.
    const Eigen::Vector3d axis = aim.cross(previous).normalized();
    const Eigen::Vector3d head_dir = Eigen::AngleAxisd(short_deg * kDeg, axis) * aim;
    YawPitch(head_dir, &yaw, &pitch);
    const double turn = uniform(0.4, 0.6), hold = uniform(0.6, 1.0);
    keys.push_back({yaw, pitch, time + turn, time + turn + hold});
    Glance gl;
    gl.tag = static_cast<int>(i);
    gl.start = static_cast<int>(std::lround((time + turn) * o.fps));
    gl.end = static_cast<int>(std::lround((time + turn + hold) * o.fps));
    gl.head_offset_deg = AngleDeg(head_dir, (targets[i].center - (head_ws + Look(yaw, pitch) * eyes_ls)).normalized());
    g.glances.push_back(gl);
    looks.push_back(head_dir);
    hold_eyes.push_back(head_ws + Look(yaw, pitch) * eyes_ls);
    previous = head_dir;
    time += turn + hold;
  }
  keys.push_back({uniform(-30, 30), -40.0, time + 0.5, time + 1.0});
  time += 1.0;
  // Where the head rests looking up, at the start and the end: nothing may be in view there.
  std::vector<Eigen::Vector3d> away = {Direction(keys.front().yaw, keys.front().pitch),
                                       Direction(keys.back().yaw, keys.back().pitch)};

  // Distractors beside each object: farther from that hold's line of sight than the object by
  // a clear margin, and away from every other hold's line of sight.
  for (size_t i = 0; i < targets.size(); ++i) {
    const Eigen::Vector3d look = looks[i];
    const double object_offset = std::max(0.0, g.glances[i].head_offset_deg - targets[i].radius_deg);
    for (int attempt = 0; attempt < 1000; ++attempt) {
      const double distance = uniform(0.5, 3.0), size = uniform(0.05, 0.30);
      const double radius = std::asin(std::min(1.0, 0.87 * size / distance)) / kDeg;
      if (radius > 8.0) continue;
      const double separation = object_offset + radius + uniform(10.0, 25.0);
      const Eigen::Vector3d perp = look.unitOrthogonal();
      const Eigen::Vector3d axis = Eigen::AngleAxisd(uniform(0, 2 * kPi), look) * perp;
      const Eigen::Vector3d dir = Eigen::AngleAxisd(separation * kDeg, axis) * look;
      bool clear = true;
      for (size_t k = 0; k < looks.size(); ++k) {
        if (k != i) clear = clear && AngleDeg(dir, looks[k]) > radius + 20.0;
      }
      for (const Eigen::Vector3d& a : away) clear = clear && AngleDeg(dir, a) > radius + 20.0;
      if (!clear) continue;
      g.tags.push_back(Box("distractor" + std::to_string(i), hold_eyes[i] + distance * dir,
                           Eigen::Vector3d::Constant(size / 2), uniform(-90, 90)));
      break;
    }
  }
  g.tags.push_back(Box("table", table_center, table_half, 0.0));

  const int frames = static_cast<int>(std::ceil(time * o.fps)) + 1;
  g.motion = Motion::Rest(frames, nj, o.fps);
  std::normal_distribution<double> noise(0.0, o.noise_deg * kDeg);
  for (int f = 0; f < frames; ++f) {
    const double t = f / o.fps;
    double yaw = keys[0].yaw, pitch = keys[0].pitch;
    for (size_t k = 1; k < keys.size(); ++k) {
      const double from = keys[k - 1].leave, to = keys[k].arrive;
      if (t < from) break;
      const double u = MinimumJerk((t - from) / (to - from));
      yaw = keys[k - 1].yaw + u * (keys[k].yaw - keys[k - 1].yaw);
      pitch = keys[k - 1].pitch + u * (keys[k].pitch - keys[k - 1].pitch);
    }
    const Eigen::Quaterniond jitter(Eigen::AngleAxisd(noise(rng), Eigen::Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(noise(rng), Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(noise(rng), Eigen::Vector3d::UnitZ()));
    g.motion.rotations[static_cast<size_t>(f) * nj + head] = (Look(yaw, pitch) * jitter).normalized();
  }
  return g;
}

}  // namespace mimic::testing
