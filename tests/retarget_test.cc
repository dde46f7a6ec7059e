#include "mimic/retarget/retarget.h"

#include "mimic/base/rotation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "mimic/io/bvh.h"
#include "mimic/rig/anthropometry.h"
#include "mimic/rig/kinematics.h"
#include "support/mapping_fixtures.h"

namespace mimic {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

// Gaze error by FK with the project's line of sight (gaze.h, not the mapping's code): the
// head's ray from the eye midpoint, and each eye's ray along the same rest forward.
double SightErrorDeg(const Skeleton& s, const PoseTrack& t, int f, const Vector3d& point,
                     const std::vector<int>& eyes) {
  Result<LineOfSight> los = FindLineOfSight(s);
  EXPECT_TRUE(los.ok());
  std::vector<Vector3d> hr;
  std::vector<Quaterniond> qr;
  RestPose(s, &hr, &qr);
  const int h = los.value.head;
  auto angle = [](const Vector3d& a, const Vector3d& b) {
    return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
  };
  double worst = angle(t.rotation(f, h) * los.value.forward_ls,
                       point - (t.position(f, h) + t.rotation(f, h) * los.value.origin_ls));
  const Vector3d forward_rest = qr[h] * los.value.forward_ls;
  for (int e : eyes)
    worst = std::max(worst, angle(t.rotation(f, e) * (qr[e].conjugate() * forward_rest), point - t.position(f, e)));
  return worst;
}

// Adult (CMU 14_37, drink soda) -> nine-year-old, with constraints placed from the source
// motion as the abstraction would find them: the left hand's slowest frames at the grasp and
// the put-down (absolute, where the bottle was), the bottle at the mouth held [200, 290]
// (relative to the head, offset rescaled by head size), gaze on the bottle, the bottle carried.
class RetargetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string path = mapping_fixtures::SharedData("bvh/cmu_14_37_drink_soda.bvh");
    MIMIC_SKIP_IF_MISSING(path);
    Result<BvhClip> c = ReadBvhFile(path);
    ASSERT_TRUE(c.ok());
    clip = c.value;
    map = DetectBoneMap(clip.skeleton).value.map;
    ASSERT_TRUE(ForwardKinematics(clip.skeleton, clip.motion, &src).ok());
    Result<BodyScaleResult> ch = DeriveScaledSkeleton(clip.skeleton, map, {9.0, -1.0});
    ASSERT_TRUE(ch.ok());
    child = ch.value.skeleton;
    hand = map[Role::kLeftHand];
    head = map[Role::kHead];
    grasp = mapping_fixtures::SlowestFrame(src, hand, 10, 60);
    put_down = mapping_fixtures::SlowestFrame(src, hand, 425, 480);
  }

  RetargetRequest Request(const Skeleton& target, const BoneMap& tmap) {
    std::vector<Vector3d> ha, hc;
    std::vector<Quaterniond> qa, qc;
    RestPose(clip.skeleton, &ha, &qa);
    RestPose(target, &hc, &qc);
    const double head_ratio = (hc[tmap[Role::kLeftEye]] - hc[tmap[Role::kHead]]).norm() /
                              (ha[map[Role::kLeftEye]] - ha[map[Role::kHead]]).norm();
    RetargetRequest r;
    r.source = &clip.skeleton;
    r.source_motion = &clip.motion;
    r.target = &target;
    r.source_map = map;
    r.target_map = tmap;
    const int th = tmap[Role::kLeftHand];
    EffectorGoal g;
    g.effector = th;
    g.frame = grasp;
    g.location_ms = src.position(grasp, hand);
    r.goals.push_back(g);
    EffectorGoal mouth;
    mouth.effector = th;
    mouth.frame = 245;
    mouth.hold_start = 200;
    mouth.hold_end = 290;
    mouth.kind = GoalLocationKind::kRelative;
    mouth.relative_joint = tmap[Role::kHead];
    // The offset in the source head's frame, re-expressed in the target head's rest axes
    // (rest frames may differ between rigs) and rescaled by head size.
    const Vector3d off_src = src.rotation(245, head).conjugate() * (src.position(245, hand) - src.position(245, head));
    const Vector3d off_world_rest = qa[head] * off_src;
    mouth.relative_offset_ls = qc[tmap[Role::kHead]].conjugate() * off_world_rest * head_ratio;
    r.goals.push_back(mouth);
    EffectorGoal down = g;
    down.frame = put_down;
    down.location_ms = src.position(put_down, hand);
    r.goals.push_back(down);
    r.gaze.push_back({grasp, src.position(grasp, hand)});
    r.gaze.push_back({put_down, src.position(put_down, hand)});
    CarriedObject bottle;
    bottle.effector = th;
    bottle.grasp_frame = grasp;
    bottle.release_frame = put_down;
    bottle.offset_position_ls = Vector3d(0.0, -0.03, 0.05);
    r.carried.push_back(bottle);
    return r;
  }

  // Goal location and effector point of the result, by FK (not trusting the report).
  double ErrorAt(const Skeleton& target, const PoseTrack& t, const EffectorGoal& g, int f) {
    const Vector3d p = t.position(f, g.effector) + t.rotation(f, g.effector) * g.effector_offset_ls;
    const Vector3d want =
        g.kind == GoalLocationKind::kAbsolute
            ? g.location_ms
            : Vector3d(t.position(f, g.relative_joint) + t.rotation(f, g.relative_joint) * g.relative_offset_ls);
    (void)target;
    return (p - want).norm();
  }

  void CheckAll(const char* label, const Skeleton& target, const BoneMap& tmap, InterpolationMode mode) {
    RetargetRequest req = Request(target, tmap);
    RetargetSettings settings;
    settings.mode = mode;
    RetargetResult res;
    Status st = Retarget(req, settings, &res);
    ASSERT_TRUE(st.ok()) << st.message;
    PoseTrack t, mapped;
    ASSERT_TRUE(ForwardKinematics(target, res.motion, &t).ok());
    ASSERT_TRUE(ForwardKinematics(target, res.mapped, &mapped).ok());
    const int th = tmap[Role::kLeftHand], sh = tmap[Role::kLeftUpperArm];
    const double reach = 0.98 * (child_reach(target, tmap));
    for (size_t i = 0; i < req.goals.size(); ++i) {
      const EffectorGoal& g = req.goals[i];
      double worst = 0.0;
      bool reachable = true;
      for (int f = g.first(); f <= g.last(); ++f) {
        worst = std::max(worst, ErrorAt(target, t, g, f));
        const Vector3d want =
            g.kind == GoalLocationKind::kAbsolute
                ? g.location_ms
                : Vector3d(t.position(f, g.relative_joint) + t.rotation(f, g.relative_joint) * g.relative_offset_ls);
        reachable &= (want - mapped.position(f, sh)).norm() < reach;
      }
      std::printf("%s %s goal %zu (%s, frames %d..%d): error before %.1f mm, after (FK) %.2e mm, report %.2e mm%s\n",
                  label, mode == InterpolationMode::kProfile ? "profile" : "warp", i,
                  g.kind == GoalLocationKind::kAbsolute ? "absolute" : "relative hold", g.first(), g.last(),
                  res.goals[i].error_before_m * 1e3, worst * 1e3, res.goals[i].error_after_m * 1e3,
                  reachable ? "" : " (not reachable from the mapped shoulder)");
      // Every goal of these fixtures is reachable from the mapped shoulder: the guard holds, so
      // the error bound below is checked on each of them.
      EXPECT_TRUE(reachable) << "goal " << i;
      EXPECT_LE(worst, mapping_fixtures::kMetreTol) << "goal " << i;
      EXPECT_NEAR(worst, res.goals[i].error_after_m, 1e-9);
    }
    // Gaze, measured by FK with the project's line of sight (head ray and both eyes).
    for (size_t i = 0; i < req.gaze.size(); ++i) {
      const double worst = SightErrorDeg(target, t, req.gaze[i].frame, req.gaze[i].point_ms,
                                         {tmap[Role::kLeftEye], tmap[Role::kRightEye]});
      std::printf("%s gaze %zu at frame %d: before %.2f deg, after %.2e deg\n", label, i, req.gaze[i].frame,
                  res.gaze[i].error_before_deg, worst);
      EXPECT_LE(worst, mapping_fixtures::kDegTol);
      EXPECT_NEAR(worst, res.gaze[i].error_after_deg, 1e-6);
    }
    // Smoothness around constraint frames vs the source's envelope.
    std::vector<int> all(target.num_joints()), src_all(clip.skeleton.num_joints());
    for (int j = 0; j < target.num_joints(); ++j) all[j] = j;
    for (int j = 0; j < clip.skeleton.num_joints(); ++j) src_all[j] = j;
    const double src_max =
        mapping_fixtures::MaxAngularAcceleration(clip.motion, 0, clip.motion.num_frames - 1, src_all);
    double res_max = 0.0;
    for (const EffectorGoal& g : req.goals) {
      res_max =
          std::max(res_max, mapping_fixtures::MaxAngularAcceleration(res.motion, g.first() - 15, g.last() + 15, all));
    }
    std::printf("%s angular acceleration around constraint frames: max %.0f rad/s^2 (source's max %.0f)\n", label,
                res_max, src_max);
    EXPECT_LE(res_max, src_max);
    // The same for the constrained arm alone, against the source's arm (informative).
    const std::vector<int> arm = {tmap[Role::kLeftClavicle], tmap[Role::kLeftUpperArm], tmap[Role::kLeftForearm],
                                  tmap[Role::kLeftHand]};
    const std::vector<int> src_arm = {map[Role::kLeftClavicle], map[Role::kLeftUpperArm], map[Role::kLeftForearm],
                                      map[Role::kLeftHand]};
    double arm_max = 0.0;
    for (const EffectorGoal& g : req.goals) {
      arm_max =
          std::max(arm_max, mapping_fixtures::MaxAngularAcceleration(res.motion, g.first() - 15, g.last() + 15, arm));
    }
    std::printf("%s   left arm only: max %.0f rad/s^2 around constraints (source's left arm max %.0f over the clip)\n",
                label, arm_max,
                mapping_fixtures::MaxAngularAcceleration(clip.motion, 0, clip.motion.num_frames - 1, src_arm));
    EXPECT_TRUE(mapping_fixtures::AllFinite(res.motion));
    EXPECT_TRUE(mapping_fixtures::NoHemisphereFlips(res.motion));
    // The bottle follows the hand between grasp and release and waits / stays otherwise.
    const CarriedTrack& b = res.carried[0];
    ASSERT_EQ(static_cast<int>(b.positions_ms.size()), res.motion.num_frames);
    for (int f = grasp; f <= put_down; f += 7) {
      const Vector3d want = t.position(f, th) + t.rotation(f, th) * req.carried[0].offset_position_ls;
      EXPECT_LT((b.positions_ms[f] - want).norm(), 1e-9);
    }
    EXPECT_EQ(b.positions_ms[0], b.positions_ms[grasp]);
    EXPECT_EQ(b.positions_ms[res.motion.num_frames - 1], b.positions_ms[put_down]);
    for (const std::string& w : res.warnings) std::printf("  warning: %s\n", w.c_str());
    if (mode == InterpolationMode::kProfile) CheckProfile(res, target, tmap, req);
  }

  // Each interpolated arm joint's normalised progress equals s_hat of the source's arm chain.
  void CheckProfile(const RetargetResult& res, const Skeleton& target, const BoneMap& tmap,
                    const RetargetRequest& req) {
    const std::vector<int>& arm = res.chains.joints[static_cast<int>(ChainKind::kLeftArm)];
    std::vector<int> src_arm;
    for (int j : arm)
      src_arm.push_back(map[Role::kLeftClavicle] + (j - tmap[Role::kLeftClavicle]));  // same joint order
    const int periods[2][2] = {{req.goals[0].frame, req.goals[1].first()}, {req.goals[1].last(), req.goals[2].frame}};
    double worst = 0.0;
    for (const auto& pr : periods) {
      const int k0 = pr[0], k1 = pr[1];
      std::vector<double> s(k1 - k0 + 1, 0.0);
      for (int f = k0; f < k1; ++f) {
        double sum = 0.0;
        for (int j : src_arm) {
          const double a = clip.motion.rotation(f, j).angularDistance(clip.motion.rotation(f + 1, j));
          sum += a * a;
        }
        s[f - k0 + 1] = s[f - k0] + std::sqrt(sum);
      }
      for (double& v : s) v /= s.back();
      for (int j : arm) {
        const double total = res.motion.rotation(k0, j).angularDistance(res.motion.rotation(k1, j));
        if (total < 1e-3) continue;
        for (int f = k0; f <= k1; ++f) {
          const double p = res.motion.rotation(k0, j).angularDistance(res.motion.rotation(f, j)) / total;
          worst = std::max(worst, std::abs(p - s[f - k0]));
        }
      }
    }
    std::printf("profile mode: max |joint progress - s_hat| over the arm chain = %.2e\n", worst);
    EXPECT_LT(worst, 1e-3);
    (void)target;
  }

  static double child_reach(const Skeleton& s, const BoneMap& m) {
    std::vector<Vector3d> h;
    std::vector<Quaterniond> q;
    RestPose(s, &h, &q);
    return (h[m[Role::kLeftForearm]] - h[m[Role::kLeftUpperArm]]).norm() +
           (h[m[Role::kLeftHand]] - h[m[Role::kLeftForearm]]).norm();
  }

  BvhClip clip;
  BoneMap map;
  PoseTrack src;
  Skeleton child;
  int hand = -1, head = -1, grasp = -1, put_down = -1;
};

