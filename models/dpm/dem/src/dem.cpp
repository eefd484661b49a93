// Soft-sphere DEM integrator: contact kernels (thesis Table 3.1), neighbour lists, walls, time stepping.
//
// Forces: full neighbour lists (every pair appears in the lists of both particles) and each particle sums
// its own contact forces in the order of its neighbours' ids. No two threads write the same particle,
// no atomics are needed, and the result of a step does not depend on the number of threads, on the
// spatial sort, on the skin or on when the lists were rebuilt: runs are bitwise reproducible across
// OpenMP thread counts and across restarts. The tangential spring of a pair is kept in both lists
// (xi_ba = -xi_ab, both updated by the same antisymmetric arithmetic).
//
// Time integration: velocity Verlet (half kick, drift, forces, half kick) as LIGGGHTS fix nve/sphere.
// The velocity-dependent contact forces (dashpots, tangential spring increment) use the velocity predicted
// for the end of the step, v* = v(t + dt/2) + dt/2 a(t), instead of the half-step velocity that LIGGGHTS
// uses: the rebound error then falls as (dt / t_c)^2 instead of dt / t_c (docs/dpm-dem.md, time-step table).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include <fmt/format.h>
#include <omp.h>

#include "mlfb/core/error.hpp"
#include "mlfb/dpm/contact.hpp"
#include "mlfb/dpm/dem.hpp"

namespace mlfb::dpm {
namespace {

/// Hot copy of the contact coefficients of a pair (species-species or species-wall).
struct Coef {
  double k_n = 0.0, eta_n = 0.0, k_t = 0.0, eta_t = 0.0, mu = 0.0;
};

constexpr std::uint64_t kWallKeyBase = 0xFFFFFFFFull;  ///< wall w has history key id_b = kWallKeyBase - w

/// Contact force (and torque for friction) on particle a of one contact with b (a particle or a wall).
/// n = n_ab (unit vector from a to b), overlap = xi_n > 0, (vrx, vry, vrz) = v_a - v_b (translation),
/// ws = R_a omega_a + R_b omega_b (thesis Table 3.1), xi = tangential spring of the pair (updated).
template <bool Fric>
inline void contact_force(const Coef& c, double dt, double nx, double ny, double nz, double overlap,
                          double vrx, double vry, double vrz, double wsx, double wsy, double wsz, double ra,
                          double* xi, double& fx, double& fy, double& fz, double& tx, double& ty,
                          double& tz) {
  // Normal part (Table 3.1): F_n,ab = -k_n xi_n n_ab - eta_n v_n,ab; the rotation term of v_ab is
  // normal to n_ab, so v_n comes from the translational velocities alone.
  const double vn = vrx * nx + vry * ny + vrz * nz;
  const double fn = -c.k_n * overlap - c.eta_n * vn;
  double Fx = fn * nx, Fy = fn * ny, Fz = fn * nz;
  if constexpr (Fric) {
    // v_t,ab = v_ab - v_n,ab with v_ab = (v_a - v_b) + (R_a omega_a + R_b omega_b) x n_ab.
    const double vtx = vrx - vn * nx + (wsy * nz - wsz * ny);
    const double vty = vry - vn * ny + (wsz * nx - wsx * nz);
    const double vtz = vrz - vn * nz + (wsx * ny - wsy * nx);
    // Tangential spring xi_t = int v_t dt, its old value projected onto the current tangent plane.
    const double s = xi[0] * nx + xi[1] * ny + xi[2] * nz;
    double ex = xi[0] - s * nx + vtx * dt;
    double ey = xi[1] - s * ny + vty * dt;
    double ez = xi[2] - s * nz + vtz * dt;
    // Sticking: F_t = -k_t xi_t - eta_t v_t; sliding when |F_t| > mu |F_n|: F_t = mu |F_n| along the
    // trial force and the spring truncated so that -k_t xi_t - eta_t v_t equals it (Cundall & Strack 1979).
    double ftx = -c.k_t * ex - c.eta_t * vtx;
    double fty = -c.k_t * ey - c.eta_t * vty;
    double ftz = -c.k_t * ez - c.eta_t * vtz;
    const double ft2 = ftx * ftx + fty * fty + ftz * ftz;
    const double lim = c.mu * std::fabs(fn);
    if (ft2 > lim * lim) {
      const double scale = lim / std::sqrt(ft2);
      ftx *= scale;
      fty *= scale;
      ftz *= scale;
      ex = -(ftx + c.eta_t * vtx) / c.k_t;
      ey = -(fty + c.eta_t * vty) / c.k_t;
      ez = -(ftz + c.eta_t * vtz) / c.k_t;
    }
    xi[0] = ex;
    xi[1] = ey;
    xi[2] = ez;
    Fx += ftx;
    Fy += fty;
    Fz += ftz;
    // Torque on a (thesis eq. 3.8): T_a = R_a n_ab x F_t,ab.
    tx += ra * (ny * ftz - nz * fty);
    ty += ra * (nz * ftx - nx * ftz);
    tz += ra * (nx * fty - ny * ftx);
  }
  fx += Fx;
  fy += Fy;
  fz += Fz;
}

std::string vec_text(double x, double y, double z) {
  return fmt::format("({:.6g}, {:.6g}, {:.6g}) m", x, y, z);
}

}  // namespace

/// Tangential springs by particle id (sorted neighbour ids), carried over a list rebuild.
struct OldHistory {
  std::vector<std::size_t> start;  ///< by id, size max_id + 2
  std::vector<std::uint64_t> nb;   ///< neighbour id
  std::vector<double> xi;          ///< 3 per entry
};

struct Dem::Impl {
  DemConfig cfg;
  Particles p;
  double time = 0.0;
  double dt = 0.0;
  double t_contact = 0.0;
  std::uint64_t steps = 0;
  DemStats stats;
  int ns = 0;
  int nw = 0;
  std::vector<Coef> pair;      ///< ns * ns
  std::vector<Coef> wall;      ///< nw * ns
  std::vector<double> wall_n;  ///< 3 per wall, unit normal into the domain
  std::vector<double> wall_d;  ///< n . point
  double skin = 0.0;
  bool friction = false;
  bool mono = false;
  bool general = false;
  // Neighbour lists (CSR over particle index; each list sorted by neighbour id).
  std::vector<std::size_t> start;
  std::vector<std::uint32_t> nbr;
  std::vector<double> hist;   ///< 3 per list entry: tangential spring [m]
  std::vector<double> whist;  ///< 3 * nw per particle: tangential spring against each wall [m]
  // Which springs are non-zero: the kernel reads and clears a spring only where its flag is set, so a
  // contact-free list entry or wall costs one byte of memory traffic instead of 48 (read and write).
  std::vector<std::uint8_t> touch;   ///< per list entry
  std::vector<std::uint32_t> wmask;  ///< per particle, bit w: wall w
  void refresh_touch();
  std::array<std::vector<double>, 3> r0;  ///< positions at the last rebuild
  std::vector<double> inv_mass, inv_inertia;
  std::array<std::vector<double>, 3> vp, wp;  ///< predicted v, omega at the end of the step (contact damping)
  std::uint64_t last_sort_step = 0;
  bool sorted = false;
  // Cell grid.
  std::array<int, 3> nc{1, 1, 1};
  std::array<double, 3> inv_cs{1.0, 1.0, 1.0};
  std::vector<std::size_t> cell_start, cell_items;
  std::vector<std::uint32_t> cell_of;
  std::uint64_t max_id = 0;

