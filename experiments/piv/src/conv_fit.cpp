#include "mlfb/piv/conv_fit.hpp"

#include <fftw3.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <mutex>

#include "mlfb/core/error.hpp"

namespace mlfb::piv {

namespace {

constexpr double kPi = 3.14159265358979323846;
// Radius of the fit disc in standard deviations of the modelled cross peak. Measured on the synthetic
// grid (docs/piv.md): 2 beats 3 for wide, sparse peaks (a wider disc takes in more random-pair blobs, which
// are positive and widen the fit), and makes no difference for dense images.
constexpr double kDiscRadius = 2.0;
constexpr int kParams = 7;  // a, mu_x, mu_y, S_xx, S_yy, S_xy, b

std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}

}  // namespace

class ConvolutionFit::Workspace {
 public:
  explicit Workspace(int p)
      : p_size(p),
        nc(std::size_t(p) * std::size_t(p / 2 + 1)),
        real(fftw_alloc_real(std::size_t(p) * std::size_t(p))),
        spec(fftw_alloc_complex(nc)),
        tmp(fftw_alloc_complex(nc)),
        gauss(fftw_alloc_complex(nc)) {}
  ~Workspace() {
    fftw_free(real);
    fftw_free(spec);
    fftw_free(tmp);
    fftw_free(gauss);
  }
  Workspace(const Workspace&) = delete;
  Workspace& operator=(const Workspace&) = delete;

  int p_size;
  std::size_t nc;
  double* real;
  fftw_complex *spec, *tmp, *gauss;
};

void ConvolutionFit::WorkspaceDeleter::operator()(Workspace* w) const {
  delete w;
}

ConvolutionFit::WorkspacePtr ConvolutionFit::workspace() const {
  return WorkspacePtr(new Workspace(p_));
}

// The FFT size 4 half (twice the plane) keeps the periodic images of the convolved autocorrelation
// (support: the autocorrelation disc plus a few displacement standard deviations) away from the fit
// points, which lie within `half` of the peak.
ConvolutionFit::ConvolutionFit(int half) : h_(half), p_(4 * std::max(half, 2)) {
  MLFB_CHECK(half >= 2, "convolution fit: plane half-width {} too small", half);
  std::lock_guard<std::mutex> lock(planner_mutex());
  Workspace ws(p_);
  plan_forward_ = fftw_plan_dft_r2c_2d(p_, p_, ws.real, ws.spec, FFTW_MEASURE);
  plan_backward_ = fftw_plan_dft_c2r_2d(p_, p_, ws.tmp, ws.real, FFTW_MEASURE);
  MLFB_CHECK(plan_forward_ && plan_backward_, "convolution fit: FFTW planning failed for {} px", p_);
}

ConvolutionFit::~ConvolutionFit() {
  std::lock_guard<std::mutex> lock(planner_mutex());
  fftw_destroy_plan(static_cast<fftw_plan>(plan_forward_));
  fftw_destroy_plan(static_cast<fftw_plan>(plan_backward_));
}