TEST_F(RetargetTest, AdultToNineYearOldWarp) { CheckAll("child", child, map, InterpolationMode::kWarp); }
TEST_F(RetargetTest, AdultToNineYearOldProfile) { CheckAll("child", child, map, InterpolationMode::kProfile); }

TEST_F(RetargetTest, AdultToChildWithAPoseRolledRig) {
  const Skeleton rig = mapping_fixtures::APoseRolled(child, map);
  const BoneMap rmap = DetectBoneMap(rig).value.map;
  CheckAll("child A-pose rolled", rig, rmap, InterpolationMode::kWarp);
}

TEST_F(RetargetTest, UnreachableIsClosestFiniteAndReported) {
  RetargetRequest req = Request(child, map);
  req.goals.resize(1);
  req.gaze.clear();
  req.carried.clear();
  req.goals[0].location_ms = src.position(grasp, hand) + Vector3d(0.0, -1.5, 0.3);
  RetargetResult res;
  ASSERT_TRUE(Retarget(req, {}, &res).ok());
  PoseTrack t, m;
  ASSERT_TRUE(ForwardKinematics(child, res.motion, &t).ok());
  ASSERT_TRUE(ForwardKinematics(child, res.mapped, &m).ok());
  const double err = ErrorAt(child, t, req.goals[0], grasp);
  const double straight =
      (req.goals[0].location_ms - m.position(grasp, map[Role::kLeftUpperArm])).norm() - child_reach(child, map);
  std::printf(
      "unreachable: remaining %.1f mm (arm alone from the mapped shoulder: %.1f mm; naive %.1f mm), reached=%d\n",
      err * 1e3, straight * 1e3, res.goals[0].error_before_m * 1e3, res.goals[0].reached);
  EXPECT_FALSE(res.goals[0].reached);
  EXPECT_LE(err, straight + 1e-6);
  EXPECT_NEAR(err, res.goals[0].error_after_m, 1e-9);
  EXPECT_GT(res.goals[0].remaining_m, 0.0);
  EXPECT_TRUE(mapping_fixtures::AllFinite(res.motion));
  EXPECT_TRUE(mapping_fixtures::NoHemisphereFlips(res.motion));
  bool warned = false;
  for (const std::string& w : res.warnings) warned |= w.find("out of reach") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST_F(RetargetTest, SpineJoinsWhenTheArmCannotReach) {
  RetargetRequest req = Request(child, map);
  req.goals.resize(1);
  req.gaze.clear();
  req.carried.clear();
  PoseTrack m;
  RetargetResult plain;
  ASSERT_TRUE(Retarget(req, {}, &plain).ok());
  ASSERT_TRUE(ForwardKinematics(child, plain.mapped, &m).ok());
  const Vector3d shoulder = m.position(grasp, map[Role::kLeftUpperArm]);
  const Vector3d dir = (req.goals[0].location_ms - shoulder).normalized();
  req.goals[0].location_ms = shoulder + dir * (child_reach(child, map) + 0.06);  // 6 cm beyond the arm
  RetargetResult res;
  ASSERT_TRUE(Retarget(req, {}, &res).ok());
  std::printf("6 cm beyond arm's reach: error %.4f mm with spine (spine used: %d)\n", res.goals[0].error_after_m * 1e3,
              res.goals[0].spine_used);
  EXPECT_TRUE(res.goals[0].spine_used);
  EXPECT_LE(res.goals[0].error_after_m, mapping_fixtures::kMetreTol);
  RetargetSettings no_spine;
  no_spine.spine_assist = false;
  RetargetResult stiff;
  ASSERT_TRUE(Retarget(req, no_spine, &stiff).ok());
  std::printf("  without spine: %.1f mm short\n", stiff.goals[0].error_after_m * 1e3);
  EXPECT_GT(stiff.goals[0].error_after_m, 0.01);
}

TEST_F(RetargetTest, KeepsHandOrientationAtAGrasp) {
  RetargetRequest req = Request(child, map);
  req.goals.resize(1);
  req.gaze.clear();
  req.carried.clear();
  req.goals[0].keep_orientation = true;
  req.goals[0].orientation_ms = src.rotation(grasp, hand);
  RetargetResult res;
  ASSERT_TRUE(Retarget(req, {}, &res).ok());
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(child, res.motion, &t).ok());
  const double deg = t.rotation(grasp, map[Role::kLeftHand]).angularDistance(src.rotation(grasp, hand)) * 180.0 / M_PI;
  std::printf("grasp with orientation: position error %.4f mm, orientation error %.2e deg\n",
              res.goals[0].error_after_m * 1e3, deg);
  EXPECT_LE(res.goals[0].error_after_m, mapping_fixtures::kMetreTol);
  EXPECT_LT(deg, 1e-3);
}

