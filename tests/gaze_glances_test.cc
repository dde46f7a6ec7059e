// Gaze detection on generated glance scenes with ground truth (support/glance_scenes.h): rigs
// with and without eye joints, head-only and head-plus-eyes turns, objects 5-30 cm across at
// 0.5-3 m with distractors beside them. Precision and recall are computed from the detections.
#include <gtest/gtest.h>

#include <cstdio>

#include "mimic/abstraction/gaze.h"
#include "mimic/rig/kinematics.h"
#include "support/glance_scenes.h"

namespace mimic {
namespace {

constexpr int kSeeds = 10;
constexpr double kEarlyS = 0.3;  // a gaze may start this much before the hold (the head arriving)

struct Score {
  int truths = 0, detections = 0, matched = 0;
  double precision() const { return detections ? static_cast<double>(matched) / detections : 1.0; }
  double recall() const { return truths ? static_cast<double>(matched) / truths : 1.0; }
};

void ScoreScene(const testing::GlanceScene& scene, const GazeSettings& settings, Score* score) {
  ASSERT_EQ(scene.glances.size(), 3u) << "the generator could not place three objects";
  PoseTrack track;
  ASSERT_TRUE(ForwardKinematics(scene.skeleton, scene.motion, &track).ok());
  TagTrack tags;
  BuildTagTrack(track, {}, scene.tags, {}, &tags);
  Result<LineOfSight> sight = FindLineOfSight(scene.skeleton);
  ASSERT_TRUE(sight.ok()) << sight.status.message;
  GazeContext ctx;
  GazeResult out;
  ASSERT_TRUE(
      FindGazeConstraints(scene.skeleton, track, scene.motion.fps, sight.value, scene.tags, tags, settings, &ctx, &out)
          .ok());
  std::vector<char> used(out.constraints.size(), 0);
  const int early = static_cast<int>(kEarlyS * scene.motion.fps);
  for (const testing::Glance& truth : scene.glances) {
    for (size_t i = 0; i < out.constraints.size(); ++i) {
      const GazeConstraint& g = out.constraints[i];
      if (!used[i] && g.tag == truth.tag && g.frame >= truth.start - early && g.frame <= truth.end) {
        used[i] = 1;
        ++score->matched;
        break;
      }
    }
  }
  score->truths += static_cast<int>(scene.glances.size());
  score->detections += static_cast<int>(out.constraints.size());
}

Score ScoreScenes(bool eye_joints, bool head_and_eyes, const GazeSettings& settings) {
  Score score;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    testing::GlanceOptions o;
    o.eye_joints = eye_joints;
    o.head_and_eyes = head_and_eyes;
    o.seed = static_cast<uint32_t>(seed * 7919 + (eye_joints ? 1 : 0) + (head_and_eyes ? 2 : 0));
    ScoreScene(testing::MakeGlanceScene(o), settings, &score);
  }
  return score;
}

TEST(GazeGlances, PrecisionAndRecallOnEveryKindOfRigAndTurn) {
  const GazeSettings settings;  // the defaults: what users get
  Score all;
  for (bool eyes : {true, false}) {
    for (bool partial : {false, true}) {
      const Score s = ScoreScenes(eyes, partial, settings);
      std::printf("glances %s eyes, %s: precision %.3f recall %.3f (%d of %d found, %d detections)\n",
                  eyes ? "with" : "without", partial ? "head-plus-eyes turns" : "head-only turns", s.precision(),
                  s.recall(), s.matched, s.truths, s.detections);
      all.truths += s.truths;
      all.detections += s.detections;
      all.matched += s.matched;
    }
  }
  std::printf("glances overall: precision %.3f recall %.3f\n", all.precision(), all.recall());
  EXPECT_GE(all.precision(), 0.95);
  EXPECT_GE(all.recall(), 0.95);
}

TEST(GazeGlances, ARayAloneMissesWhatTheEyesFinish) {
  // The cone is what finds glances the head turns only part of the way to: with a bare ray
  // (cone 0) from a rig without eyes, most are lost.
  GazeSettings ray;
  ray.cone_deg = 0.0;
  const Score bare = ScoreScenes(false, true, ray);
  const Score cone = ScoreScenes(false, true, GazeSettings());
  std::printf("head-plus-eyes turns without eye joints: recall %.3f with a ray, %.3f with the cone\n", bare.recall(),
              cone.recall());
  EXPECT_LT(bare.recall(), 0.5);
  EXPECT_GE(cone.recall(), 0.95);
}

TEST(GazeGlances, EstimatedEyesSitAboveAndInFrontOfTheHeadJoint) {
  testing::GlanceOptions o;
  o.eye_joints = false;
  const testing::GlanceScene scene = testing::MakeGlanceScene(o);
  Result<LineOfSight> sight = FindLineOfSight(scene.skeleton);
  ASSERT_TRUE(sight.ok());
  // Head extent 0.17-0.22 m: eyes 7.7-9.9 cm up, 8.5-11 cm forward (-Y), in the head's frame.
  EXPECT_GT(sight.value.origin_ls.z(), 0.07);
  EXPECT_LT(sight.value.origin_ls.z(), 0.10);
  EXPECT_LT(sight.value.origin_ls.y(), -0.08);
  EXPECT_GT(sight.value.origin_ls.y(), -0.115);
  EXPECT_NEAR(sight.value.origin_ls.x(), 0.0, 1e-12);
}

TEST(GazeGlances, RayBoxAngleIsTheSmallestAngleIntoTheBox) {
  OrientedBox box;
  box.center = {0.0, -2.0, 0.0};
  box.half_extents = {0.1, 0.1, 0.1};
  double along = 0.0;
  EXPECT_EQ(RayBoxAngle({0, 0, 0}, {0, -1, 0}, box, 20.0, &along), 0.0);  // a hit
  EXPECT_NEAR(along, 1.9, 1e-12);
  // Aimed 10 degrees to the side: the nearest edge of the box is at atan(0.1 / 1.9) and
  // beyond; the smallest angle is to the box's near corner line, below 10 degrees.
  const double a = 10.0 * 3.14159265358979323846 / 180.0;
  const double offset = RayBoxAngle({0, 0, 0}, {std::sin(a), -std::cos(a), 0}, box, 20.0, &along);
  const double expected = a - std::atan(0.1 / 1.9);  // the near edge's corner at x = 0.1, y = -1.9
  EXPECT_NEAR(offset, expected, 1e-6);
  EXPECT_GT(along, 1.5);
  EXPECT_LT(along, 2.1);
  OrientedBox empty;
  EXPECT_EQ(RayBoxAngle({0, 0, 0}, {0, -1, 0}, empty, 20.0, &along), -1.0);
  EXPECT_EQ(RayBoxAngle(box.center, {0, -1, 0}, box, 20.0, &along), -1.0);  // from inside
}

}  // namespace
}  // namespace mimic
