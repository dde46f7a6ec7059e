// Spatial constraint recognition: synthetic clips with ground truth, grasp/release of mobile
// tags, SELF locations, input validation, and the real CMU clips.
#include "mimic/abstraction/constraints.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "mimic/abstraction/abstraction.h"
#include "mimic/io/bvh.h"
#include "mimic/rig/kinematics.h"
#include "support/mapping_fixtures.h"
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
constexpr uint32_t kSeeds = 10;  // clips per variant: 80 contacts, so one miss is 1.25 %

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
  int loose_tp = 0, loose_fp = 0;  // matched within 1 s: detection regardless of timing
  for (uint32_t seed = 1; seed <= kSeeds; ++seed) {
    ReachOptions o;
    o.fps = v.fps;
    o.noise_m = v.noise_m;
    o.seed = seed;
    const testing::SyntheticClip clip = MakeReachHoldReturn(o);
    ConstraintResult r;
    ASSERT_TRUE(Detect(clip, ConstraintSettings(), &r).ok());
    const testing::DetectionScore s = Score(clip, r.constraints, kMatchToleranceS);
    const testing::DetectionScore loose = Score(clip, r.constraints, 1.0);
    loose_tp += loose.true_positives;
    loose_fp += loose.false_positives;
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
  std::printf(
      "%3.0f Hz, %.0f mm noise, %u clips x 8 contacts + 4 decoys: precision %.3f recall %.3f, max frame error %.1f ms "
      "(%.1f frames at 120 Hz), max location error %.2f mm, max hold-end error %.0f ms\n",
      v.fps, v.noise_m * 1000, kSeeds, precision, recall, 1000 * max_frame_err_s, max_frame_err_s * 120.0,
      1000 * max_loc, 1000 * max_hold_s);
  std::printf("      within 1 s instead: %d of %d contacts found, %d false (decoys included)\n", loose_tp,
              total.true_positives + total.false_negatives, loose_fp);
  EXPECT_GE(precision, kMinPrecision);
  EXPECT_GE(recall, kMinRecall);
  EXPECT_LE(max_loc, kMaxLocationErrorM);
}

INSTANTIATE_TEST_SUITE_P(NoiseAndRates, SyntheticDetection,
                         ::testing::Values(Variant{120, 0.001}, Variant{120, 0.002}, Variant{120, 0.003},
                                           Variant{60, 0.002}, Variant{30, 0.002}, Variant{120, 0.0}));

TEST(Constraints, DecoysPassedAtSpeedAreNotContacts) {
  ReachOptions o;
  o.noise_m = 0.002;
  const testing::SyntheticClip clip = MakeReachHoldReturn(o);
  ConstraintResult r;
  ASSERT_TRUE(Detect(clip, ConstraintSettings(), &r).ok());
  int decoy_hits = 0;
  for (const SpatialConstraint& c : r.constraints) decoy_hits += c.tag >= o.num_reaches;
  EXPECT_EQ(decoy_hits, 0);
  // The paper's literal rule (test at speed maxima too) does hit them: why it is off by default.
  ConstraintSettings literal;
  literal.contacts_at_speed_maxima = true;
  ASSERT_TRUE(Detect(clip, literal, &r).ok());
  int literal_hits = 0;
  for (const SpatialConstraint& c : r.constraints) literal_hits += c.tag >= o.num_reaches;
  std::printf("decoys hit: %d with minima only (default), %d when maxima are tested too\n", decoy_hits, literal_hits);
  EXPECT_GT(literal_hits, 0);
}