// A sensor below the hand (a fingertip joint, plus a point offset on it): the arm solves for
// that point; the fingers keep their mapped angles.
TEST_F(RetargetTest, FingerSensorWithOffset) {
  RetargetRequest req = Request(child, map);
  req.goals.resize(1);
  req.gaze.clear();
  req.carried.clear();
  const int finger = map[FingerRole(true, 1, 1)];  // lIndex2
  ASSERT_GE(finger, 0);
  req.goals[0].effector = finger;
  req.goals[0].effector_offset_ls = Vector3d(0.02, 0.0, 0.0);
  req.goals[0].location_ms = src.position(grasp, finger) + src.rotation(grasp, finger) * Vector3d(0.02, 0.0, 0.0);
  RetargetResult res;
  ASSERT_TRUE(Retarget(req, {}, &res).ok());
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(child, res.motion, &t).ok());
  const double err =
      (t.position(grasp, finger) + t.rotation(grasp, finger) * Vector3d(0.02, 0.0, 0.0) - req.goals[0].location_ms)
          .norm();
  std::printf("finger sensor with offset: error before %.1f mm, after (FK) %.2e mm\n",
              res.goals[0].error_before_m * 1e3, err * 1e3);
  EXPECT_LE(err, mapping_fixtures::kMetreTol);
  EXPECT_LT(res.motion.rotation(grasp, finger).angularDistance(res.mapped.rotation(grasp, finger)), 1e-12);
}