ConvFitResult ConvolutionFit::fit(Workspace& ws, const std::vector<double>& cross,
                                  const std::vector<std::uint8_t>& usable_cross,
                                  const std::vector<double>& auto_plane,
                                  const std::vector<std::uint8_t>& usable_auto,
                                  const ConvFitStart& st) const {
  ConvFitResult res;
  const int h = h_, w = 2 * h + 1, p = p_, pc = p / 2 + 1;
  const auto fwd = static_cast<fftw_plan>(plan_forward_);
  const auto bwd = static_cast<fftw_plan>(plan_backward_);
  auto idx = [w, h](int sx, int sy) { return std::size_t(sy + h) * std::size_t(w) + std::size_t(sx + h); };
  auto wrap = [p](int s) { return std::size_t((s % p + p) % p); };
  const double sac_x2 = std::max(st.sac_x2, 0.05), sac_y2 = std::max(st.sac_y2, 0.05);

  // Autocorrelation on a disc of radius 6 sigma_ac around zero shift (self peak and the exclusion hole of
  // non-overlapping images, ~d_t + 2 sigma_ac = 4.8 sigma_ac; beyond it E[R_aa] = 0 and only noise would
  // enter the model), placed periodically with zero shift at (0, 0).
  const double ra = std::min(double(h), 6.0 * std::sqrt(std::max(sac_x2, sac_y2)));
  std::fill(ws.real, ws.real + std::size_t(p) * std::size_t(p), 0.0);
  for (int sy = -h; sy <= h; ++sy)
    for (int sx = -h; sx <= h; ++sx)
      if (usable_auto[idx(sx, sy)] && double(sx * sx + sy * sy) <= ra * ra)
        ws.real[wrap(sy) * std::size_t(p) + wrap(sx)] = auto_plane[idx(sx, sy)];
  fftw_execute_dft_r2c(fwd, ws.real, ws.spec);
  // Nyquist row and column: a fractional shift has no real-valued representation there; drop them.
  for (int iy = 0; iy < p; ++iy) {
    ws.spec[std::size_t(iy) * pc + std::size_t(pc - 1)][0] = 0.0;
    ws.spec[std::size_t(iy) * pc + std::size_t(pc - 1)][1] = 0.0;
  }
  for (int ix = 0; ix < pc; ++ix) {
    ws.spec[std::size_t(p / 2) * pc + std::size_t(ix)][0] = 0.0;
    ws.spec[std::size_t(p / 2) * pc + std::size_t(ix)][1] = 0.0;
  }
  const double norm = 1.0 / (double(p) * double(p));

  // Fit points (shift s and value), rebuilt for each disc.
  std::vector<std::array<int, 2>> pts;
  std::vector<double> data;

  // Model values (column 0) and, with `jac`, the derivatives by mu_x, mu_y, S_xx, S_yy, S_xy (columns 1-5)
  // of M(s) = [R_aa * G_S](s - mu) at the fit points.
  Eigen::MatrixXd cols;
  auto evaluate = [&](const std::array<double, kParams>& q, bool jac) {
    const int ncol = jac ? 6 : 1;
    cols.resize(Eigen::Index(pts.size()), ncol);
    // Transform of the shifted Gaussian times that of R_aa: exp(-2 pi^2 k^T S k) exp(-2 pi i k.mu) A(k).
    for (int iy = 0; iy < p; ++iy) {
      const double ky = double(iy <= p / 2 ? iy : iy - p) / p;
      for (int ix = 0; ix < pc; ++ix) {
        const double kx = double(ix) / p;
        const std::size_t k = std::size_t(iy) * pc + std::size_t(ix);
        const double mag =
            std::exp(-2.0 * kPi * kPi * (q[3] * kx * kx + 2.0 * q[5] * kx * ky + q[4] * ky * ky));
        const double ph = -2.0 * kPi * (kx * q[1] + ky * q[2]);
        const double gr = mag * std::cos(ph), gi = mag * std::sin(ph);
        const double ar = ws.spec[k][0], ai = ws.spec[k][1];
        ws.gauss[k][0] = ar * gr - ai * gi;
        ws.gauss[k][1] = ar * gi + ai * gr;
      }
    }
    for (int c = 0; c < ncol; ++c) {
      for (int iy = 0; iy < p; ++iy) {
        const double ky = double(iy <= p / 2 ? iy : iy - p) / p;
        for (int ix = 0; ix < pc; ++ix) {
          const double kx = double(ix) / p;
          const std::size_t k = std::size_t(iy) * pc + std::size_t(ix);
          const double fr = ws.gauss[k][0], fi = ws.gauss[k][1];
          // Derivative factors: d/dmu = -2 pi i k, d/dS_xx = -2 pi^2 kx^2, d/dS_yy = -2 pi^2 ky^2,
          // d/dS_xy = -4 pi^2 kx ky (S_xy enters the quadratic form twice).
          if (c == 0) {
            ws.tmp[k][0] = fr;
            ws.tmp[k][1] = fi;
          } else if (c <= 2) {
            const double kk = c == 1 ? kx : ky;  // (-2 pi i kk)(fr + i fi) = 2 pi kk (fi - i fr)
            ws.tmp[k][0] = 2.0 * kPi * kk * fi;
            ws.tmp[k][1] = -2.0 * kPi * kk * fr;
          } else {
            const double f = c == 3 ? -2.0 * kPi * kPi * kx * kx
                                    : (c == 4 ? -2.0 * kPi * kPi * ky * ky : -4.0 * kPi * kPi * kx * ky);
            ws.tmp[k][0] = f * fr;
            ws.tmp[k][1] = f * fi;
          }
        }
      }
      fftw_execute_dft_c2r(bwd, ws.tmp, ws.real);
      for (std::size_t i = 0; i < pts.size(); ++i)
        cols(Eigen::Index(i), c) = norm * ws.real[wrap(pts[i][1]) * std::size_t(p) + wrap(pts[i][0])];
    }
    ++res.evaluations;
  };
  auto cost_of = [&](double a, double b) {
    double c = 0.0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double r = a * cols(Eigen::Index(i), 0) + b - data[i];
      c += r * r;
    }
    return c;
  };
  // Bounds: the cross peak's covariance S + S_ac stays positive definite with S_xx >= -0.3 sigma_ac,x^2
  // (a slightly narrower cross peak is noise, not physics); S below (half/2)^2; |mu| within the plane.
  const double smax = 0.25 * double(h) * double(h);
  auto project = [&](std::array<double, kParams>& q) {
    q[1] = std::clamp(q[1], -double(h), double(h));
    q[2] = std::clamp(q[2], -double(h), double(h));
    q[3] = std::clamp(q[3], -0.3 * sac_x2, smax);
    q[4] = std::clamp(q[4], -0.3 * sac_y2, smax);
    const double lim = 0.95 * std::sqrt((q[3] + sac_x2) * (q[4] + sac_y2));
    q[5] = std::clamp(q[5], -lim, lim);
  };

  std::array<double, kParams> q{1.0, st.xc, st.yc, std::max(st.sx2, 0.0), std::max(st.sy2, 0.0), 0.0, 0.0};
  project(q);
  bool converged = false;
  // Outer passes: the disc (kDiscRadius standard deviations of the modelled cross peak) follows the fit.
  for (int pass = 0; pass < 3; ++pass) {
    const double rad =
        std::clamp(kDiscRadius * std::sqrt(std::max(q[3] + sac_x2, q[4] + sac_y2)), 3.0, double(h));
    if (pass > 0 && std::abs(rad - res.radius) < 0.5) break;
    res.radius = rad;
    pts.clear();
    data.clear();
    const int cx = int(std::lround(q[1])), cy = int(std::lround(q[2]));
    const int ri = int(std::ceil(rad));
    for (int sy = cy - ri; sy <= cy + ri; ++sy)
      for (int sx = cx - ri; sx <= cx + ri; ++sx) {
        if (sx < -h || sx > h || sy < -h || sy > h || !usable_cross[idx(sx, sy)]) continue;
        const double ex = sx - q[1], ey = sy - q[2];
        if (ex * ex + ey * ey > rad * rad) continue;
        pts.push_back({sx, sy});
        data.push_back(cross[idx(sx, sy)]);
      }
    if (pts.size() < 12) return res;
    // Amplitude and offset by linear least squares for the start values.
    evaluate(q, true);
    {
      Eigen::MatrixXd lin(Eigen::Index(pts.size()), 2);
      Eigen::VectorXd rhs(Eigen::Index(pts.size()));
      for (std::size_t i = 0; i < pts.size(); ++i) {
        lin(Eigen::Index(i), 0) = cols(Eigen::Index(i), 0);
        lin(Eigen::Index(i), 1) = 1.0;
        rhs(Eigen::Index(i)) = data[i];
      }
      const Eigen::Vector2d ab = (lin.transpose() * lin).ldlt().solve(lin.transpose() * rhs);
      if (!ab.allFinite()) return res;
      q[0] = ab(0);
      q[6] = ab(1);
    }
    double cost = cost_of(q[0], q[6]);
    double lambda = 1e-3;
    converged = false;
    for (int it = 0; it < 60 && !converged; ++it) {
      // Jacobian of r = a M - C: dr/da = M, dr/dq_k = a dM/dq_k.
      const Eigen::Index m = Eigen::Index(pts.size());
      Eigen::MatrixXd jm(m, kParams);
      Eigen::VectorXd r(m);
      jm.col(0) = cols.col(0);
      for (int c = 1; c < 6; ++c) jm.col(c) = q[0] * cols.col(c);
      jm.col(6).setOnes();
      for (Eigen::Index i = 0; i < m; ++i) r(i) = q[0] * cols(i, 0) + q[6] - data[std::size_t(i)];
      const Eigen::MatrixXd hm = jm.transpose() * jm;
      const Eigen::VectorXd g = jm.transpose() * r;
      const std::array<double, kParams> q_old = q;
      bool accepted = false;
      while (!accepted) {
        Eigen::MatrixXd damped = hm;
        for (int c = 0; c < kParams; ++c) damped(c, c) += lambda * std::max(hm(c, c), 1e-300);
        const Eigen::VectorXd step = damped.ldlt().solve(-g);
        if (!step.allFinite()) return res;
        std::array<double, kParams> trial = q_old;
        for (int c = 0; c < kParams; ++c) trial[std::size_t(c)] += step(c);
        project(trial);
        evaluate(trial, false);
        const double trial_cost = cost_of(trial[0], trial[6]);
        if (trial_cost < cost) {
          double change = 0.0;
          for (int c = 1; c < 6; ++c)
            change = std::max(change, std::abs(trial[std::size_t(c)] - q_old[std::size_t(c)]));
          converged = change < 1e-5 || cost - trial_cost < 1e-12 * cost;
          q = trial;
          cost = trial_cost;
          lambda = std::max(lambda * 0.3, 1e-9);
          accepted = true;
          evaluate(q, true);
        } else {
          lambda *= 8.0;
          if (lambda > 1e10) {
            // No descent direction left: a minimum within round-off.
            converged = true;
            evaluate(q, true);
            break;
          }
        }
      }
    }
  }
  if (!converged || !(q[0] > 0.0)) return res;
  res.ok = true;
  res.amplitude = q[0];
  res.xc = q[1];
  res.yc = q[2];
  res.sx2 = q[3];
  res.sy2 = q[4];
  res.sxy = q[5];
  res.offset = q[6];
  res.points = int(pts.size());
  return res;
}

}  // namespace mlfb::piv
