// Observables of a DPM run (definitions and sources in observables.hpp and docs/dpm.md).
#include "mlfb/dpm/observables.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

namespace mlfb::dpm {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double sphere_volume(double radius) {
  return 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
}

}  // namespace

std::size_t PlaneGrid::cell_of(double x, double y) const {
  const int i = std::clamp(static_cast<int>(std::floor((x - x0) / dx)), 0, nx - 1);
  const int j = std::clamp(static_cast<int>(std::floor((y - y0) / dy)), 0, ny - 1);
  return static_cast<std::size_t>(i) + static_cast<std::size_t>(nx) * static_cast<std::size_t>(j);
}

std::vector<double> porosity_field(const Particles& p, const PlaneGrid& g) {
  std::vector<double> solid(g.cells(), 0.0);
  for (std::size_t k = 0; k < p.size(); ++k)
    solid[g.cell_of(p.r[0][k], p.r[1][k])] += sphere_volume(p.radius[k]);
  const double v_cell = g.dx * g.dy * g.depth;
  std::vector<double> eps(g.cells());
  for (std::size_t c = 0; c < eps.size(); ++c) eps[c] = 1.0 - solid[c] / v_cell;
  return eps;
}

double mean_height(const Particles& p) {
  double sv = 0.0, svy = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double v = sphere_volume(p.radius[k]);
    sv += v;
    svy += v * p.r[1][k];
  }
  return sv > 0.0 ? svy / sv : kNaN;
}

std::vector<double> mean_height_by_species(const Particles& p, int n_species) {
  std::vector<double> sum(static_cast<std::size_t>(n_species), 0.0),
      cnt(static_cast<std::size_t>(n_species), 0.0);
  for (std::size_t k = 0; k < p.size(); ++k) {
    const auto s = static_cast<std::size_t>(p.species[k]);
    if (s >= sum.size()) continue;
    sum[s] += p.r[1][k];
    cnt[s] += 1.0;
  }
  for (std::size_t s = 0; s < sum.size(); ++s) sum[s] = cnt[s] > 0.0 ? sum[s] / cnt[s] : kNaN;
  return sum;
}

double bed_porosity(const Particles& p, double y_floor, double width, double depth) {
  double v_p = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) v_p += sphere_volume(p.radius[k]);
  const double h_bed = 2.0 * (mean_height(p) - y_floor);
  return 1.0 - v_p / (width * depth * h_bed);
}

double relative_segregation(double h_small, double h_large, double x_small) {
  // Thesis eqs. 5.1-5.2 (Goldschmidt, Kuipers & van Swaaij 2003).
  const double s_ratio = h_small / h_large;
  const double s_max = (2.0 - x_small) / (1.0 - x_small);
  return (s_ratio - 1.0) / (s_max - 1.0);
}

double relative_segregation(const Particles& p, int small, int large, double y_floor) {
  double h_s = 0.0, h_l = 0.0, n_s = 0.0, n_l = 0.0, v_s = 0.0, v_l = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double v = sphere_volume(p.radius[k]);
    if (p.species[k] == small) {
      h_s += p.r[1][k] - y_floor;
      n_s += 1.0;
      v_s += v;
    } else if (p.species[k] == large) {
      h_l += p.r[1][k] - y_floor;
      n_l += 1.0;
      v_l += v;
    }
  }
  if (n_s == 0.0 || n_l == 0.0) return kNaN;
  return relative_segregation(h_s / n_s, h_l / n_l, v_s / (v_s + v_l));
}

