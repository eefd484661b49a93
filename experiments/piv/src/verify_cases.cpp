// Verification cases of the PIV tool (`mlfb verify piv_*`); tests/piv runs the same cases.
#include <cmath>
#include <limits>

#include "mlfb/core/verify.hpp"
#include "mlfb/piv/correlate.hpp"
#include "mlfb/piv/render.hpp"
#include "mlfb/piv/synth.hpp"
#include "mlfb/piv/synthetic_tests.hpp"

namespace mlfb::piv {
namespace {

// Uniform displacement (thesis 2.3.2, Table 2.1): RMS displacement error below a tolerance. Default
// tolerance 0.05 px is the goal for image diameters 4-12 px at densities >= 20.
VerifyResult run_uniform(const VerifyParams& p) {
  const double d = p.number("diameter", 1.0, 30.0);
  const double dens = p.number("density", 1.0, 200.0);
  const PeakFit fit = parse_peak_fit(p.choice("fit", {"lsq", "3point"}));
  const ThetaMethod theta = parse_theta_method(p.choice("theta", {"conv", "width"}));
  const double tol = p.number("tol_rms_px", 0.0, 1.0);
  const UniformTestResult r = uniform_test(d, dens, fit, int(p.integer("window", 0, 512)), 11,
                                           std::uint64_t(p.integer("seed", 0, 1000000)), true, 6, theta);
  VerifyResult v;
  v.metrics = {{"rms_error_px", r.rms_error_px},
               {"valid_fraction", r.valid_fraction},
               {"window_px", r.window},
               {"sigma_ac2_px2", r.mean_sigma_ac2}};
  v.reference = {{"imposed_displacements", "0..0.5 px in 0.05 px steps (thesis Table 2.1)"},
                 {"tol_rms_px", tol},
                 {"min_valid_fraction", 0.9}};
  v.passed = r.rms_error_px < tol && r.valid_fraction >= 0.9;
  return v;
}

// Gaussian displacement (thesis 2.3.3, Figure 2.9): relative error of theta against the particles'
// own per-window displacement variances.
VerifyResult run_gaussian(const VerifyParams& p) {
  const double sx2 = p.number("sigma_x2", 0.0, 40.0), sy2 = p.number("sigma_y2", 0.0, 40.0);
  const double d = p.number("diameter", 1.0, 30.0), dens = p.number("density", 1.0, 200.0);
  const int window = int(p.integer("window", 16, 512));
  const double tol = p.number("tol_rel", 0.0, 10.0);
  const PeakFit fit = parse_peak_fit(p.choice("fit", {"lsq", "3point"}));
  const ThetaMethod theta = parse_theta_method(p.choice("theta", {"conv", "width"}));
  const int ensemble = int(p.integer("ensemble", 1, 64));
  const GaussianTestResult r = gaussian_test(sx2, sy2, d, dens, window, fit, int(p.integer("repeats", 1, 20)),
                                             std::uint64_t(p.integer("seed", 0, 1000000)), theta, ensemble,
                                             int(p.integer("tiles", 2, 16)));
  VerifyResult v;
  v.metrics = {{"sigma_d_x2_px2", r.sigma_d_x2},       {"sigma_d_y2_px2", r.sigma_d_y2},
               {"theta_rel_error", r.theta_rel_error}, {"rms_rel_error_per_window", r.rms_rel_error_window},
               {"valid_fraction", r.valid_fraction},   {"windows", r.windows}};
  const double min_valid = p.number("min_valid", 0.0, 1.0);
  v.reference = {{"true_sigma_x2_px2", r.true_x2},
                 {"true_sigma_y2_px2", r.true_y2},
                 {"tol_rel", tol},
                 {"min_valid_fraction", min_valid}};
  v.passed = std::abs(r.theta_rel_error) < tol && r.valid_fraction >= min_valid;
  return v;
}

// Autocorrelation width versus d_t = 2 sqrt(2) sigma_ac (eq. 2.10) for pixel-integrated images: a
// Gaussian image of sigma_p integrated over unit pixels has variance sigma_p^2 + 1/12 per axis, so its
// autocorrelation has sigma_ac^2 = 2 sigma_p^2 + 1/6 = d_t^2/8 + 1/6. Sparse images, where particle
// images rarely neighbour each other.
VerifyResult run_autocorr(const VerifyParams& p) {
  const double d = p.number("diameter", 1.0, 30.0);
  const double dens = p.number("density", 0.5, 200.0);
  const double tol = p.number("tol_rel", 0.0, 1.0);
  const UniformTestResult r =
      uniform_test(d, dens, PeakFit::kLeastSquares, int(p.integer("window", 0, 512)), 3);
  VerifyResult v;
  const double rel = r.mean_sigma_ac2 / r.sigma_ac2_theory - 1.0;
  v.metrics = {{"sigma_ac2_px2", r.mean_sigma_ac2}, {"relative_deviation", rel}, {"window_px", r.window}};
  v.reference = {{"sigma_ac2_theory_px2", r.sigma_ac2_theory},
                 {"formula", "d_t^2/8 + 1/6 (eq. 2.10 + pixels)"},
                 {"tol_rel", tol}};
  v.passed = std::abs(rel) < tol;
  return v;
}

// Inhomogeneous windows (thesis 2.4.4): a window half filled with particles gives the same sigma_cc as
// full windows of the same image with the background correction, and not without it.
VerifyResult run_inhomogeneous(const VerifyParams& p) {
  const double tol = p.number("tol_rel", 0.0, 1.0);
  const int n = int(p.integer("window", 32, 256));
  SynthSettings s;
  s.window = n;
  s.width = 6 * n;
  s.height = 6 * n;
  s.diameter = p.number("diameter", 2.0, 20.0);
  s.density = p.number("density", 5.0, 100.0);
  s.dx = 0.3;
  s.dy = 0.2;
  s.seed = std::uint64_t(p.integer("seed", 0, 1000000));
  SynthPair pair = generate_pair(s);
  // Empty the right half of the image in both frames: windows straddling x = 3n are half filled.
  const int cut = 3 * n;
  for (Image* im : {&pair.a, &pair.b})
    for (int y = 0; y < im->height; ++y)
      for (int x = cut; x < im->width; ++x) im->at(x, y) = 0.f;
  // Particles straddling the cut were clipped; the images are otherwise untouched.
  auto measure = [&](bool mask) {
    PivSettings ps;
    ps.window = n;
    ps.overlap = 0.5;
    ps.dt = 1.0;
    ps.magnification = 1.0;
    ps.mask_background = mask;
    const PivField f = analyse_pair(pair.a, pair.b, ps);
    double full = 0, half = 0;
    int nf = 0, nh = 0;
    for (const WindowResult& w : f.windows) {
      if ((w.flags & (kFlagFitFailed | kFlagEmpty)) != 0) continue;
      const double x0 = w.x - 0.5 * n + 0.5, x1 = x0 + n;
      const double sc = 0.5 * (w.sigma_cc_x2 + w.sigma_cc_y2);
      if (x1 <= cut - 2 * s.diameter) {
        full += sc;
        ++nf;
      } else if (std::abs(x0 + 0.5 * n - cut) < 1.0) {
        half += sc;
        ++nh;
      }
    }
    return std::pair<double, double>{nf ? full / nf : std::numeric_limits<double>::quiet_NaN(),
                                     nh ? half / nh : std::numeric_limits<double>::quiet_NaN()};
  };
  const auto [full_c, half_c] = measure(true);
  const auto [full_u, half_u] = measure(false);
  const double dev_c = std::sqrt(half_c / full_c) - 1.0, dev_u = std::sqrt(half_u / full_u) - 1.0;
  VerifyResult v;
  v.metrics = {{"sigma_cc_full_px", std::sqrt(full_c)},
               {"sigma_cc_half_px", std::sqrt(half_c)},
               {"relative_deviation_corrected", dev_c},
               {"sigma_cc_full_uncorrected_px", std::sqrt(full_u)},
               {"sigma_cc_half_uncorrected_px", std::sqrt(half_u)},
               {"relative_deviation_uncorrected", dev_u}};
  v.reference = {{"tol_rel", tol}, {"expect", "corrected within tol, uncorrected outside tol"}};
  v.passed = std::abs(dev_c) < tol && std::abs(dev_u) > tol;
  return v;
}

// FFT correlation (zero-padded, FFTW) equals the direct sum of eq. 2.3 with eq. 2.5.
VerifyResult run_fft_direct(const VerifyParams& p) {
  const int n = int(p.integer("window", 8, 64));
  SynthSettings s;
  s.window = n;
  s.width = s.height = n;
  s.diameter = 3.0;
  s.density = 10.0;
  s.dx = 1.3;
  s.dy = -0.7;
  s.seed = 3;
  const SynthPair pair = generate_pair(s);
  std::vector<double> a(std::size_t(n) * n), b(std::size_t(n) * n);
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ma += double(pair.a.pixels[i]);
    mb += double(pair.b.pixels[i]);
  }
  ma /= double(a.size());
  mb /= double(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    a[i] = double(pair.a.pixels[i]) - ma;
    b[i] = double(pair.b.pixels[i]) - mb;
  }
  const Correlator c(n, true);
  auto ws = c.workspace();
  Correlator::Planes fft, direct;
  c.correlate(*ws, a, b, nullptr, nullptr, true, 0.25, fft);
  correlate_direct(a, b, n, true, 0.25, direct);
  double maxdiff = 0, maxval = 0;
  for (std::size_t i = 0; i < fft.cross.size(); ++i) {
    maxdiff = std::max(
        {maxdiff, std::abs(fft.cross[i] - direct.cross[i]), std::abs(fft.auto_a[i] - direct.auto_a[i])});
    maxval = std::max(maxval, std::abs(direct.cross[i]));
  }
  VerifyResult v;
  v.metrics = {{"max_relative_difference", maxdiff / maxval}};
  v.reference = {{"direct_sum", "eq. 2.3 with F_I of eq. 2.5"}, {"tol", 1e-10}};
  v.passed = maxdiff / maxval < 1e-10;
  return v;
}

// Rendered bed snapshot: PIV against the particles' own per-window mean displacement and theta.
VerifyResult run_render(const VerifyParams& p) {
  TestBedSettings tb;
  tb.seed = std::uint64_t(p.integer("seed", 0, 1000000));
  const ParticleSnapshot snap = make_test_bed(tb);
  RenderSettings rs;
  rs.window = int(p.integer("window", 32, 256));
  rs.overlap = 0.5;
  rs.image_diameter = p.number("image_diameter", 0.2, 2.0);
  const RenderedPair rp = render_snapshot(snap, rs);
  PivSettings ps;
  ps.window = rs.window;
  ps.overlap = rs.overlap;
  ps.dt = rs.dt;
  ps.magnification = rs.magnification;
  ps.particle_mass = rp.mass;
  ps.theta = parse_theta_method(p.choice("theta", {"conv", "width"}));
  const PivField f = analyse_pair(rp.a, rp.b, ps);
  double se = 0, tb_sum = 0, tp_sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < f.windows.size(); ++k) {
    const WindowResult& w = f.windows[k];
    const WindowTruth& t = rp.truth[k];
    if (!w.valid() || t.count < 5) continue;
    ++n;
    se += (w.dx - t.dx) * (w.dx - t.dx) + (w.dy - t.dy) * (w.dy - t.dy);
    tb_sum += t.theta;
    tp_sum += w.theta;
  }
  const double rms = n ? std::sqrt(se / (2.0 * n)) : std::numeric_limits<double>::quiet_NaN();
  const double bias = tb_sum > 0 ? tp_sum / tb_sum - 1.0 : std::numeric_limits<double>::quiet_NaN();
  const double tol_d = p.number("tol_rms_px", 0.0, 5.0), tol_t = p.number("tol_theta_rel", 0.0, 5.0);
  VerifyResult v;
  v.metrics = {{"windows", n},
               {"valid_fraction", double(n) / double(f.windows.size())},
               {"rms_displacement_error_px", rms},
               {"mean_theta_piv", n ? tp_sum / n : 0.0},
               {"mean_theta_particles", n ? tb_sum / n : 0.0},
               {"theta_relative_bias", bias}};
  v.reference = {{"truth", "particles' own weighted per-window statistics"},
                 {"tol_rms_px", tol_d},
                 {"tol_theta_rel", tol_t}};
  v.passed = n > 0 && rms < tol_d && std::abs(bias) < tol_t;
  return v;
}

