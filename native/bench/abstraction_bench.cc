// Abstraction of a 10,000-frame, 43-joint clip with 3 sensors and 10 tags (target: < 20 ms).
//
// The clip is the real CMU drink clip (504 frames at 120 Hz) tiled ping-pong (forward, then
// backward, ...) to 10,000 frames so the motion stays continuous. Sensors: both hands and the
// head. Tags: the mouth (SELF on the head), a MOBILE bottle and a FIXED table spot where the
// left hand stops, and seven FIXED boxes around the actor for gaze.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>

#include "mimic/abstraction.h"
#include "mimic/bvh.h"
#include "mimic/kinematics.h"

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
    const int head = out.skeleton.Find("head");
    const int lhand = out.skeleton.Find("lHand");
    for (const char* name : {"lHand", "rHand", "head"}) {
      Sensor sn;
      sn.name = name;
      sn.joint = out.skeleton.Find(name);
      out.sensors.push_back(sn);
    }
    TagSite mouth;
    mouth.name = "mouth";
    mouth.type = TagType::kSelf;
    mouth.bone = head;
    mouth.offset_ls = SelfOffsetFromRestAxes(out.skeleton, head, Eigen::Vector3d(0, -0.10, 0.01));
    mouth.epsilon = 0.15;
    out.tags.push_back(mouth);
    TagSite bottle;
    bottle.name = "bottle";
    bottle.type = TagType::kMobile;
    bottle.location_ws = out.track.position(40, lhand) + Eigen::Vector3d(0, 0, 0.05);
    bottle.figure_ss.half_extents = Eigen::Vector3d(0.035, 0.035, 0.11);
    bottle.epsilon = 0.1;
    out.tags.push_back(bottle);
    TagSite table;
    table.name = "table";
    table.type = TagType::kFixed;
    table.location_ws = out.track.position(480, lhand) + Eigen::Vector3d(0, 0, -0.03);
    table.figure_ss.half_extents = Eigen::Vector3d(0.4, 0.3, 0.02);
    table.epsilon = 0.1;
    out.tags.push_back(table);
    for (int i = 0; i < 7; ++i) {
      TagSite box;
      box.name = "box" + std::to_string(i);
      box.type = TagType::kFixed;
      const double a = -1.2 + 0.4 * i;
      box.location_ws = Eigen::Vector3d(2.0 * std::sin(a), -2.0 * std::cos(a), 1.0 + 0.1 * i);
      box.figure_ss.half_extents = Eigen::Vector3d(0.2, 0.2, 0.2);
      out.tags.push_back(box);
    }
    out.ok = true;
    return out;
  }();
  return s;
}

void BM_AbstractFromTrack(benchmark::State& state) {
  const Setup& s = GetSetup();
  if (!s.ok) {
    state.SkipWithError("could not load the drink clip");
    return;
  }
  AbstractionSettings settings;
  AbstractionContext ctx;
  AbstractionResult result;
  for (auto _ : state) {
    const Status st = Abstract(s.skeleton, s.track, s.motion.fps, s.sensors, s.tags, settings, &ctx, &result);
    if (!st.ok()) state.SkipWithError(st.message.c_str());
    benchmark::DoNotOptimize(result.constraints.data());
  }
  state.counters["frames/s"] = benchmark::Counter(kFrames, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["constraints"] = static_cast<double>(result.constraints.size());
  state.counters["gaze"] = static_cast<double>(result.gaze.size());
}
BENCHMARK(BM_AbstractFromTrack)->Unit(benchmark::kMillisecond);

void BM_AbstractFromMotionWithFK(benchmark::State& state) {
  const Setup& s = GetSetup();
  if (!s.ok) {
    state.SkipWithError("could not load the drink clip");
    return;
  }
  AbstractionSettings settings;
  AbstractionContext ctx;
  AbstractionResult result;
  for (auto _ : state) {
    const Status st = Abstract(s.skeleton, s.motion, s.sensors, s.tags, settings, &ctx, &result);
    if (!st.ok()) state.SkipWithError(st.message.c_str());
    benchmark::DoNotOptimize(result.constraints.data());
  }
  state.counters["frames/s"] = benchmark::Counter(kFrames, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_AbstractFromMotionWithFK)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mimic
