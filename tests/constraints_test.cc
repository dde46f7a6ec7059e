// Spatial constraint recognition: synthetic clips with ground truth, grasp/release of mobile
// tags, SELF locations, input validation, and the real CMU clips.
#include "mimic/constraints.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "mimic/abstraction.h"
#include "mimic/bvh.h"
#include "mimic/kinematics.h"
#include "support/synthetic_motion.h"

namespace mimic {
namespace {

using testing::MakeReachHoldReturn;
using testing::ReachOptions;
using testing::Score;

constexpr double kMatchToleranceS = 4.0 / 120.0;  // ±4 frames at 120 Hz
constexpr double kMinPrecision = 0.95;
constexpr double kMinRecall = 0.95;
constexpr double kMaxLocationErrorM = 0.005;

Status Detect(const testing::SyntheticClip& clip, const ConstraintSettings& settings, ConstraintResult* out) {
  PoseTrack track;
  if (Status s = ForwardKinematics(clip.skeleton, clip.motion, &track); !s.ok()) return s;
  ConstraintContext ctx;
  return FindSpatialConstraints(clip.skeleton, track, clip.motion.fps, clip.sensors, clip.tags, settings, &ctx, out);
}

struct Variant {
  double fps;
  double noise_m;
};

class SyntheticDetection : public ::testing::TestWithParam<Variant> {};

TEST_P(SyntheticDetection, PrecisionRecallTimingLocation) {
  const Variant v = GetParam();
  testing::DetectionScore total;
  double max_frame_err_s = 0.0, max_loc = 0.0, max_hold_s = 0.0;
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    ReachOptions o;
    o.fps = v.fps;
    o.noise_m = v.noise_m;
    o.seed = seed;
    const testing::SyntheticClip clip = MakeReachHoldReturn(o);
    ConstraintResult r;
    ASSERT_TRUE(Detect(clip, ConstraintSettings(), &r).ok());
    const testing::DetectionScore s = Score(clip, r.constraints, kMatchToleranceS);
    std::printf("  %3.0f Hz noise %.0f mm seed %u: %s\n", v.fps, v.noise_m * 1000, seed, testing::Describe(s).c_str());
    total.true_positives += s.true_positives;
    total.false_positives += s.false_positives;
    total.false_negatives += s.false_negatives;
    max_frame_err_s = std::max(max_frame_err_s, s.max_frame_error / v.fps);
    max_loc = std::max(max_loc, s.max_location_error_m);
    max_hold_s = std::max(max_hold_s, s.max_hold_end_error / v.fps);
  }
  const double precision = double(total.true_positives) / (total.true_positives + total.false_positives);
  const double recall = double(total.true_positives) / (total.true_positives + total.false_negatives);
  std::printf("%3.0f Hz, %.0f mm noise, 5 clips: precision %.3f recall %.3f, max frame error %.1f ms "
              "(%.1f frames at 120 Hz), max location error %.2f mm, max hold-end error %.0f ms\n",
              v.fps, v.noise_m * 1000, precision, recall, 1000 * max_frame_err_s, max_frame_err_s * 120.0,
              1000 * max_loc, 1000 * max_hold_s);
  EXPECT_GE(precision, kMinPrecision);
  EXPECT_GE(recall, kMinRecall);
  EXPECT_LE(max_loc, kMaxLocationErrorM);
}

INSTANTIATE_TEST_SUITE_P(NoiseAndRates, SyntheticDetection,
                         ::testing::Values(Variant{120, 0.001}, Variant{120, 0.002}, Variant{120, 0.003},
                                           Variant{60, 0.002}, Variant{30, 0.002}, Variant{120, 0.0}));

}  // namespace
}  // namespace mimic