CellTheta granular_temperature_cells(const Particles& p, const PlaneGrid& g, int min_count) {
  const std::size_t nc = g.cells();
  CellTheta out;
  out.theta.assign(nc, 0.0);
  out.theta_2d.assign(nc, 0.0);
  out.u_mean.assign(3 * nc, 0.0);
  out.count.assign(nc, 0);
  std::vector<double> msum(nc, 0.0);
  std::vector<std::size_t> cell(p.size());
  for (std::size_t k = 0; k < p.size(); ++k) {
    const std::size_t c = g.cell_of(p.r[0][k], p.r[1][k]);
    cell[k] = c;
    msum[c] += p.mass[k];
    ++out.count[c];
    for (int d = 0; d < 3; ++d) out.u_mean[3 * c + static_cast<std::size_t>(d)] += p.mass[k] * p.v[d][k];
  }
  for (std::size_t c = 0; c < nc; ++c)
    if (msum[c] > 0.0)
      for (int d = 0; d < 3; ++d) out.u_mean[3 * c + static_cast<std::size_t>(d)] /= msum[c];
  // Second pass about the mean (numerically safer than <c^2> - <c>^2).
  std::vector<std::array<double, 3>> var(nc, {0.0, 0.0, 0.0});
  for (std::size_t k = 0; k < p.size(); ++k) {
    const std::size_t c = cell[k];
    for (int d = 0; d < 3; ++d) {
      const double dc = p.v[d][k] - out.u_mean[3 * c + static_cast<std::size_t>(d)];
      var[c][static_cast<std::size_t>(d)] += p.mass[k] * dc * dc;
    }
  }
  for (std::size_t c = 0; c < nc; ++c) {
    if (out.count[c] < min_count || msum[c] <= 0.0) continue;
    out.theta[c] = (var[c][0] + var[c][1] + var[c][2]) / (3.0 * msum[c]);  // eq. 3.14
    out.theta_2d[c] = (var[c][0] + var[c][1]) / (2.0 * msum[c]);           // eqs. 2.14-2.18
  }
  return out;
}

SpeciesTheta granular_temperature_species(const Particles& p, const PlaneGrid& g, int n_species) {
  const CellTheta cells = granular_temperature_cells(p, g, 1);
  const auto ns = static_cast<std::size_t>(n_species);
  SpeciesTheta out;
  out.theta_n.assign(ns, 0.0);
  out.theta_n_per_kg.assign(ns, 0.0);
  out.count.assign(ns, 0);
  std::vector<double> msum(ns, 0.0);
  for (std::size_t k = 0; k < p.size(); ++k) {
    const auto s = static_cast<std::size_t>(p.species[k]);
    if (s >= ns) continue;
    const std::size_t c = g.cell_of(p.r[0][k], p.r[1][k]);
    double c2 = 0.0;
    for (int d = 0; d < 3; ++d) {
      const double dc = p.v[d][k] - cells.u_mean[3 * c + static_cast<std::size_t>(d)];
      c2 += dc * dc;
    }
    out.theta_n[s] += p.mass[k] * c2;  // m_n C_n^2
    out.theta_n_per_kg[s] += c2;
    msum[s] += p.mass[k];
    ++out.count[s];
  }
  double n_total = 0.0;
  for (std::size_t s = 0; s < ns; ++s) {
    if (out.count[s] == 0) continue;
    const double n = static_cast<double>(out.count[s]);
    out.theta_n[s] /= 3.0 * n;  // eq. 4.8: (1/3) m_n <C_n^2>
    out.theta_n_per_kg[s] /= 3.0 * n;
    out.theta_s += n * out.theta_n[s];  // eq. 4.9: (1/n_s) sum_n n_n theta_n
    n_total += n;
  }
  if (n_total > 0.0) out.theta_s /= n_total;
  return out;
}

