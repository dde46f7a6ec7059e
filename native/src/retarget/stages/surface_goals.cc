#include "stages/surface_goals.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "mimic/abstraction/tags.h"
#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

using Eigen::Vector3d;

constexpr int kMaxBalls = 33;      // hold frames checked (evenly spread, both ends included)
constexpr int kIterations = 200;   // alternating projections
constexpr double kSlack = 0.995;   // of the reach: the limb stays a little bent
constexpr double kWithinM = 1e-4;  // a point this close to every ball is reachable

struct Ball {
  Vector3d center;
  double radius;
};

Vector3d OnOffsetSurface(const OrientedBox& box, double standoff, const Vector3d& q) {
  const SurfacePoint sp = NearestSurfacePoint(box, q);
  return sp.point + standoff * sp.normal;
}

std::string Cm(double m) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f cm", 100.0 * m);
  return buf;
}

}  // namespace

Status SlideOnSurfaces(const Skeleton& target, const Motion& solved, double tolerance_m, SurfaceData data) {
  std::vector<PlannedGoal>* plan = data.plan;
  bool* moved = data.moved;
  std::vector<std::string>* warnings = data.warnings;
  *moved = false;
  std::vector<int> frames;
  PoseTrack track;
  for (size_t gi = 0; gi < plan->size(); ++gi) {
    PlannedGoal& pg = (*plan)[gi];
    EffectorGoal& g = pg.goal;
    if (g.surface_ms.empty() || g.kind != GoalLocationKind::kAbsolute || pg.limb.upper < 0 || pg.planted) continue;
    if (pg.report.remaining_m <= tolerance_m) continue;
    const int first = g.first(), last = g.last();
    const int n = std::min(kMaxBalls, last - first + 1);
    frames.clear();
    for (int i = 0; i < n; ++i)
      frames.push_back(n == 1 ? first : first + static_cast<int>(std::lround(double(i) * (last - first) / (n - 1))));
    frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
    if (Status st = ForwardKinematicsFrames(target, solved, frames, &track); !st.ok()) return st;
    std::vector<Ball> balls;
    for (size_t r = 0; r < frames.size(); ++r) {
      const int row = static_cast<int>(r);
      const Vector3d shoulder = track.position(row, pg.limb.upper);
      const Vector3d effector =
          track.position(row, g.effector) + track.rotation(row, g.effector) * g.effector_offset_ls;
      balls.push_back({shoulder, kSlack * (effector - shoulder).norm()});
    }
    const Vector3d original = g.location_ms;
    const double standoff = std::max(0.0, NearestSurfacePoint(g.surface_ms, original).signed_distance);
    Vector3d q = original;
    for (int it = 0; it < kIterations; ++it) {
      for (const Ball& b : balls) {
        const Vector3d d = q - b.center;
        if (d.norm() > b.radius) q = b.center + b.radius * d.normalized();
      }
      q = OnOffsetSurface(g.surface_ms, standoff, q);
    }
    double outside = 0.0;
    for (const Ball& b : balls) outside = std::max(outside, (q - b.center).norm() - b.radius / kSlack);
    const std::string who = "goal " + std::to_string(gi);
    if (outside > kWithinM) {
      warnings->push_back(who + ": out of reach on its surface too (the nearest point of it is " + Cm(outside) +
                          " beyond the limb's reach); kept where it was");
      continue;
    }
    g.location_ms = q;
    pg.report.surface_location_ms = q;
    pg.report.surface_moved_m = (q - original).norm();
    pg.report.remaining_m = 0.0;
    *moved = true;
    warnings->push_back(who + ": out of reach at the source's point of the surface; moved " +
                        Cm(pg.report.surface_moved_m) + " to the nearest point of the surface the limb reaches");
  }
  return Status::Ok();
}

}  // namespace mimic
