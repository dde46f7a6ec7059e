// Curves: a Motion laid out as animation curves (one curve per component), ready for bulk
// writing into a DCC's keyframe arrays (Blender: keyframe_points.foreach_set).
//
// Values are float32, the precision Blender keys store. Quaternions are made sign-continuous
// along time (linear interpolation between q and -q would pass through zero). A component
// that never changes (within kConstantTolerance) is flagged constant: one key holds it exactly.
#pragma once

#include <cstdint>
#include <vector>

#include "mimic/motion.h"

namespace mimic {

struct CurveChannels {
  static constexpr double kConstantTolerance = 1e-7;  // below float32 resolution near 1
  int num_frames = 0;
  int num_joints = 0;
  // Joint-major, then component, then frame: rotations[(j * 4 + c) * num_frames + f],
  // c = w, x, y, z.
  std::vector<float> rotations;
  std::vector<uint8_t> rotation_constant;  // [j * 4 + c]
  // Only joints whose translation is non-zero somewhere (usually just the root), in joint order.
  std::vector<int> translated_joints;
  std::vector<float> translations;  // [(k * 3 + c) * num_frames + f] for translated_joints[k]
  std::vector<uint8_t> translation_constant;  // [k * 3 + c]
};

// translation_scale multiplies every translation (e.g. metres -> armature units).
void MakeCurveChannels(const Motion& motion, double translation_scale, CurveChannels* out);

}  // namespace mimic
