// Mapping speed: a 10,000-frame clip with 20 constraints onto a 43-joint (child) target.
// Target: under 50 ms per clip (issue 4). The clip is CMU 14_37 played back and forth.
#include <benchmark/benchmark.h>

#include <cstdio>

#include "bench_clips.h"
#include "mimic/io/bvh.h"
#include "mimic/retarget/retarget.h"
#include "mimic/rig/anthropometry.h"
#include "mimic/rig/kinematics.h"

namespace {

using namespace mimic;

struct Setup {
  BvhClip clip;
  Motion long_motion;
  Skeleton child;
  BoneMap map;
  RetargetRequest request;
  bool ok = false;
};

Setup& Get() {
  static Setup s;
  static bool done = false;
  if (done) return s;
  done = true;
  Result<BvhClip> c = ReadBvhFile(std::string(MIMIC_SHARED_DATA) + "/bvh/cmu_14_37_drink_soda.bvh");
  if (!c.ok()) return s;
  s.clip = c.value;
  const int nj = s.clip.skeleton.num_joints(), n = s.clip.motion.num_frames;
  const int frames = 10000;
  s.long_motion = Motion::Rest(frames, nj, s.clip.motion.fps);
  for (int f = 0; f < frames; ++f) {
    const int cycle = f / (n - 1), k = f % (n - 1);
    const int src = cycle % 2 == 0 ? k : n - 1 - k;  // back and forth: no jumps
    for (int j = 0; j < nj; ++j) {
      s.long_motion.rotations[static_cast<size_t>(f) * nj + j] = s.clip.motion.rotation(src, j);
      s.long_motion.translations[static_cast<size_t>(f) * nj + j] = s.clip.motion.translation(src, j);
    }
  }
  s.map = DetectBoneMap(s.clip.skeleton).value.map;
  s.child = DeriveScaledSkeleton(s.clip.skeleton, s.map, {9.0, -1.0}).value.skeleton;
  PoseTrack track;
  ForwardKinematics(s.clip.skeleton, s.long_motion, &track);
  RetargetRequest& r = s.request;
  r.source = &s.clip.skeleton;
  r.source_motion = &s.long_motion;
  r.target = &s.child;
  r.source_map = s.map;
  r.target_map = s.map;
  const int hand = s.map[Role::kLeftHand];
  for (int i = 0; i < 20; ++i) {
    EffectorGoal g;
    g.effector = hand;
    g.frame = 250 + i * 490;
    if (i % 5 == 4) {  // every fifth a 30-frame hold
      g.hold_start = g.frame - 15;
      g.hold_end = g.frame + 15;
    }
    g.location_ms = track.position(g.frame, hand);
    r.goals.push_back(g);
  }
  r.gaze.push_back({250, track.position(250, hand)});
  s.ok = true;
  return s;
}

void BM_Retarget10kFrames20Constraints(benchmark::State& state) {
  Setup& s = Get();
  if (!s.ok) {
    state.SkipWithError("CMU clip not found");
    return;
  }
  RetargetSettings settings;
  settings.mode = static_cast<InterpolationMode>(state.range(0));
  RetargetContext ctx;
  RetargetResult result;
  mimic_bench::TimeSteps(state, [&] {
    const Status st = Retarget(s.request, settings, &result, &ctx);
    benchmark::DoNotOptimize(result.motion.rotations.data());
    return st;
  });
  int reached = 0;
  for (const GoalReport& g : result.goals) reached += g.reached;
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(s.long_motion.num_frames) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["goals_reached"] = reached;
  state.counters["target_joints"] = s.child.num_joints();
  state.SetLabel(settings.mode == InterpolationMode::kWarp ? "warp" : "profile");
}
BENCHMARK(BM_Retarget10kFrames20Constraints)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// The same clip without constraints: what the transfer, copies and checks cost alone.
void BM_Retarget10kFramesNoConstraints(benchmark::State& state) {
  Setup& s = Get();
  if (!s.ok) {
    state.SkipWithError("CMU clip not found");
    return;
  }
  RetargetRequest r = s.request;
  r.goals.clear();
  r.gaze.clear();
  RetargetContext ctx;
  RetargetResult result;
  for (auto _ : state) {
    Retarget(r, {}, &result, &ctx);
    benchmark::DoNotOptimize(result.motion.rotations.data());
  }
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(s.long_motion.num_frames) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Retarget10kFramesNoConstraints)->Unit(benchmark::kMillisecond);

void BM_TransferOnly10kFrames(benchmark::State& state) {
  Setup& s = Get();
  if (!s.ok) {
    state.SkipWithError("CMU clip not found");
    return;
  }
  TransferSetup setup;
  PrepareTransfer(s.clip.skeleton, s.map, s.child, s.map, {}, &setup);
  TransferScratch scratch;
  Motion out;
  for (auto _ : state) {
    TransferMotion(setup, s.clip.skeleton, s.long_motion, s.child, &out, &scratch);
    benchmark::DoNotOptimize(out.rotations.data());
  }
  state.counters["frames_per_s"] = benchmark::Counter(
      static_cast<double>(s.long_motion.num_frames) * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TransferOnly10kFrames)->Unit(benchmark::kMillisecond);

}  // namespace
