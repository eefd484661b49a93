// The registered piv_* verification cases, run with their default parameters (the same as
// `mlfb verify CASE`); each compares with an independent reference and a stated tolerance.
#include <gtest/gtest.h>

#include <cmath>

#include "mlfb/core/verify.hpp"

namespace {

void expect_pass(const std::string& name, const std::map<std::string, std::string>& args = {}) {
  const mlfb::Json r = mlfb::run_verify_case(name, args);
  EXPECT_TRUE(r["passed"].get<bool>()) << r.dump(2);
}

}  // namespace

TEST(PivVerify, FftEqualsDirect) {
  expect_pass("piv_fft_direct");
}
TEST(PivVerify, UniformLeastSquares) {
  expect_pass("piv_uniform");
}
TEST(PivVerify, UniformThreePointSmallImages) {
  expect_pass("piv_uniform", {{"diameter", "3"}, {"fit", "3point"}});
}
TEST(PivVerify, Autocorrelation) {
  expect_pass("piv_autocorr");
}
TEST(PivVerify, InhomogeneousWindow) {
  expect_pass("piv_inhomogeneous");
}
TEST(PivVerify, GaussianTheta) {
  expect_pass("piv_gaussian");
}
// Dense images (d_t 6 px, 50 per 64 px window, coverage 35%): the exclusion hole of non-overlapping
// images biases the width method (eqs. 2.12-2.13) by about -60%; the convolution fit uses the measured
// autocorrelation with its hole (measured +4.6%). Tolerance 15% (piv_gaussian's default): 128 windows with
// a per-window RMS error of ~25% give a standard error of ~2.5%, and the residual bias over the
// small-variance part of the synthetic grid is +4..+9% (docs/piv.md).
TEST(PivVerify, GaussianThetaDenseConvolution) {
  expect_pass("piv_gaussian", {{"sigma_x2", "1"}, {"sigma_y2", "1"}, {"diameter", "6"}, {"density", "50"}});
}
TEST(PivVerify, GaussianThetaDenseWidthMethodFails) {
  const mlfb::Json r = mlfb::run_verify_case(
      "piv_gaussian",
      {{"sigma_x2", "1"}, {"sigma_y2", "1"}, {"diameter", "6"}, {"density", "50"}, {"theta", "width"}});
  EXPECT_LT(r["metrics"]["theta_rel_error"].get<double>(), -0.3) << r.dump(2);
}
// Sparse, anisotropic and wide in one direction (Figure 2.9's band): the width method is off by more than
// 10% there (measured +74%), the convolution fit within the tolerance (measured +1.8%). Wide peaks have low
// peak ratios: 50% valid windows required.
TEST(PivVerify, GaussianThetaAnisotropic) {
  expect_pass("piv_gaussian", {{"sigma_x2", "10"}, {"sigma_y2", "0.5"}, {"min_valid", "0.5"}});
  const mlfb::Json w = mlfb::run_verify_case(
      "piv_gaussian", {{"sigma_x2", "10"}, {"sigma_y2", "0.5"}, {"min_valid", "0.5"}, {"theta", "width"}});
  EXPECT_GT(std::abs(w["metrics"]["theta_rel_error"].get<double>()), 0.1) << w.dump(2);
}
// Ensemble correlation (16 pairs, planes summed per window) removes the finite-sample bias of single
// pairs (same settings, one pair: +8.2%, docs/piv.md) and the noise of wide distributions. Measured (seed
// 1, 64 windows): sparse (0.5, 0.5) px^2 +0.2% (per-window RMS 4.6%, standard error 0.6%), dense +-0.2%
// (4.4%), sparse (2, 10) px^2 -0.6% (57 windows, RMS 11.7%, standard error 1.5%). Tolerance 4% (5% for
// the wide case): the goal's 10% less room for 2-3 standard errors, and tight enough to fail on the
// single-pair bias.
TEST(PivVerify, GaussianThetaEnsembleSmallVariance) {
  expect_pass("piv_gaussian", {{"sigma_x2", "0.5"},
                               {"sigma_y2", "0.5"},
                               {"ensemble", "16"},
                               {"repeats", "1"},
                               {"tol_rel", "0.04"},
                               {"min_valid", "0.9"}});
}
TEST(PivVerify, GaussianThetaEnsembleDense) {
  expect_pass("piv_gaussian", {{"sigma_x2", "0.5"},
                               {"sigma_y2", "0.5"},
                               {"diameter", "6"},
                               {"density", "50"},
                               {"ensemble", "16"},
                               {"repeats", "1"},
                               {"tol_rel", "0.04"},
                               {"min_valid", "0.9"}});
}
TEST(PivVerify, GaussianThetaEnsembleWideAnisotropic) {
  expect_pass("piv_gaussian", {{"sigma_x2", "2"},
                               {"sigma_y2", "10"},
                               {"ensemble", "16"},
                               {"repeats", "1"},
                               {"tol_rel", "0.05"},
                               {"min_valid", "0.8"}});
}
TEST(PivVerify, RenderedBed) {
  expect_pass("piv_render");
}

// The 3-point fit is worse than least squares for large particle images (thesis Figure 2.7): at 12 px the
// 3-point RMS error exceeds the least-squares tolerance of 0.05 px.
TEST(PivVerify, ThreePointFailsForLargeImages) {
  // Displacements from the peak fits themselves (theta width), not from the convolution fit.
  const mlfb::Json r =
      mlfb::run_verify_case("piv_uniform", {{"diameter", "12"}, {"fit", "3point"}, {"theta", "width"}});
  const mlfb::Json l =
      mlfb::run_verify_case("piv_uniform", {{"diameter", "12"}, {"fit", "lsq"}, {"theta", "width"}});
  EXPECT_GT(r["metrics"]["rms_error_px"].get<double>(), l["metrics"]["rms_error_px"].get<double>());
}
