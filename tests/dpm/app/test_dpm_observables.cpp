// Observables of the DPM against analytic cases: porosity of known packings, a disc of high porosity
// (bubble diameter, centroid, rise velocity), known velocity distributions (granular temperature),
// segregated and mixed beds (relative segregation), ramps with a known u_mf (both criteria), and
// snapshot files read back by the PIV tool's reader.
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "mlfb/dpm/observables.hpp"
#include "mlfb/dpm/output.hpp"
#include "mlfb/piv/render.hpp"

namespace {

using mlfb::dpm::Particles;
using mlfb::dpm::PlaneGrid;

/// Appends one particle to all arrays (mass from the density; inertia 2/5 m R^2).
void push(Particles& p, double x, double y, double z, double vx, double vy, double vz, double radius,
          double density = 2500.0, int species = 0, int tag = 0) {
  const double m = density * 4.0 / 3.0 * std::numbers::pi * radius * radius * radius;
  const double r[3] = {x, y, z}, v[3] = {vx, vy, vz};
  for (std::size_t d = 0; d < 3; ++d) {
    p.r[d].push_back(r[d]);
    p.v[d].push_back(v[d]);
    p.omega[d].push_back(0.0);
    p.f[d].push_back(0.0);
    p.torque[d].push_back(0.0);
    p.f_ext[d].push_back(0.0);
  }
  p.radius.push_back(radius);
  p.mass.push_back(m);
  p.inertia.push_back(0.4 * m * radius * radius);
  p.species.push_back(species);
  p.tag.push_back(tag);
  p.id.push_back(p.id.size());
}

PlaneGrid grid(int nx, int ny, double dx, double dy, double depth) {
  PlaneGrid g;
  g.nx = nx;
  g.ny = ny;
  g.dx = dx;
  g.dy = dy;
  g.depth = depth;
  return g;
}

TEST(DpmObservables, PorosityOfKnownPackingEqualsVolumeBalance) {
  // 4 x 4 x 4 particles of d = 2 mm in a cell of 1 cm x 1 cm x 1 cm: eps = 1 - 64 pi d^3/6 / 1e-6.
  Particles p;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k)
        push(p, 0.00125 + 0.0025 * i, 0.00125 + 0.0025 * j, 0.00125 + 0.0025 * k, 0, 0, 0, 1e-3);
  const PlaneGrid g = grid(2, 1, 0.01, 0.01, 0.01);
  const auto eps = mlfb::dpm::porosity_field(p, g);
  const double expected = 1.0 - 64.0 * std::numbers::pi * 8e-9 / 6.0 / 1e-6;
  EXPECT_NEAR(eps[0], expected, 1e-12);
  EXPECT_DOUBLE_EQ(eps[1], 1.0);
  // Mean height of a uniform lattice: the middle of the layers; bed porosity from 2 <y> = 1 cm.
  EXPECT_NEAR(mlfb::dpm::mean_height(p), 0.005, 1e-15);
  EXPECT_NEAR(mlfb::dpm::bed_porosity(p, 0.0, 0.01, 0.01), expected, 1e-12);
}

/// Porosity field with a disc of eps = 1 (radius R, centre (xc, yc)) in a bed of eps = 0.4.
std::vector<double> disc_field(const PlaneGrid& g, double xc, double yc, double R) {
  std::vector<double> eps(g.cells(), 0.4);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const double x = (i + 0.5) * g.dx, y = (j + 0.5) * g.dy;
      if (std::hypot(x - xc, y - yc) < R) eps[static_cast<std::size_t>(i + g.nx * j)] = 1.0;
    }
  return eps;
}