  void setup(bool check_overlaps = true);
  /// Threads only for systems large enough to pay for the fork/join of a parallel loop.
  bool parallel() const { return p.size() >= cfg.omp_min_particles; }
  void check_positions() const;
  OldHistory history_from_lists() const;
  void rebuild(const OldHistory& old, bool allow_sort);
  void bin();
  void sort_by_cell();
  void build_lists(const OldHistory& old);
  void check_initial_overlaps() const;
  void compute_forces();
  template <bool Fric, bool Mono, bool Walls>
  void forces();
  /// Half kick, predicted end-of-step velocities, drift; `Close`: preceded by the closing kick of the
  /// previous step with the same forces (fused passes). Returns 1 | 2 flags: non-finite, rebuild.
  template <bool Fric, bool Close>
  int kick_drift_pass();
  template <bool Fric>
  bool kick();
  /// One step; `first`: the step's own kick-drift is still to do (else the previous step did it, fused
  /// with its closing kick); `last`: close with a plain kick, so that v and omega are full-step values.
  void step(bool first, bool last);
  bool drift_done = false;       ///< the next step's kick-drift has been done (fused)
  bool rebuild_pending = false;  ///< ... and asked for a list rebuild
  [[noreturn]] void throw_overlap() const;
  [[noreturn]] void throw_nonfinite() const;
  std::string kernel_name() const;
};

namespace {
double m_eff_of(double ma, double mb) {
  return ma * mb / (ma + mb);
}
}  // namespace

void Dem::Impl::setup(bool check_overlaps) {
  auto& c = cfg;
  ns = static_cast<int>(c.species.size());
  MLFB_CHECK(ns > 0, "dem: at least one species is needed");
  for (int a = 0; a < ns; ++a) {
    const auto& s = c.species[static_cast<std::size_t>(a)];
    MLFB_CHECK(s.diameter > 0.0 && std::isfinite(s.diameter), "dem: species '{}' diameter = {} m must be > 0",
               s.name, s.diameter);
    MLFB_CHECK(s.density > 0.0 && std::isfinite(s.density),
               "dem: species '{}' density = {} kg/m3 must be > 0", s.name, s.density);
  }
  const auto nsz = static_cast<std::size_t>(ns);
  MLFB_CHECK(c.pair.size() == nsz * nsz, "dem: pair parameters have {} entries, need species^2 = {}",
             c.pair.size(), nsz * nsz);
  for (int d = 0; d < 3; ++d)
    MLFB_CHECK(c.domain_max[d] > c.domain_min[d], "dem: domain_max[{}] = {} must exceed domain_min[{}] = {}",
               d, c.domain_max[d], d, c.domain_min[d]);
  MLFB_CHECK(c.contact_time_ratio > 0.0 && c.contact_time_ratio <= 1.0,
             "dem: contact_time_ratio = {} must lie in (0, 1]", c.contact_time_ratio);
  MLFB_CHECK(c.max_overlap_fraction > 0.0 && c.max_overlap_fraction < 1.0,
             "dem: max_overlap_fraction = {} must lie in (0, 1)", c.max_overlap_fraction);
  MLFB_CHECK(c.sort_interval >= 0, "dem: sort_interval = {} must be >= 0", c.sort_interval);
  MLFB_CHECK(c.skin >= 0.0, "dem: skin = {} m must be >= 0", c.skin);
  MLFB_CHECK(c.dt >= 0.0 && std::isfinite(c.dt), "dem: dt = {} s must be >= 0", c.dt);

  // Coefficients per pair and per wall; smallest contact time.
  pair.assign(nsz * nsz, Coef{});
  t_contact = std::numeric_limits<double>::infinity();
  std::string t_where;
  friction = false;
  auto take = [&](const ContactCoefficients& k, const std::string& where) {
    if (k.t_contact < t_contact) {
      t_contact = k.t_contact;
      t_where = where;
    }
    if (k.mu > 0.0) friction = true;
    return Coef{k.k_n, k.eta_n, k.k_t, k.eta_t, k.mu};
  };
  for (std::size_t a = 0; a < nsz; ++a)
    for (std::size_t b = 0; b < nsz; ++b) {
      const auto& pa = c.pair[a * nsz + b];
      const auto& pb = c.pair[b * nsz + a];
      const std::string where = fmt::format("dem: pair ({}, {})", c.species[a].name, c.species[b].name);
      MLFB_CHECK(pa.k_n == pb.k_n && pa.e == pb.e && pa.beta_0 == pb.beta_0 && pa.mu == pb.mu &&
                     pa.k_t == pb.k_t && pa.gamma_n == pb.gamma_n && pa.gamma_t == pb.gamma_t,
                 "{}: pair parameters must be symmetric (entry {} differs from {})", where, a * nsz + b,
                 b * nsz + a);
      const double meff = m_eff_of(c.species[a].mass(), c.species[b].mass());
      pair[a * nsz + b] = take(contact_coefficients(pa, meff, where), where);
    }
  nw = static_cast<int>(c.walls.size());
  MLFB_CHECK(nw <= 32, "dem: {} walls; at most 32 are supported", nw);
  wall.assign(static_cast<std::size_t>(nw) * nsz, Coef{});
  wall_n.assign(3 * static_cast<std::size_t>(nw), 0.0);
  wall_d.assign(static_cast<std::size_t>(nw), 0.0);
  for (std::size_t w = 0; w < static_cast<std::size_t>(nw); ++w) {
    auto& wl = c.walls[w];
    const double len =
        std::sqrt(wl.normal[0] * wl.normal[0] + wl.normal[1] * wl.normal[1] + wl.normal[2] * wl.normal[2]);
    MLFB_CHECK(len > 0.0 && std::isfinite(len), "dem: wall '{}' normal must be a nonzero vector", wl.name);
    MLFB_CHECK(wl.params.size() == nsz, "dem: wall '{}' has {} parameter sets, need one per species ({})",
               wl.name, wl.params.size(), nsz);
    for (int d = 0; d < 3; ++d) wl.normal[static_cast<std::size_t>(d)] /= len;
    for (std::size_t d = 0; d < 3; ++d) wall_n[3 * w + d] = wl.normal[d];
    wall_d[w] = wl.normal[0] * wl.point[0] + wl.normal[1] * wl.point[1] + wl.normal[2] * wl.point[2];
    for (std::size_t a = 0; a < nsz; ++a) {
      const std::string where = fmt::format("dem: wall '{}' with species '{}'", wl.name, c.species[a].name);
      wall[w * nsz + a] = take(contact_coefficients(wl.params[a], c.species[a].mass(), where), where);
    }
  }
  // Time step from the contact time (Table 3.1) and its limit.
  const double limit = c.contact_time_ratio * t_contact;
  if (c.dt == 0.0) {
    dt = limit;
  } else {
    MLFB_CHECK(
        c.dt <= limit * (1.0 + 1e-12),
        "dem: dt = {:.6g} s is above the contact limit {:.6g} s = contact_time_ratio {:.6g} x contact time "
        "{:.6g} s ({}); use dt <= {:.6g} s or a softer k_n",
        c.dt, limit, c.contact_time_ratio, t_contact, t_where, limit);
    dt = c.dt;
  }
  double d_min = std::numeric_limits<double>::infinity(), d_max = 0.0;
  for (const auto& s : c.species) {
    d_min = std::min(d_min, s.diameter);
    d_max = std::max(d_max, s.diameter);
  }
  skin = c.skin > 0.0 ? c.skin : 0.1 * d_min;

  // Particles: consistent arrays, species in range, unique ids.
  const std::size_t n = p.size();
  for (int d = 0; d < 3; ++d) {
    MLFB_CHECK(p.r[d].size() == n && p.v[d].size() == n && p.omega[d].size() == n,
               "dem: particle arrays r, v, omega must all have {} entries", n);
    p.f[d].resize(n, 0.0);
    p.torque[d].resize(n, 0.0);
    p.f_ext[d].resize(n, 0.0);
  }
  MLFB_CHECK(p.mass.size() == n && p.inertia.size() == n && p.species.size() == n && p.id.size() == n,
             "dem: particle arrays mass, inertia, species, id must all have {} entries", n);
  p.tag.resize(n, 0);
  max_id = 0;
  for (std::size_t i = 0; i < n; ++i) {
    MLFB_CHECK(p.species[i] >= 0 && p.species[i] < ns, "dem: particle id {} has species {} (allowed 0..{})",
               p.id[i], p.species[i], ns - 1);
    MLFB_CHECK(p.radius[i] > 0.0 && p.mass[i] > 0.0 && p.inertia[i] > 0.0,
               "dem: particle id {} has radius {} m, mass {} kg, inertia {} kg m2 (all must be > 0)", p.id[i],
               p.radius[i], p.mass[i], p.inertia[i]);
    MLFB_CHECK(p.id[i] < kWallKeyBase - 1024, "dem: particle id {} is too large", p.id[i]);
    max_id = std::max(max_id, p.id[i]);
  }
  {
    std::vector<char> seen(n == 0 ? 0 : max_id + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      MLFB_CHECK(!seen[p.id[i]], "dem: particle id {} appears twice", p.id[i]);
      seen[p.id[i]] = 1;
    }
  }
  // One species with identical particles: the mono kernels use the constants of particle 0.
  mono = ns == 1;
  for (std::size_t i = 1; i < n && mono; ++i)
    mono = p.radius[i] == p.radius[0] && p.mass[i] == p.mass[0] && p.inertia[i] == p.inertia[0];

  // Cell grid: cells at least as large as the largest cutoff (2 R_max + skin), capped in number.
  double cut = d_max + skin;
  for (;;) {
    double total = 1.0;
    for (int d = 0; d < 3; ++d) {
      const double len = c.domain_max[d] - c.domain_min[d];
      nc[d] = std::max(1, static_cast<int>(std::floor(len / cut)));
      inv_cs[d] = nc[d] / len;
      total *= nc[d];
    }
    if (total <= std::max(4096.0, 4.0 * static_cast<double>(n))) break;
    cut *= 1.25;
  }
  whist.assign(3 * static_cast<std::size_t>(nw) * n, 0.0);
  for (int d = 0; d < 3; ++d) {
    vp[d] = p.v[d];  // forces of the set-up: with the current velocities
    wp[d] = p.omega[d];
  }
  rebuild(OldHistory{}, true);
  if (check_overlaps) check_initial_overlaps();
  compute_forces();
  std::fill(hist.begin(), hist.end(), 0.0);  // the initial particles carry no tangential history
  std::fill(whist.begin(), whist.end(), 0.0);
  refresh_touch();
}

void Dem::Impl::refresh_touch() {
  const std::size_t n = p.size();
  touch.assign(hist.size() / 3, 0);
  for (std::size_t k = 0; k < touch.size(); ++k)
    touch[k] = (hist[3 * k] != 0.0 || hist[3 * k + 1] != 0.0 || hist[3 * k + 2] != 0.0) ? 1 : 0;
  wmask.assign(n, 0u);
  const auto w3 = static_cast<std::size_t>(nw);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t w = 0; w < w3; ++w) {
      const double* xi = whist.data() + 3 * (w3 * i + w);
      if (xi[0] != 0.0 || xi[1] != 0.0 || xi[2] != 0.0) wmask[i] |= 1u << w;
    }
}

