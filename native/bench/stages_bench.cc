// The native stages one by one at 1k, 10k and 100k frames (43 joints, 120 Hz).
//
// Clip: the three real CMU subject-14 clips (3,838 frames together) played one after the
// other and repeated to length, each piece's root shifted on the floor so it starts where the
// previous one stopped (bench_clips.h). Sensors: both hands and the head. Tags: the mouth
// (SELF on the head), a MOBILE bottle and a FIXED table where the left hand stops in 14_37,
// and seven FIXED boxes around the actor (as abstraction_bench.cc). Target for the mapping
// stages: a nine-year-old derived from the source rig (as mapping_bench.cc).
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench_clips.h"
#include "mimic/abstraction/abstraction.h"
#include "mimic/abstraction/constraints.h"
#include "mimic/abstraction/tags.h"
#include "mimic/abstraction/zero_crossings.h"
#include "mimic/base/signal.h"
#include "mimic/retarget/interpolate.h"
#include "mimic/retarget/retarget.h"
#include "mimic/retarget/transfer.h"
#include "mimic/rig/anthropometry.h"
#include "mimic/rig/bone_map.h"
#include "mimic/rig/ik.h"
#include "mimic/rig/kinematics.h"

namespace {

using namespace mimic;

constexpr double kSigmaS = 0.055;
constexpr int kKeyEvery = 250;

struct Stage {
  std::string error;  // non-empty: benchmarks skip with it
  const BvhClip* clip = nullptr;
  PoseTrack track;
  std::vector<Sensor> sensors;
  std::vector<TagSite> tags;
  // Mapping onto the child.
  BoneMap map;
  Skeleton child;
  TransferSetup setup;
  Motion mapped;
  ChainDecomposition chains;
  RetargetRequest request;
  bool goals_from_abstraction = false;

