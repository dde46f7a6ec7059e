#include "mimic/retarget/interpolate.h"

#include <cmath>
#include <string>
#include <utility>

#include "mimic/base/enum_names.h"
#include "mimic/base/rotation.h"

namespace mimic {

using Eigen::Quaterniond;

constexpr EnumNames<InterpolationMode, 2> kModeNames = {
    {{InterpolationMode::kWarp, "warp"}, {InterpolationMode::kProfile, "profile"}}};

const char* InterpolationModeName(InterpolationMode mode) { return EnumName(kModeNames, mode); }
std::vector<std::string> InterpolationModeNames() { return EnumNameList(kModeNames); }

Status ParseInterpolationMode(const std::string& name, InterpolationMode* out) {
  return ParseEnum(kModeNames, name, "mode", out);
}

ChainKeys ChainKeysFor(const std::vector<int>& joints, const std::vector<int>& source_of_target) {
  ChainKeys k;
  k.joints = joints;
  for (int j : k.joints) {
    if (source_of_target[j] >= 0) k.source_joints.push_back(source_of_target[j]);
  }
  return k;
}

void AddKey(ChainKeys* keys, int frame, const Eigen::Quaterniond* local_rotations) {
  keys->frames.push_back(frame);
  for (int j : keys->joints) keys->rotations.push_back(local_rotations[j]);
}

void MergeKeys(const std::vector<int>& anchors, const Motion& motion, ChainKeys* keys) {
  if (anchors.empty()) return;
  ChainKeys merged;
  merged.joints = keys->joints;
  merged.source_joints = keys->source_joints;
  const size_t nj = keys->joints.size();
  size_t a = 0, b = 0;
  while (a < anchors.size() || b < keys->frames.size()) {
    const bool take_key = a >= anchors.size() || (b < keys->frames.size() && keys->frames[b] <= anchors[a]);
    if (take_key) {
      if (a < anchors.size() && anchors[a] == keys->frames[b]) ++a;
      merged.frames.push_back(keys->frames[b]);
      merged.rotations.insert(merged.rotations.end(), keys->rotations.begin() + b * nj,
                              keys->rotations.begin() + (b + 1) * nj);
      ++b;
    } else {
      AddKey(&merged, anchors[a], &motion.rotations[static_cast<size_t>(anchors[a]) * motion.num_joints]);
      ++a;
    }
  }
  *keys = std::move(merged);
}

double AngleBetween(const Quaterniond& a, const Quaterniond& b) {
  const Quaterniond d = a.conjugate() * b;
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

Status ComputeProgress(const Motion& source, const std::vector<int>& source_joints, int k0, int k1, double* out) {
  if (k0 < 0 || k1 >= source.num_frames || k0 >= k1) {
    return Status::Invalid("progress period [" + std::to_string(k0) + ", " + std::to_string(k1) +
                           "] is not inside the source clip of " + std::to_string(source.num_frames) + " frames");
  }
  for (int j : source_joints) {
    if (j < 0 || j >= source.num_joints)
      return Status::Invalid("progress joint " + std::to_string(j) + " is not in the source");
  }
  out[0] = 0.0;
  for (int f = k0; f < k1; ++f) {
    double step2 = 0.0;
    for (int j : source_joints) {
      const double a = AngleBetween(source.rotation(f, j), source.rotation(f + 1, j));
      step2 += a * a;
    }
    out[f - k0 + 1] = out[f - k0] + std::sqrt(step2);
  }
  const int n = k1 - k0;
  const double total = out[n];
  for (int i = 0; i <= n; ++i) out[i] = total > 1e-9 ? out[i] / total : static_cast<double>(i) / n;
  out[n] = 1.0;
  return Status::Ok();
}

Status InterpolateChain(const ChainKeys& keys, const Motion& source, InterpolationMode mode, Motion* motion,
                        InterpolateScratch* scratch) {
  const int nk = static_cast<int>(keys.frames.size());
  const int nj = static_cast<int>(keys.joints.size());
  if (nk == 0 || nj == 0) return Status::Ok();
  if (motion->num_frames != source.num_frames)
    return Status::Invalid("target and source motions differ in frame count");
  if (static_cast<int>(keys.rotations.size()) != nk * nj)
    return Status::Invalid("chain keys need frames x joints rotations");
  for (int i = 0; i < nk; ++i) {
    if (keys.frames[i] < 0 || keys.frames[i] >= motion->num_frames || (i > 0 && keys.frames[i] <= keys.frames[i - 1])) {
      return Status::Invalid("chain key frames must be increasing and inside the clip");
    }
  }
  for (int j : keys.joints) {
    if (j < 0 || j >= motion->num_joints)
      return Status::Invalid("chain joint " + std::to_string(j) + " is not in the target");
  }
  const int nt = motion->num_joints;
  auto at = [&](int f, int j) -> Quaterniond& { return motion->rotations[static_cast<size_t>(f) * nt + j]; };

  // The clip's first and last frames are keys too, with the mapped pose (no correction), so
  // the chain leaves the mapped motion only on its way to a constraint and comes back after
  // the last one, with the source's timing, instead of carrying a correction to the ends.
  std::vector<int>& frames = scratch->frames;
  std::vector<Quaterniond>& key_rotations = scratch->key_rotations;
  frames.clear();
  key_rotations.clear();
  auto push_key = [&](int frame, const Quaterniond* rotations) {
    frames.push_back(frame);
    for (int i = 0; i < nj; ++i) key_rotations.push_back(rotations ? rotations[i] : at(frame, keys.joints[i]));
  };
  if (keys.frames.front() > 0) push_key(0, nullptr);
  for (int k = 0; k < nk; ++k) push_key(keys.frames[k], &keys.rotations[static_cast<size_t>(k) * nj]);
  if (keys.frames.back() < motion->num_frames - 1) push_key(motion->num_frames - 1, nullptr);
  const int nkeys = static_cast<int>(frames.size());
  auto key = [&](int k, int i) -> const Quaterniond& { return key_rotations[static_cast<size_t>(k) * nj + i]; };

  // Corrections mapped^-1 * solved at every key, taken before any frame is rewritten.
  scratch->corrections.resize(static_cast<size_t>(nkeys) * nj);
  for (int k = 0; k < nkeys; ++k) {
    for (int i = 0; i < nj; ++i) {
      scratch->corrections[static_cast<size_t>(k) * nj + i] =
          (at(frames[k], keys.joints[i]).conjugate() * key(k, i)).normalized();
    }
  }
  auto corr = [&](int k, int i) -> const Quaterniond& { return scratch->corrections[static_cast<size_t>(k) * nj + i]; };
  // Warp: a span between two keys that both carry no correction stays as it is (a chain
  // re-interpolated after one new key, as clearance does, rewrites only the spans beside it).
  auto uncorrected = [&](int k) {
    for (int i = 0; i < nj; ++i) {
      if (corr(k, i).vec().squaredNorm() > 1e-30) return false;
    }
    return true;
  };
  for (int k = 0; k + 1 < nkeys; ++k) {
    const int k0 = frames[k], k1 = frames[k + 1];
    if (mode == InterpolationMode::kWarp && uncorrected(k) && uncorrected(k + 1)) continue;
    if (k1 - k0 >= 2) {
      scratch->progress.resize(k1 - k0 + 1);
      if (Status st = ComputeProgress(source, keys.source_joints, k0, k1, scratch->progress.data()); !st.ok())
        return st;
      const double* s_hat = scratch->progress.data();
      for (int i = 0; i < nj; ++i) {
        const int j = keys.joints[i];
        if (mode == InterpolationMode::kProfile) {
          const Quaterniond& p0 = key(k, i);
          const Quaterniond p1 = SameHemisphere(key(k + 1, i), p0);
          for (int f = k0 + 1; f < k1; ++f) at(f, j) = p0.slerp(s_hat[f - k0], p1).normalized();
        } else {
          const Quaterniond& d0 = corr(k, i);
          const Quaterniond d1 = SameHemisphere(corr(k + 1, i), d0);
          for (int f = k0 + 1; f < k1; ++f) at(f, j) = (at(f, j) * d0.slerp(s_hat[f - k0], d1)).normalized();
        }
      }
    }
  }
  for (int k = 0; k < nkeys; ++k) {
    for (int i = 0; i < nj; ++i) at(frames[k], keys.joints[i]) = key(k, i);
  }
  // Keep each curve in one hemisphere (the products above may land on -q).
  for (int i = 0; i < nj; ++i) {
    const int j = keys.joints[i];
    for (int f = 1; f < motion->num_frames; ++f) at(f, j) = SameHemisphere(at(f, j), at(f - 1, j));
  }
  return Status::Ok();
}

}  // namespace mimic
