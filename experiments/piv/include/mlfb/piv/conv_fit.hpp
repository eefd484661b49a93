#pragma once
/// Displacement covariance from the whole cross-correlation peak: least-squares fit of the
/// cross-correlation plane with the measured autocorrelation convolved with an anisotropic Gaussian.
///
/// For particles whose displacements d are independent of their positions and of each other, the
/// expected cross-correlation of a window pair is the expected autocorrelation convolved with the
/// displacement probability density: E[R_cc] = E[R_aa] * p_d (both the self term of each particle and
/// the pair terms between different particles, including the exclusion hole of non-overlapping images).
/// The thesis' estimator sigma_d^2 = sigma_cc^2 - sigma_ac^2 (eqs. 2.12-2.13) follows from this only when
/// both peaks are Gaussian; this fit uses the measured R_aa as it is, so it needs no Gaussian
/// particle images and no isolated particles. Model (p_d Gaussian with mean mu and covariance S):
///   R_cc(s) ~ a [R_aa * G_S](s - mu) + b,
/// evaluated with FFTs: the transform of G_S(. - mu) is exp(-2 pi^2 k^T S k - 2 pi i k.mu) (k in
/// cycles per pixel), and the derivatives with respect to mu and S multiply it by -2 pi i k and
/// -2 pi^2 k k^T (the heat-equation identity dG/dS = 1/2 grad grad G). Parameters (a, mu, S) by
/// Levenberg-Marquardt on the usable points of a disc around the peak.
#include <cstdint>
#include <memory>
#include <vector>

namespace mlfb::piv {

/// Result of a convolution fit.
struct ConvFitResult {
  bool ok = false;                   ///< converged to a finite covariance inside the bounds
  double xc = 0, yc = 0;             ///< fitted mean displacement mu [px]
  double sx2 = 0, sy2 = 0, sxy = 0;  ///< fitted displacement covariance S [px^2]
  double amplitude = 0;              ///< fitted a (fraction of the autocorrelation found paired)
  double offset = 0;                 ///< fitted constant b (mean-subtraction and pair-loss mismatch)
  int points = 0;                    ///< correlation values in the fit
  int evaluations = 0;               ///< model evaluations
  double radius = 0;                 ///< radius of the fit disc [px]
};

/// Initial values of a convolution fit (normally the 3-point / least-squares peak fit).
struct ConvFitStart {
  double xc = 0, yc = 0;          ///< peak location [px]
  double sx2 = 0, sy2 = 0;        ///< first guess of the displacement variance [px^2]
  double sac_x2 = 1, sac_y2 = 1;  ///< autocorrelation peak variance [px^2] (sets the disc radii)
};

/// FFT convolution fitter for correlation planes of half-width `half` (shifts -half..half). The FFTW
/// plans are created in the constructor (not thread safe); fit() may run concurrently with one
/// Workspace per thread.
class ConvolutionFit {
 public:
  /// Plans for planes of (2 half + 1)^2 values.
  explicit ConvolutionFit(int half);
  ~ConvolutionFit();
  ConvolutionFit(const ConvolutionFit&) = delete;
  ConvolutionFit& operator=(const ConvolutionFit&) = delete;

  /// Buffers of one thread.
  class Workspace;
  /// Frees a workspace.
  struct WorkspaceDeleter {
    void operator()(Workspace* w) const;  ///< deletes w
  };
  /// An owned workspace.
  using WorkspacePtr = std::unique_ptr<Workspace, WorkspaceDeleter>;
  /// A new per-thread workspace.
  WorkspacePtr workspace() const;

  /// Fits `cross` (usable where usable_cross != 0) with the autocorrelation `auto_plane` (usable where
  /// usable_auto != 0) convolved with a Gaussian; planes indexed like Correlator::Planes.
  ConvFitResult fit(Workspace& ws, const std::vector<double>& cross,
                    const std::vector<std::uint8_t>& usable_cross, const std::vector<double>& auto_plane,
                    const std::vector<std::uint8_t>& usable_auto, const ConvFitStart& start) const;

  /// Half-width of the planes.
  int half() const { return h_; }
  /// FFT size [px].
  int padded() const { return p_; }

 private:
  int h_, p_;
  void* plan_forward_;
  void* plan_backward_;
};

}  // namespace mlfb::piv