TEST(Constraints, LastingContactIsOneConstraintWithHold) {
  ReachOptions o;
  o.noise_m = 0.003;
  const testing::SyntheticClip clip = MakeReachHoldReturn(o);
  ConstraintResult r;
  ASSERT_TRUE(Detect(clip, ConstraintSettings(), &r).ok());
  for (const testing::SyntheticContact& truth : clip.contacts) {
    int n = 0;
    for (const SpatialConstraint& c : r.constraints) {
      if (c.tag != truth.tag) continue;
      ++n;
      EXPECT_LE(c.hold_start, c.frame);
      EXPECT_GE(c.hold_end, c.frame);
      // The hold covers the true hold (minus the tolerance at each end) and not much more.
      const int tol = 4;
      EXPECT_LE(c.hold_start, truth.arrive + tol);
      EXPECT_GE(c.hold_end, truth.depart - tol) << "tag " << truth.tag;
      EXPECT_LE(c.hold_end - c.hold_start, truth.depart - truth.arrive + static_cast<int>(0.3 * o.fps));
    }
    EXPECT_EQ(n, 1) << "tag " << truth.tag;
  }
}

TEST(Constraints, GraspCarryReleaseOfMobileTag) {
  const testing::CarryClip carry = testing::MakeCarryClip(120.0, 0.002, 3);
  const testing::SyntheticClip& clip = carry.clip;
  PoseTrack track;
  ASSERT_TRUE(ForwardKinematics(clip.skeleton, clip.motion, &track).ok());
  ConstraintContext ctx;
  ConstraintResult r;
  ASSERT_TRUE(
      FindSpatialConstraints(clip.skeleton, track, 120.0, clip.sensors, clip.tags, ConstraintSettings(), &ctx, &r)
          .ok());
  for (const SpatialConstraint& c : r.constraints) {
    std::printf("carry clip: constraint %d tag %s action %d frame %d hold [%d, %d] distance %.3f\n", c.id,
                clip.tags[c.tag].name.c_str(), static_cast<int>(c.action), c.frame, c.hold_start, c.hold_end,
                c.distance);
  }
  ASSERT_EQ(r.constraints.size(), 3u);
  const SpatialConstraint& grasp = r.constraints[0];
  const SpatialConstraint& drink = r.constraints[1];
  const SpatialConstraint& put = r.constraints[2];
  EXPECT_EQ(grasp.tag, 0);
  EXPECT_EQ(grasp.action, ConstraintAction::kGrasp);
  EXPECT_EQ(grasp.type, TagType::kMobile);
  EXPECT_EQ(drink.tag, 1);
  EXPECT_EQ(drink.type, TagType::kSelf);
  EXPECT_EQ(put.tag, 2);
  EXPECT_EQ(put.action, ConstraintAction::kRelease);
  EXPECT_EQ(put.released_tag, 0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.constraints[i].frame, clip.contacts[i].arrive, 4) << i;
    EXPECT_LT((r.constraints[i].location_ws - clip.contacts[i].location_ws).norm(), kMaxLocationErrorM) << i;
  }
  // FIXED / MOBILE locations are absolute; SELF is in the head's frame (head turned 30 deg).
  EXPECT_EQ(grasp.location, grasp.location_ws);
  EXPECT_EQ(drink.bone, clip.head);
  const double self_err = (drink.location - carry.mouth_location_ls).norm();
  std::printf("SELF location error in the head frame: %.2f mm; grasp offset error %.2f mm\n", 1000 * self_err,
              1000 * (r.carries.empty() ? -1.0 : (r.carries[0].grasp_offset_ls - carry.bottle_grasp_offset_ws).norm()));
  EXPECT_LT(self_err, kMaxLocationErrorM);

  ASSERT_EQ(r.carries.size(), 1u);
  const CarryInterval& c = r.carries[0];
  EXPECT_EQ(c.tag, 0);
  EXPECT_EQ(c.sensor, 0);
  EXPECT_EQ(c.start, grasp.frame);
  EXPECT_EQ(c.end, put.frame);
  // The hand joint does not rotate in this rig, so the grasp offset is the world offset.
  EXPECT_LT((c.grasp_offset_ls - carry.bottle_grasp_offset_ws).norm(), kMaxLocationErrorM);
  // Carried sites move with the sensor; afterwards the bottle stays where it was put down.
  const int mid = (drink.hold_start + drink.hold_end) / 2;
  EXPECT_EQ(r.tags.carrier[static_cast<size_t>(mid) * 3 + 0], 0);
  EXPECT_LT((r.tags.site(mid, 0) - (SensorPoint(track, clip.sensors[0], mid) + c.grasp_offset_ls)).norm(), 1e-9);
  const Eigen::Vector3d put_down = r.tags.site(put.frame, 0);
  EXPECT_EQ(r.tags.carrier[static_cast<size_t>(track.num_frames - 1) * 3 + 0], -1);
  EXPECT_LT((r.tags.site(track.num_frames - 1, 0) - put_down).norm(), 1e-12);
  EXPECT_LT((put_down - (clip.contacts[2].location_ws + carry.bottle_grasp_offset_ws)).norm(), 0.01);
  EXPECT_LT((r.tags.site(0, 0) - clip.tags[0].location_ws).norm(), 1e-12);
}