TEST_F(RetargetTest, RefusesBrokenInputs) {
  RetargetResult res;
  auto expect_refused = [&](const RetargetRequest& r, const RetargetSettings& s, const char* what) {
    const Status st = Retarget(r, s, &res);
    EXPECT_FALSE(st.ok()) << what;
    EXPECT_FALSE(st.message.empty()) << what;
  };
  const RetargetRequest good = Request(child, map);
  ASSERT_TRUE(Retarget(good, {}, &res).ok());
  {
    RetargetRequest r = good;
    r.source = nullptr;
    expect_refused(r, {}, "no source");
  }
  {
    RetargetRequest r = good;
    r.target = nullptr;
    expect_refused(r, {}, "no target");
  }
  {
    RetargetRequest r = good;
    r.source_motion = nullptr;
    expect_refused(r, {}, "no motion");
  }
  Motion nan_motion = clip.motion;
  nan_motion.rotations[5] = Quaterniond(std::nan(""), 0, 0, 0);
  {
    RetargetRequest r = good;
    r.source_motion = &nan_motion;
    expect_refused(r, {}, "NaN motion");
  }
  Skeleton bad_skel = child;
  bad_skel.parents[3] = 7;
  {
    RetargetRequest r = good;
    r.target = &bad_skel;
    expect_refused(r, {}, "bad target skeleton");
  }
  {
    RetargetRequest r = good;
    r.source_map[Role::kHead] = 1000;
    expect_refused(r, {}, "bad source map");
  }
  {
    RetargetRequest r = good;
    r.target_map[Role::kHead] = r.target_map[Role::kNeck];
    expect_refused(r, {}, "bad target map");
  }
  {
    RetargetRequest r = good;
    r.goals[0].effector = -1;
    expect_refused(r, {}, "effector");
  }
  {
    RetargetRequest r = good;
    r.goals[0].frame = 100000;
    expect_refused(r, {}, "frame");
  }
  {
    RetargetRequest r = good;
    r.goals[1].hold_start = 250;
    expect_refused(r, {}, "hold without frame");
  }
  {
    RetargetRequest r = good;
    r.goals[1].hold_end = -1;
    expect_refused(r, {}, "half hold");
  }
  {
    RetargetRequest r = good;
    r.goals[0].location_ms.x() = std::nan("");
    expect_refused(r, {}, "NaN location");
  }
  {
    RetargetRequest r = good;
    r.goals[1].relative_joint = 999;
    expect_refused(r, {}, "relative joint");
  }
  {
    RetargetRequest r = good;
    r.goals[1].relative_joint = r.goals[1].effector;
    expect_refused(r, {}, "relative to itself");
  }
  {
    RetargetRequest r = good;
    r.goals[0].keep_orientation = true;
    r.goals[0].orientation_ms = Quaterniond(0, 0, 0, 0);
    expect_refused(r, {}, "orientation");
  }
  {
    RetargetRequest r = good;
    r.gaze[0].frame = -3;
    expect_refused(r, {}, "gaze frame");
  }
  {
    RetargetRequest r = good;
    r.gaze[0].point_ms.z() = INFINITY;
    expect_refused(r, {}, "gaze point");
  }
  {
    RetargetRequest r = good;
    r.carried[0].effector = 500;
    expect_refused(r, {}, "carried effector");
  }
  {
    RetargetRequest r = good;
    r.carried[0].release_frame = r.carried[0].grasp_frame - 1;
    expect_refused(r, {}, "release before grasp");
  }
  {
    RetargetSettings s;
    s.reach_tolerance_m = 0.0;
    expect_refused(good, s, "tolerance");
  }
  {
    RetargetSettings s;
    s.neck_share = 2.0;
    expect_refused(good, s, "neck share");
  }
  const Status st = [&] {
    RetargetRequest r = good;
    r.goals[0].frame = 100000;
    return Retarget(r, {}, &res);
  }();
  EXPECT_NE(st.message.find("goal 0"), std::string::npos) << st.message;
}

