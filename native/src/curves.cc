#include "mimic/curves.h"

#include <cmath>

namespace mimic {
namespace {

// Flags component rows of `values` (rows of num_frames floats) whose doubles never move.
template <typename Get>
void FlagConstant(int rows, int frames, Get get, std::vector<uint8_t>* out) {
  out->assign(static_cast<size_t>(rows), 1);
  for (int r = 0; r < rows; ++r) {
    const double first = get(r, 0);
    for (int f = 1; f < frames; ++f) {
      if (std::abs(get(r, f) - first) > CurveChannels::kConstantTolerance) {
        (*out)[r] = 0;
        break;
      }
    }
  }
}

}  // namespace

void MakeCurveChannels(const Motion& motion, double translation_scale, CurveChannels* out) {
  const int nf = motion.num_frames, nj = motion.num_joints;
  out->num_frames = nf;
  out->num_joints = nj;
  out->rotations.resize(static_cast<size_t>(nj) * 4 * nf);
  // Sign-continuous quaternions, one joint at a time (w, x, y, z rows of nf frames).
  std::vector<double> q(static_cast<size_t>(4) * nf);
  std::vector<uint8_t> constant;
  out->rotation_constant.assign(static_cast<size_t>(nj) * 4, 1);
  for (int j = 0; j < nj; ++j) {
    Eigen::Vector4d previous(1.0, 0.0, 0.0, 0.0);
    for (int f = 0; f < nf; ++f) {
      const Eigen::Quaterniond& r = motion.rotation(f, j);
      Eigen::Vector4d v(r.w(), r.x(), r.y(), r.z());
      if (f > 0 && v.dot(previous) < 0.0) v = -v;
      previous = v;
      for (int c = 0; c < 4; ++c) q[static_cast<size_t>(c) * nf + f] = v[c];
    }
    FlagConstant(4, nf, [&](int c, int f) { return q[static_cast<size_t>(c) * nf + f]; }, &constant);
    for (int c = 0; c < 4; ++c) {
      out->rotation_constant[static_cast<size_t>(j) * 4 + c] = constant[c];
      float* row = &out->rotations[(static_cast<size_t>(j) * 4 + c) * nf];
      for (int f = 0; f < nf; ++f) row[f] = static_cast<float>(q[static_cast<size_t>(c) * nf + f]);
    }
  }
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
  const int nt = static_cast<int>(out->translated_joints.size());
  out->translations.resize(static_cast<size_t>(nt) * 3 * nf);
  out->translation_constant.assign(static_cast<size_t>(nt) * 3, 1);
  for (int k = 0; k < nt; ++k) {
    const int j = out->translated_joints[k];
    FlagConstant(3, nf, [&](int c, int f) { return motion.translation(f, j)[c] * translation_scale; }, &constant);
    for (int c = 0; c < 3; ++c) {
      out->translation_constant[static_cast<size_t>(k) * 3 + c] = constant[c];
      float* row = &out->translations[(static_cast<size_t>(k) * 3 + c) * nf];
      for (int f = 0; f < nf; ++f) row[f] = static_cast<float>(motion.translation(f, j)[c] * translation_scale);
    }
  }
}

}  // namespace mimic