TEST(Constraints, MobileStartingConstrainedIsCarriedFromFrameZero) {
  testing::CarryClip carry = testing::MakeCarryClip(120.0, 0.0, 1);
  testing::SyntheticClip& clip = carry.clip;
  // Put the bottle in the hand at frame 0 instead.
  PoseTrack track;
  ASSERT_TRUE(ForwardKinematics(clip.skeleton, clip.motion, &track).ok());
  clip.tags[0].location_ws = SensorPoint(track, clip.sensors[0], 0) + Eigen::Vector3d(0, 0, 0.05);
  clip.tags[0].initial_status = MobileStatus::kConstrained;
  ConstraintContext ctx;
  ConstraintResult r;
  ASSERT_TRUE(
      FindSpatialConstraints(clip.skeleton, track, 120.0, clip.sensors, clip.tags, ConstraintSettings(), &ctx, &r)
          .ok());
  ASSERT_FALSE(r.carries.empty());
  EXPECT_EQ(r.carries[0].start, 0);
  EXPECT_EQ(r.carries[0].sensor, 0);  // nearest sensor
  EXPECT_EQ(r.tags.carrier[0], 0);
  // The first table contact puts it down.
  bool released = false;
  for (const SpatialConstraint& c : r.constraints) released |= c.action == ConstraintAction::kRelease;
  EXPECT_TRUE(released);
}

// --- validity: break each required input in turn -------------------------------------------