const VerifyRegistrar kUniform{
    "piv_uniform",
    VerifyCase{"PIV uniform displacement: RMS error vs imposed displacement (thesis 2.3.2, Table 2.1)",
               {{"diameter", "6", "particle image diameter d_t [px]"},
                {"density", "20", "particles per window"},
                {"window", "0", "window [px] (0: smallest with <= 25% image coverage)"},
                {"fit", "lsq", "peak fit: lsq or 3point"},
                {"theta", "conv", "conv: displacement from the convolution fit; width: from the peak fit"},
                {"seed", "1", "random seed"},
                {"tol_rms_px", "0.05", "pass if the RMS error is below [px]"}},
               run_uniform}};
const VerifyRegistrar kGaussian{
    "piv_gaussian",
    VerifyCase{"PIV Gaussian displacement: theta vs the particles' displacement variance (thesis 2.3.3)",
               {{"sigma_x2", "2", "x displacement variance [px^2]"},
                {"sigma_y2", "0.5", "y displacement variance [px^2]"},
                {"diameter", "4", "particle image diameter [px]"},
                {"density", "20", "particles per window"},
                {"window", "64", "window [px]"},
                {"fit", "lsq", "peak fit"},
                {"theta", "conv", "displacement variance: conv (convolution fit) or width (eqs. 2.12-2.13)"},
                {"repeats", "2", "analyses (each of `ensemble` pairs)"},
                {"ensemble", "1", "pairs per analysis, correlation planes summed (1: single pairs)"},
                {"tiles", "8", "windows per image side"},
                {"seed", "1", "random seed"},
                {"tol_rel", "0.15", "pass if |relative theta error| is below"},
                {"min_valid", "0.8", "pass only if at least this fraction of windows is valid"}},
               run_gaussian}};
