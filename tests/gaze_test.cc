// Visual attention: line of sight from the rig, ray vs oriented boxes, fixations on three boxes,
// input validation, and the real clips' rigs.
#include "mimic/abstraction/gaze.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "mimic/abstraction/abstraction.h"
#include "mimic/io/bvh.h"
#include "mimic/rig/kinematics.h"
#include "support/mapping_fixtures.h"
#include "support/synthetic_motion.h"

namespace mimic {
namespace {

constexpr double kOnBoxTol = 1e-6;  // metres: a hit point lies on the box surface
constexpr double kDirTol = 1e-9;
constexpr double kFixationTolS = 4.0 / 120.0;

// Distance of p outside the box (0 inside or on it) and whether it is on the surface.
double OutsideDistance(const OrientedBox& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d l = b.rotation.conjugate() * (p - b.center);
  return (l.cwiseAbs() - b.half_extents).cwiseMax(0.0).norm();
}
bool OnSurface(const OrientedBox& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d l = b.rotation.conjugate() * (p - b.center);
  const Eigen::Vector3d d = l.cwiseAbs() - b.half_extents;
  return OutsideDistance(b, p) < kOnBoxTol && d.maxCoeff() > -kOnBoxTol;
}

TEST(Gaze, RayBoxDistance) {
  OrientedBox b;
  b.center = Eigen::Vector3d(0, -2, 1);
  b.half_extents = Eigen::Vector3d(0.5, 0.25, 0.5);
  const Eigen::Vector3d o(0, 0, 1);
  EXPECT_NEAR(RayBoxDistance(o, Eigen::Vector3d(0, -1, 0), b), 1.75, kDirTol);
  EXPECT_EQ(RayBoxDistance(o, Eigen::Vector3d(0, 1, 0), b), -1.0);          // behind
  EXPECT_EQ(RayBoxDistance(o, Eigen::Vector3d(1, 0, 0), b), -1.0);          // beside
  EXPECT_EQ(RayBoxDistance(b.center, Eigen::Vector3d(0, -1, 0), b), -1.0);  // from inside
  // Rotated 45 degrees about Z: the ray now enters through a slanted face.
  b.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()));
  const double t = RayBoxDistance(o, Eigen::Vector3d(0, -1, 0), b);
  ASSERT_GT(t, 0.0);
  EXPECT_TRUE(OnSurface(b, o + t * Eigen::Vector3d(0, -1, 0)));
  // Parallel to a slab and outside it: miss.
  EXPECT_EQ(RayBoxDistance(Eigen::Vector3d(0, 0, 3), Eigen::Vector3d(0, -1, 0), b), -1.0);
  OrientedBox empty;
  EXPECT_EQ(RayBoxDistance(o, Eigen::Vector3d(0, -1, 0), empty), -1.0);
}

TEST(Gaze, LineOfSightFromEyes) {
  const testing::SyntheticClip clip = testing::MakeRestingClip(120, 1, 0, 1);
  Result<LineOfSight> los = FindLineOfSight(clip.skeleton);
  ASSERT_TRUE(los.ok()) << los.status.message;
  EXPECT_EQ(los.value.head, clip.head);
  EXPECT_EQ(los.value.eyes.size(), 2u);
  EXPECT_NEAR((los.value.forward_ls - Eigen::Vector3d(0, -1, 0)).norm(), 0.0, kDirTol);
  EXPECT_NEAR((los.value.origin_ls - Eigen::Vector3d(0, -0.08, 0.07)).norm(), 0.0, kDirTol);
}