// Surfaces: a hand resting on a table 44 cm from its site and on a wall is a contact with the
// figure's surface; a hand stopping 10 cm above the table (epsilon 5 cm) is none; a tag nothing
// touches is a near miss at the hand's closest stop. Off, the same clip has no contact at all.
struct SurfaceScene {
  testing::SyntheticClip clip;
  Eigen::Vector3d on_table, on_wall, hover;
  int table_frame = 0, wall_frame = 0, hover_frame = 0;
};
SurfaceScene MakeSurfaceScene(double noise_m, uint32_t seed) {
  SurfaceScene sc;
  const double fps = 120.0;
  const Eigen::Vector3d home(-0.25, -0.15, 0.95);
  sc.on_table = Eigen::Vector3d(-0.30, -0.60, 0.76);  // 1 cm above the top
  sc.hover = Eigen::Vector3d(0.0, -0.60, 0.85);       // 10 cm above it
  sc.on_wall = Eigen::Vector3d(-0.69, -0.30, 1.20);   // 1 cm off the wall at x = -0.70
  struct Leg {
    Eigen::Vector3d at;
    double hold;
    int* frame;
  };
  const std::vector<Leg> legs = {
      {sc.on_table, 0.8, &sc.table_frame}, {sc.hover, 0.6, &sc.hover_frame}, {sc.on_wall, 0.8, &sc.wall_frame}};
  std::vector<std::pair<double, Eigen::Vector3d>> keys = {{0.0, home}, {0.5, home}};
  double t = 0.5;
  for (const Leg& l : legs) {
    t += 0.8;
    *l.frame = static_cast<int>(std::lround(t * fps));
    keys.push_back({t, l.at});
    t += l.hold;
    keys.push_back({t, l.at});
    t += 0.8;
    keys.push_back({t, home});
    t += 0.4;
    keys.push_back({t, home});
  }
  const int frames = static_cast<int>(std::ceil((t + 0.5) * fps));
  sc.clip = testing::MakeRestingClip(fps, frames / fps, noise_m, seed);
  testing::SyntheticClip& c = sc.clip;
  std::mt19937 rng(seed * 31u + 7u);
  std::normal_distribution<double> noise(0.0, noise_m);
  const int nj = c.skeleton.num_joints();
  const Eigen::Vector3d rest(-0.2, 0, 1.0);  // the right hand's rest head
  for (int f = 0; f < frames; ++f) {
    const double tf = f / fps;
    Eigen::Vector3d p = keys.back().second;
    for (size_t k = 1; k < keys.size(); ++k) {
      if (tf <= keys[k].first) {
        const double u = (tf - keys[k - 1].first) / (keys[k].first - keys[k - 1].first);
        p = keys[k - 1].second + testing::MinimumJerk(u) * (keys[k].second - keys[k - 1].second);
        break;
      }
    }
    c.motion.translations[static_cast<size_t>(f) * nj + c.right_hand] =
        p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)) - rest;
  }
  TagSite table;
  table.name = "table";
  table.type = TagType::kFixed;
  table.location_ws = Eigen::Vector3d(0.40, -0.35, 0.75);  // a corner of the top: far from where the hand rests
  table.figure_ss.center = Eigen::Vector3d(0.0, -0.60, 0.375) - table.location_ws;
  table.figure_ss.half_extents = Eigen::Vector3d(0.6, 0.3, 0.375);
  table.epsilon = 0.05;
  TagSite wall;
  wall.name = "wall";
  wall.type = TagType::kFixed;
  wall.location_ws = Eigen::Vector3d(-0.70, -1.0, 0.0);
  wall.figure_ss.center = Eigen::Vector3d(0.0, 0.5, 1.25);
  wall.figure_ss.half_extents = Eigen::Vector3d(0.0, 2.0, 1.25);  // a plane
  wall.epsilon = 0.05;
  TagSite shelf;  // nothing touches it
  shelf.name = "shelf";
  shelf.type = TagType::kFixed;
  shelf.location_ws = Eigen::Vector3d(0.5, -0.5, 1.6);
  shelf.figure_ss.half_extents = Eigen::Vector3d(0.2, 0.15, 0.01);
  shelf.epsilon = 0.05;
  c.tags = {table, wall, shelf};
  return sc;
}