const VerifyRegistrar kAutocorr{
    "piv_autocorr",
    VerifyCase{"PIV autocorrelation width vs d_t = 2 sqrt(2) sigma_ac (eq. 2.10) with pixel integration",
               {{"diameter", "6", "particle image diameter [px]"},
                {"density", "5", "particles per window (sparse)"},
                {"window", "64", "window [px]"},
                {"tol_rel", "0.05", "pass if |sigma_ac^2 / theory - 1| is below"}},
               run_autocorr}};
const VerifyRegistrar kInhomogeneous{
    "piv_inhomogeneous",
    VerifyCase{
        "PIV half-filled window: sigma_cc equals full windows with the background correction (thesis 2.4.4)",
        {{"window", "64", "window [px]"},
         {"diameter", "6", "particle image diameter [px]"},
         {"density", "60", "particles per (full) window (dense: coverage 0.26)"},
         {"seed", "5", "random seed"},
         {"tol_rel", "0.05", "corrected within, uncorrected outside this relative deviation"}},
        run_inhomogeneous}};
const VerifyRegistrar kFftDirect{
    "piv_fft_direct",
    VerifyCase{"PIV FFT correlation (50% zero-padding) equals the direct sum of eq. 2.3 / eq. 2.5",
               {{"window", "16", "window [px]"}},
               run_fft_direct}};
const VerifyRegistrar kRender{
    "piv_render",
    VerifyCase{"PIV on a rendered bed snapshot against the particles' own displacement and theta",
               {{"window", "64", "window [px]"},
                {"image_diameter", "0.6", "particle image diameter / particle diameter"},
                {"seed", "7", "random seed of the test bed"},
                {"theta", "conv", "displacement variance: conv or width"},
                {"tol_rms_px", "0.3", "pass if the RMS displacement error is below [px]"},
                {"tol_theta_rel", "0.5", "pass if |mean theta bias| is below"}},
               run_render}};

}  // namespace
}  // namespace mlfb::piv