std::vector<Bubble> find_bubbles(const std::vector<double>& eps, const PlaneGrid& g, double threshold,
                                 int min_cells) {
  const int nx = g.nx, ny = g.ny;
  std::vector<int> label(g.cells(), -1);
  std::vector<Bubble> out;
  std::vector<int> stack;
  int next = 0;
  for (int j0 = 0; j0 < ny; ++j0) {
    for (int i0 = 0; i0 < nx; ++i0) {
      const int c0 = i0 + nx * j0;
      if (label[static_cast<std::size_t>(c0)] >= 0 || !(eps[static_cast<std::size_t>(c0)] > threshold))
        continue;
      // Flood fill of one 4-connected component.
      int n = 0, imin = i0, imax = i0, jmin = j0, jmax = j0;
      double sx = 0.0, sy = 0.0;
      stack.assign(1, c0);
      label[static_cast<std::size_t>(c0)] = next;
      while (!stack.empty()) {
        const int c = stack.back();
        stack.pop_back();
        const int i = c % nx, j = c / nx;
        ++n;
        sx += g.x0 + (i + 0.5) * g.dx;
        sy += g.y0 + (j + 0.5) * g.dy;
        imin = std::min(imin, i);
        imax = std::max(imax, i);
        jmin = std::min(jmin, j);
        jmax = std::max(jmax, j);
        const int nb[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
        for (const auto& q : nb) {
          if (q[0] < 0 || q[0] >= nx || q[1] < 0 || q[1] >= ny) continue;
          const int cq = q[0] + nx * q[1];
          if (label[static_cast<std::size_t>(cq)] >= 0 || !(eps[static_cast<std::size_t>(cq)] > threshold))
            continue;
          label[static_cast<std::size_t>(cq)] = next;
          stack.push_back(cq);
        }
      }
      ++next;
      if (jmax == ny - 1 || n < min_cells) continue;  // freeboard / erupting bubble, or noise
      Bubble b;
      b.cells = n;
      b.area = n * g.dx * g.dy;
      b.diameter = std::sqrt(4.0 * b.area / std::numbers::pi);
      b.x = sx / n;
      b.y = sy / n;
      b.width = (imax - imin + 1) * g.dx;
      b.height = (jmax - jmin + 1) * g.dy;
      b.aspect_ratio = b.height / b.width;
      out.push_back(b);
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const Bubble& a, const Bubble& b) { return a.area > b.area; });
  return out;
}

void BubbleTracker::update(std::vector<Bubble>& bubbles, double time) {
  const double dt = time - t_prev_;
  std::vector<bool> used(prev_.size(), false);
  for (Bubble& b : bubbles) {
    int best = -1;
    double best_d = max_distance_;
    for (std::size_t q = 0; q < prev_.size(); ++q) {
      if (used[q]) continue;
      const double d = std::hypot(b.x - prev_[q].x, b.y - prev_[q].y);
      if (d <= best_d) {
        best_d = d;
        best = static_cast<int>(q);
      }
    }
    if (best >= 0 && dt > 0.0) {
      used[static_cast<std::size_t>(best)] = true;
      b.track = prev_[static_cast<std::size_t>(best)].track;
    } else {
      b.track = next_track_++;
    }
  }
  // Keep the samples of the tracks still alive that lie within the window, and each track's latest
  // sample (so that a window shorter than the output interval gives the two-point difference).
  const double t_start = time - window_ * (1.0 + 1e-9);
  std::vector<Sample> kept;
  for (std::size_t k = 0; k < history_.size(); ++k) {
    const Sample& h = history_[k];
    const bool alive =
        std::any_of(bubbles.begin(), bubbles.end(), [&](const Bubble& b) { return b.track == h.track; });
    if (!alive) continue;
    const bool latest = std::none_of(history_.begin() + static_cast<std::ptrdiff_t>(k) + 1, history_.end(),
                                     [&](const Sample& o) { return o.track == h.track; });
    if (h.t >= t_start || latest) kept.push_back(h);
  }
  history_ = std::move(kept);
  for (Bubble& b : bubbles) {
    history_.push_back({b.track, time, b.y});
    // Least-squares slope of y(t) over this track's samples (times relative to now for conditioning).
    double n = 0.0, st = 0.0, sy = 0.0, stt = 0.0, sty = 0.0;
    for (const Sample& h : history_) {
      if (h.track != b.track) continue;
      const double t = h.t - time;
      n += 1.0;
      st += t;
      sy += h.y;
      stt += t * t;
      sty += t * h.y;
    }
    const double det = n * stt - st * st;
    b.rise_velocity = n >= 2.0 && det > 0.0 ? (n * sty - st * sy) / det : 0.0;
  }
  prev_ = bubbles;
  t_prev_ = time;
}

std::vector<double> BubbleTracker::history() const {
  std::vector<double> h;
  for (const Sample& s : history_) h.insert(h.end(), {static_cast<double>(s.track), s.t, s.y});
  return h;
}

void BubbleTracker::set_history(const std::vector<double>& h) {
  history_.clear();
  for (std::size_t k = 0; k + 3 <= h.size(); k += 3)
    history_.push_back({static_cast<int>(h[k]), h[k + 1], h[k + 2]});
}

std::vector<double> BubbleTracker::state() const {
  std::vector<double> s{t_prev_, static_cast<double>(next_track_)};
  for (const Bubble& b : prev_) s.insert(s.end(), {b.x, b.y, static_cast<double>(b.track)});
  return s;
}

void BubbleTracker::set_state(const std::vector<double>& s) {
  prev_.clear();
  if (s.size() < 2) return;
  t_prev_ = s[0];
  next_track_ = static_cast<int>(s[1]);
  for (std::size_t k = 2; k + 3 <= s.size(); k += 3) {
    Bubble b;
    b.x = s[k];
    b.y = s[k + 1];
    b.track = static_cast<int>(s[k + 2]);
    prev_.push_back(b);
  }
  // Without set_history() (a state saved before the fit window existed) the fit starts from the
  // previous positions: the next velocity is the two-point difference, as it was then.
  history_.clear();
  for (const Bubble& b : prev_) history_.push_back({b.track, t_prev_, b.y});
}

LayerDrift layer_drift(const Particles& p, int tag, double interface_height, double initial_mean, double x0,
                       double width, int columns) {
  LayerDrift out;
  const auto nc = static_cast<std::size_t>(columns);
  out.profile.assign(nc, 0.0);
  out.profile_top.assign(nc, 0.0);
  const double dxc = width / columns;
  const int c_lo = (columns - 1) / 2, c_hi = columns / 2;
  double r_max = 0.0, y_max = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    r_max = std::max(r_max, p.radius[k]);
    y_max = std::max(y_max, p.r[1][k]);
  }
  const double dh = 4.0 * r_max;  // bin height: two largest diameters
  const std::size_t nb = dh > 0.0 ? static_cast<std::size_t>(y_max / dh) + 1 : 1;
  std::vector<double> total(nc * nb, 0.0), tagged(nc * nb, 0.0);
  double n = 0.0, above = 0.0, sum_y = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double y = p.r[1][k];
    const auto c = static_cast<std::size_t>(
        std::clamp(static_cast<int>(std::floor((p.r[0][k] - x0) / dxc)), 0, columns - 1));
    const std::size_t b = std::min(nb - 1, static_cast<std::size_t>(std::max(0.0, y) / dh));
    total[c * nb + b] += 1.0;
    if (p.tag[k] != tag) continue;
    tagged[c * nb + b] += 1.0;
    n += 1.0;
    sum_y += y;
    if (y > interface_height) above += 1.0;
    out.profile_top[c] = std::max(out.profile_top[c], y + p.radius[k]);
  }
  for (std::size_t c = 0; c < nc; ++c) {
    double y_prev = 0.0, f_prev = 1.0;  // the distributor: below the layer
    for (std::size_t b = 0; b < nb; ++b) {
      if (total[c * nb + b] == 0.0) continue;
      const double f = tagged[c * nb + b] / total[c * nb + b], y_b = (static_cast<double>(b) + 0.5) * dh;
      if (f < 0.5) {
        out.profile[c] = y_prev + (f_prev - 0.5) / (f_prev - f) * (y_b - y_prev);
        break;
      }
      y_prev = y_b;
      f_prev = f;
      out.profile[c] = y_b;  // tagged to the top of the column
    }
    if (static_cast<int>(c) >= c_lo && static_cast<int>(c) <= c_hi)
      out.peak_height = std::max(out.peak_height, out.profile[c]);
  }
  if (n > 0.0) {
    out.fraction_above = above / n;
    out.mean_displacement = sum_y / n - initial_mean;
  }
  return out;
}