TEST(Gaze, LineOfSightFromLeftRightWhenNoEyes) {
  Skeleton s;
  const int hips = s.AddJoint("Hips", -1, Eigen::Vector3d(0, 0, 1));
  const int chest = s.AddJoint("Chest", hips, Eigen::Vector3d(0, 0, 0.4));
  s.AddJoint("Head", chest, Eigen::Vector3d(0, 0, 0.2),
             Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX())));
  s.AddJoint("LeftShoulder", chest, Eigen::Vector3d(0.18, 0, 0));
  s.AddJoint("RightShoulder", chest, Eigen::Vector3d(-0.18, 0, 0));
  Result<LineOfSight> los = FindLineOfSight(s);
  ASSERT_TRUE(los.ok()) << los.status.message;
  // Forward is -Y in the world (left x up = X x Z); the head's rest frame is pitched, so in the
  // head frame it is that rotated back.
  const Eigen::Vector3d expected = Eigen::AngleAxisd(-0.5, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0, -1, 0);
  EXPECT_NEAR((los.value.forward_ls - expected).norm(), 0.0, kDirTol);
  EXPECT_TRUE(los.value.eyes.empty());
}

TEST(Gaze, LineOfSightFromSuffixConventions) {
  for (const auto& names : std::vector<std::pair<std::string, std::string>>{
           {"upper_arm.L", "upper_arm.R"}, {"upperarm_l", "upperarm_r"}, {"lShldr", "rShldr"}}) {
    Skeleton s;
    s.AddJoint("pelvis", -1, Eigen::Vector3d(0, 0, 1));
    s.AddJoint("head", 0, Eigen::Vector3d(0, 0, 0.6));
    s.AddJoint(names.first, 0, Eigen::Vector3d(0.2, 0, 0.4));
    s.AddJoint(names.second, 0, Eigen::Vector3d(-0.2, 0, 0.4));
    Result<LineOfSight> los = FindLineOfSight(s);
    ASSERT_TRUE(los.ok()) << names.first << ": " << los.status.message;
    EXPECT_NEAR((los.value.forward_ls - Eigen::Vector3d(0, -1, 0)).norm(), 0.0, kDirTol) << names.first;
  }
}

TEST(Gaze, LineOfSightRefusals) {
  Skeleton s;
  s.AddJoint("root", -1, Eigen::Vector3d::Zero());
  s.AddJoint("spine", 0, Eigen::Vector3d(0, 0, 0.5));
  Result<LineOfSight> los = FindLineOfSight(s);
  EXPECT_EQ(los.status.code, StatusCode::kNotFound);
  EXPECT_NE(los.status.message.find("head"), std::string::npos);
  s.AddJoint("head", 1, Eigen::Vector3d(0, 0, 0.2));
  los = FindLineOfSight(s);
  EXPECT_EQ(los.status.code, StatusCode::kInvalidArgument);
  EXPECT_NE(los.status.message.find("forward"), std::string::npos);
}

TEST(Gaze, ThreeFixationsOnTheRightBoxes) {
  for (double fps : {120.0, 60.0, 30.0}) {
    const testing::GazeClip g = testing::MakeGazeClip(fps, 0.3, 7);
    AbstractionSettings settings;
    AbstractionContext ctx;
    AbstractionResult r;
    const Status s = Abstract(g.clip.skeleton, g.clip.motion, g.clip.sensors, g.clip.tags, settings, &ctx, &r);
    ASSERT_TRUE(s.ok()) << s.message;
    std::printf("%.0f Hz gaze constraints:", fps);
    for (const GazeConstraint& c : r.gaze) {
      std::printf(" [%s frame %d, distance %.2f m]", g.clip.tags[c.tag].name.c_str(), c.frame, c.distance);
    }
    std::printf("\n");
    ASSERT_EQ(r.gaze.size(), 3u);
    double max_err_s = 0.0;
    for (int i = 0; i < 3; ++i) {
      const GazeConstraint& c = r.gaze[i];
      EXPECT_EQ(c.tag, g.fixated_tags[i]);
      EXPECT_EQ(c.id, i);
      const OrientedBox box = WorldFigure(g.clip.tags[c.tag], r.tags, c.frame, c.tag);
      EXPECT_TRUE(OnSurface(box, c.point_ws)) << "point not on box " << i;
      max_err_s = std::max(max_err_s, std::abs(c.frame - g.fixation_start[i]) / fps);
      EXPECT_GE(c.frame, g.fixation_start[i] - static_cast<int>(std::ceil(kFixationTolS * fps)));
      EXPECT_LE(c.frame, g.fixation_end[i]);
    }
    std::printf("  max fixation-start error %.1f ms\n", 1000 * max_err_s);
    EXPECT_LE(max_err_s, 0.1);
  }
}

