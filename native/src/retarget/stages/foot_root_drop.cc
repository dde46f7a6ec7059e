// The feet stage's root lowering (foot_plant.h): where a planted leg would need more than
// max_extension of its reach, the root goes down by a smooth offset.
#include "stages/foot_goals.h"

#include <algorithm>
#include <cmath>

namespace mimic::foot_plant_detail {

void PlantRootDrop(const PlantInput& in, const std::vector<PlannedGoal>& goals, const Motion& motion,
                   const PoseTrack& legs, const FootPlantSettings& settings, FramePose* pose,
                   std::vector<double>* drop) {
  const Skeleton& tgt = *in.target;
  const int nf = motion.num_frames;
  std::vector<double> need(nf, 0.0);
  std::vector<Vector3d> heads;
  std::vector<Quaterniond> rests;
  RestPose(tgt, &heads, &rests);
  for (const PlannedGoal& pg : goals) {
    const EffectorGoal& g = pg.goal;
    const Limb& l = in.legs[pg.side];
    const double reach = settings.max_extension * LimbReach(l, heads);
    const double full = reach / settings.max_extension;
    for (int f = g.first(); f <= g.last(); ++f) {
      LoadTrackFrame(legs, f, pose);
      const IkTarget t = LimbTarget(pg, *pose);  // the ankle's target: the end's frame, not the effector's
      const Vector3d ankle =
          t.position_ms - (t.has_orientation ? t.orientation_ms : pose->rotations_ms[l.end]) * t.offset_ls;
      const Vector3d d = ankle - pose->positions_ms[l.upper];
      // A leg the mapped pose already holds this straight (standing) may stay so.
      const double mapped = (pose->positions_ms[l.end] - pose->positions_ms[l.upper]).norm();
      const double allowed = std::min(std::max(reach, mapped), 0.999 * full);
      if (d.norm() <= allowed) continue;
      const double h = d.head<2>().norm();
      const double dz = h < allowed ? -std::sqrt(allowed * allowed - h * h) - d.z() : -d.z();
      need[f] = std::max(need[f], std::clamp(dz, 0.0, settings.max_root_drop_m));
    }
  }
  drop->assign(nf, 0.0);
  if (std::all_of(need.begin(), need.end(), [](double n) { return n == 0.0; })) return;
  const int w = std::max(1, static_cast<int>(std::lround(settings.root_ease_s * motion.fps)));
  std::vector<double> wide(nf, 0.0);
  for (int f = 0; f < nf; ++f) {
    for (int k = std::max(0, f - w); k <= std::min(nf - 1, f + w); ++k) wide[f] = std::max(wide[f], need[k]);
  }
  const double sigma = 0.5 * w;
  std::vector<double> window(2 * w + 1);
  double weight = 0.0;
  for (int k = -w; k <= w; ++k) weight += window[k + w] = std::exp(-0.5 * k * k / (sigma * sigma));
  for (int f = 0; f < nf; ++f) {
    double sum = 0.0;
    for (int k = -w; k <= w; ++k) sum += window[k + w] * wide[std::clamp(f + k, 0, nf - 1)];
    (*drop)[f] = sum / weight;
  }
}

}  // namespace mimic::foot_plant_detail
