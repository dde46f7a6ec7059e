// Tag sites: per-frame world locations (SELF rigid with its bone, FIXED static, MOBILE static
// until carried), figures as oriented boxes, rest-axes offsets.
#include "mimic/abstraction/tags.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

constexpr double kTol = 1e-12;  // metres

struct Fixture {
  Skeleton s;
  Motion m;
  PoseTrack track;
  Fixture() {
    s.AddJoint("root", -1, Eigen::Vector3d(0, 0, 1));
    // Head bone with a rest rotation, so bone frame != world axes.
    s.AddJoint("head", 0, Eigen::Vector3d(0, 0, 0.5),
               Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX())));
    s.AddJoint("hand", 0, Eigen::Vector3d(0.3, 0, 0));
    m = Motion::Rest(10, 3, 30.0);
    for (int f = 0; f < 10; ++f) {
      m.rotations[f * 3 + 1] = Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * f, Eigen::Vector3d::UnitZ()));
      m.translations[f * 3 + 2] = Eigen::Vector3d(0, -0.05 * f, 0);
      m.rotations[f * 3 + 2] = Eigen::Quaterniond(Eigen::AngleAxisd(0.2 * f, Eigen::Vector3d::UnitY()));
    }
    EXPECT_TRUE(ForwardKinematics(s, m, &track).ok());
  }
};

TEST(Tags, SelfOffsetFromRestAxes) {
  Fixture fx;
  // 0.1 m forward (-Y) in world axes at rest; the head's rest frame is turned 90 deg about X.
  const Eigen::Vector3d off = SelfOffsetFromRestAxes(fx.s, 1, Eigen::Vector3d(0, -0.1, 0));
  std::vector<Eigen::Vector3d> heads;
  std::vector<Eigen::Quaterniond> frames;
  RestPose(fx.s, &heads, &frames);
  EXPECT_NEAR((frames[1] * off - Eigen::Vector3d(0, -0.1, 0)).norm(), 0.0, kTol);
  EXPECT_NEAR((off - Eigen::Vector3d(0, 0, 0.1)).norm(), 0.0, 1e-12);
}

TEST(Tags, TrackMovesSelfRigidlyFixedStaysMobileFollowsCarrier) {
  Fixture fx;
  std::vector<TagSite> tags(3);
  tags[0].name = "mouth";
  tags[0].type = TagType::kSelf;
  tags[0].bone = 1;
  tags[0].offset_ls = Eigen::Vector3d(0, 0, 0.1);
  tags[0].figure_ss.half_extents = Eigen::Vector3d(0.02, 0.02, 0.02);
  tags[0].figure_ss.center = Eigen::Vector3d(0, 0, 0.01);
  tags[1].name = "table";
  tags[1].type = TagType::kFixed;
  tags[1].location_ws = Eigen::Vector3d(1, 2, 0.7);
  tags[2].name = "cup";
  tags[2].type = TagType::kMobile;
  tags[2].location_ws = Eigen::Vector3d(0.3, 0, 1.05);
  std::vector<Sensor> sensors(1);
  sensors[0].joint = 2;
  sensors[0].offset_ls = Eigen::Vector3d(0.02, 0, 0);
  ASSERT_TRUE(ValidateTags(fx.s, tags, 1).ok());
  ASSERT_TRUE(ValidateSensors(fx.s, sensors).ok());

  CarryInterval carry;
  carry.tag = 2;
  carry.sensor = 0;
  carry.start = 3;
  carry.end = 6;
  GraspOffset(fx.track, sensors[0], 3, tags[2].location_ws, Eigen::Quaterniond::Identity(), &carry);
  TagTrack tt;
  BuildTagTrack(fx.track, sensors, tags, {carry}, &tt);
  ASSERT_EQ(tt.num_frames, 10);
  ASSERT_EQ(tt.num_tags, 3);
  for (int f = 0; f < 10; ++f) {
    const Eigen::Vector3d mouth = fx.track.position(f, 1) + fx.track.rotation(f, 1) * tags[0].offset_ls;
    EXPECT_NEAR((tt.site(f, 0) - mouth).norm(), 0.0, kTol);
    EXPECT_NEAR((tt.site(f, 1) - tags[1].location_ws).norm(), 0.0, kTol);
    const OrientedBox box = WorldFigure(tags[0], tt, f, 0);
    EXPECT_NEAR((box.center - (mouth + fx.track.rotation(f, 1) * tags[0].figure_ss.center)).norm(), 0.0, kTol);
    EXPECT_TRUE(WorldFigure(tags[1], tt, f, 1).empty());
  }
  // Cup: put at frames 0-2, with the hand (offset kept) for 3-6, left where it was at 6.
  for (int f = 0; f < 3; ++f) {
    EXPECT_NEAR((tt.site(f, 2) - tags[2].location_ws).norm(), 0.0, kTol);
    EXPECT_EQ(tt.carrier[f * 3 + 2], -1);
  }
  EXPECT_NEAR((tt.site(3, 2) - tags[2].location_ws).norm(), 0.0, 1e-12);  // grasp keeps the pose
  for (int f = 3; f <= 6; ++f) {
    const Eigen::Vector3d expect =
        SensorPoint(fx.track, sensors[0], f) + fx.track.rotation(f, 2) * carry.grasp_offset_ls;
    EXPECT_NEAR((tt.site(f, 2) - expect).norm(), 0.0, kTol);
    EXPECT_EQ(tt.carrier[f * 3 + 2], 0);
  }
  for (int f = 7; f < 10; ++f) EXPECT_NEAR((tt.site(f, 2) - tt.site(6, 2)).norm(), 0.0, kTol);
  EXPECT_GT((tt.site(6, 2) - tags[2].location_ws).norm(), 0.1);  // it really moved
}

