// Tag sites: per-frame world locations (SELF rigid with its bone, FIXED static, MOBILE static
// until carried), figures as oriented boxes, rest-axes offsets.
#include "mimic/tags.h"

#include <gtest/gtest.h>

#include "mimic/kinematics.h"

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
    s.AddJoint("head", 0, Eigen::Vector3d(0, 0, 0.5), Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX())));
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