void Dem::Impl::check_positions() const {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double x = p.r[0][i], y = p.r[1][i], z = p.r[2][i];
    bool inside = true;
    for (int d = 0; d < 3; ++d) {
      const double q = p.r[d][i];
      inside = inside && q >= cfg.domain_min[d] && q <= cfg.domain_max[d];
    }
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      throw NumericalError(
          fmt::format("dem: step {} (t = {:.6g} s): particle id {} has a non-finite position {}", steps, time,
                      p.id[i], vec_text(x, y, z)));
    if (!inside) {
      const std::string msg = fmt::format(
          "dem: step {} (t = {:.6g} s): particle id {} at {} is outside the domain {} .. {}", steps, time,
          p.id[i], vec_text(x, y, z), vec_text(cfg.domain_min[0], cfg.domain_min[1], cfg.domain_min[2]),
          vec_text(cfg.domain_max[0], cfg.domain_max[1], cfg.domain_max[2]));
      if (steps == 0) throw InputError(msg);
      throw NumericalError(msg);
    }
  }
}

OldHistory Dem::Impl::history_from_lists() const {
  OldHistory old;
  const std::size_t n = p.size();
  if (start.size() != n + 1) return old;
  old.start.assign(max_id + 2, 0);
  auto nonzero = [&](std::size_t k) {
    return hist[3 * k] != 0.0 || hist[3 * k + 1] != 0.0 || hist[3 * k + 2] != 0.0;
  };
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = start[i]; k < start[i + 1]; ++k)
      if (nonzero(k)) ++old.start[p.id[i] + 1];
  for (std::size_t q = 1; q < old.start.size(); ++q) old.start[q] += old.start[q - 1];
  old.nb.resize(old.start.back());
  old.xi.resize(3 * old.start.back());
  std::vector<std::size_t> pos(old.start.begin(), old.start.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = start[i]; k < start[i + 1]; ++k)
      if (nonzero(k)) {
        const std::size_t q = pos[p.id[i]]++;
        old.nb[q] = p.id[nbr[k]];
        for (int d = 0; d < 3; ++d)
          old.xi[3 * q + static_cast<std::size_t>(d)] = hist[3 * k + static_cast<std::size_t>(d)];
      }
  return old;
}

