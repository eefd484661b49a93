#pragma once
/// The thesis' synthetic tests (2.3.2-2.3.3, Table 2.1) as library functions, used by the verification
/// cases, the tests and the validation tables.
#include <cstdint>

#include "mlfb/piv/correlate.hpp"

namespace mlfb::piv {

/// Uniform displacement test: RMS displacement error over the valid windows of `repeats` pairs whose
/// displacements step through the Table 2.1 range (0..0.5 px in steps of 0.05 px, both axes).
struct UniformTestResult {
  double rms_error_px = 0;      ///< sqrt(mean((dx - dx_true)^2 + (dy - dy_true)^2) / 2) [px]
  double mean_sigma_ac2 = 0;    ///< mean measured autocorrelation variance (both axes) [px^2]
  double sigma_ac2_theory = 0;  ///< d_t^2/8 (eq. 2.10) + 1/6 (pixel integration of both images) [px^2]
  double valid_fraction = 0;    ///< valid / all windows
  int window = 0;               ///< window used [px]
};
/// Runs the uniform test for particle image diameter d [px] and density per window.
UniformTestResult uniform_test(double diameter, double density, PeakFit fit, int window = 0, int repeats = 11,
                               std::uint64_t seed = 1, bool mask = true, int tiles = 6,
                               ThetaMethod theta = ThetaMethod::kConvolution);

/// Gaussian displacement test: measured versus true displacement variances and theta.
struct GaussianTestResult {
  double sigma_d_x2 = 0, sigma_d_y2 = 0;  ///< mean measured over valid windows [px^2]
  double true_x2 = 0, true_y2 = 0;        ///< mean of the per-window sample variances [px^2]
  double theta_rel_error = 0;             ///< (theta_measured - theta_true) / theta_true, theta ~ (x2 + y2)/2
  double rms_rel_error_window = 0;        ///< RMS over windows of the per-window relative theta error
  double valid_fraction = 0;              ///< valid / all windows
  int windows = 0;                        ///< valid windows compared
};
/// Runs the Gaussian test for displacement variances (sx2, sy2) [px^2]: `repeats` analyses, each of
/// `ensemble` pairs (ensemble correlation, analyse_ensemble; 1: single pairs) of tiles x tiles windows.
/// With ensembles the truth is the pooled sample of the pairs' particles in each window.
GaussianTestResult gaussian_test(double sx2, double sy2, double diameter, double density, int window,
                                 PeakFit fit, int repeats = 2, std::uint64_t seed = 1,
                                 ThetaMethod theta = ThetaMethod::kConvolution, int ensemble = 1,
                                 int tiles = 8, bool search_area = false);

/// Window side used for a (diameter, density) pair: the smallest multiple of 16 (>= 32 px) where the
/// particle images cover at most 25% of the window.
int window_for(double diameter, double density);

}  // namespace mlfb::piv
