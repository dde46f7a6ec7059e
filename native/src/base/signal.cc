#include "mimic/base/signal.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace mimic {
namespace {

// Point reflection about the clip's end points, repeated for kernels wider than the clip, so
// the extension stays a continuation of the end velocity however short the clip is.
Eigen::Vector3d Extended(const Eigen::Vector3d* x, int n, int i, const Eigen::Vector3d& head,
                         const Eigen::Vector3d& tail) {
  if (i < 0) return 2.0 * head - Extended(x, n, -i, head, tail);
  if (i > n - 1) return 2.0 * tail - Extended(x, n, 2 * (n - 1) - i, head, tail);
  return x[i];
}

// The reflection centre: the end value of a least-squares line through the last `m` samples
// (step +1 from x[0] or -1 from x[n-1]). Reflecting about the raw end sample would mirror its
// noise into a fake velocity at the clip's ends; a line still keeps constant motion exact.
Eigen::Vector3d EndAnchor(const Eigen::Vector3d* x, int n, int m, bool at_tail) {
  m = std::max(2, std::min(m, n));
  Eigen::Vector3d sum_x = Eigen::Vector3d::Zero(), sum_kx = Eigen::Vector3d::Zero();
  double sum_k = 0.0, sum_kk = 0.0;
  for (int k = 0; k < m; ++k) {
    const Eigen::Vector3d& v = at_tail ? x[n - 1 - k] : x[k];
    sum_x += v;
    sum_kx += k * v;
    sum_k += k;
    sum_kk += double(k) * k;
  }
  const double det = m * sum_kk - sum_k * sum_k;
  return (sum_kk * sum_x - sum_k * sum_kx) / det;  // intercept at k = 0
}

}  // namespace

Status MakeGaussianKernels(double sigma_s, double fps, GaussianKernels* out) {
  if (!(std::isfinite(fps) && fps > 0.0)) {
    return Status::Invalid("filter: fps must be a positive number, got " + std::to_string(fps));
  }
  if (!(std::isfinite(sigma_s) && sigma_s > 0.0)) {
    return Status::Invalid("filter: smoothing width sigma must be a positive number of seconds, got " +
                           std::to_string(sigma_s));
  }
  const double s = std::max(sigma_s * fps, kMinSigmaFrames);
  const int r = std::max(1, static_cast<int>(std::ceil(kKernelRadiusSigmas * s)));
  out->sigma_s = sigma_s;
  out->fps = fps;
  out->radius = r;
  const int taps = 2 * r + 1;
  out->g0.assign(taps, 0.0);
  out->g1.assign(taps, 0.0);
  out->g2.assign(taps, 0.0);
  double sum_g = 0.0, sum_k2g = 0.0;
  for (int k = -r; k <= r; ++k) {
    const double g = std::exp(-0.5 * k * k / (s * s));
    out->g0[k + r] = g;
    sum_g += g;
    sum_k2g += double(k) * k * g;
  }
  // Normalising the sampled kernels by their discrete moments (not the continuous ones) makes
  // them exact on low-order polynomials at any sigma, which the end extension relies on.
  double sum_h = 0.0;
  for (int k = -r; k <= r; ++k) {
    const double g = out->g0[k + r];
    out->g1[k + r] = k * g / sum_k2g;
    out->g2[k + r] = (double(k) * k - s * s) * g;
    sum_h += out->g2[k + r];
  }
  double sum_hk2 = 0.0;
  for (int k = -r; k <= r; ++k) {
    out->g2[k + r] -= sum_h / sum_g * out->g0[k + r];
    sum_hk2 += out->g2[k + r] * k * k;
  }
  for (int k = -r; k <= r; ++k) {
    out->g0[k + r] /= sum_g;
    out->g2[k + r] *= 2.0 / sum_hk2;
  }
  return Status::Ok();
}

Status FilterTrajectory(const Eigen::Vector3d* points, int num_frames, const GaussianKernels& kernels,
                        SignalScratch* scratch, FilteredTrajectory* out) {
  if (points == nullptr || num_frames < 2) {
    return Status::Invalid("filter: a trajectory needs at least 2 frames, got " + std::to_string(num_frames));
  }
  if (kernels.radius < 1 || kernels.g0.size() != static_cast<size_t>(2 * kernels.radius + 1) || !(kernels.fps > 0.0)) {
    return Status::Invalid("filter: kernels not built (call MakeGaussianKernels)");
  }
  for (int f = 0; f < num_frames; ++f) {
    if (!points[f].allFinite()) {
      return Status::Invalid("filter: trajectory point at frame " + std::to_string(f) + " is not finite");
    }
  }
  const int r = kernels.radius;
  const int n = num_frames;
  const size_t padded = static_cast<size_t>(n) + 2 * r;
  if (scratch->padded.size() < padded) scratch->padded.resize(padded);
  Eigen::Vector3d* x = scratch->padded.data();
  const Eigen::Vector3d head = EndAnchor(points, n, r + 1, false);
  const Eigen::Vector3d tail = EndAnchor(points, n, r + 1, true);
  for (int i = -r; i < n + r; ++i) x[i + r] = (i >= 0 && i < n) ? points[i] : Extended(points, n, i, head, tail);

  out->position.resize(n);
  out->velocity.resize(n);
  out->acceleration.resize(n);
  out->speed.resize(n);
  out->tangential_acceleration.resize(n);
  const double* g0 = kernels.g0.data();
  const double* g1 = kernels.g1.data();
  const double* g2 = kernels.g2.data();
  const double fps = kernels.fps;
  const double fps2 = fps * fps;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d* w = x + i;  // w[k + r] is frame i + k
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero();
    for (int t = 0; t <= 2 * r; ++t) {
      p += g0[t] * w[t];
      v += g1[t] * w[t];
      a += g2[t] * w[t];
    }
    v *= fps;
    a *= fps2;
    out->position[i] = p;
    out->velocity[i] = v;
    out->acceleration[i] = a;
    const double sp = v.norm();
    out->speed[i] = sp;
    out->tangential_acceleration[i] = sp > 0.0 ? a.dot(v) / sp : 0.0;
  }
  return Status::Ok();
}

}  // namespace mimic