void Dem::Impl::bin() {
  const std::size_t n = p.size();
  const std::size_t ncell =
      static_cast<std::size_t>(nc[0]) * static_cast<std::size_t>(nc[1]) * static_cast<std::size_t>(nc[2]);
  cell_of.resize(n);
  cell_start.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    std::array<int, 3> ic{};
    for (int d = 0; d < 3; ++d)
      ic[d] = std::clamp(static_cast<int>((p.r[d][i] - cfg.domain_min[d]) * inv_cs[d]), 0, nc[d] - 1);
    const auto c = static_cast<std::uint32_t>(ic[0] + nc[0] * (ic[1] + nc[1] * ic[2]));
    cell_of[i] = c;
    ++cell_start[c + 1];
  }
  for (std::size_t c = 1; c <= ncell; ++c) cell_start[c] += cell_start[c - 1];
  cell_items.resize(n);
  std::vector<std::size_t> pos(cell_start.begin(), cell_start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) cell_items[pos[cell_of[i]]++] = i;
}

void Dem::Impl::sort_by_cell() {
  // Particles reordered by cell (stable): neighbours lie close in memory.
  const std::size_t n = p.size();
  std::vector<std::size_t> order(cell_items.begin(), cell_items.end());
  p.permute(order);
  for (int d = 0; d < 3; ++d) {
    for (auto* a : {&vp[d], &wp[d]}) {
      std::vector<double> b(n);
      for (std::size_t k = 0; k < n; ++k) b[k] = (*a)[order[k]];
      a->swap(b);
    }
  }
  if (nw > 0) {
    const std::size_t w3 = 3 * static_cast<std::size_t>(nw);
    std::vector<double> nh(whist.size());
    for (std::size_t k = 0; k < n; ++k)
      std::copy_n(whist.begin() + static_cast<std::ptrdiff_t>(order[k] * w3), w3,
                  nh.begin() + static_cast<std::ptrdiff_t>(k * w3));
    whist.swap(nh);
  }
  bin();
}

void Dem::Impl::build_lists(const OldHistory& old) {
  const std::size_t n = p.size();
  start.assign(n + 1, 0);
  const double* x = p.r[0].data();
  const double* y = p.r[1].data();
  const double* z = p.r[2].data();
  const double* rad = p.radius.data();
  auto scan = [&](std::size_t i, auto&& visit) {
    std::array<int, 3> ic{};
    int c = static_cast<int>(cell_of[i]);
    ic[0] = c % nc[0];
    c /= nc[0];
    ic[1] = c % nc[1];
    ic[2] = c / nc[1];
    for (int dz = -1; dz <= 1; ++dz) {
      const int kz = ic[2] + dz;
      if (kz < 0 || kz >= nc[2]) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int ky = ic[1] + dy;
        if (ky < 0 || ky >= nc[1]) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int kx = ic[0] + dx;
          if (kx < 0 || kx >= nc[0]) continue;
          const auto cc = static_cast<std::size_t>(kx + nc[0] * (ky + nc[1] * kz));
          for (std::size_t q = cell_start[cc]; q < cell_start[cc + 1]; ++q) {
            const std::size_t j = cell_items[q];
            if (j == i) continue;
            const double ex = x[j] - x[i], ey = y[j] - y[i], ez = z[j] - z[i];
            const double cut = rad[i] + rad[j] + skin;
            if (ex * ex + ey * ey + ez * ez < cut * cut) visit(j);
          }
        }
      }
    }
  };
  const auto sn = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) if (parallel())
  for (std::ptrdiff_t ii = 0; ii < sn; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    std::size_t count = 0;
    scan(i, [&](std::size_t) { ++count; });
    start[i + 1] = count;
  }
  for (std::size_t i = 1; i <= n; ++i) start[i] += start[i - 1];
  nbr.resize(start[n]);
  hist.assign(3 * start[n], 0.0);
  const bool carry = !old.start.empty();
#pragma omp parallel for schedule(static) if (parallel())
  for (std::ptrdiff_t ii = 0; ii < sn; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    std::uint32_t* list = nbr.data() + start[i];
    std::size_t m = 0;
    scan(i, [&](std::size_t j) { list[m++] = static_cast<std::uint32_t>(j); });
    // Canonical order: by neighbour id (the force sum does not depend on memory order or list history).
    for (std::size_t a = 1; a < m; ++a) {
      const std::uint32_t v = list[a];
      const std::uint64_t key = p.id[v];
      std::size_t b = a;
      while (b > 0 && p.id[list[b - 1]] > key) {
        list[b] = list[b - 1];
        --b;
      }
      list[b] = v;
    }
    if (carry) {
      const std::uint64_t idi = p.id[i];
      if (idi + 1 < old.start.size()) {
        std::size_t q = old.start[idi];
        const std::size_t qe = old.start[idi + 1];
        for (std::size_t a = 0; a < m && q < qe; ++a) {
          const std::uint64_t idj = p.id[list[a]];
          while (q < qe && old.nb[q] < idj) ++q;
          if (q < qe && old.nb[q] == idj)
            std::copy_n(old.xi.begin() + static_cast<std::ptrdiff_t>(3 * q), 3,
                        hist.begin() + static_cast<std::ptrdiff_t>(3 * (start[i] + a)));
        }
      }
    }
  }
  refresh_touch();
  for (int d = 0; d < 3; ++d) r0[d] = p.r[d];
  inv_mass.resize(n);
  inv_inertia.resize(n);

  for (std::size_t i = 0; i < n; ++i) {
    inv_mass[i] = 1.0 / p.mass[i];
    inv_inertia[i] = 1.0 / p.inertia[i];
  }
}

