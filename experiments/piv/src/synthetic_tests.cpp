#include "mlfb/piv/synthetic_tests.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "mlfb/piv/synth.hpp"

namespace mlfb::piv {

int window_for(double diameter, double density) {
  const double area = density * M_PI / 4.0 * diameter * diameter / 0.25;
  int n = std::max(32, int(std::ceil(std::sqrt(area) / 16.0)) * 16);
  return n;
}

UniformTestResult uniform_test(double diameter, double density, PeakFit fit, int window, int repeats,
                               std::uint64_t seed, bool mask, int tiles, ThetaMethod theta) {
  UniformTestResult out;
  out.window = window > 0 ? window : window_for(diameter, density);
  double se = 0.0, sac = 0.0;
  long n = 0, total = 0;
  for (int k = 0; k < repeats; ++k) {
    SynthSettings s;
    s.window = out.window;
    s.width = s.height = tiles * out.window;
    s.diameter = diameter;
    s.density = density;
    // Table 2.1: displacements 0..0.5 px in steps of 0.05 px; x and y stepped in different orders.
    s.dx = 0.05 * (k % 11);
    s.dy = 0.05 * ((7 * k + 3) % 11);
    s.seed = seed + std::uint64_t(k);
    const SynthPair p = generate_pair(s);
    PivSettings ps;
    ps.window = out.window;
    ps.overlap = 0.0;
    ps.fit = fit;
    ps.theta = theta;
    ps.dt = 1.0;
    ps.magnification = 1.0;
    ps.mask_background = mask;
    const PivField f = analyse_pair(p.a, p.b, ps);
    for (const WindowResult& w : f.windows) {
      ++total;
      if (!w.valid()) continue;
      ++n;
      se += (w.dx - s.dx) * (w.dx - s.dx) + (w.dy - s.dy) * (w.dy - s.dy);
      sac += 0.5 * (w.sigma_ac_x2 + w.sigma_ac_y2);
    }
  }
  out.rms_error_px = n > 0 ? std::sqrt(se / (2.0 * double(n))) : std::numeric_limits<double>::quiet_NaN();
  out.mean_sigma_ac2 = n > 0 ? sac / double(n) : std::numeric_limits<double>::quiet_NaN();
  out.sigma_ac2_theory = diameter * diameter / 8.0 + 1.0 / 6.0;
  out.valid_fraction = total > 0 ? double(n) / double(total) : 0.0;
  return out;
}

GaussianTestResult gaussian_test(double sx2, double sy2, double diameter, double density, int window,
                                 PeakFit fit, int repeats, std::uint64_t seed, ThetaMethod theta,
                                 int ensemble, int tiles, bool search_area) {
  GaussianTestResult out;
  double mx = 0, my = 0, tx = 0, ty = 0, se = 0;
  long n = 0, total = 0;
  for (int k = 0; k < repeats; ++k) {
    // One ensemble: `ensemble` independent pairs of the same (steady) displacement statistics.
    std::vector<SynthPair> pairs;
    pairs.reserve(std::size_t(ensemble));
    for (int e = 0; e < ensemble; ++e) {
      SynthSettings s;
      s.window = window;
      s.width = s.height = tiles * window;
      s.diameter = diameter;
      s.density = density;
      s.gaussian = true;
      s.sigma_x = std::sqrt(sx2);
      s.sigma_y = std::sqrt(sy2);
      s.dx = 0.05 * (k % 11);
      s.dy = 0.05 * ((3 * k + 5) % 11);
      s.seed = seed + std::uint64_t(k) + 1000u * std::uint64_t(e);
      pairs.push_back(generate_pair(s));
    }
    std::vector<FramePairRef> refs;
    for (const SynthPair& p : pairs) refs.push_back({&p.a, &p.b});
    PivSettings ps;
    ps.window = window;
    ps.overlap = 0.0;
    ps.fit = fit;
    ps.theta = theta;
    ps.dt = 1.0;
    ps.magnification = 1.0;
    ps.search_area = search_area;
    const PivField f = analyse_ensemble(refs, ps);
    for (const WindowResult& w : f.windows) {
      ++total;
      if (!w.valid()) continue;
      // Truth: the pooled sample of all pairs' particles whose frame-A centre lies in the window, variance
      // about the pooled mean (1/n), which is the displacement distribution the summed planes hold.
      const double x0 = w.x - 0.5 * window, y0 = w.y - 0.5 * window;
      double c = 0, sx = 0, sy = 0, sxx = 0, syy = 0;
      for (const SynthPair& p : pairs) {
        const DisplacementStats st = displacement_stats(p, x0, y0, x0 + window, y0 + window);
        const double m = double(st.count);
        c += m;
        sx += m * st.dx;
        sy += m * st.dy;
        sxx += m * (st.var_x + st.dx * st.dx);
        syy += m * (st.var_y + st.dy * st.dy);
      }
      if (c < 2) continue;
      const double var_x = sxx / c - (sx / c) * (sx / c), var_y = syy / c - (sy / c) * (sy / c);
      ++n;
      mx += w.sigma_d_x2;
      my += w.sigma_d_y2;
      tx += var_x;
      ty += var_y;
      const double tt = var_x + var_y;
      if (tt > 0) se += std::pow((w.sigma_d_x2 + w.sigma_d_y2 - tt) / tt, 2);
    }
  }
  if (n > 0) {
    out.sigma_d_x2 = mx / double(n);
    out.sigma_d_y2 = my / double(n);
    out.true_x2 = tx / double(n);
    out.true_y2 = ty / double(n);
    const double tt = out.true_x2 + out.true_y2;
    out.theta_rel_error =
        tt > 0 ? (out.sigma_d_x2 + out.sigma_d_y2 - tt) / tt : std::numeric_limits<double>::quiet_NaN();
    out.rms_rel_error_window = std::sqrt(se / double(n));
  }
  out.valid_fraction = total > 0 ? double(n) / double(total) : 0.0;
  out.windows = int(n);
  return out;
}

}  // namespace mlfb::piv
