// The top-level Abstract(): both stages together, gaze fallbacks, context reuse, validation.
#include "mimic/abstraction/abstraction.h"

#include <gtest/gtest.h>

#include "support/synthetic_motion.h"

namespace mimic {
namespace {

TEST(Abstraction, ConstraintsAndGazeTogether) {
  testing::ReachOptions o;
  const testing::SyntheticClip clip = testing::MakeReachHoldReturn(o);
  AbstractionContext ctx;
  AbstractionResult a, b;
  ASSERT_TRUE(Abstract(clip.skeleton, clip.motion, clip.sensors, clip.tags, {}, &ctx, &a).ok());
  EXPECT_EQ(static_cast<int>(a.constraints.size()), o.num_reaches);
  EXPECT_EQ(a.sensors.size(), clip.sensors.size());
  EXPECT_EQ(a.tags.num_frames, clip.motion.num_frames);
  EXPECT_EQ(a.line_of_sight.head, clip.head);
  EXPECT_TRUE(a.warnings.empty());
  // Reusing the context gives the same answer.
  ASSERT_TRUE(Abstract(clip.skeleton, clip.motion, clip.sensors, clip.tags, {}, &ctx, &b).ok());
  ASSERT_EQ(a.constraints.size(), b.constraints.size());
  for (size_t i = 0; i < a.constraints.size(); ++i) {
    EXPECT_EQ(a.constraints[i].frame, b.constraints[i].frame);
    EXPECT_EQ(a.constraints[i].hold_end, b.constraints[i].hold_end);
    EXPECT_EQ(a.constraints[i].location_ws, b.constraints[i].location_ws);
  }
}

TEST(Abstraction, MotionOverloadEqualsFullTrack) {
  // The Motion overload runs forward kinematics of the joints abstraction reads only; the
  // answer must be the one from every joint's transforms.
  testing::ReachOptions o;
  const testing::SyntheticClip clip = testing::MakeReachHoldReturn(o);
  PoseTrack track;
  ASSERT_TRUE(ForwardKinematics(clip.skeleton, clip.motion, &track).ok());
  AbstractionContext ctx_a, ctx_b;
  AbstractionResult a, b;
  ASSERT_TRUE(Abstract(clip.skeleton, clip.motion, clip.sensors, clip.tags, {}, &ctx_a, &a).ok());
  ASSERT_TRUE(Abstract(clip.skeleton, track, clip.motion.fps, clip.sensors, clip.tags, {}, &ctx_b, &b).ok());
  ASSERT_EQ(a.constraints.size(), b.constraints.size());
  for (size_t i = 0; i < a.constraints.size(); ++i) {
    EXPECT_EQ(a.constraints[i].frame, b.constraints[i].frame);
    EXPECT_EQ(a.constraints[i].hold_start, b.constraints[i].hold_start);
    EXPECT_EQ(a.constraints[i].location_ws, b.constraints[i].location_ws);
  }
  ASSERT_EQ(a.gaze.size(), b.gaze.size());
  for (size_t i = 0; i < a.gaze.size(); ++i) EXPECT_EQ(a.gaze[i].frame, b.gaze[i].frame);
  EXPECT_EQ(a.tags.sites_ws, b.tags.sites_ws);
}

TEST(Abstraction, GazeSkippedWithWarningWhenRigHasNoHead) {
  testing::SyntheticClip clip = testing::MakeRestingClip(120, 2, 0.001, 1);
  clip.skeleton.names[clip.head] = "skull";  // no joint called "head" any more
  AbstractionContext ctx;
  AbstractionResult r;
  ASSERT_TRUE(Abstract(clip.skeleton, clip.motion, clip.sensors, clip.tags, {}, &ctx, &r).ok());
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("gaze skipped"), std::string::npos) << r.warnings[0];
  // An explicit line of sight works on any rig.
  AbstractionSettings st;
  st.line_of_sight.head = clip.head;
  ASSERT_TRUE(Abstract(clip.skeleton, clip.motion, clip.sensors, clip.tags, st, &ctx, &r).ok());
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_EQ(r.line_of_sight.head, clip.head);
  st.find_gaze = false;
  ASSERT_TRUE(Abstract(clip.skeleton, clip.motion, clip.sensors, clip.tags, st, &ctx, &r).ok());
  EXPECT_TRUE(r.gaze.empty());
  EXPECT_TRUE(r.gaze_analysis.extrema.empty());
}

TEST(Abstraction, RefusesBeforeWorking) {
  const testing::SyntheticClip clip = testing::MakeRestingClip(120, 1, 0.0, 1);
  AbstractionContext ctx;
  AbstractionResult r;
  AbstractionSettings st;
  st.gaze.max_distance = 0.0;
  Status s = Abstract(clip.skeleton, clip.motion, clip.sensors, clip.tags, st, &ctx, &r);
  EXPECT_NE(s.message.find("gaze: max_distance"), std::string::npos) << s.message;
  Motion bad = clip.motion;
  bad.fps = -1;
  s = Abstract(clip.skeleton, bad, clip.sensors, clip.tags, {}, &ctx, &r);
  EXPECT_FALSE(s.ok());
  st = {};
  st.line_of_sight.head = 3;
  st.line_of_sight.forward_ls.setZero();
  s = Abstract(clip.skeleton, clip.motion, clip.sensors, clip.tags, st, &ctx, &r);
  EXPECT_NE(s.message.find("non-zero forward"), std::string::npos) << s.message;
}

}  // namespace
}  // namespace mimic