void Dem::Impl::rebuild(const OldHistory& old, bool allow_sort) {
  check_positions();
  bin();
  if (allow_sort && cfg.sort_interval > 0 &&
      (!sorted || steps - last_sort_step >= static_cast<std::uint64_t>(cfg.sort_interval))) {
    sort_by_cell();
    sorted = true;
    last_sort_step = steps;
  }
  build_lists(old);
  ++stats.list_rebuilds;
}

void Dem::Impl::check_initial_overlaps() const {
  const std::size_t n = p.size();
  const double tol = cfg.initial_overlap_tolerance;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = start[i]; k < start[i + 1]; ++k) {
      const std::size_t j = nbr[k];
      if (p.id[j] < p.id[i]) continue;
      double r2 = 0.0;
      for (int d = 0; d < 3; ++d) r2 += (p.r[d][j] - p.r[d][i]) * (p.r[d][j] - p.r[d][i]);
      const double ov = p.radius[i] + p.radius[j] - std::sqrt(r2);
      const double dmin = 2.0 * std::min(p.radius[i], p.radius[j]);
      MLFB_CHECK(
          ov <= tol * dmin,
          "dem: initial particles id {} at {} and id {} at {} overlap by {:.4g} of the smaller diameter "
          "(allowed initial_overlap_tolerance = {:.3g})",
          p.id[i], vec_text(p.r[0][i], p.r[1][i], p.r[2][i]), p.id[j],
          vec_text(p.r[0][j], p.r[1][j], p.r[2][j]), ov / dmin, tol);
    }
    for (std::size_t w = 0; w < static_cast<std::size_t>(nw); ++w) {
      const double dist = wall_n[3 * w] * p.r[0][i] + wall_n[3 * w + 1] * p.r[1][i] +
                          wall_n[3 * w + 2] * p.r[2][i] - wall_d[w];
      const double ov = p.radius[i] - dist;
      MLFB_CHECK(ov <= tol * 2.0 * p.radius[i],
                 "dem: initial particle id {} at {} overlaps wall '{}' by {:.4g} of its diameter (allowed "
                 "initial_overlap_tolerance = {:.3g})",
                 p.id[i], vec_text(p.r[0][i], p.r[1][i], p.r[2][i]), cfg.walls[w].name,
                 ov / (2.0 * p.radius[i]), tol);
    }
  }
}

template <bool Fric, bool Mono, bool Walls>
void Dem::Impl::forces() {
  const std::size_t n = p.size();
  const double* x = p.r[0].data();
  const double* y = p.r[1].data();
  const double* z = p.r[2].data();
  const double* vx = vp[0].data();
  const double* vy = vp[1].data();
  const double* vz = vp[2].data();
  const double* wx = wp[0].data();
  const double* wy = wp[1].data();
  const double* wz = wp[2].data();
  const double* rad = p.radius.data();
  const double* mass = p.mass.data();
  const int* spc = p.species.data();
  double* fxa = p.f[0].data();
  double* fya = p.f[1].data();
  double* fza = p.f[2].data();
  double* txa = p.torque[0].data();
  double* tya = p.torque[1].data();
  double* tza = p.torque[2].data();
  const double* ex = p.f_ext[0].data();
  const double* ey = p.f_ext[1].data();
  const double* ez = p.f_ext[2].data();
  const std::size_t* st = start.data();
  const std::uint32_t* nb = nbr.data();
  double* hi = hist.data();
  double* wh = whist.data();
  std::uint8_t* tc = touch.data();
  std::uint32_t* wm = wmask.data();
  const double* wn = wall_n.data();
  const double* wd = wall_d.data();
  const Coef c0 = pair[0];
  const double r_mono = n > 0 ? rad[0] : 0.0;
  const double gx = cfg.gravity[0], gy = cfg.gravity[1], gz = cfg.gravity[2];
  const double h = dt;
  const int nsp = ns;
  const int nwl = nw;
  const Coef* pc = pair.data();
  const Coef* wc = wall.data();
  double maxov = 0.0;
  long long npair = 0, nwall = 0;
  const auto sn = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) reduction(max : maxov) reduction(+ : npair, nwall) if (parallel())
  for (std::ptrdiff_t ii = 0; ii < sn; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const double xi = x[i], yi = y[i], zi = z[i];
    const double vxi = vx[i], vyi = vy[i], vzi = vz[i];
    const double ri = Mono ? r_mono : rad[i];
    double wrx = 0.0, wry = 0.0, wrz = 0.0;
    if constexpr (Fric) {
      wrx = ri * wx[i];
      wry = ri * wy[i];
      wrz = ri * wz[i];
    }
    const Coef* row = pc + (Mono ? 0 : static_cast<std::ptrdiff_t>(spc[i]) * nsp);
    double fx = 0.0, fy = 0.0, fz = 0.0, tx = 0.0, ty = 0.0, tz = 0.0;
    double ov_max = 0.0;
    for (std::size_t k = st[i]; k < st[i + 1]; ++k) {
      const std::uint32_t j = nb[k];
      const double dx = x[j] - xi, dy = y[j] - yi, dz = z[j] - zi;
      const double r2 = dx * dx + dy * dy + dz * dz;
      const double rj = Mono ? r_mono : rad[j];
      const double rsum = ri + rj;
      if (r2 >= rsum * rsum) {
        if constexpr (Fric) {
          if (tc[k]) {
            hi[3 * k] = 0.0;
            hi[3 * k + 1] = 0.0;
            hi[3 * k + 2] = 0.0;
            tc[k] = 0;
          }
        }
        continue;
      }
      const double r = std::sqrt(r2);
      const double inv = 1.0 / r;
      const double nx = dx * inv, ny = dy * inv, nz = dz * inv;
      const double overlap = rsum - r;
      const double ovf = overlap / (2.0 * (Mono ? r_mono : std::min(ri, rj)));
      ov_max = std::max(ov_max, ovf);
      ++npair;
      double wsx = 0.0, wsy = 0.0, wsz = 0.0;
      if constexpr (Fric) {
        wsx = wrx + rj * wx[j];
        wsy = wry + rj * wy[j];
        wsz = wrz + rj * wz[j];
      }
      const Coef& c = Mono ? c0 : row[spc[j]];
      if constexpr (Fric) tc[k] = 1;
      contact_force<Fric>(c, h, nx, ny, nz, overlap, vxi - vx[j], vyi - vy[j], vzi - vz[j], wsx, wsy, wsz, ri,
                          hi + 3 * k, fx, fy, fz, tx, ty, tz);
    }
    if constexpr (Walls) {
      double* whi = wh + 3 * static_cast<std::size_t>(nwl) * i;
      std::uint32_t mask = Fric ? wm[i] : 0u;
      for (int w = 0; w < nwl; ++w) {
        const double* nw3 = wn + 3 * w;
        const double dist = nw3[0] * xi + nw3[1] * yi + nw3[2] * zi - wd[w];
        double* xiw = whi + 3 * w;
        if (dist >= ri) {
          if constexpr (Fric) {
            if (mask & (1u << w)) {
              xiw[0] = 0.0;
              xiw[1] = 0.0;
              xiw[2] = 0.0;
              mask &= ~(1u << w);
            }
          }
          continue;
        }
        if constexpr (Fric) mask |= 1u << w;
        const double overlap = ri - dist;
        ov_max = std::max(ov_max, overlap / (2.0 * ri));
        ++nwall;
        const Coef& c = wc[static_cast<std::ptrdiff_t>(w) * nsp + (Mono ? 0 : spc[i])];
        // n_ab points from the particle to the wall: -normal.
        contact_force<Fric>(c, h, -nw3[0], -nw3[1], -nw3[2], overlap, vxi, vyi, vzi, wrx, wry, wrz, ri, xiw,
                            fx, fy, fz, tx, ty, tz);
      }
      if constexpr (Fric) wm[i] = mask;
    }
    const double mi = mass[i];
    fxa[i] = fx + mi * gx + ex[i];
    fya[i] = fy + mi * gy + ey[i];
    fza[i] = fz + mi * gz + ez[i];
    if constexpr (Fric) {
      txa[i] = tx;
      tya[i] = ty;
      tza[i] = tz;
    }
    maxov = std::max(maxov, ov_max);
  }
  if constexpr (!Fric) {
    (void)tc;
    (void)txa;
    (void)tya;
    (void)tza;
    (void)wx;
    (void)wy;
    (void)wz;
  }
  stats.contacts = static_cast<std::uint64_t>(npair / 2);
  stats.wall_contacts = static_cast<std::uint64_t>(nwall);
  stats.max_overlap_fraction = maxov;
}