TEST(DpmObservables, DiscOfHighPorosityGivesItsDiameterCentroidAndRiseVelocity) {
  const PlaneGrid g = grid(200, 300, 1e-3, 1e-3, 0.015);
  const double R = 0.03;
  auto eps = disc_field(g, 0.1, 0.12, R);
  auto bubbles = mlfb::dpm::find_bubbles(eps, g, 0.8);
  ASSERT_EQ(bubbles.size(), 1u);
  // Cells whose centres lie in the disc: area error ~ perimeter * dx / sqrt(N) -> well below 0.5% here.
  EXPECT_NEAR(bubbles[0].diameter, 2.0 * R, 0.005 * 2.0 * R);
  EXPECT_NEAR(bubbles[0].x, 0.1, 1e-9);  // symmetric disc on cell boundaries
  EXPECT_NEAR(bubbles[0].y, 0.12, 1e-9);
  EXPECT_NEAR(bubbles[0].aspect_ratio, 1.0, 1e-12);
  EXPECT_NEAR(bubbles[0].width, 0.06, 1e-12);

  // Tracking: the disc risen by 5 mm in 0.01 s -> 0.5 m/s.
  mlfb::dpm::BubbleTracker tracker(0.05);
  tracker.update(bubbles, 1.0);
  auto moved = mlfb::dpm::find_bubbles(disc_field(g, 0.1, 0.125, R), g, 0.8);
  tracker.update(moved, 1.01);
  ASSERT_EQ(moved.size(), 1u);
  EXPECT_NEAR(moved[0].rise_velocity, 0.5, 1e-9);
  EXPECT_EQ(moved[0].track, bubbles[0].track);
  // Restart of the tracker continues the same tracks.
  mlfb::dpm::BubbleTracker restored(0.05);
  restored.set_state(tracker.state());
  auto again = mlfb::dpm::find_bubbles(disc_field(g, 0.1, 0.13, R), g, 0.8);
  restored.update(again, 1.02);
  EXPECT_NEAR(again[0].rise_velocity, 0.5, 1e-9);
  EXPECT_EQ(again[0].track, bubbles[0].track);

  // An ellipse twice as tall as wide: aspect ratio 2 (to one cell).
  std::vector<double> ell(g.cells(), 0.4);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      const double x = (i + 0.5) * g.dx - 0.1, y = (j + 0.5) * g.dy - 0.15;
      if (x * x / (0.02 * 0.02) + y * y / (0.04 * 0.04) < 1.0)
        ell[static_cast<std::size_t>(i + g.nx * j)] = 1.0;
    }
  auto e = mlfb::dpm::find_bubbles(ell, g, 0.8);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NEAR(e[0].aspect_ratio, 2.0, 0.05);
  EXPECT_NEAR(e[0].diameter, 2.0 * std::sqrt(0.02 * 0.04), 0.01 * 2.0 * std::sqrt(0.02 * 0.04));
}

