// Abstraction of a 10,000-frame, 43-joint clip with 3 sensors and 10 tags (target: < 20 ms).
//
// The clip is the real CMU drink clip (504 frames at 120 Hz) tiled ping-pong (forward, then
// backward, ...) to 10,000 frames so the motion stays continuous. Sensors: both hands and the
// head. Tags: the mouth (SELF on the head), a MOBILE bottle and a FIXED table spot where the
// left hand stops, and seven FIXED boxes around the actor for gaze.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

#include "bench_clips.h"
#include "mimic/abstraction/abstraction.h"
#include "mimic/io/bvh.h"
#include "mimic/rig/kinematics.h"

namespace mimic {
namespace {

constexpr int kFrames = 10000;

struct Setup {
  Skeleton skeleton;
  Motion motion;
  PoseTrack track;
  std::vector<Sensor> sensors;
  std::vector<TagSite> tags;
  bool ok = false;
};

const Setup& GetSetup() {
  static Setup s = [] {
    Setup out;
    Result<BvhClip> clip = ReadBvhFile(std::string(MIMIC_SHARED_DATA) + "/bvh/cmu_14_37_drink_soda.bvh");
    if (!clip.ok()) {
      std::fprintf(stderr, "%s\n", clip.status.message.c_str());
      return out;
    }
    out.skeleton = clip.value.skeleton;
    const Motion& src = clip.value.motion;
    const int nj = src.num_joints;
    out.motion = Motion::Rest(kFrames, nj, src.fps);
    for (int f = 0; f < kFrames; ++f) {
      const int cycle = f / src.num_frames, k = f % src.num_frames;
      const int g = cycle % 2 == 0 ? k : src.num_frames - 1 - k;
      for (int j = 0; j < nj; ++j) {
        out.motion.rotations[static_cast<size_t>(f) * nj + j] = src.rotation(g, j);
        out.motion.translations[static_cast<size_t>(f) * nj + j] = src.translation(g, j);
      }
    }
    if (!ForwardKinematics(out.skeleton, out.motion, &out.track).ok()) return out;
    for (const char* name : {"lHand", "rHand", "head"}) {
      Sensor sn;
      sn.name = name;
      sn.joint = out.skeleton.Find(name);
      out.sensors.push_back(sn);
    }
    out.tags = mimic_bench::DrinkSceneTags(out.skeleton, out.track);
    out.ok = true;
    return out;
  }();
  return s;
}

const Setup* SetupOrSkip(benchmark::State& state) {
  const Setup& s = GetSetup();
  if (!s.ok) state.SkipWithError("could not load the drink clip");
  return s.ok ? &s : nullptr;
}

// The drink clip's abstraction, from its pose track or from its motion (forward kinematics inside).
void AbstractDrinkClip(benchmark::State& state, bool from_motion) {
  const Setup* setup = SetupOrSkip(state);
  if (!setup) return;
  const Setup& s = *setup;
  AbstractionSettings settings;
  AbstractionContext ctx;
  AbstractionResult result;
  mimic_bench::TimeSteps(state, [&] {
    const Status st = from_motion
                          ? Abstract(s.skeleton, s.motion, s.sensors, s.tags, settings, &ctx, &result)
                          : Abstract(s.skeleton, s.track, s.motion.fps, s.sensors, s.tags, settings, &ctx, &result);
    benchmark::DoNotOptimize(result.constraints.data());
    return st;
  });
  state.counters["frames/s"] = benchmark::Counter(kFrames, benchmark::Counter::kIsIterationInvariantRate);
  if (from_motion) return;
  state.counters["constraints"] = static_cast<double>(result.constraints.size());
  state.counters["gaze"] = static_cast<double>(result.gaze.size());
}

void BM_AbstractFromTrack(benchmark::State& state) { AbstractDrinkClip(state, false); }
BENCHMARK(BM_AbstractFromTrack)->Unit(benchmark::kMillisecond);

void BM_AbstractFromMotionWithFK(benchmark::State& state) { AbstractDrinkClip(state, true); }
BENCHMARK(BM_AbstractFromMotionWithFK)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mimic
