#include "mimic/rig/curves.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "mimic/base/parallel.h"

namespace mimic {

size_t CurveKeys::total_keys() const {
  size_t n = 0;
  for (const auto& co : rotation_co) n += co.size() / 2;
  for (const auto& co : translation_co) n += co.size() / 2;
  return n;
}

void ReduceLinearKeys(const double* v, int n, double tolerance, std::vector<int>* kept) {
  kept->clear();
  if (n <= 0) return;
  kept->push_back(0);
  bool flat = true;
  for (int i = 1; i < n && flat; ++i) flat = std::abs(v[i] - v[0]) <= tolerance;
  if (flat) return;
  int s = 0;
  while (s < n - 1) {
    // Extend the segment from key s while the straight line to sample e stays within
    // tolerance of every sample between: its slope must lie in the interval all of them allow.
    double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
    int end = s + 1;
    for (int e = s + 1; e < n; ++e) {
      const double d = e - s;
      const double slope = (v[e] - v[s]) / d;
      if (slope < lo || slope > hi) break;
      end = e;
      lo = std::max(lo, (v[e] - tolerance - v[s]) / d);
      hi = std::min(hi, (v[e] + tolerance - v[s]) / d);
      if (lo > hi) break;
    }
    kept->push_back(end);
    s = end;
  }
}

void ReduceLinearKeysKeeping(const double* v, int n, double tolerance, const std::vector<int>& exact,
                             std::vector<int>* kept) {
  if (exact.empty()) {
    ReduceLinearKeys(v, n, tolerance, kept);
    return;
  }
  kept->clear();
  std::vector<int> piece;
  int a = 0;
  for (size_t i = 0; i <= exact.size(); ++i) {
    const int b = i < exact.size() ? exact[i] : n - 1;
    if (b < a) continue;  // a repeated frame, or frame 0 first
    ReduceLinearKeys(v + a, b - a + 1, tolerance, &piece);
    if (piece.back() != b - a) piece.push_back(b - a);  // a flat piece keeps its end too
    for (int k : piece) {
      if (kept->empty() || a + k > kept->back()) kept->push_back(a + k);
    }
    a = b;
  }
}

namespace {

constexpr int kFramesForThreads = 4096;  // shorter clips are keyed on one thread

const std::vector<int>& ExactFrames(const CurveKeySettings& settings, int joint) {
  static const std::vector<int> none;
  return settings.exact_frames.empty() ? none : settings.exact_frames[joint];
}

void AppendCurve(const std::vector<double>& values, double tolerance, const std::vector<int>& exact, double frame_start,
                 std::vector<int>* kept, std::vector<float>* co) {
  ReduceLinearKeysKeeping(values.data(), static_cast<int>(values.size()), tolerance, exact, kept);
  co->resize(2 * kept->size());
  for (size_t i = 0; i < kept->size(); ++i) {
    (*co)[2 * i] = static_cast<float>((*kept)[i] + frame_start);
    (*co)[2 * i + 1] = static_cast<float>(values[(*kept)[i]]);
  }
}

}  // namespace

Status ValidateCurveKeySettings(const Motion& motion, const CurveKeySettings& settings) {
  if (!(settings.rotation_tolerance >= 0.0 && std::isfinite(settings.rotation_tolerance)) ||
      !(settings.translation_tolerance_m >= 0.0 && std::isfinite(settings.translation_tolerance_m))) {
    return Status::Invalid("key tolerances must be >= 0");
  }
  if (!std::isfinite(settings.translation_scale) || !std::isfinite(settings.frame_start)) {
    return Status::Invalid("key translation_scale and frame_start must be finite");
  }
  if (!settings.frame_change.empty() && static_cast<int>(settings.frame_change.size()) != motion.num_joints) {
    return Status::Invalid("key frame_change needs one rotation per joint (or none)");
  }
  const std::vector<std::vector<int>>& exact = settings.exact_frames;
  if (!exact.empty() && static_cast<int>(exact.size()) != motion.num_joints) {
    return Status::Invalid("exact_frames needs one list of frames per joint (or none)");
  }
  for (const std::vector<int>& frames : exact) {
    for (size_t i = 0; i < frames.size(); ++i) {
      if (frames[i] < 0 || frames[i] >= motion.num_frames || (i > 0 && frames[i] <= frames[i - 1])) {
        return Status::Invalid("exact_frames must be increasing frames inside the clip (0-" +
                               std::to_string(motion.num_frames - 1) + ")");
      }
    }
  }
  return Status::Ok();
}

Status MakeCurveKeys(const Motion& motion, const CurveKeySettings& settings, CurveKeys* out) {
  if (Status st = ValidateCurveKeySettings(motion, settings); !st.ok()) return st;
  const int nf = motion.num_frames, nj = motion.num_joints;
  std::vector<double> values(static_cast<size_t>(nf));
  std::vector<int> kept;
  out->rotation_co.assign(static_cast<size_t>(nj) * 4, {});
  const bool change = !settings.frame_change.empty();
  auto changed = [&](int j, const Eigen::Quaterniond& r) {
    return change
               ? Eigen::Quaterniond((settings.frame_change[j] * r * settings.frame_change[j].conjugate()).normalized())
               : r;
  };
  // Joints are independent: on long clips they are split between the cores.
  ParallelRanges(nj, nf >= kFramesForThreads ? 1 : nj, [&](int begin, int end) {
    std::vector<std::vector<double>> q(4, std::vector<double>(static_cast<size_t>(nf)));
    std::vector<int> kept_here;
    for (int j = begin; j < end; ++j) {
      Eigen::Vector4d previous(1.0, 0.0, 0.0, 0.0);
      for (int f = 0; f < nf; ++f) {
        const Eigen::Quaterniond r = changed(j, motion.rotation(f, j));
        Eigen::Vector4d w(r.w(), r.x(), r.y(), r.z());
        if (f > 0 && w.dot(previous) < 0.0) w = -w;
        previous = w;
        for (int c = 0; c < 4; ++c) q[c][f] = w[c];
      }
      for (int c = 0; c < 4; ++c) {
        AppendCurve(q[c], settings.rotation_tolerance, ExactFrames(settings, j), settings.frame_start, &kept_here,
                    &out->rotation_co[j * 4 + c]);
      }
    }
  });
  out->translated_joints.clear();
  for (int j = 0; j < nj; ++j) {
    for (int f = 0; f < nf; ++f) {
      // Not the 1e-17 residue of round trips.
      if (motion.translation(f, j).cwiseAbs().maxCoeff() > 1e-9) {
        out->translated_joints.push_back(j);
        break;
      }
    }
  }
  out->translation_co.assign(out->translated_joints.size() * 3, {});
  const double tolerance = settings.translation_tolerance_m * std::abs(settings.translation_scale);
  for (size_t k = 0; k < out->translated_joints.size(); ++k) {
    const int j = out->translated_joints[k];
    for (int c = 0; c < 3; ++c) {
      for (int f = 0; f < nf; ++f) {
        const Eigen::Vector3d t =
            change ? Eigen::Vector3d(settings.frame_change[j] * motion.translation(f, j)) : motion.translation(f, j);
        values[f] = t[c] * settings.translation_scale;
      }
      AppendCurve(values, tolerance, ExactFrames(settings, j), settings.frame_start, &kept,
                  &out->translation_co[k * 3 + c]);
    }
  }
  return Status::Ok();
}

}  // namespace mimic