void Dem::Impl::compute_forces() {
  if (general) return forces<true, false, true>();
  const bool walls = nw > 0;
  if (friction) {
    if (mono) return walls ? forces<true, true, true>() : forces<true, true, false>();
    return walls ? forces<true, false, true>() : forces<true, false, false>();
  }
  if (mono) return walls ? forces<false, true, true>() : forces<false, true, false>();
  return walls ? forces<false, false, true>() : forces<false, false, false>();
}

std::string Dem::Impl::kernel_name() const {
  if (general) return "general";
  return fmt::format("{}_{}{}", friction ? "frictional" : "frictionless", mono ? "mono" : "polydisperse",
                     nw > 0 ? "_walls" : "");
}

template <bool Fric, bool Close>
int Dem::Impl::kick_drift_pass() {
  const std::size_t n = p.size();
  const double half = 0.5 * dt;
  const double h = dt;
  const double lim2 = 0.25 * skin * skin;
  int flags = 0;  // 1: non-finite velocity after the closing kick, 2: list rebuild needed
  const auto sn = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) reduction(| : flags) if (parallel())
  for (std::ptrdiff_t ii = 0; ii < sn; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const double im = inv_mass[i];
    double s = 0.0, d2 = 0.0;
    for (int d = 0; d < 3; ++d) {
      double& v = p.v[d][i];
      const double a = half * p.f[d][i] * im;
      if constexpr (Close) {
        v += a;  // closing kick of the previous step (as kick())
        s += v;
      }
      v += a;
      vp[d][i] = v + a;
      double& r = p.r[d][i];
      r += h * v;
      const double dd = r - r0[d][i];
      d2 += dd * dd;
    }
    if constexpr (Fric) {
      const double ii_ = inv_inertia[i];
      for (int d = 0; d < 3; ++d) {
        double& w = p.omega[d][i];
        const double a = half * p.torque[d][i] * ii_;
        if constexpr (Close) {
          w += a;
          s += w;
        }
        w += a;
        wp[d][i] = w + a;
      }
    }
    if (Close && !std::isfinite(s)) flags |= 1;
    if (!(d2 <= lim2)) flags |= 2;
  }
  return flags;
}

template <bool Fric>
bool Dem::Impl::kick() {
  const std::size_t n = p.size();
  const double half = 0.5 * dt;
  int bad = 0;
  const auto sn = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) reduction(| : bad) if (parallel())
  for (std::ptrdiff_t ii = 0; ii < sn; ++ii) {
    const auto i = static_cast<std::size_t>(ii);
    const double im = inv_mass[i];
    double s = 0.0;
    for (int d = 0; d < 3; ++d) {
      double& v = p.v[d][i];
      v += half * p.f[d][i] * im;
      s += v;
    }
    if constexpr (Fric) {
      const double ii_ = inv_inertia[i];
      for (int d = 0; d < 3; ++d) {
        double& w = p.omega[d][i];
        w += half * p.torque[d][i] * ii_;
        s += w;
      }
    }
    if (!std::isfinite(s)) bad = 1;
  }
  return bad == 0;
}