TEST(Constraints, SurfaceContactsAnywhereOnTheFigure) {
  for (uint32_t seed = 101; seed <= 105; ++seed) {
    const SurfaceScene sc = MakeSurfaceScene(0.002, seed);
    ConstraintResult r;
    ASSERT_TRUE(Detect(sc.clip, ConstraintSettings(), &r).ok());
    ASSERT_EQ(r.constraints.size(), 2u) << "seed " << seed;
    const SpatialConstraint& table = r.constraints[0];
    const SpatialConstraint& wall = r.constraints[1];
    EXPECT_EQ(table.tag, 0);
    EXPECT_EQ(wall.tag, 1);
    for (const SpatialConstraint* c : {&table, &wall}) {
      EXPECT_TRUE(c->on_surface);
      EXPECT_EQ(c->sensor, 0);
      EXPECT_LT(c->distance, 0.05);
    }
    EXPECT_LE(std::abs(table.frame - sc.table_frame), 4) << table.frame << " vs " << sc.table_frame;
    EXPECT_LE(std::abs(wall.frame - sc.wall_frame), 4) << wall.frame << " vs " << sc.wall_frame;
    EXPECT_LE((table.location - sc.on_table).norm(), 0.005);
    EXPECT_LE((table.surface_point - Eigen::Vector3d(sc.on_table.x(), sc.on_table.y(), 0.75)).norm(), 0.005);
    EXPECT_LE((table.surface_normal - Eigen::Vector3d::UnitZ()).norm(), 1e-9);
    EXPECT_LE((wall.location - sc.on_wall).norm(), 0.005);
    EXPECT_NEAR(wall.surface_point.x(), -0.70, 1e-9);
    // The untouched shelf: each hand's closest stop, closest first, against its epsilon.
    ASSERT_EQ(r.near_misses.size(), 2u);
    EXPECT_LE(r.near_misses[0].distance, r.near_misses[1].distance);
    const NearMiss& m = r.near_misses[0].sensor == 0 ? r.near_misses[0] : r.near_misses[1];
    EXPECT_EQ(m.tag, 2);
    EXPECT_EQ(m.sensor, 0);
    EXPECT_TRUE(m.stopped);
    EXPECT_DOUBLE_EQ(m.threshold, 0.05);
    // Where the hand stops nearest the shelf: the hover above the table (0.5 m from it, at x 0.3).
    const Eigen::Vector3d shelf_near(0.3, -0.6, 1.59);
    EXPECT_NEAR(m.distance, (sc.hover - shelf_near).norm(), 0.01);
    EXPECT_LE(std::abs(m.frame - sc.hover_frame), static_cast<int>(0.6 * 120) + 10);
  }
  // The site rule alone finds none of these (each is 0.4 m or more from its site).
  const SurfaceScene sc = MakeSurfaceScene(0.002, 101);
  ConstraintSettings sites_only;
  sites_only.surface_contacts = false;
  ConstraintResult r;
  ASSERT_TRUE(Detect(sc.clip, sites_only, &r).ok());
  EXPECT_TRUE(r.constraints.empty());
  EXPECT_EQ(r.near_misses.size(), 6u);  // every tag, both hands
}

class ConstraintValidity : public ::testing::Test {
 protected:
  void SetUp() override {
    carry_ = testing::MakeCarryClip(120.0, 0.0, 1);
    ASSERT_TRUE(ForwardKinematics(carry_.clip.skeleton, carry_.clip.motion, &track_).ok());
  }
  std::string Message(const PoseTrack& track, double fps, const std::vector<Sensor>& sensors,
                      const std::vector<TagSite>& tags, const ConstraintSettings& settings = {}) {
    ConstraintContext ctx;
    ConstraintResult r;
    const Status s = FindSpatialConstraints(carry_.clip.skeleton, track, fps, sensors, tags, settings, &ctx, &r);
    EXPECT_FALSE(s.ok());
    return s.message;
  }
  testing::CarryClip carry_;
  PoseTrack track_;
};

#define EXPECT_MENTIONS(msg, what) EXPECT_NE((msg).find(what), std::string::npos) << (msg)