TEST(Gaze, InvalidInputsNamed) {
  const testing::GazeClip g = testing::MakeGazeClip(120.0, 0.0, 1);
  PoseTrack track;
  ASSERT_TRUE(ForwardKinematics(g.clip.skeleton, g.clip.motion, &track).ok());
  TagTrack tags;
  BuildTagTrack(track, g.clip.sensors, g.clip.tags, {}, &tags);
  LineOfSight los = FindLineOfSight(g.clip.skeleton).value;
  GazeContext ctx;
  GazeResult out;
  auto msg = [&](const LineOfSight& l, const TagTrack& t, const GazeSettings& st) {
    const Status s = FindGazeConstraints(g.clip.skeleton, track, 120.0, l, g.clip.tags, t, st, &ctx, &out);
    EXPECT_FALSE(s.ok());
    return s.message;
  };
  LineOfSight bad = los;
  bad.head = 42;
  EXPECT_NE(msg(bad, tags, {}).find("head joint index 42"), std::string::npos);
  bad = los;
  bad.forward_ls.setZero();
  EXPECT_NE(msg(bad, tags, {}).find("non-zero forward"), std::string::npos);
  TagTrack short_tags = tags;
  short_tags.num_frames = 3;
  EXPECT_NE(msg(los, short_tags, {}).find("tag track"), std::string::npos);
  GazeSettings st;
  st.smoothing_sigma_s = -1;
  EXPECT_NE(msg(los, tags, st).find("smoothing_sigma_s"), std::string::npos);
  st = {};
  st.max_fixation_speed = 0;
  EXPECT_NE(msg(los, tags, st).find("max_fixation_speed"), std::string::npos);
  st = {};
  st.zero_crossings.min_prominence = -1;
  EXPECT_NE(msg(los, tags, st).find("gaze zero-crossings"), std::string::npos);
}

TEST(Gaze, RealRigsLineOfSight) {
  // DAZ rig: eyes under the head; 3dsMax-named rig: no eyes, so Left*/Right* joints give the
  // axis. Both actors face -Y in Blender's world at rest.
  for (const char* name : {"cmu_14_37_drink_soda.bvh", "cmu_131_01_start_walk_stop.bvh"}) {
    MIMIC_SKIP_IF_MISSING(std::string(MIMIC_SHARED_DATA) + "/bvh/" + name);
    Result<BvhClip> clip = ReadBvhFile(std::string(MIMIC_SHARED_DATA) + "/bvh/" + name);
    ASSERT_TRUE(clip.ok()) << clip.status.message;
    Result<LineOfSight> los = FindLineOfSight(clip.value.skeleton);
    ASSERT_TRUE(los.ok()) << los.status.message;
    std::vector<Eigen::Vector3d> heads;
    std::vector<Eigen::Quaterniond> frames;
    RestPose(clip.value.skeleton, &heads, &frames);
    const Eigen::Vector3d fwd_ws = frames[los.value.head] * los.value.forward_ls;
    std::printf("%s: head '%s', %zu eyes, rest forward (%.3f, %.3f, %.3f)\n", name,
                clip.value.skeleton.names[los.value.head].c_str(), los.value.eyes.size(), fwd_ws.x(), fwd_ws.y(),
                fwd_ws.z());
    EXPECT_LT(fwd_ws.y(), -0.99);
  }
}

}  // namespace
}  // namespace mimic