void Dem::Impl::throw_overlap() const {
  // Slow path: find the deepest contact and name it.
  const std::size_t n = p.size();
  double worst = -1.0;
  std::size_t wi = 0, wj = 0;
  int ww = -1;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = start[i]; k < start[i + 1]; ++k) {
      const std::size_t j = nbr[k];
      double r2 = 0.0;
      for (int d = 0; d < 3; ++d) r2 += (p.r[d][j] - p.r[d][i]) * (p.r[d][j] - p.r[d][i]);
      const double f =
          (p.radius[i] + p.radius[j] - std::sqrt(r2)) / (2.0 * std::min(p.radius[i], p.radius[j]));
      if (f > worst) {
        worst = f;
        wi = i;
        wj = j;
        ww = -1;
      }
    }
    for (std::size_t w = 0; w < static_cast<std::size_t>(nw); ++w) {
      const double dist = wall_n[3 * w] * p.r[0][i] + wall_n[3 * w + 1] * p.r[1][i] +
                          wall_n[3 * w + 2] * p.r[2][i] - wall_d[w];
      const double f = (p.radius[i] - dist) / (2.0 * p.radius[i]);
      if (f > worst) {
        worst = f;
        wi = i;
        ww = static_cast<int>(w);
      }
    }
  }
  const std::string head = fmt::format("dem: step {} (t = {:.6g} s): ", steps, time);
  const std::string tail = fmt::format(
      " is {:.4g} of the diameter, above max_overlap_fraction = {:.3g} (time step {:.4g} s too large for the "
      "stiffness, or the forces on the particles too strong)",
      worst, cfg.max_overlap_fraction, dt);
  if (ww >= 0)
    throw NumericalError(head +
                         fmt::format("overlap of particle id {} at {} with wall '{}'", p.id[wi],
                                     vec_text(p.r[0][wi], p.r[1][wi], p.r[2][wi]),
                                     cfg.walls[static_cast<std::size_t>(ww)].name) +
                         tail);
  throw NumericalError(head +
                       fmt::format("overlap of particles id {} at {} and id {} at {}", p.id[wi],
                                   vec_text(p.r[0][wi], p.r[1][wi], p.r[2][wi]), p.id[wj],
                                   vec_text(p.r[0][wj], p.r[1][wj], p.r[2][wj])) +
                       tail);
}

void Dem::Impl::throw_nonfinite() const {
  for (std::size_t i = 0; i < p.size(); ++i) {
    bool ok = true;
    for (int d = 0; d < 3; ++d)
      ok = ok && std::isfinite(p.v[d][i]) && std::isfinite(p.omega[d][i]) && std::isfinite(p.f[d][i]);
    if (!ok)
      throw NumericalError(
          fmt::format("dem: step {} (t = {:.6g} s): particle id {} at {} has a non-finite velocity ({}, {}, "
                      "{}) m/s or force "
                      "({}, {}, {}) N",
                      steps, time, p.id[i], vec_text(p.r[0][i], p.r[1][i], p.r[2][i]), p.v[0][i], p.v[1][i],
                      p.v[2][i], p.f[0][i], p.f[1][i], p.f[2][i]));
  }
  throw NumericalError(fmt::format("dem: step {}: non-finite state", steps));
}

void Dem::Impl::step(bool first, bool last) {
  const bool rot = friction || general;
  const double t0 = omp_get_wtime();
  bool need = rebuild_pending;
  if (first || !drift_done)
    need = (rot ? kick_drift_pass<true, false>() : kick_drift_pass<false, false>()) != 0;
  drift_done = false;
  rebuild_pending = false;
  const double t1 = omp_get_wtime();
  if (need) rebuild(friction || general ? history_from_lists() : OldHistory{}, true);
  const double t2 = omp_get_wtime();
  compute_forces();
  const double t3 = omp_get_wtime();
  const bool overlap_bad = stats.max_overlap_fraction > cfg.max_overlap_fraction;
  bool ok = true;
  if (last || overlap_bad) {
    ok = rot ? kick<true>() : kick<false>();
  } else {
    // This step's closing kick and the next step's kick-drift use the same forces: one pass over
    // the particles instead of two (the same operations in the same order: the same bits).
    const int r = rot ? kick_drift_pass<true, true>() : kick_drift_pass<false, true>();
    ok = (r & 1) == 0;
    drift_done = true;
    rebuild_pending = (r & 2) != 0;
  }
  const double t4 = omp_get_wtime();
  stats.time_integrate += (t1 - t0) + (t4 - t3);
  stats.time_lists += t2 - t1;
  stats.time_forces += t3 - t2;
  time += dt;
  ++steps;
  stats.steps = steps;
  if (!ok) throw_nonfinite();
  if (overlap_bad) throw_overlap();
}

// ---------------------------------------------------------------------------------------------------------

Dem::Dem(DemConfig config, Particles particles) : impl_(std::make_unique<Impl>()) {
  impl_->cfg = std::move(config);
  impl_->p = std::move(particles);
  impl_->setup();
}
Dem::~Dem() = default;
Dem::Dem(Dem&&) noexcept = default;
Dem& Dem::operator=(Dem&&) noexcept = default;

void Dem::step() {
  impl_->step(true, true);
}
void Dem::advance(std::uint64_t n) {
  for (std::uint64_t k = 0; k < n; ++k) impl_->step(k == 0, k + 1 == n);
}
double Dem::time() const {
  return impl_->time;
}
double Dem::dt() const {
  return impl_->dt;
}
double Dem::contact_time() const {
  return impl_->t_contact;
}
const DemConfig& Dem::config() const {
  return impl_->cfg;
}
Particles& Dem::particles() {
  return impl_->p;
}
const Particles& Dem::particles() const {
  return impl_->p;
}
const DemStats& Dem::stats() const {
  return impl_->stats;
}

double Dem::kinetic_energy() const {
  const auto& p = impl_->p;
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    double v2 = 0.0, w2 = 0.0;
    for (int d = 0; d < 3; ++d) {
      v2 += p.v[d][i] * p.v[d][i];
      w2 += p.omega[d][i] * p.omega[d][i];
    }
    e += 0.5 * p.mass[i] * v2 + 0.5 * p.inertia[i] * w2;
  }
  return e;
}

std::string Dem::kernel_name() const {
  return impl_->kernel_name();
}
void Dem::use_general_kernel(bool general) {
  impl_->general = general;
}

DemState Dem::state() const {
  const auto& m = *impl_;
  DemState s;
  s.particles = m.p;
  s.time = m.time;
  s.steps = m.steps;
  const std::size_t n = m.p.size();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = m.start[i]; k < m.start[i + 1]; ++k) {
      const double* xi = m.hist.data() + 3 * k;
      if (xi[0] == 0.0 && xi[1] == 0.0 && xi[2] == 0.0) continue;
      s.history_keys.push_back(m.p.id[i] << 32 | m.p.id[m.nbr[k]]);
      s.history_xi.insert(s.history_xi.end(), xi, xi + 3);
    }
    for (std::size_t w = 0; w < static_cast<std::size_t>(m.nw); ++w) {
      const double* xi = m.whist.data() + 3 * (static_cast<std::size_t>(m.nw) * i + w);
      if (xi[0] == 0.0 && xi[1] == 0.0 && xi[2] == 0.0) continue;
      s.history_keys.push_back(m.p.id[i] << 32 | (kWallKeyBase - w));
      s.history_xi.insert(s.history_xi.end(), xi, xi + 3);
    }
  }
  return s;
}