TEST_F(ConstraintValidity, EachBrokenInputIsNamed) {
  const auto& sensors = carry_.clip.sensors;
  const auto& tags = carry_.clip.tags;
  EXPECT_MENTIONS(Message(track_, 0.0, sensors, tags), "fps");
  PoseTrack short_track = track_;
  short_track.num_frames = 1;
  EXPECT_MENTIONS(Message(short_track, 120.0, sensors, tags), "at least 2 frames");
  PoseTrack wrong_joints = track_;
  wrong_joints.num_joints = 3;
  EXPECT_MENTIONS(Message(wrong_joints, 120.0, sensors, tags), "joints");
  PoseTrack truncated = track_;
  truncated.positions_ms.pop_back();
  EXPECT_MENTIONS(Message(truncated, 120.0, sensors, tags), "expected frames*joints");
  PoseTrack nan = track_;
  nan.positions_ms[10 * nan.num_joints + 2].x() = std::nan("");
  EXPECT_MENTIONS(Message(nan, 120.0, sensors, tags), "frame 10 joint 'head'");

  std::vector<Sensor> bad_sensor = sensors;
  bad_sensor[1].joint = 99;
  EXPECT_MENTIONS(Message(track_, 120.0, bad_sensor, tags), "sensor 1 'lHand'");
  bad_sensor = sensors;
  bad_sensor[0].offset_ls.z() = INFINITY;
  EXPECT_MENTIONS(Message(track_, 120.0, bad_sensor, tags), "offset is not finite");

  std::vector<TagSite> t = tags;
  t[1].bone = -1;
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, t), "tag 'mouth': SELF site needs a bone");
  t = tags;
  t[2].epsilon = -0.1;
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, t), "tag 'table_spot': epsilon");
  t = tags;
  t[2].name = "bottle";
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, t), "name used by two tags");
  t = tags;
  t[0].name = "";
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, t), "tag 0: name is empty");
  t = tags;
  t[2].initial_status = MobileStatus::kConstrained;
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, t), "only MOBILE tags can start CONSTRAINED");
  t = tags;
  t[0].initial_status = MobileStatus::kConstrained;
  t[0].initial_carrier = 5;
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, t), "initial carrier 5");
  t = tags;
  t[0].rotation_ws = Eigen::Quaterniond(2, 0, 0, 0);
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, t), "unit quaternion");
  t = tags;
  t[0].figure_ss.half_extents.x() = -1;
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, t), "half extents");
  t = tags;
  t[0].location_ws.y() = NAN;
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, t), "location is not finite");

  ConstraintSettings st;
  st.smoothing_sigma_s = 0;
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, tags, st), "smoothing_sigma_s");
  st = {};
  st.default_epsilon = 0;
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, tags, st), "default_epsilon");
  st = {};
  st.max_contact_speed = -1;
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, tags, st), "max_contact_speed");
  st = {};
  st.hold_max_speed = NAN;
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, tags, st), "hold_max_speed");
  st = {};
  st.zero_crossings.min_prominence = 0;
  EXPECT_MENTIONS(Message(track_, 120.0, sensors, tags, st), "min_prominence");
}

// --- real clips ----------------------------------------------------------------------------
//
// No dataset records where the bottle or the chin were, so tags are placed from the rig:
// the mouth is a SELF site on the `head` bone, 0.10 m in front of the head joint and 0.01 m
// above it (world axes at the rest pose; the DAZ rig's eyes sit 0.08 m in front and 0.08 m
// above the head joint, the mouth ~7 cm below the eyes). Its epsilon is 0.15 m: the tracked
// point is the wrist joint (lHand / rHand), which sits 11-13 cm from the lips when the hand
// holds a soda bottle to them. The same tag (same offset and epsilon) is used on every clip;
// the settings are the defaults throughout.

struct RealClip {
  BvhClip clip;
  PoseTrack track;
};

bool LoadReal(const char* name, RealClip* out) {
  Result<BvhClip> r = ReadBvhFile(std::string(MIMIC_SHARED_DATA) + "/bvh/" + name);
  if (!r.ok()) {
    ADD_FAILURE() << r.status.message;
    return false;
  }
  out->clip = std::move(r.value);
  return ForwardKinematics(out->clip.skeleton, out->clip.motion, &out->track).ok();
}

TagSite MouthTag(const Skeleton& s) {
  TagSite mouth;
  mouth.name = "mouth";
  mouth.type = TagType::kSelf;
  mouth.bone = s.Find("head") >= 0 ? s.Find("head") : s.Find("Head");
  mouth.offset_ls = SelfOffsetFromRestAxes(s, mouth.bone, Eigen::Vector3d(0.0, -0.10, 0.01));
  mouth.epsilon = 0.15;
  return mouth;
}

std::vector<Sensor> HandsAndHead(const Skeleton& s, const char* left, const char* right, const char* head) {
  std::vector<Sensor> v(3);
  v[0].name = left;
  v[0].joint = s.Find(left);
  v[1].name = right;
  v[1].joint = s.Find(right);
  v[2].name = head;
  v[2].joint = s.Find(head);
  return v;
}

