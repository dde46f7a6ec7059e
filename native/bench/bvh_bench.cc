// BVH parse and forward kinematics over whole clips at 1k, 10k and 100k frames.
// Clips are the real CMU drink clip tiled to length (43 joints).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "mimic/io/bvh.h"
#include "mimic/rig/kinematics.h"

namespace {

const std::string kClip = std::string(MIMIC_SHARED_DATA) + "/bvh/cmu_14_37_drink_soda.bvh";

// The clip's text with its data lines repeated until `frames` frames.
std::string TiledText(int frames) {
  std::ifstream in(kClip);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const size_t motion = text.find("Frame Time:");
  const size_t data = text.find('\n', motion) + 1;
  std::vector<std::string> lines;
  std::istringstream body(text.substr(data));
  for (std::string line; std::getline(body, line);) {
    if (!line.empty()) lines.push_back(line);
  }
  std::string header = text.substr(0, text.find("Frames:"));
  std::string out = header + "Frames: " + std::to_string(frames) + "\nFrame Time: 0.0083333\n";
  for (int f = 0; f < frames; ++f) out += lines[f % lines.size()] + "\n";
  return out;
}

void BM_ReadBvh(benchmark::State& state) {
  const int frames = static_cast<int>(state.range(0));
  const std::string text = TiledText(frames);
  for (auto _ : state) {
    mimic::Result<mimic::BvhClip> r = mimic::ReadBvhText(text);
    if (!r.ok()) state.SkipWithError(r.status.message.c_str());
    benchmark::DoNotOptimize(r.value.motion.rotations.data());
  }
  state.counters["frames/s"] = benchmark::Counter(frames, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["MB/s"] = benchmark::Counter(text.size() / 1e6, benchmark::Counter::kIsIterationInvariantRate);
}

// The importer's path: the file mapped from the page cache (written once before timing).
void BM_ReadBvhFile(benchmark::State& state) {
  const int frames = static_cast<int>(state.range(0));
  const std::string text = TiledText(frames);
  const std::string path = "/tmp/mimic_bvh_bench_" + std::to_string(frames) + ".bvh";
  std::ofstream(path, std::ios::binary) << text;
  for (auto _ : state) {
    mimic::Result<mimic::BvhClip> r = mimic::ReadBvhFile(path);
    if (!r.ok()) state.SkipWithError(r.status.message.c_str());
    benchmark::DoNotOptimize(r.value.motion.rotations.data());
  }
  std::remove(path.c_str());
  state.counters["frames/s"] = benchmark::Counter(frames, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["MB/s"] = benchmark::Counter(text.size() / 1e6, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_ForwardKinematics(benchmark::State& state) {
  const int frames = static_cast<int>(state.range(0));
  mimic::Result<mimic::BvhClip> r = mimic::ReadBvhText(TiledText(frames));
  mimic::PoseTrack track;
  mimic::ForwardKinematics(r.value.skeleton, r.value.motion, &track);  // first touch of the output pages
  for (auto _ : state) {
    mimic::Status s = mimic::ForwardKinematics(r.value.skeleton, r.value.motion, &track);
    benchmark::DoNotOptimize(track.positions_ms.data());
    if (!s.ok()) state.SkipWithError(s.message.c_str());
  }
  const int joints = r.value.skeleton.num_joints();
  state.counters["frames/s"] = benchmark::Counter(frames, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["joints/s"] =
      benchmark::Counter(double(frames) * joints, benchmark::Counter::kIsIterationInvariantRate);
}

// Real time: the parser splits long clips between the cores (rates are per wall-clock second).
BENCHMARK(BM_ReadBvh)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ReadBvhFile)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ForwardKinematics)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

}  // namespace