void Dem::set_state(const DemState& s) {
  auto& m = *impl_;
  MLFB_CHECK(s.history_xi.size() == 3 * s.history_keys.size(),
             "dem state: {} history values for {} keys (need 3 per key)", s.history_xi.size(),
             s.history_keys.size());
  // Re-validate the particles through a fresh set-up with the same configuration, then restore.
  Impl fresh;
  fresh.cfg = m.cfg;
  fresh.p = s.particles;
  fresh.general = m.general;
  fresh.setup(false);  // validates, builds lists (a state in contact overlaps; forces restored below)
  fresh.p.f = s.particles.f;
  fresh.p.torque = s.particles.torque;
  fresh.p.f_ext = s.particles.f_ext;
  fresh.time = s.time;
  fresh.steps = s.steps;
  fresh.stats = DemStats{};
  fresh.stats.steps = s.steps;
  fresh.stats.list_rebuilds = m.stats.list_rebuilds;
  fresh.last_sort_step = s.steps;
  // The setup may have sorted the particles: restore the stored order exactly and rebuild the lists
  // with the stored tangential springs (keys sorted by (id_a, id_b)).
  fresh.p.r = s.particles.r;
  fresh.p.v = s.particles.v;
  fresh.p.omega = s.particles.omega;
  fresh.p.radius = s.particles.radius;
  fresh.p.mass = s.particles.mass;
  fresh.p.inertia = s.particles.inertia;
  fresh.p.species = s.particles.species;
  fresh.p.tag = s.particles.tag;
  fresh.p.id = s.particles.id;
  fresh.vp = s.particles.v;
  fresh.wp = s.particles.omega;
  std::vector<std::size_t> order(s.history_keys.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return s.history_keys[a] < s.history_keys[b]; });
  OldHistory old;
  old.start.assign(fresh.max_id + 2, 0);
  std::vector<std::size_t> index_of(fresh.max_id + 1, 0);
  for (std::size_t i = 0; i < fresh.p.size(); ++i) index_of[fresh.p.id[i]] = i;
  fresh.whist.assign(3 * static_cast<std::size_t>(fresh.nw) * fresh.p.size(), 0.0);
  for (const std::size_t q : order) {
    const std::uint64_t a = s.history_keys[q] >> 32, b = s.history_keys[q] & 0xFFFFFFFFull;
    MLFB_CHECK(a <= fresh.max_id, "dem state: history key names unknown particle id {}", a);
    if (b > kWallKeyBase - 1024) {
      const std::uint64_t w = kWallKeyBase - b;
      MLFB_CHECK(w < static_cast<std::uint64_t>(fresh.nw), "dem state: history key names unknown wall {}", w);
      std::copy_n(s.history_xi.begin() + static_cast<std::ptrdiff_t>(3 * q), 3,
                  fresh.whist.begin() + static_cast<std::ptrdiff_t>(
                                            3 * (static_cast<std::size_t>(fresh.nw) * index_of[a] + w)));
    } else {
      ++old.start[a + 1];
      old.nb.push_back(b);
      old.xi.insert(old.xi.end(), s.history_xi.begin() + static_cast<std::ptrdiff_t>(3 * q),
                    s.history_xi.begin() + static_cast<std::ptrdiff_t>(3 * q + 3));
    }
  }
  for (std::size_t q = 1; q < old.start.size(); ++q) old.start[q] += old.start[q - 1];
  fresh.bin();
  fresh.build_lists(old);
  m = std::move(fresh);
}

// ---------------------------------------------------------------------------------------------------------

std::vector<Wall> box_walls(const Vec3& lo, const Vec3& hi, const std::vector<ContactParams>& params,
                            bool with_top) {
  static constexpr std::array<const char*, 6> kNames = {"x_low", "x_high", "distributor",
                                                        "top",   "z_low",  "z_high"};
  std::vector<Wall> walls;
  for (std::size_t f = 0; f < 6; ++f) {
    if (f == 3 && !with_top) continue;
    Wall w;
    w.name = kNames[f];
    const std::size_t ax = f / 2;
    w.normal = {0.0, 0.0, 0.0};
    w.normal[ax] = (f % 2 == 0) ? 1.0 : -1.0;
    w.point = lo;
    w.point[ax] = (f % 2 == 0) ? lo[ax] : hi[ax];
    w.params = params;
    walls.push_back(std::move(w));
  }
  return walls;
}

Particles fill_lattice(const Species& sp, int species_index, const Vec3& lo, const Vec3& hi, double spacing,
                       std::size_t max_count) {
  const double R = 0.5 * sp.diameter;
  MLFB_CHECK(sp.diameter > 0.0, "fill_lattice: species '{}' diameter = {} m must be > 0", sp.name,
             sp.diameter);
  MLFB_CHECK(spacing >= sp.diameter, "fill_lattice: spacing = {} m must be >= the diameter {} m (no overlap)",
             spacing, sp.diameter);
  std::array<std::size_t, 3> cnt{};
  for (int d = 0; d < 3; ++d) {
    const double len = hi[d] - lo[d] - 2.0 * R;
    MLFB_CHECK(len >= 0.0, "fill_lattice: box [{}, {}] along axis {} is narrower than one diameter {} m",
               lo[d], hi[d], d, sp.diameter);
    cnt[d] = static_cast<std::size_t>(std::floor(len / spacing * (1.0 + 1e-12))) + 1;
  }
  Particles p;
  // Fill from the bottom (y, the height) up, x fastest, so a count limit fills the lowest layers.
  for (std::size_t j = 0; j < cnt[1]; ++j)
    for (std::size_t k = 0; k < cnt[2]; ++k)
      for (std::size_t i = 0; i < cnt[0]; ++i) {
        if (max_count > 0 && p.size() >= max_count) return p;
        p.add(sp, species_index,
              {lo[0] + R + static_cast<double>(i) * spacing, lo[1] + R + static_cast<double>(j) * spacing,
               lo[2] + R + static_cast<double>(k) * spacing});
      }
  return p;
}

}  // namespace mlfb::dpm