std::vector<SpatialConstraint> RealConstraints(const RealClip& rc, const std::vector<Sensor>& sensors,
                                               const std::vector<TagSite>& tags) {
  ConstraintContext ctx;
  ConstraintResult r;
  const Status s = FindSpatialConstraints(rc.clip.skeleton, rc.track, rc.clip.motion.fps, sensors, tags,
                                          ConstraintSettings(), &ctx, &r);
  EXPECT_TRUE(s.ok()) << s.message;
  for (const SpatialConstraint& c : r.constraints) {
    std::printf(
        "  %s -> %s at frame %d (%.2f s), hold [%d, %d] (%.2f s), distance %.3f m, location in head "
        "frame (%.3f, %.3f, %.3f)\n",
        sensors[c.sensor].name.c_str(), tags[c.tag].name.c_str(), c.frame, c.frame / rc.clip.motion.fps, c.hold_start,
        c.hold_end, (c.hold_end - c.hold_start) / rc.clip.motion.fps, c.distance, c.location.x(), c.location.y(),
        c.location.z());
  }
  return r.constraints;
}

TEST(RealClips, DrinkSodaFindsTheOneDrinkWithItsHold) {
  RealClip rc;
  MIMIC_SKIP_IF_MISSING(std::string(MIMIC_SHARED_DATA) + "/bvh/cmu_14_37_drink_soda.bvh");
  ASSERT_TRUE(LoadReal("cmu_14_37_drink_soda.bvh", &rc));
  const Skeleton& s = rc.clip.skeleton;
  const auto sensors = HandsAndHead(s, "lHand", "rHand", "head");
  const auto c = RealConstraints(rc, sensors, {MouthTag(s)});
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(sensors[c[0].sensor].name, "lHand");
  // The left hand holds the bottle at the lips from about 1.7 s to 2.4 s (frames 200-290,
  // where its speed stays below 0.07 m/s at a 0.13 m distance), inside the clip's 4.2 s.
  EXPECT_GE(c[0].hold_start, 180);
  EXPECT_LE(c[0].hold_start, 230);
  EXPECT_GE(c[0].hold_end, 260);
  EXPECT_LE(c[0].hold_end, 310);
  EXPECT_GE(c[0].hold_end - c[0].hold_start, static_cast<int>(0.5 * rc.clip.motion.fps));
}

TEST(RealClips, HandOnChinIsFound) {
  RealClip rc;
  MIMIC_SKIP_IF_MISSING(std::string(MIMIC_SHARED_DATA) + "/bvh/cmu_14_30_stepstool_hand_on_chin.bvh");
  ASSERT_TRUE(LoadReal("cmu_14_30_stepstool_hand_on_chin.bvh", &rc));
  const Skeleton& s = rc.clip.skeleton;
  const auto sensors = HandsAndHead(s, "lHand", "rHand", "head");
  const auto c = RealConstraints(rc, sensors, {MouthTag(s)});
  // The right hand comes up to the chin at ~18.4 s and rests there about a second (its wrist
  // is 5-9 cm from the mouth site over frames 2200-2360).
  ASSERT_GE(c.size(), 1u);
  bool found = false;
  for (const SpatialConstraint& k : c) {
    found |= sensors[k.sensor].name == "rHand" && k.frame >= 2180 && k.frame <= 2240 && k.hold_end >= 2300;
  }
  EXPECT_TRUE(found);
}

TEST(RealClips, WalkingHasNoMouthContact) {
  RealClip rc;
  MIMIC_SKIP_IF_MISSING(std::string(MIMIC_SHARED_DATA) + "/bvh/cmu_131_01_start_walk_stop.bvh");
  ASSERT_TRUE(LoadReal("cmu_131_01_start_walk_stop.bvh", &rc));
  const Skeleton& s = rc.clip.skeleton;
  const auto sensors = HandsAndHead(s, "LeftWrist", "RightWrist", "Head");
  // The right wrist sweeps within 9 cm of the mouth site around frame 380 (the subject bends
  // down), at 0.25 m/s without stopping: not a contact.
  const auto c = RealConstraints(rc, sensors, {MouthTag(s)});
  EXPECT_TRUE(c.empty());
}

}  // namespace
}  // namespace mimic
