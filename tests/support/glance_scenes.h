// Generated glance scenes with ground truth, for gaze detection (gaze.h): a seated or standing
// character turns its head to look at small objects in turn, with distractors beside each.
//
// Varied per seed: head size and where the true eyes sit in it (7-10 cm up, 8-11 cm forward
// of the head joint), objects 5-30 cm across at 0.5-3 m, turn and hold durations, sensor noise.
// Per option: the rig has eye joints at the true eyes, or none (the detector must estimate
// them); the head points straight at each object (head-only turns, up to 2 degrees off) or
// only part of the way (head-plus-eyes turns, 5-10 degrees short, the eyes doing the rest).
// Distractors: one beside each object, farther from the head's direction than the object
// (so the truth is decidable), and a table to the side.
#pragma once

#include <cstdint>
#include <vector>

#include "mimic/abstraction/tags.h"
#include "mimic/rig/motion.h"
#include "mimic/rig/skeleton.h"

namespace mimic::testing {

struct GlanceOptions {
  bool eye_joints = true;
  bool head_and_eyes = false;  // the head turns only part of the way
  uint32_t seed = 1;
  double fps = 120.0;
  double noise_deg = 0.3;  // per-frame head rotation noise (capture jitter)
};

struct Glance {
  int tag = -1;   // the object looked at
  int start = 0;  // first and last frame of the hold (the head is still, on the object)
  int end = 0;
  double head_offset_deg = 0.0;  // how far the head's line of sight is from the object's centre
};

struct GlanceScene {
  Skeleton skeleton;
  Motion motion;
  std::vector<TagSite> tags;  // objects first (one per glance), then distractors, then the table
  std::vector<Glance> glances;
};

GlanceScene MakeGlanceScene(const GlanceOptions& options);

}  // namespace mimic::testing