  bool ok() const { return error.empty(); }
  int frames() const { return clip->motion.num_frames; }
};

// Abstraction constraints -> retarget goals, as addon/core/pipeline.py retarget() does (without
// the grasp orientations and carried objects). Returns false when a sensor or bone has no role.
bool GoalsFromAbstraction(Stage* s, const AbstractionResult& abs) {
  auto role_of = [&](int joint) {
    for (int r = 0; r < kRoleCount; ++r) {
      if (s->map.joints[r] == joint) return r;
    }
    return -1;
  };
  for (const SpatialConstraint& c : abs.constraints) {
    const int role = role_of(s->sensors[c.sensor].joint);
    if (role < 0 || s->map.joints[role] < 0) return false;
    EffectorGoal g;
    g.effector = s->map.joints[role];  // target map == source map (derived rig)
    g.frame = c.frame;
    g.hold_start = c.hold_start;
    g.hold_end = c.hold_end;
    if (c.type == TagType::kSelf) {
      const int bone_role = role_of(c.bone);
      if (bone_role < 0) return false;
      g.kind = GoalLocationKind::kRelative;
      g.relative_joint = s->map.joints[bone_role];
      Result<Eigen::Vector3d> off = MapOffsetToTarget(s->setup, g.relative_joint, c.location);
      if (!off.ok()) return false;
      g.relative_offset_ls = off.value;
    } else {
      g.kind = GoalLocationKind::kAbsolute;
      g.location_ms = c.location_ws;
    }
    s->request.goals.push_back(g);
  }
  for (const GazeConstraint& g : abs.gaze) s->request.gaze.push_back({g.frame, g.point_ws});
  return !s->request.goals.empty();
}

// mapping_bench.cc's goals: a left-hand goal every 490 frames (every fifth a 30-frame hold)
// at the source hand's position, and a gaze goal every 2,000 frames.
void FallbackGoals(Stage* s) {
  s->request.goals.clear();
  s->request.gaze.clear();
  const int hand = s->map[Role::kLeftHand], n = s->frames();
  for (int i = 0; 250 + i * 490 < n - 15; ++i) {
    EffectorGoal g;
    g.effector = hand;
    g.frame = 250 + i * 490;
    if (i % 5 == 4) {
      g.hold_start = g.frame - 15;
      g.hold_end = g.frame + 15;
    }
    g.location_ms = s->track.position(g.frame, hand);
    s->request.goals.push_back(g);
  }
  for (int f = 250; f < n; f += 2000) s->request.gaze.push_back({f, s->track.position(f, hand)});
}

void Build(int frames, Stage* s) {
  const mimic_bench::ConcatenatedClip& c = mimic_bench::ConcatenatedCmuClip(frames);
  if (!c.ok()) {
    s->error = "CMU clips not available: " + c.error;
    return;
  }
  s->clip = &c.clip;
  const Skeleton& sk = c.clip.skeleton;
  if (Status st = ForwardKinematics(sk, c.clip.motion, &s->track); !st.ok()) {
    s->error = st.message;
    return;
  }
  for (const char* name : {"lHand", "rHand", "head"}) {
    Sensor sn;
    sn.name = name;
    sn.joint = sk.Find(name);
    if (sn.joint < 0) {
      s->error = std::string("no joint ") + name;
      return;
    }
    s->sensors.push_back(sn);
  }
  s->tags = mimic_bench::DrinkSceneTags(sk, s->track);

  Result<BoneMapDetection> det = DetectBoneMap(sk);
  if (!det.ok()) {
    s->error = det.status.message;
    return;
  }
  s->map = det.value.map;
  Result<BodyScaleResult> child = DeriveScaledSkeleton(sk, s->map, {9.0, -1.0});
  if (!child.ok()) {
    s->error = child.status.message;
    return;
  }
  s->child = child.value.skeleton;
  if (Status st = PrepareTransfer(sk, s->map, s->child, s->map, {}, &s->setup); !st.ok()) {
    s->error = st.message;
    return;
  }
  TransferScratch scratch;
  if (Status st = TransferMotion(s->setup, sk, c.clip.motion, s->child, &s->mapped, &scratch); !st.ok()) {
    s->error = st.message;
    return;
  }
  Result<ChainDecomposition> chains = DecomposeChains(s->child, s->map);
  if (!chains.ok()) {
    s->error = chains.status.message;
    return;
  }
  s->chains = chains.value;

  RetargetRequest& r = s->request;
  r.source = &sk;
  r.source_motion = &c.clip.motion;
  r.target = &s->child;
  r.source_map = s->map;
  r.target_map = s->map;
  AbstractionContext actx;
  AbstractionResult abs;
  s->goals_from_abstraction =
      Abstract(sk, s->track, c.clip.motion.fps, s->sensors, s->tags, AbstractionSettings{}, &actx, &abs).ok() &&
      GoalsFromAbstraction(s, abs);
  if (!s->goals_from_abstraction) FallbackGoals(s);
}

const Stage& GetStage(int frames) {
  static std::map<int, std::unique_ptr<Stage>> cache;
  std::unique_ptr<Stage>& slot = cache[frames];
  if (!slot) {
    slot = std::make_unique<Stage>();
    Build(frames, slot.get());
  }
  return *slot;
}

// The stage for state.range(0) frames, or nullptr after SkipWithError.
const Stage* StageOrSkip(benchmark::State& state) {
  const Stage& s = GetStage(static_cast<int>(state.range(0)));
  if (!s.ok()) {
    state.SkipWithError(s.error.c_str());
    return nullptr;
  }
  return &s;
}

void SetFrameRate(benchmark::State& state, const Stage& s) {
  state.counters["frames/s"] = benchmark::Counter(s.frames(), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_ForwardKinematics(benchmark::State& state) {
  const Stage* s = StageOrSkip(state);
  if (!s) return;
  PoseTrack track = s->track;  // output pages already touched
  mimic_bench::TimeSteps(state, [&] {
    const Status st = ForwardKinematics(s->clip->skeleton, s->clip->motion, &track);
    benchmark::DoNotOptimize(track.positions_ms.data());
    return st;
  });
  SetFrameRate(state, *s);
  state.counters["joints/s"] = benchmark::Counter(double(s->frames()) * s->clip->skeleton.num_joints(),
                                                  benchmark::Counter::kIsIterationInvariantRate);
}

void BM_FilterAndZeroCrossings(benchmark::State& state) {
  const Stage* s = StageOrSkip(state);
  if (!s) return;
  const int n = s->frames();
  GaussianKernels kernels;
  if (Status st = MakeGaussianKernels(kSigmaS, s->clip->motion.fps, &kernels); !st.ok()) {
    state.SkipWithError(st.message.c_str());
    return;
  }
  const ZeroCrossingSettings zc;
  SignalScratch scratch;
  std::vector<Eigen::Vector3d> points(n);
  std::vector<FilteredTrajectory> filtered(s->sensors.size());
  std::vector<std::vector<SpeedExtremum>> extrema(s->sensors.size());
  for (auto _ : state) {
    Status st;
    for (size_t i = 0; i < s->sensors.size() && st.ok(); ++i) {
      for (int f = 0; f < n; ++f) points[f] = SensorPoint(s->track, s->sensors[i], f);
      st = FilterTrajectory(points.data(), n, kernels, &scratch, &filtered[i]);
      if (st.ok()) {
        st = FindSpeedExtrema(filtered[i].speed.data(), filtered[i].tangential_acceleration.data(), n, zc, &extrema[i]);
      }
    }
    if (!st.ok()) {
      state.SkipWithError(st.message.c_str());
      break;
    }
    benchmark::DoNotOptimize(extrema.data());
  }
  SetFrameRate(state, *s);
  size_t count = 0;
  for (const auto& e : extrema) count += e.size();
  state.counters["extrema"] = static_cast<double>(count);
}

void BM_Proximity(benchmark::State& state) {
  const Stage* s = StageOrSkip(state);
  if (!s) return;
  const ConstraintSettings settings;
  ConstraintContext ctx;
  ConstraintResult result;
  mimic_bench::TimeSteps(state, [&] {
    const Status st = FindSpatialConstraints(s->clip->skeleton, s->track, s->clip->motion.fps, s->sensors, s->tags,
                                             settings, &ctx, &result);
    benchmark::DoNotOptimize(result.constraints.data());
    return st;
  });
  SetFrameRate(state, *s);
  state.counters["constraints"] = static_cast<double>(result.constraints.size());
}

void BM_Abstraction(benchmark::State& state) {
  const Stage* s = StageOrSkip(state);
  if (!s) return;
  const AbstractionSettings settings;
  AbstractionContext ctx;
  AbstractionResult result;
  mimic_bench::TimeSteps(state, [&] {
    const Status st = Abstract(s->clip->skeleton, s->clip->motion, s->sensors, s->tags, settings, &ctx, &result);
    benchmark::DoNotOptimize(result.constraints.data());
    return st;
  });
  SetFrameRate(state, *s);
  state.counters["constraints"] = static_cast<double>(result.constraints.size());
  state.counters["gaze"] = static_cast<double>(result.gaze.size());
}

void BM_TwoBoneIK(benchmark::State& state) {
  const Stage* s = StageOrSkip(state);
  if (!s) return;
  const Skeleton& t = s->child;
  const Motion& m = s->mapped;
  const int nj = t.num_joints(), n = m.num_frames;
  const TwoBoneChain chain{s->map[Role::kLeftUpperArm], s->map[Role::kLeftForearm], s->map[Role::kLeftHand]};
  const TwoBoneOptions options;
  const Eigen::Vector3d offset(0.03, -0.03, -0.02824);  // 5 cm
  FramePose pose;
  pose.Resize(nj);
  IkTarget target;
  target.effector = chain.effector_joint;
  IkReport report;
  int reached = 0;
  Status st;
  for (auto _ : state) {
    reached = 0;
    for (int f = 0; f < n && st.ok(); ++f) {
      const size_t base = static_cast<size_t>(f) * nj;
      std::copy(m.rotations.begin() + base, m.rotations.begin() + base + nj, pose.rotations.begin());
      std::copy(m.translations.begin() + base, m.translations.begin() + base + nj, pose.translations.begin());
      pose.Update(t);
      target.position_ms = pose.positions_ms[chain.effector_joint] + offset;
      st = SolveTwoBone(t, chain, target, options, &pose, &report);
      reached += report.reached;
    }
    if (!st.ok()) {
      state.SkipWithError(st.message.c_str());
      break;
    }
    benchmark::DoNotOptimize(pose.rotations.data());
  }
  SetFrameRate(state, *s);
  state.counters["solves/s"] = benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["reached"] = reached;
}

void BM_Interpolation(benchmark::State& state) {
  const Stage* s = StageOrSkip(state);
  if (!s) return;
  const Motion& mapped = s->mapped;
  const int n = mapped.num_frames, nj = mapped.num_joints;
  ChainKeys keys;  // as retarget.cc's chain_keys
  keys.joints = s->chains.joints[static_cast<int>(ChainKind::kLeftArm)];
  for (int j : keys.joints) {
    if (s->setup.source_of_target[j] >= 0) keys.source_joints.push_back(s->setup.source_of_target[j]);
  }
  const Eigen::Quaterniond nudge(Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 2, 3).normalized()));
  for (int f = kKeyEvery; f < n - 1; f += kKeyEvery) {
    keys.frames.push_back(f);
    for (int j : keys.joints)
      keys.rotations.push_back((mapped.rotations[static_cast<size_t>(f) * nj + j] * nudge).normalized());
  }
  Motion work = mapped;
  InterpolateScratch scratch;
  for (auto _ : state) {
    state.PauseTiming();
    work.rotations = mapped.rotations;  // same size: no reallocation
    state.ResumeTiming();
    const Status st = InterpolateChain(keys, s->clip->motion, InterpolationMode::kWarp, &work, &scratch);
    if (!st.ok()) {
      state.SkipWithError(st.message.c_str());
      break;
    }
    benchmark::DoNotOptimize(work.rotations.data());
  }
  SetFrameRate(state, *s);
  state.counters["joints/s"] =
      benchmark::Counter(double(n) * keys.joints.size(), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["keys"] = static_cast<double>(keys.frames.size());
}

void BM_Retarget(benchmark::State& state) {
  const Stage* s = StageOrSkip(state);
  if (!s) return;
  const RetargetSettings settings;  // warp
  RetargetContext ctx;
  RetargetResult result;
  mimic_bench::TimeSteps(state, [&] {
    const Status st = Retarget(s->request, settings, &result, &ctx);
    benchmark::DoNotOptimize(result.motion.rotations.data());
    return st;
  });
  int reached = 0;
  for (const GoalReport& g : result.goals) reached += g.reached;
  SetFrameRate(state, *s);
  state.counters["joints/s"] =
      benchmark::Counter(double(s->frames()) * s->child.num_joints(), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["goals"] = static_cast<double>(s->request.goals.size());
  state.counters["goals_reached"] = reached;
  state.counters["gaze_goals"] = static_cast<double>(s->request.gaze.size());
  state.SetLabel(s->goals_from_abstraction ? "goals from abstraction" : "synthetic goals");
}

// As BM_Retarget, with what the add-on turns on by default: planted feet (the feet stage and
// the feet report) and clearance against the FIXED tags' boxes (the clearance stage).
void BM_RetargetFeetAndClearance(benchmark::State& state) {
  const Stage* s = StageOrSkip(state);
  if (!s) return;
  RetargetSettings settings;
  settings.feet.enabled = true;
  settings.clearance.enabled = true;
  RetargetRequest request = s->request;
  for (const TagSite& t : s->tags) {
    if (t.type != TagType::kFixed || t.figure_ss.empty()) continue;
    Obstacle o;
    o.box_ms.center = t.location_ws + t.rotation_ws * t.figure_ss.center;
    o.box_ms.rotation = t.rotation_ws * t.figure_ss.rotation;
    o.box_ms.half_extents = t.figure_ss.half_extents;
    request.obstacles.push_back(o);
  }
  RetargetContext ctx;
  RetargetResult result;
  mimic_bench::TimeSteps(state, [&] {
    const Status st = Retarget(request, settings, &result, &ctx);
    benchmark::DoNotOptimize(result.motion.rotations.data());
    return st;
  });
  SetFrameRate(state, *s);
  state.counters["plant_goals"] = result.feet.plant_goals;
  state.counters["obstacles"] = static_cast<double>(request.obstacles.size());
  state.counters["waypoints"] = static_cast<double>(result.clearance.waypoints);
  state.counters["clearance_passes"] = static_cast<double>(result.clearance.iterations);
}

#define MIMIC_STAGE_BENCH(fn) \
  BENCHMARK(fn)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond)->MinWarmUpTime(0.1)
MIMIC_STAGE_BENCH(BM_ForwardKinematics);
MIMIC_STAGE_BENCH(BM_FilterAndZeroCrossings);
MIMIC_STAGE_BENCH(BM_Proximity);
MIMIC_STAGE_BENCH(BM_Abstraction);
MIMIC_STAGE_BENCH(BM_TwoBoneIK);
MIMIC_STAGE_BENCH(BM_Interpolation);
MIMIC_STAGE_BENCH(BM_Retarget);
MIMIC_STAGE_BENCH(BM_RetargetFeetAndClearance);

}  // namespace