// Which mode should be the default: both meet the constraints exactly; compare how far each
// strays from the mapped (source-detailed) motion and how hard it accelerates.
TEST_F(RetargetTest, ModeQualityComparison) {
  const RetargetRequest req = Request(child, map);
  std::vector<int> arm = {map[Role::kLeftClavicle], map[Role::kLeftUpperArm], map[Role::kLeftForearm],
                          map[Role::kLeftHand]};
  double deviation_deg[2] = {0.0, 0.0}, lost_detail[2] = {0.0, 0.0};  // [warp, profile]
  for (InterpolationMode mode : {InterpolationMode::kWarp, InterpolationMode::kProfile}) {
    RetargetSettings s;
    s.mode = mode;
    RetargetResult res;
    ASSERT_TRUE(Retarget(req, s, &res).ok());
    // Detail: the frame-to-frame wiggle of the mapped motion that survives, measured as the
    // RMS difference between result and mapped second differences (rad/frame^2).
    double dev = 0.0, detail = 0.0;
    int n = 0;
    for (int f = 1; f + 1 < res.motion.num_frames; ++f) {
      for (int j : arm) {
        dev += res.motion.rotation(f, j).angularDistance(res.mapped.rotation(f, j));
        auto second = [&](const Motion& m) {
          const Eigen::AngleAxisd a(
              SameHemisphere(m.rotation(f - 1, j).conjugate() * m.rotation(f, j), Quaterniond::Identity()));
          const Eigen::AngleAxisd b(
              SameHemisphere(m.rotation(f, j).conjugate() * m.rotation(f + 1, j), Quaterniond::Identity()));
          return Vector3d(m.rotation(f, j) * (b.axis() * b.angle() - a.axis() * a.angle()));
        };
        detail += (second(res.motion) - second(res.mapped)).squaredNorm();
        ++n;
      }
    }
    std::vector<int> all(child.num_joints());
    for (int j = 0; j < child.num_joints(); ++j) all[j] = j;
    std::printf(
        "%s: mean arm deviation from mapped %.2f deg, RMS lost detail %.2e rad/frame^2, max accel %.0f rad/s^2\n",
        mode == InterpolationMode::kWarp ? "warp" : "profile", dev / n * 180.0 / M_PI, std::sqrt(detail / n),
        mapping_fixtures::MaxAngularAcceleration(res.motion, 0, res.motion.num_frames - 1, all));
    const int k = mode == InterpolationMode::kWarp ? 0 : 1;
    deviation_deg[k] = dev / n * 180.0 / M_PI;
    lost_detail[k] = std::sqrt(detail / n);
    for (const GoalReport& g : res.goals) EXPECT_LE(g.error_after_m, mapping_fixtures::kMetreTol);
  }
  // Why warp is the default (RetargetSettings, docs/method.md): both meet every goal, warp stays closer
  // to the mapped motion and keeps more of its frame-to-frame detail (docs/method.md: 8.3 vs 19.6 deg).
  EXPECT_LT(deviation_deg[0], deviation_deg[1]);
  EXPECT_LT(lost_detail[0], lost_detail[1]);
  EXPECT_LT(deviation_deg[0], 0.6 * deviation_deg[1]);
}