TEST(DpmObservables, RiseVelocityFitOverAWindowAveragesTheCentroidJumpsOfWholeCells) {
  // A disc of R = 3 cm rising at 0.7 m/s through 1 cm cells (the 15 cm bubble bed's gas grid), sampled
  // every 1 ms: the centroid of the cells inside the disc jumps when a row joins or leaves it.
  const PlaneGrid g = grid(15, 45, 0.01, 0.01, 0.015);
  const double R = 0.03, v = 0.7, dt = 1e-3, W = 0.02;
  mlfb::dpm::BubbleTracker fit(0.05, W), pair(0.05, 0.0);
  std::vector<double> t_s, err;  // sample times, centroid error y_c - y_true
  double sq_fit = 0.0, sq_pair = 0.0;
  int n_checked = 0;
  for (int k = 0; k <= 80; ++k) {
    const double t = k * dt, y = 0.1 + v * t;
    auto b1 = mlfb::dpm::find_bubbles(disc_field(g, 0.075, y, R), g, 0.8);
    auto b2 = b1;
    ASSERT_EQ(b1.size(), 1u);
    fit.update(b1, t);
    pair.update(b2, t);
    t_s.push_back(t);
    err.push_back(b1[0].y - y);
    if (t < W * (1.0 - 1e-9)) continue;
    // Least-squares slope error = sum (t_i - tbar) e_i / sum (t_i - tbar)^2 over the window's samples:
    // bounded by max|e| sum|t_i - tbar| / sum (t_i - tbar)^2, with max|e| measured here.
    const std::size_t first = t_s.size() - 21;
    double tbar = 0.0, e_max = 0.0;
    for (std::size_t i = first; i < t_s.size(); ++i) tbar += t_s[i] / 21.0;
    double s_abs = 0.0, s_sq = 0.0;
    for (std::size_t i = first; i < t_s.size(); ++i) {
      s_abs += std::abs(t_s[i] - tbar);
      s_sq += (t_s[i] - tbar) * (t_s[i] - tbar);
      e_max = std::max(e_max, std::abs(err[i]));
    }
    EXPECT_LE(std::abs(b1[0].rise_velocity - v), e_max * s_abs / s_sq + 1e-9) << "t = " << t;
    sq_fit += (b1[0].rise_velocity - v) * (b1[0].rise_velocity - v);
    sq_pair += (b2[0].rise_velocity - v) * (b2[0].rise_velocity - v);
    ++n_checked;
  }
  const double rms_fit = std::sqrt(sq_fit / n_checked), rms_pair = std::sqrt(sq_pair / n_checked);
  // The two-point difference is dominated by the jumps (one row of ~6 cells of 28 moves the centroid by
  // about 2 mm in 1 ms: errors of order 1 m/s); the 21-sample fit reduces them by sqrt(12/21) dt / W
  // = 0.04 for independent errors, less for these correlated ones: at least a factor 5 asked here.
  EXPECT_LT(rms_fit, 0.2 * rms_pair) << "fit " << rms_fit << " m/s, two-point " << rms_pair << " m/s";
  EXPECT_GT(rms_pair, 0.3);  // the case does exercise the jumps

  // Restart: state + history continue the same fit bitwise.
  mlfb::dpm::BubbleTracker restored(0.05, W);
  restored.set_state(fit.state());
  restored.set_history(fit.history());
  auto a = mlfb::dpm::find_bubbles(disc_field(g, 0.075, 0.1 + v * 0.081, R), g, 0.8);
  auto b = a;
  fit.update(a, 0.081);
  restored.update(b, 0.081);
  EXPECT_EQ(a[0].rise_velocity, b[0].rise_velocity);
  EXPECT_EQ(a[0].track, b[0].track);
}

TEST(DpmObservables, FreeboardAndTooSmallRegionsAreNotBubbles) {
  const PlaneGrid g = grid(20, 40, 0.01, 0.01, 0.015);
  std::vector<double> eps(g.cells(), 0.4);
  for (int j = 30; j < 40; ++j)
    for (int i = 0; i < 20; ++i) eps[static_cast<std::size_t>(i + 20 * j)] = 1.0;  // freeboard
  eps[5 + 20 * 10] = 0.9;  // one cell: below min_cells = 2
  EXPECT_TRUE(mlfb::dpm::find_bubbles(eps, g, 0.8, 2).empty());
  eps[6 + 20 * 10] = 0.9;
  const auto b = mlfb::dpm::find_bubbles(eps, g, 0.8, 2);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0].cells, 2);
  EXPECT_NEAR(b[0].area, 2e-4, 1e-15);
}

TEST(DpmObservables, GranularTemperatureOfKnownVelocities) {
  // Six equal particles in one cell with velocities U +- a along each axis: <C.C> = a^2, so
  // theta (eq. 3.14) = a^2 / 3 and the in-plane theta_2d (eqs. 2.14-2.18) = (2a^2/6 + 2a^2/6) / 2 = a^2/3.
  const double a = 0.3, U[3] = {0.5, -1.0, 2.0};
  Particles p;
  for (int d = 0; d < 3; ++d)
    for (int sgn : {-1, 1}) {
      double v[3] = {U[0], U[1], U[2]};
      v[d] += sgn * a;
      push(p, 0.005, 0.005, 0.005, v[0], v[1], v[2], 1e-3);
    }
  const PlaneGrid g = grid(1, 1, 0.01, 0.01, 0.01);
  const auto ct = mlfb::dpm::granular_temperature_cells(p, g, 2);
  EXPECT_NEAR(ct.theta[0], a * a / 3.0, 1e-14);
  EXPECT_NEAR(ct.theta_2d[0], a * a / 3.0, 1e-14);
  EXPECT_NEAR(ct.u_mean[0], U[0], 1e-14);
  EXPECT_NEAR(ct.u_mean[1], U[1], 1e-14);
  EXPECT_NEAR(ct.u_mean[2], U[2], 1e-14);
  // Per species (eq. 4.8): theta_n = (1/3) m_n <C_n^2> = m a^2 / 3 [J].
  const auto st = mlfb::dpm::granular_temperature_species(p, g, 1);
  EXPECT_NEAR(st.theta_n[0], p.mass[0] * a * a / 3.0, 1e-12 * p.mass[0]);
  EXPECT_NEAR(st.theta_n_per_kg[0], a * a / 3.0, 1e-14);
  EXPECT_NEAR(st.theta_s, st.theta_n[0], 1e-20);
}

