// Gaussian smoothing and derivative-of-Gaussian differentiation of 3D trajectories
// (paper §3.1: the Marr-Hildreth analogy; docs/spec.md §3.2).
//
// A trajectory is one point per frame at a fixed frame rate, in any one space (world for
// sensors, unit vectors for lines of sight). Filters are sampled Gaussians of width sigma given
// in SECONDS, so the same setting means the same thing at 30, 60 or 120 Hz.
//
// Clip ends: the trajectory is extended past each end by point reflection (x[-k] = 2 a - x[k])
// about the end value `a` of a least-squares line through the last kernel-radius samples (not
// the raw end sample, whose noise would be mirrored into a fake end velocity). That extension
// continues a constant velocity exactly, so a clip that
// starts or ends in steady motion (or at rest) is smoothed and differentiated without the
// "everything slows down at the edges" bias of zero or clamp padding, and without truncated
// kernels whose derivative weights no longer sum correctly.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "mimic/base/status.h"

namespace mimic {

// Sampled kernels for one (sigma, fps). Build once per clip rate; read-only afterwards.
struct GaussianKernels {
  double sigma_s = 0.0;  // seconds
  double fps = 0.0;      // frames per second
  int radius = 0;        // taps each side: ceil(kRadiusSigmas * sigma in frames), >= 1
  // Correlation weights, index k + radius for offset k in [-radius, radius], per FRAME units:
  //   smooth[i] = sum_k g0[k] x[i+k]; d/dframe = sum_k g1[k] x[i+k]; d2/dframe2 likewise g2.
  // g0 sums to 1; g1 is exact on linear signals; g2 sums to 0 and is exact on quadratics.
  std::vector<double> g0, g1, g2;
};

// Kernel half-width in sigmas: 4 keeps the cut-off tail below 1e-4 of the peak.
constexpr double kKernelRadiusSigmas = 4.0;
// Narrowest useful sigma, in frames: below this the sampled Gaussian is a spike and its
// derivative a plain finite difference.
constexpr double kMinSigmaFrames = 0.5;

// sigma_s > 0 and fps > 0 (finite). A sigma narrower than kMinSigmaFrames frames is widened to
// it (not refused: a very fine setting at a low frame rate just means "no smoothing").
Status MakeGaussianKernels(double sigma_s, double fps, GaussianKernels* out);

// Caller-owned scratch: grows to the longest clip seen, then never allocates again.
struct SignalScratch {
  std::vector<Eigen::Vector3d> padded;
};

// Outputs of FilterTrajectory, each one value per frame. Storage is reused when sized.
struct FilteredTrajectory {
  std::vector<Eigen::Vector3d> position;      // smoothed, same space and units as the input
  std::vector<Eigen::Vector3d> velocity;      // units per second
  std::vector<Eigen::Vector3d> acceleration;  // units per second^2
  std::vector<double> speed;                  // |velocity|, units per second
  // Acceleration along the motion, a . v / |v| = d|v|/dt (units/s^2): its zero-crossings are
  // the speed extrema (starting, stopping, reversing). 0 where |v| is 0.
  std::vector<double> tangential_acceleration;
};

// Smooths and differentiates `num_frames` points. Refuses num_frames < 2, a null input and
// non-finite points (the message names the frame). `out` vectors are resized (no reallocation
// when already large enough); `scratch` is grown once.
Status FilterTrajectory(const Eigen::Vector3d* points, int num_frames, const GaussianKernels& kernels,
                        SignalScratch* scratch, FilteredTrajectory* out);

}  // namespace mimic