// CMU 14_30: sits on a step stool, hand on chin, stands up. The seat is placed under the
// source's hips while seated (hips = root goal, held), the left foot stays on its spot on the
// floor while seated (leg two-bone), the right hand rests on the chin (relative to the head).
TEST(RetargetStool, SeatFootAndChinOnAChild) {
  const std::string path = mapping_fixtures::SharedData("bvh/cmu_14_30_stepstool_hand_on_chin.bvh");
  MIMIC_SKIP_IF_MISSING(path);
  Result<BvhClip> c = ReadBvhFile(path);
  ASSERT_TRUE(c.ok());
  const BvhClip& clip = c.value;
  const BoneMap map = DetectBoneMap(clip.skeleton).value.map;
  const Skeleton child = DeriveScaledSkeleton(clip.skeleton, map, {9.0, -1.0}).value.skeleton;
  PoseTrack src;
  ASSERT_TRUE(ForwardKinematics(clip.skeleton, clip.motion, &src).ok());
  RetargetRequest req;
  req.source = &clip.skeleton;
  req.source_motion = &clip.motion;
  req.target = &child;
  req.source_map = map;
  req.target_map = map;
  EffectorGoal seat;
  seat.effector = 0;
  seat.frame = 500;
  seat.hold_start = 350;
  seat.hold_end = 650;
  seat.location_ms = src.position(500, 0);
  req.goals.push_back(seat);
  EffectorGoal foot = seat;
  foot.effector = map[Role::kLeftFoot];
  foot.location_ms = src.position(500, foot.effector);
  req.goals.push_back(foot);
  const int head = map[Role::kHead], hand = map[Role::kRightHand];
  std::vector<Eigen::Vector3d> ha, hc;
  std::vector<Quaterniond> qa, qc;
  RestPose(clip.skeleton, &ha, &qa);
  RestPose(child, &hc, &qc);
  const double head_ratio = (hc[map[Role::kLeftEye]] - hc[head]).norm() / (ha[map[Role::kLeftEye]] - ha[head]).norm();
  EffectorGoal chin;
  chin.effector = hand;
  chin.frame = 2250;
  chin.hold_start = 2200;
  chin.hold_end = 2300;
  chin.kind = GoalLocationKind::kRelative;
  chin.relative_joint = head;
  chin.relative_offset_ls =
      head_ratio * (src.rotation(2250, head).conjugate() * (src.position(2250, hand) - src.position(2250, head)));
  req.goals.push_back(chin);
  for (InterpolationMode mode : {InterpolationMode::kWarp, InterpolationMode::kProfile}) {
    RetargetSettings settings;
    settings.mode = mode;
    RetargetResult res;
    const Status st = Retarget(req, settings, &res);
    ASSERT_TRUE(st.ok()) << st.message;
    PoseTrack t;
    ASSERT_TRUE(ForwardKinematics(child, res.motion, &t).ok());
    const char* names[3] = {"seat (hips)", "left foot", "chin (right hand)"};
    for (size_t i = 0; i < req.goals.size(); ++i) {
      const EffectorGoal& g = req.goals[i];
      double worst = 0.0;
      for (int f = g.first(); f <= g.last(); ++f) {
        const Vector3d want =
            g.kind == GoalLocationKind::kAbsolute
                ? g.location_ms
                : Vector3d(t.position(f, g.relative_joint) + t.rotation(f, g.relative_joint) * g.relative_offset_ls);
        worst = std::max(worst, (t.position(f, g.effector) - want).norm());
      }
      std::printf("stool %s %s hold [%d, %d]: error before %.1f mm, after (FK, worst frame) %.2e mm\n",
                  mode == InterpolationMode::kWarp ? "warp" : "profile", names[i], g.first(), g.last(),
                  res.goals[i].error_before_m * 1e3, worst * 1e3);
      EXPECT_LE(worst, mapping_fixtures::kMetreTol) << names[i];
    }
    EXPECT_TRUE(mapping_fixtures::AllFinite(res.motion));
    EXPECT_TRUE(mapping_fixtures::NoHemisphereFlips(res.motion));
    for (const std::string& w : res.warnings) std::printf("  warning: %s\n", w.c_str());
  }
}

// A head goal (no limb: DLS over the neck chain) next to a gaze key: the gaze frame stays
// exact (earlier keys are kept as anchors); a rig without eyes gazes with the head.
TEST_F(RetargetTest, HeadGoalKeepsGazeAndHeadOnlyGaze) {
  RetargetRequest req = Request(child, map);
  req.goals.clear();
  req.carried.clear();
  RetargetResult plain;
  ASSERT_TRUE(Retarget(req, {}, &plain).ok());
  PoseTrack m;
  ASSERT_TRUE(ForwardKinematics(child, plain.motion, &m).ok());
  EffectorGoal g;
  g.effector = head;
  g.frame = 150;
  // Reachable by the neck alone: the head's point turned 6 degrees about the neck joint.
  const int neck = map[Role::kNeck];
  g.location_ms = m.position(150, neck) +
                  Eigen::AngleAxisd(0.1, Vector3d::UnitX()) * (m.position(150, head) - m.position(150, neck));
  req.goals.push_back(g);
  RetargetResult res;
  ASSERT_TRUE(Retarget(req, {}, &res).ok());
  std::printf("head goal (DLS on the neck chain): error %.2e mm; gaze after: %.2e deg, %.2e deg\n",
              res.goals[0].error_after_m * 1e3, res.gaze[0].error_after_deg, res.gaze[1].error_after_deg);
  EXPECT_LE(res.goals[0].error_after_m, mapping_fixtures::kMetreTol);
  for (const GazeReport& z : res.gaze) EXPECT_LE(z.error_after_deg, mapping_fixtures::kDegTol);

  RetargetRequest no_eyes = Request(child, map);
  no_eyes.goals.clear();
  no_eyes.target_map[Role::kLeftEye] = -1;
  no_eyes.target_map[Role::kRightEye] = -1;
  RetargetResult r2;
  ASSERT_TRUE(Retarget(no_eyes, {}, &r2).ok());
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(child, r2.motion, &t).ok());
  for (size_t i = 0; i < no_eyes.gaze.size(); ++i) {
    const double deg = SightErrorDeg(child, t, no_eyes.gaze[i].frame, no_eyes.gaze[i].point_ms, {});
    std::printf("head-only gaze %zu: before %.2f deg, after %.2e deg (FK)\n", i, r2.gaze[i].error_before_deg, deg);
    EXPECT_LE(deg, mapping_fixtures::kDegTol);
  }
}