TEST(DpmObservables, GranularTemperatureOfAMaxwellianSample) {
  // 20000 particles with Gaussian velocities of standard deviation sigma about a mean flow: theta =
  // sigma^2 within the sampling error (relative sd of a variance estimate sqrt(2/(3N)) = 0.6%; 3%).
  std::mt19937_64 rng(42);
  const double sigma = 0.05;
  std::normal_distribution<double> n(0.0, sigma);
  Particles p;
  for (int k = 0; k < 20000; ++k)
    push(p, 0.02, 0.02, 0.005, 1.0 + n(rng), n(rng), n(rng), 5e-4, 2500.0, k % 2);
  const PlaneGrid g = grid(1, 1, 0.04, 0.04, 0.01);
  const auto ct = mlfb::dpm::granular_temperature_cells(p, g, 2);
  EXPECT_NEAR(ct.theta[0], sigma * sigma, 0.03 * sigma * sigma);
  EXPECT_NEAR(ct.theta_2d[0], sigma * sigma, 0.03 * sigma * sigma);
  const auto st = mlfb::dpm::granular_temperature_species(p, g, 2);
  EXPECT_NEAR(st.theta_n_per_kg[0], sigma * sigma, 0.04 * sigma * sigma);
  EXPECT_NEAR(st.theta_n_per_kg[1], sigma * sigma, 0.04 * sigma * sigma);
}

/// Small (species 0) and large (species 1) particles uniformly spread over the height ranges given.
Particles binary_bed(double small_lo, double small_hi, double large_lo, double large_hi, int n_small,
                     int n_large, double r_small, double r_large) {
  Particles p;
  for (int k = 0; k < n_large; ++k)
    push(p, 0.01, large_lo + (k + 0.5) * (large_hi - large_lo) / n_large, 0.005, 0, 0, 0, r_large, 2500.0, 1);
  for (int k = 0; k < n_small; ++k)
    push(p, 0.02, small_lo + (k + 0.5) * (small_hi - small_lo) / n_small, 0.005, 0, 0, 0, r_small, 2500.0, 0);
  return p;
}

TEST(DpmObservables, RelativeSegregationOfSegregatedAndMixedBeds) {
  // Thesis eqs. 5.1-5.2. 25 vol% small (d 1.5 mm) and 75 vol% large (d 2.5 mm): volume per large
  // particle / small = (5/3)^3, so n_small / n_large = (1/3) (5/3)^3 = 125/81 -> 1250 small, 810 large.
  const double rs = 0.75e-3, rl = 1.25e-3;
  const int nl = 810, ns = 1250;
  const double H = 0.2, x_small = 0.25;
  // Small particles on top of the large ones: s = 1.
  const Particles seg = binary_bed((1 - x_small) * H, H, 0.0, (1 - x_small) * H, ns, nl, rs, rl);
  EXPECT_NEAR(mlfb::dpm::relative_segregation(seg, 0, 1, 0.0), 1.0, 1e-12);
  // Both spread over the whole bed: s = 0.
  const Particles mix = binary_bed(0.0, H, 0.0, H, ns, nl, rs, rl);
  EXPECT_NEAR(mlfb::dpm::relative_segregation(mix, 0, 1, 0.0), 0.0, 1e-12);
  // Inverted (small at the bottom): S = (0.125/0.625) -> s = (0.2 - 1) / (7/3 - 1) = -0.6.
  const Particles inv = binary_bed(0.0, x_small * H, x_small * H, H, ns, nl, rs, rl);
  EXPECT_NEAR(mlfb::dpm::relative_segregation(inv, 0, 1, 0.0), -0.6, 1e-12);
  EXPECT_NEAR(mlfb::dpm::relative_segregation(0.875, 0.375, 0.25), 1.0, 1e-12);
}

