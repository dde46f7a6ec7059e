// Benchmark clips of any length from the real CMU clips (header-only; benchmarks only).
//
// The three CMU subject-14 clips in shared/data/bvh share one 43-joint hierarchy (3,838
// frames at 120 Hz together). ConcatenatedCmuClip(n) reads them with ReadBvhFile (Z up,
// metres: X and Y are the floor), plays them one after the other, repeated until n frames,
// and shifts each piece's root translation on the floor (X, Y; height untouched) so the piece
// starts where the previous one stopped. Each length is built once (static cache).
#pragma once

#include <malloc.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "mimic/abstraction/tags.h"
#include "mimic/io/bvh.h"
#include "mimic/rig/kinematics.h"

namespace mimic_bench {

// The timed loop of a benchmark: `step` (returning a mimic::Status) once per iteration; the
// first failure skips the benchmark with its message and ends the loop.
template <class Step>
void TimeSteps(benchmark::State& state, Step step) {
  for (auto _ : state) {
    const mimic::Status st = step();
    if (!st.ok()) {
      state.SkipWithError(st.message.c_str());
      break;
    }
  }
}

// MIMIC_BENCH_REUSE_MEMORY=1: glibc keeps freed blocks of any size for reuse (no mmap per large
// block), so iterations after the first measure computation on memory already touched.
// Unset: every large temporary is a fresh mapping whose first touch faults its pages in, as in
// a one-off run (on this VM first touch runs at about 190 MB/s, re-touch at about 10 GB/s).
inline const bool kMemoryReuse = [] {
  const char* v = std::getenv("MIMIC_BENCH_REUSE_MEMORY");
  if (v == nullptr || std::string(v) != "1") return false;
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  return true;
}();

// 14_37 first: the abstraction tags (bench_clips users) sit where its hand stops at frames
// 40 and 480, as in abstraction_bench.cc.
inline const std::vector<std::string>& CmuSubject14Clips() {
  static const std::vector<std::string> names = {
      "cmu_14_37_drink_soda.bvh",
      "cmu_14_04_drink_soda_screw_cap.bvh",
      "cmu_14_30_stepstool_hand_on_chin.bvh",
  };
  return names;
}

struct ConcatenatedClip {
  mimic::BvhClip clip;  // skeleton of the first piece; motion of n frames
  std::string error;    // non-empty: the clips could not be read or do not agree
  bool ok() const { return error.empty(); }
};

namespace detail {

struct Pieces {
  std::vector<mimic::BvhClip> clips;
  std::string error;
};

inline const Pieces& LoadPieces() {
  static const Pieces pieces = [] {
    Pieces p;
    for (const std::string& name : CmuSubject14Clips()) {
      mimic::Result<mimic::BvhClip> r = mimic::ReadBvhFile(std::string(MIMIC_SHARED_DATA) + "/bvh/" + name);
      if (!r.ok()) {
        p.error = r.status.message;
        return p;
      }
      if (!p.clips.empty()) {
        const mimic::Skeleton& a = p.clips.front().skeleton;
        const mimic::Skeleton& b = r.value.skeleton;
        if (a.names != b.names || a.parents != b.parents) {
          p.error = name + ": hierarchy differs from " + CmuSubject14Clips().front();
          return p;
        }
        if (r.value.motion.fps != p.clips.front().motion.fps) {
          p.error = name + ": frame rate differs from " + CmuSubject14Clips().front();
          return p;
        }
      }
      if (r.value.motion.num_frames < 2) {
        p.error = name + ": fewer than 2 frames";
        return p;
      }
      p.clips.push_back(std::move(r.value));
    }
    return p;
  }();
  return pieces;
}

inline ConcatenatedClip Build(int frames) {
  ConcatenatedClip out;
  const Pieces& p = LoadPieces();
  if (!p.error.empty()) {
    out.error = p.error;
    return out;
  }
  if (frames < 2) {
    out.error = "need at least 2 frames";
    return out;
  }
  const mimic::BvhClip& first = p.clips.front();
  out.clip.skeleton = first.skeleton;
  out.clip.channels = first.channels;
  out.clip.units = first.units;
  out.clip.body_extent = first.body_extent;
  out.clip.header_frames = frames;
  const int nj = first.skeleton.num_joints();
  mimic::Motion& m = out.clip.motion;
  m = mimic::Motion::Rest(frames, nj, first.motion.fps);
  // Root (joint 0, identity rest rotation): its translation is in model axes.
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  int f = 0;
  for (size_t piece = 0; f < frames; ++piece) {
    const mimic::Motion& src = p.clips[piece % p.clips.size()].motion;
    if (f > 0) {
      const Eigen::Vector3d& end = m.translation(f - 1, 0);
      const Eigen::Vector3d& start = src.translation(0, 0);
      shift = Eigen::Vector3d(end.x() - start.x(), end.y() - start.y(), 0.0);
    }
    for (int k = 0; k < src.num_frames && f < frames; ++k, ++f) {
      const size_t dst = static_cast<size_t>(f) * nj, from = static_cast<size_t>(k) * nj;
      for (int j = 0; j < nj; ++j) {
        m.rotations[dst + j] = src.rotations[from + j];
        m.translations[dst + j] = src.translations[from + j];
      }
      m.translations[dst] += shift;
    }
  }
  return out;
}

}  // namespace detail

// The clip of `frames` frames (>= 2); built on first use, then cached for the process.
inline const ConcatenatedClip& ConcatenatedCmuClip(int frames) {
  static std::map<int, std::unique_ptr<ConcatenatedClip>> cache;
  std::unique_ptr<ConcatenatedClip>& slot = cache[frames];
  if (!slot) slot = std::make_unique<ConcatenatedClip>(detail::Build(frames));
  return *slot;
}

// The benchmarks' ten tags on CMU 14_37 (or a clip starting with it): a SELF mouth site on the
// head, a MOBILE bottle where the left hand stops at frame 40, a FIXED table where it stops at
// frame 480, and seven FIXED 40 cm boxes on an arc 2 m around the origin.
inline std::vector<mimic::TagSite> DrinkSceneTags(const mimic::Skeleton& sk, const mimic::PoseTrack& track) {
  using mimic::TagSite;
  using mimic::TagType;
  const int head = sk.Find("head"), lhand = sk.Find("lHand");
  std::vector<TagSite> tags;
  TagSite mouth;
  mouth.name = "mouth";
  mouth.type = TagType::kSelf;
  mouth.bone = head;
  mouth.offset_ls = mimic::SelfOffsetFromRestAxes(sk, head, Eigen::Vector3d(0, -0.10, 0.01));
  mouth.epsilon = 0.15;
  tags.push_back(mouth);
  TagSite bottle;
  bottle.name = "bottle";
  bottle.type = TagType::kMobile;
  bottle.location_ws = track.position(40, lhand) + Eigen::Vector3d(0, 0, 0.05);
  bottle.figure_ss.half_extents = Eigen::Vector3d(0.035, 0.035, 0.11);
  bottle.epsilon = 0.1;
  tags.push_back(bottle);
  TagSite table;
  table.name = "table";
  table.type = TagType::kFixed;
  table.location_ws = track.position(480, lhand) + Eigen::Vector3d(0, 0, -0.03);
  table.figure_ss.half_extents = Eigen::Vector3d(0.4, 0.3, 0.02);
  table.epsilon = 0.1;
  tags.push_back(table);
  for (int i = 0; i < 7; ++i) {
    TagSite box;
    box.name = "box" + std::to_string(i);
    box.type = TagType::kFixed;
    const double a = -1.2 + 0.4 * i;
    box.location_ws = Eigen::Vector3d(2.0 * std::sin(a), -2.0 * std::cos(a), 1.0 + 0.1 * i);
    box.figure_ss.half_extents = Eigen::Vector3d(0.2, 0.2, 0.2);
    tags.push_back(box);
  }
  return tags;
}

}  // namespace mimic_bench