double umf_height_criterion(const std::vector<double>& u, const std::vector<double>& h, double departure) {
  if (u.empty() || u.size() != h.size()) return kNaN;
  const double h0 = h.front();
  const double limit = departure * std::abs(h0);
  for (std::size_t k = 1; k < h.size(); ++k) {
    const double d1 = std::abs(h[k] - h0);
    if (d1 > limit) {
      const double d0 = std::abs(h[k - 1] - h0);
      const double f = (limit - d0) / (d1 - d0);
      return u[k - 1] + f * (u[k] - u[k - 1]);
    }
  }
  return kNaN;
}

UmfPressure umf_pressure_plateau(const std::vector<double>& u, const std::vector<double>& dp,
                                 double plateau_fraction) {
  UmfPressure r{kNaN, kNaN, kNaN, kNaN};
  if (u.size() < 4 || u.size() != dp.size()) return r;
  const auto [umin_it, umax_it] = std::minmax_element(u.begin(), u.end());
  const double u_lo = *umin_it, u_hi = *umax_it;
  const double u_top = u_hi - 0.25 * (u_hi - u_lo);
  std::vector<double> top;
  for (std::size_t k = 0; k < u.size(); ++k)
    if (u[k] >= u_top) top.push_back(dp[k]);
  if (top.empty()) return r;
  std::nth_element(top.begin(), top.begin() + static_cast<std::ptrdiff_t>(top.size() / 2), top.end());
  r.plateau = top[top.size() / 2];
  // Least squares of dp = a u + b u^2 over the fixed-bed samples (normal equations, 2 x 2): those
  // before dp first reaches plateau_fraction * plateau. A fluidised bed's dp dips below that too when
  // slugs erupt; such samples lie far off the fixed-bed curve and are not part of it.
  double s11 = 0.0, s12 = 0.0, s22 = 0.0, r1 = 0.0, r2 = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < u.size(); ++k) {
    if (!(dp[k] < plateau_fraction * r.plateau)) break;
    if (u[k] <= 0.0) continue;
    const double x1 = u[k], x2 = u[k] * u[k];
    s11 += x1 * x1;
    s12 += x1 * x2;
    s22 += x2 * x2;
    r1 += x1 * dp[k];
    r2 += x2 * dp[k];
    ++n;
  }
  if (n < 2) return r;
  const double det = s11 * s22 - s12 * s12;
  if (std::abs(det) <= 1e-14 * s11 * s22) {
    r.a = r1 / s11;
    r.b = 0.0;
  } else {
    r.a = (r1 * s22 - r2 * s12) / det;
    r.b = (s11 * r2 - s12 * r1) / det;
  }
  // Positive root of b u^2 + a u - plateau = 0 (stable form).
  const double disc = r.a * r.a + 4.0 * r.b * r.plateau;
  if (disc < 0.0) return r;
  const double q = r.a + std::sqrt(disc);
  r.u_mf = q > 0.0 ? 2.0 * r.plateau / q : kNaN;
  return r;
}

double umf_at_pressure(const UmfPressure& fit, double dp_mf) {
  if (!std::isfinite(fit.a) || !std::isfinite(fit.b) || !(fit.b > 0.0) || !std::isfinite(dp_mf))
    return std::numeric_limits<double>::quiet_NaN();
  return (-fit.a + std::sqrt(fit.a * fit.a + 4.0 * fit.b * dp_mf)) / (2.0 * fit.b);
}

}  // namespace mlfb::dpm