TEST(DpmObservables, UmfByTheHeightCriterionOfAKnownRamp) {
  // h = h0 up to u = 1.3 m/s, then h0 (1 + 0.01 (u - 1.3)): a 0.05% departure at u = 1.35 m/s.
  std::vector<double> u, h;
  for (int k = 0; k <= 2000; ++k) {
    u.push_back(k * 1e-3);
    h.push_back(u.back() < 1.3 ? 0.09 : 0.09 * (1.0 + 0.01 * (u.back() - 1.3)));
  }
  EXPECT_NEAR(mlfb::dpm::umf_height_criterion(u, h, 5e-4), 1.35, 1e-9);
  EXPECT_TRUE(std::isnan(mlfb::dpm::umf_height_criterion(u, std::vector<double>(u.size(), 0.09), 5e-4)));
}

namespace {

// A ramp over 0.01-2 m/s: dp = a u + b u^2 below u_mf = 1.2 m/s, the bed weight W = dp(u_mf) above;
// with `slug_dips`, 10 samples at 1.76-1.94 m/s where an erupting slug drops dp to 0.75 W (below the
// fit's 0.8 plateau fraction; seen in a 3 cm bed at 1.58 m/s). The fit must give a, b and u_mf exactly.
void expect_ergun_ramp_fit(bool slug_dips) {
  const double a = 1000.0, b = 500.0, umf = 1.2, W = a * umf + b * umf * umf;
  std::vector<double> u, dp;
  for (int k = 1; k <= 200; ++k) {
    u.push_back(k * 0.01);
    const bool dip = slug_dips && k >= 176 && k <= 194 && k % 2 == 0;
    dp.push_back(u.back() < umf ? a * u.back() + b * u.back() * u.back() : (dip ? 0.75 * W : W));
  }
  const auto r = mlfb::dpm::umf_pressure_plateau(u, dp);
  EXPECT_NEAR(r.plateau, W, 1e-9);
  EXPECT_NEAR(r.a, a, 1e-6);
  EXPECT_NEAR(r.b, b, 1e-6);
  EXPECT_NEAR(r.u_mf, umf, 1e-9);
  // The same fit against a given pressure: the weight gives u_mf back, 1.05 W a larger root.
  EXPECT_NEAR(mlfb::dpm::umf_at_pressure(r, W), umf, 1e-9);
  const double u105 = (-a + std::sqrt(a * a + 4.0 * b * 1.05 * W)) / (2.0 * b);
  EXPECT_NEAR(mlfb::dpm::umf_at_pressure(r, 1.05 * W), u105, 1e-9);
}

}  // namespace

TEST(DpmObservables, UmfByThePressurePlateauOfAnErgunCurve) {
  expect_ergun_ramp_fit(false);
  EXPECT_TRUE(std::isnan(mlfb::dpm::umf_at_pressure(mlfb::dpm::UmfPressure{}, 1000.0)));
}

TEST(DpmObservables, UmfFitIgnoresSlugDipsOfTheFluidisedBed) {
  // Counted in, such dips moved a 50/50 mixture's u_mf_weight from 0.957 to 1.263 m/s.
  expect_ergun_ramp_fit(true);
}