// CMU 14_04: both hands meet to screw the cap on: the left hand relative to the right hand
// (a SELF constraint on another limb).
TEST(RetargetHands, LeftHandOnRightHandChild) {
  const std::string path = mapping_fixtures::SharedData("bvh/cmu_14_04_drink_soda_screw_cap.bvh");
  MIMIC_SKIP_IF_MISSING(path);
  Result<BvhClip> c = ReadBvhFile(path);
  ASSERT_TRUE(c.ok());
  const BvhClip& clip = c.value;
  const BoneMap map = DetectBoneMap(clip.skeleton).value.map;
  const Skeleton child = DeriveScaledSkeleton(clip.skeleton, map, {9.0, -1.0}).value.skeleton;
  PoseTrack src;
  ASSERT_TRUE(ForwardKinematics(clip.skeleton, clip.motion, &src).ok());
  const int lh = map[Role::kLeftHand], rh = map[Role::kRightHand];
  int meet = 0;
  double closest = 1e9;
  // Late in the clip (frame 0 is CMU's calibration T-pose, hands 1.2 m apart).
  for (int f = 400; f + 30 < clip.motion.num_frames; ++f) {
    const double d = (src.position(f, lh) - src.position(f, rh)).norm();
    if (d < closest) {
      closest = d;
      meet = f;
    }
  }
  RetargetRequest req;
  req.source = &clip.skeleton;
  req.source_motion = &clip.motion;
  req.target = &child;
  req.source_map = map;
  req.target_map = map;
  EffectorGoal g;
  g.effector = lh;
  g.frame = meet;
  g.hold_start = std::max(0, meet - 20);
  g.hold_end = std::min(clip.motion.num_frames - 1, meet + 20);
  g.kind = GoalLocationKind::kRelative;
  g.relative_joint = rh;
  g.relative_offset_ls = 0.8 * (src.rotation(meet, rh).conjugate() * (src.position(meet, lh) - src.position(meet, rh)));
  req.goals.push_back(g);
  RetargetResult res;
  ASSERT_TRUE(Retarget(req, {}, &res).ok());
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(child, res.motion, &t).ok());
  double worst = 0.0;
  for (int f = g.first(); f <= g.last(); ++f) {
    const Vector3d want = t.position(f, rh) + t.rotation(f, rh) * g.relative_offset_ls;
    worst = std::max(worst, (t.position(f, lh) - want).norm());
  }
  std::printf("hands meet at frame %d (source gap %.1f mm): hold [%d, %d] error before %.1f mm, after (FK) %.2e mm\n",
              meet, closest * 1e3, g.first(), g.last(), res.goals[0].error_before_m * 1e3, worst * 1e3);
  EXPECT_LE(worst, mapping_fixtures::kMetreTol);

  // The right hand itself constrained just outside the hold (so it is interpolated during
  // it): the left hand must follow the right hand's final motion.
  PoseTrack mapped;
  ASSERT_TRUE(ForwardKinematics(child, res.mapped, &mapped).ok());
  for (int f : {g.first() - 10, g.last() + 10}) {
    EffectorGoal r;
    r.effector = rh;
    r.frame = f;
    r.location_ms = mapped.position(f, rh) + Vector3d(0.03, -0.03, 0.02);
    req.goals.push_back(r);
  }
  ASSERT_TRUE(Retarget(req, {}, &res).ok());
  ASSERT_TRUE(ForwardKinematics(child, res.motion, &t).ok());
  worst = 0.0;
  for (int f = g.first(); f <= g.last(); ++f) {
    const Vector3d want = t.position(f, rh) + t.rotation(f, rh) * g.relative_offset_ls;
    worst = std::max(worst, (t.position(f, lh) - want).norm());
  }
  std::printf("  with the right hand moved by its own goals: left hold error %.2e mm, right goals %.2e / %.2e mm\n",
              worst * 1e3, res.goals[1].error_after_m * 1e3, res.goals[2].error_after_m * 1e3);
  EXPECT_LE(worst, mapping_fixtures::kMetreTol);
  EXPECT_LE(res.goals[1].error_after_m, mapping_fixtures::kMetreTol);
  EXPECT_LE(res.goals[2].error_after_m, mapping_fixtures::kMetreTol);
}

// CMU 131_01 (3dsMax-friendly names, 31 joints) onto the DAZ-named child rig (43 joints):
// different conventions and rest poses; limb bones keep their world directions.
TEST(RetargetCrossRig, WalkOntoDazChildKeepsLimbDirections) {
  const std::string walk_path = mapping_fixtures::SharedData("bvh/cmu_131_01_start_walk_stop.bvh");
  const std::string daz_path = mapping_fixtures::SharedData("bvh/cmu_14_37_drink_soda.bvh");
  MIMIC_SKIP_IF_MISSING(walk_path);
  MIMIC_SKIP_IF_MISSING(daz_path);
  Result<BvhClip> walk = ReadBvhFile(walk_path), daz = ReadBvhFile(daz_path);
  ASSERT_TRUE(walk.ok() && daz.ok());
  const BoneMap wmap = DetectBoneMap(walk.value.skeleton).value.map;
  const BoneMap dmap = DetectBoneMap(daz.value.skeleton).value.map;
  const Skeleton child = DeriveScaledSkeleton(daz.value.skeleton, dmap, {9.0, -1.0}).value.skeleton;
  PoseTrack src;
  ASSERT_TRUE(ForwardKinematics(walk.value.skeleton, walk.value.motion, &src).ok());
  // Feet planted at the source's slowest foot frames (as the abstraction would tag floor contact).
  RetargetRequest req;
  req.source = &walk.value.skeleton;
  req.source_motion = &walk.value.motion;
  req.target = &child;
  req.source_map = wmap;
  req.target_map = dmap;
  RetargetResult plain;
  ASSERT_TRUE(Retarget(req, {}, &plain).ok());
  PoseTrack mapped;
  ASSERT_TRUE(ForwardKinematics(child, plain.mapped, &mapped).ok());
  const std::pair<Role, Role> segments[] = {{Role::kLeftUpperArm, Role::kLeftForearm},
                                            {Role::kLeftForearm, Role::kLeftHand},
                                            {Role::kRightUpperArm, Role::kRightForearm},
                                            {Role::kRightForearm, Role::kRightHand},
                                            {Role::kLeftThigh, Role::kLeftShin},
                                            {Role::kLeftShin, Role::kLeftFoot},
                                            {Role::kRightThigh, Role::kRightShin},
                                            {Role::kRightShin, Role::kRightFoot},
                                            {Role::kNeck, Role::kHead}};
  double worst = 0.0;
  for (int f = 0; f < src.num_frames; ++f) {
    for (const auto& [a, b] : segments) {
      const Vector3d ds = src.position(f, wmap[b]) - src.position(f, wmap[a]);
      const Vector3d dt = mapped.position(f, dmap[b]) - mapped.position(f, dmap[a]);
      worst = std::max(worst, std::atan2(ds.cross(dt).norm(), ds.dot(dt)) * 180.0 / M_PI);
    }
  }
  std::printf("3dsMax walk -> DAZ child: max limb/neck bone direction error %.2e deg over %d frames\n", worst,
              src.num_frames);
  EXPECT_LT(worst, mapping_fixtures::kDegTol);
  for (Role foot : {Role::kLeftFoot, Role::kRightFoot}) {
    for (int lo = 100; lo + 120 < src.num_frames; lo += 300) {
      EffectorGoal g;
      g.effector = dmap[foot];
      g.frame = mapping_fixtures::SlowestFrame(src, wmap[foot], lo, lo + 120);
      g.location_ms = mapped.position(g.frame, g.effector) + Vector3d(0.0, 0.0, -0.01);  // 1 cm lower: on the floor
      req.goals.push_back(g);
    }
  }
  RetargetResult res;
  ASSERT_TRUE(Retarget(req, {}, &res).ok());
  double after = 0.0;
  for (const GoalReport& g : res.goals) after = std::max(after, g.error_after_m);
  std::printf("  %zu foot plants: worst error after %.2e mm\n", req.goals.size(), after * 1e3);
  EXPECT_LE(after, mapping_fixtures::kMetreTol);
  EXPECT_TRUE(mapping_fixtures::AllFinite(res.motion));
  EXPECT_TRUE(mapping_fixtures::NoHemisphereFlips(res.motion));
}