// The nearest surface point of an oriented box, against a brute-force search over a dense
// grid of its six faces: outside (faces, edges, corners), inside (nearest face) and a flat box.
TEST(Tags, NearestSurfacePointOfBoxMatchesBruteForce) {
  OrientedBox box;
  box.center = Eigen::Vector3d(0.3, -0.4, 0.7);
  box.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 2, 3).normalized()));
  box.half_extents = Eigen::Vector3d(0.6, 0.35, 0.02);  // a table top
  auto brute = [&](const Eigen::Vector3d& p, Eigen::Vector3d* best_point) {
    const int n = 120;
    double best = INFINITY;
    for (int a = 0; a < 3; ++a) {
      for (double side : {-1.0, 1.0}) {
        const int b = (a + 1) % 3, c = (a + 2) % 3;
        for (int i = 0; i <= n; ++i) {
          for (int j = 0; j <= n; ++j) {
            Eigen::Vector3d q;
            q[a] = side * box.half_extents[a];
            q[b] = box.half_extents[b] * (2.0 * i / n - 1.0);
            q[c] = box.half_extents[c] * (2.0 * j / n - 1.0);
            const Eigen::Vector3d w = box.center + box.rotation * q;
            const double d = (w - p).norm();
            if (d < best) {
              best = d;
              *best_point = w;
            }
          }
        }
      }
    }
    return best;
  };
  const double grid = 2.0 * 0.6 / 120;  // the brute force's cell, metres
  const std::vector<Eigen::Vector3d> local = {
      {0.1, 0.1, 0.3},     // above the top face
      {0.9, 0.0, 0.0},     // beside a side face
      {0.8, 0.5, 0.0},     // off an edge
      {0.7, -0.5, -0.2},   // off a corner
      {0.2, -0.1, 0.005},  // inside, nearest the top face
      {0.59, 0.0, 0.0},    // inside, nearest a side face
  };
  for (const Eigen::Vector3d& l : local) {
    const Eigen::Vector3d p = box.center + box.rotation * l;
    Eigen::Vector3d want;
    const double d = brute(p, &want);
    const SurfacePoint sp = NearestSurfacePoint(box, p);
    EXPECT_NEAR((sp.point - p).norm(), d, 1e-9 + grid) << l.transpose();
    EXPECT_LE((sp.point - want).norm(), 2.0 * grid) << l.transpose();
    EXPECT_NEAR(std::abs(sp.signed_distance), (sp.point - p).norm(), kTol);
    const bool inside = (l.cwiseAbs().array() < box.half_extents.array()).all();
    EXPECT_EQ(sp.signed_distance < 0.0, inside) << l.transpose();
    EXPECT_NEAR(sp.normal.norm(), 1.0, kTol);
    // p = point + signed_distance * normal, outside and inside.
    EXPECT_LE((sp.point + sp.signed_distance * sp.normal - p).norm(), 1e-12) << l.transpose();
  }
  // A flat box (a wall of zero thickness): distance is the plain distance to the rectangle.
  OrientedBox wall;
  wall.half_extents = Eigen::Vector3d(0.0, 1.0, 1.2);
  const SurfacePoint w = NearestSurfacePoint(wall, Eigen::Vector3d(-0.04, 0.5, 0.3));
  EXPECT_NEAR(w.signed_distance, 0.04, kTol);
  EXPECT_LE((w.point - Eigen::Vector3d(0, 0.5, 0.3)).norm(), kTol);
  EXPECT_LE((w.normal - Eigen::Vector3d(-1, 0, 0)).norm(), kTol);
  const SurfacePoint w2 = NearestSurfacePoint(wall, Eigen::Vector3d(0.0, 1.5, 0.0));  // off its edge, in plane
  EXPECT_NEAR(w2.signed_distance, 0.5, kTol);
}

TEST(Tags, ValidationNamesTheTag) {
  Fixture fx;
  std::vector<TagSite> tags(1);
  tags[0].name = "mouth";
  tags[0].type = TagType::kSelf;
  tags[0].bone = 7;
  EXPECT_NE(ValidateTags(fx.s, tags, 1).message.find("tag 'mouth': SELF site needs a bone"), std::string::npos);
  tags[0].bone = 1;
  tags[0].offset_ls.x() = NAN;
  EXPECT_NE(ValidateTags(fx.s, tags, 1).message.find("offset is not finite"), std::string::npos);
  tags[0].offset_ls.x() = 0;
  tags[0].type = static_cast<TagType>(9);
  EXPECT_NE(ValidateTags(fx.s, tags, 1).message.find("unknown tag type"), std::string::npos);
  tags[0].type = TagType::kMobile;
  tags[0].initial_status = MobileStatus::kConstrained;
  EXPECT_NE(ValidateTags(fx.s, tags, 0).message.find("no sensors"), std::string::npos);
  EXPECT_STREQ(TagTypeName(TagType::kSelf), "SELF");
  EXPECT_STREQ(TagTypeName(TagType::kFixed), "FIXED");
  EXPECT_STREQ(TagTypeName(TagType::kMobile), "MOBILE");
}

}  // namespace
}  // namespace mimic