TEST(DpmObservables, LayerDriftCountsTaggedParticlesAboveTheInterface) {
  Particles p;
  for (int k = 0; k < 10; ++k) push(p, 0.005 + 0.01 * k, 0.01, 0.005, 0, 0, 0, 1e-3, 2500.0, 0, 1);
  p.r[1][4] = 0.05;  // one tagged particle carried up in the centre
  for (int k = 0; k < 10; ++k) push(p, 0.005 + 0.01 * k, 0.03, 0.005, 0, 0, 0, 1e-3, 2500.0, 0, 0);
  const auto d = mlfb::dpm::layer_drift(p, 1, 0.02, 0.01, 0.0, 0.1, 10);
  EXPECT_NEAR(d.fraction_above, 0.1, 1e-15);
  EXPECT_NEAR(d.mean_displacement, 0.004, 1e-15);
  // Highest tagged particle: the carried-up one in column 4.
  EXPECT_NEAR(d.profile_top[4], 0.051, 1e-15);
  EXPECT_NEAR(d.profile_top[0], 0.011, 1e-15);
  // Interface (tagged fraction 1/2 between bin centres, bins of 4 mm): column 0 has its tagged
  // particle at 0.01 and the untagged one at 0.03, so halfway; the central column 4 has no tagged
  // particle below its untagged one, so its interface is in the lowest occupied bin's lower half.
  EXPECT_NEAR(d.profile[0], 0.02, 1e-15);
  EXPECT_NEAR(d.profile[4], 0.015, 1e-15);
  EXPECT_NEAR(d.peak_height, 0.02, 1e-15);  // central band: columns 4 and 5
}

TEST(DpmObservables, LayerInterfaceIgnoresParticlesTossedAboveIt) {
  // One column of touching 2 mm spheres: tagged up to y = 0.02 (10 particles), untagged above up to
  // 0.06 (20 particles), and one tagged particle tossed to y = 0.2 (a splash or a bubble's roof).
  Particles p;
  for (int k = 0; k < 30; ++k)
    push(p, 0.005, 0.001 + 0.002 * k, 0.005, 0, 0, 0, 1e-3, 2500.0, 0, k < 10 ? 1 : 0);
  push(p, 0.005, 0.2, 0.005, 0, 0, 0, 1e-3, 2500.0, 0, 1);
  const auto d = mlfb::dpm::layer_drift(p, 1, 0.02, 0.01, 0.0, 0.01, 1);
  EXPECT_NEAR(d.profile_top[0], 0.201, 1e-15);
  // The interface is at 0.02 to within half a bin (bins of 4 mm: tagged fractions 1, 1, 1, 1, 1, 0 ...
  // with bin centres 2, 6, ..., 18, 22 mm, so 1/2 is crossed at 20 mm).
  EXPECT_NEAR(d.profile[0], 0.02, 2e-3);
  EXPECT_NEAR(d.peak_height, d.profile[0], 1e-15);
}

TEST(DpmObservables, SnapshotsReadBackByThePivReaderInItsAxes) {
  Particles p;
  push(p, 0.01, 0.05, 0.002, 0.1, 0.2, 0.3, 1e-3, 2500.0, 1);
  push(p, 0.03, 0.07, 0.004, -0.1, -0.2, -0.3, 1.25e-3, 2500.0, 0);
  const auto dir = std::filesystem::temp_directory_path() / "mlfb_dpm_snapshot_test";
  std::filesystem::create_directories(dir);
  const auto file = dir / "snapshots.h5";
  {
    mlfb::dpm::SnapshotWriter w(file, {0.0, 0.0, 0.0}, {0.15, 0.45, 0.015});
    w.write(10, 0.001, p);
    w.write(20, 0.002, p);
    w.close();
  }
  const auto names = mlfb::piv::list_snapshots(file.string());
  ASSERT_EQ(names.size(), 2u);
  const auto s = mlfb::piv::read_snapshot(file.string(), "20");
  EXPECT_DOUBLE_EQ(s.time, 0.002);
  ASSERT_EQ(s.position.size(), 2u);
  // PIV axes: x = width, y = depth, z = up.
  EXPECT_DOUBLE_EQ(s.position[0][0], 0.01);
  EXPECT_DOUBLE_EQ(s.position[0][1], 0.002);
  EXPECT_DOUBLE_EQ(s.position[0][2], 0.05);
  EXPECT_DOUBLE_EQ(s.velocity[1][2], -0.2);
  EXPECT_DOUBLE_EQ(s.diameter[1], 2.5e-3);
  EXPECT_EQ(s.species[0], 1);
  EXPECT_DOUBLE_EQ(s.domain_max[2], 0.45);
  EXPECT_DOUBLE_EQ(s.domain_max[1], 0.015);
  std::filesystem::remove_all(dir);
}

}  // namespace