// CMU 01_03 (MotionBuilder names, CMU units): both hands on a bar for ~3 s. For the child the
// adult's bar is partly out of reach: every frame of the holds must be met exactly where the
// final shoulder is within reach, and otherwise missed by exactly the arm's shortfall (closest
// reach), with the spine helping, all finite.
TEST(RetargetBars, HandsOnABarPartlyOutOfReach) {
  const std::string path = "/usr/share/assimp/models/BVH/01_03.bvh";
  MIMIC_SKIP_IF_MISSING(path);
  Result<BvhClip> c = ReadBvhFile(path);
  ASSERT_TRUE(c.ok());
  const BvhClip& clip = c.value;
  const BoneMap map = DetectBoneMap(clip.skeleton).value.map;
  Result<BodyScaleResult> ch = DeriveScaledSkeleton(clip.skeleton, map, {9.0, -1.0});
  ASSERT_TRUE(ch.ok()) << ch.status.message;
  const Skeleton& child = ch.value.skeleton;
  PoseTrack src;
  ASSERT_TRUE(ForwardKinematics(clip.skeleton, clip.motion, &src).ok());
  RetargetRequest req;
  req.source = &clip.skeleton;
  req.source_motion = &clip.motion;
  req.target = &child;
  req.source_map = map;
  req.target_map = map;
  for (Role hand : {Role::kLeftHand, Role::kRightHand}) {
    EffectorGoal g;
    g.effector = map[hand];
    g.frame = 1800;
    g.hold_start = 1760;
    g.hold_end = 2160;
    g.location_ms = src.position(1800, map[hand]);  // the bar
    req.goals.push_back(g);
  }
  RetargetResult res;
  ASSERT_TRUE(Retarget(req, {}, &res).ok());
  PoseTrack t;
  ASSERT_TRUE(ForwardKinematics(child, res.motion, &t).ok());
  std::vector<Eigen::Vector3d> h;
  std::vector<Quaterniond> q;
  RestPose(child, &h, &q);
  int reachable = 0, unreachable = 0;
  double worst_reached = 0.0, worst_closest = 0.0, worst_short = 0.0;
  for (size_t i = 0; i < req.goals.size(); ++i) {
    const EffectorGoal& g = req.goals[i];
    const bool left = i == 0;
    const int up = map[left ? Role::kLeftUpperArm : Role::kRightUpperArm],
              lo = map[left ? Role::kLeftForearm : Role::kRightForearm];
    const double reach = (h[lo] - h[up]).norm() + (h[g.effector] - h[lo]).norm();
    for (int f = g.first(); f <= g.last(); ++f) {
      const double err = (t.position(f, g.effector) - g.location_ms).norm();
      const double shortfall = (g.location_ms - t.position(f, up)).norm() - reach;
      if (shortfall < -1e-3) {
        ++reachable;
        worst_reached = std::max(worst_reached, err);
      } else {
        ++unreachable;
        worst_closest = std::max(worst_closest, std::abs(err - std::max(0.0, shortfall)));
        worst_short = std::max(worst_short, err);
      }
    }
  }
  int spine = 0;
  for (const GoalReport& g : res.goals) spine += g.spine_used;
  std::printf(
      "bar holds: %d reachable frames (worst %.2e mm), %d out of reach (up to %.1f mm short; |error - arm "
      "shortfall| <= %.2e mm); spine used for %d of 2 goals\n",
      reachable, worst_reached * 1e3, unreachable, worst_short * 1e3, worst_closest * 1e3, spine);
  EXPECT_LE(worst_reached, mapping_fixtures::kMetreTol);
  EXPECT_LE(worst_closest, 1e-6);
  EXPECT_TRUE(mapping_fixtures::AllFinite(res.motion));
  EXPECT_TRUE(mapping_fixtures::NoHemisphereFlips(res.motion));
}

}  // namespace
}  // namespace mimic
