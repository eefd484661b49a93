// DEM integrator: free fall (exact for velocity Verlet), kernels (specialised = general, bitwise),
// thread-count and skin independence, restart, fills and bad input / instability messages.
#include <omp.h>

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "mlfb/core/error.hpp"
#include "mlfb/dpm/dem.hpp"

namespace mlfb::dpm {
namespace {

ContactParams glass(double mu) {
  ContactParams c;
  c.k_n = 1e4;
  c.e = 0.9;
  c.beta_0 = 0.33;
  c.mu = mu;
  return c;
}

/// A small pseudo-2D box (x width, y height, z depth) with six walls.
DemConfig box_config(const std::vector<Species>& sp, double mu, double W = 0.03, double H = 0.06,
                     double D = 0.006) {
  DemConfig cfg;
  cfg.species = sp;
  const std::size_t n = sp.size();
  cfg.pair.assign(n * n, glass(mu));
  std::vector<ContactParams> wp(n, glass(mu));
  cfg.walls = {{"x_low", {0, 0, 0}, {1, 0, 0}, wp}, {"x_high", {W, 0, 0}, {-1, 0, 0}, wp},
               {"floor", {0, 0, 0}, {0, 1, 0}, wp}, {"top", {0, H, 0}, {0, -1, 0}, wp},
               {"z_low", {0, 0, 0}, {0, 0, 1}, wp}, {"z_high", {0, 0, D}, {0, 0, -1}, wp}};
  cfg.domain_min = {0, 0, 0};
  cfg.domain_max = {W, H, D};
  cfg.contact_time_ratio = 0.1;
  return cfg;
}

Particles falling_bed(const std::vector<Species>& sp, std::size_t n_each, double W = 0.03, double H = 0.06,
                      double D = 0.006) {
  // Random in the lower half, thrown at the floor.
  std::vector<std::size_t> counts(sp.size(), n_each);
  Particles p = fill_random(sp, counts, {0, 0, 0}, {W, H / 2.0, D}, 11);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.v[0][i] = 0.1 * std::sin(static_cast<double>(i));
    p.v[1][i] = -0.5;
  }
  return p;
}

void expect_same(const Particles& a, const Particles& b) {
  ASSERT_EQ(a.size(), b.size());
  // Compare by id (the spatial sort may order the two runs differently).
  std::vector<std::size_t> ib(b.size());
  for (std::size_t i = 0; i < b.size(); ++i) ib[b.id[i]] = i;
  std::size_t bad = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::size_t j = ib[a.id[i]];
    for (int d = 0; d < 3; ++d)
      if (a.r[d][i] != b.r[d][j] || a.v[d][i] != b.v[d][j] || a.omega[d][i] != b.omega[d][j]) ++bad;
  }
  EXPECT_EQ(bad, 0u);
}

TEST(DpmDem, FreeFallIsExact) {
  // Constant force: velocity Verlet is exact, y = y0 - g t^2 / 2, v = -g t.
  Species sp{"glass", 2.5e-3, 2526.0};
  DemConfig cfg = box_config({sp}, 0.0, 0.1, 2.0, 0.1);
  Particles p;
  p.add(sp, 0, {0.05, 1.9, 0.05});
  Dem dem(cfg, p);
  dem.advance(1000);
  const double t = dem.time();
  EXPECT_NEAR(dem.particles().r[1][0], 1.9 - 0.5 * 9.81 * t * t, 1e-12);
  EXPECT_NEAR(dem.particles().v[1][0], -9.81 * t, 1e-12);
}

TEST(DpmDem, KernelNamesFollowTheScene) {
  Species a{"a", 2e-3, 2500.0}, b{"b", 3e-3, 2500.0};
  EXPECT_EQ(Dem(box_config({a}, 0.0), falling_bed({a}, 20)).kernel_name(), "frictionless_mono_walls");
  EXPECT_EQ(Dem(box_config({a}, 0.1), falling_bed({a}, 20)).kernel_name(), "frictional_mono_walls");
  EXPECT_EQ(Dem(box_config({a, b}, 0.1), falling_bed({a, b}, 20)).kernel_name(),
            "frictional_polydisperse_walls");
  Dem g(box_config({a}, 0.0), falling_bed({a}, 20));
  g.use_general_kernel(true);
  EXPECT_EQ(g.kernel_name(), "general");
}

// The specialised kernels give the same numbers as the general one.
TEST(DpmDem, SpecialisedKernelsEqualGeneralBitwise) {
  Species a{"a", 2e-3, 2500.0}, b{"b", 3e-3, 2500.0};
  for (const auto& [species, mu] : std::vector<std::pair<std::vector<Species>, double>>{
           {{a}, 0.0}, {{a}, 0.2}, {{a, b}, 0.0}, {{a, b}, 0.2}}) {
    const auto cfg = box_config(species, mu);
    const auto p = falling_bed(species, species.size() == 1 ? 150 : 60);
    Dem s(cfg, p), g(cfg, p);
    g.use_general_kernel(true);
    ASSERT_NE(s.kernel_name(), g.kernel_name());
    std::uint64_t contacts = 0;  // contact-steps over the run: the kernels did work
    for (int k = 0; k < 7000; ++k) {
      s.step();
      g.step();
      contacts += s.stats().contacts + s.stats().wall_contacts;
    }
    EXPECT_GT(contacts, 10000u) << s.kernel_name();
    expect_same(s.particles(), g.particles());
  }
}

TEST(DpmDem, SameBitsForAnyThreadCountSkinAndSortInterval) {
  Species a{"a", 2e-3, 2500.0}, b{"b", 3e-3, 2500.0};
  auto cfg = box_config({a, b}, 0.2);
  cfg.omp_min_particles = 0;  // threads even for this small bed
  const auto p = falling_bed({a, b}, 60);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  Dem one(cfg, p);
  one.advance(7000);
  omp_set_num_threads(2);
  Dem two(cfg, p);
  two.advance(7000);
  auto cfg2 = cfg;
  cfg2.skin = 1.2e-3;
  cfg2.sort_interval = 7;
  Dem other(cfg2, p);
  other.advance(7000);
  omp_set_num_threads(threads);
  expect_same(one.particles(), two.particles());
  expect_same(one.particles(), other.particles());
  EXPECT_NE(one.stats().list_rebuilds, other.stats().list_rebuilds);
}

TEST(DpmDem, RestartIsBitwise) {
  Species a{"a", 2e-3, 2500.0};
  const auto cfg = box_config({a}, 0.3);
  const auto p = falling_bed({a}, 300);
  Dem ref(cfg, p);
  ref.advance(9000);
  Dem first(cfg, p);
  first.advance(7000);
  const DemState st = first.state();
  EXPECT_GT(st.history_keys.size(), 20u);  // sticking and sliding contacts carry tangential springs
  Dem second(cfg, falling_bed({a}, 300));
  second.set_state(st);
  EXPECT_EQ(second.time(), first.time());
  second.advance(2000);
  expect_same(ref.particles(), second.particles());
}

TEST(DpmDem, BedSettlesOnTheFloor) {
  // A settled frictional bed: all particles at rest (kinetic energy of the bed falls by 1e6), the total
  // floor force equals the weight (the sum of the particle forces, gravity included, vanishes).
  Species a{"a", 2e-3, 2500.0};
  const auto cfg = box_config({a}, 0.3);
  Dem dem(cfg, falling_bed({a}, 200));
  const double ke_moving = dem.kinetic_energy();
  dem.advance(40000);
  EXPECT_LT(dem.kinetic_energy(), 1e-6 * ke_moving);
  // Time average over the small elastic vibration of the bed on its contacts.
  double fy = 0.0, weight = 0.0;
  const int n_avg = 2000;
  for (int k = 0; k < n_avg; ++k) {
    dem.step();
    for (std::size_t i = 0; i < dem.particles().size(); ++i) fy += dem.particles().f[1][i] / n_avg;
  }
  for (std::size_t i = 0; i < dem.particles().size(); ++i) weight += dem.particles().mass[i] * 9.81;
  EXPECT_LT(std::fabs(fy), 1e-3 * weight);
}

TEST(DpmDem, OverlappingInitialParticlesNameBothIds) {
  Species a{"a", 2e-3, 2500.0};
  Particles p;
  p.add(a, 0, {0.01, 0.01, 0.003});
  p.add(a, 0, {0.0115, 0.01, 0.003});
  try {
    Dem dem(box_config({a}, 0.0), p);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("id 0"), std::string::npos) << m;
    EXPECT_NE(m.find("id 1"), std::string::npos) << m;
  }
}

TEST(DpmDem, TimeStepAboveContactLimitIsRefusedWithTheLimit) {
  Species a{"a", 2e-3, 2500.0};
  auto cfg = box_config({a}, 0.0);
  Dem ok(cfg, falling_bed({a}, 5));
  const double limit = ok.dt();
  cfg.dt = 1.5 * limit;
  try {
    Dem dem(cfg, falling_bed({a}, 5));
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("contact limit"), std::string::npos) << m;
    EXPECT_NE(m.find(fmt::format("{:.6g}", limit)), std::string::npos) << m;
  }
  cfg.dt = 0.9 * limit;
  EXPECT_NO_THROW(Dem(cfg, falling_bed({a}, 5)));
}

TEST(DpmDem, ExcessiveOverlapStopsNamingTheParticle) {
  Species a{"a", 2e-3, 2500.0};
  Particles p;
  p.add(a, 0, {0.01, 0.0011, 0.003});
  p.add(a, 0, {0.02, 0.02, 0.003});
  Dem dem(box_config({a}, 0.0), p);
  dem.particles().f_ext[1][0] = -50.0;  // presses particle 0 into the floor: k_n xi = 50 N -> xi = 5 mm
  try {
    dem.advance(2000);
    FAIL() << "no error";
  } catch (const NumericalError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("particle id 0"), std::string::npos) << m;
    EXPECT_NE(m.find("floor"), std::string::npos) << m;
  }
}

TEST(DpmDem, NonFiniteStateStopsNamingTheParticle) {
  Species a{"a", 2e-3, 2500.0};
  Dem dem(box_config({a}, 0.0), falling_bed({a}, 10));
  dem.particles().f_ext[0][3] = std::nan("");
  const auto id = dem.particles().id[3];
  try {
    dem.advance(10);
    FAIL() << "no error";
  } catch (const NumericalError& e) {
    EXPECT_NE(std::string(e.what()).find(fmt::format("particle id {} ", id)), std::string::npos) << e.what();
  }
}

TEST(DpmFill, RandomFillHasNoOverlapAndIsDeterministic) {
  Species a{"a", 2e-3, 2500.0}, b{"b", 3e-3, 2500.0};
  const auto p = fill_random({a, b}, {200, 100}, {0, 0, 0}, {0.04, 0.04, 0.006}, 5);
  const auto q = fill_random({a, b}, {200, 100}, {0, 0, 0}, {0.04, 0.04, 0.006}, 5);
  ASSERT_EQ(p.size(), 300u);
  double min_gap = 1.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p.r[0][i], q.r[0][i]);
    for (int d = 0; d < 3; ++d) {
      EXPECT_GE(p.r[d][i], p.radius[i]);
    }
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      double r2 = 0.0;
      for (int d = 0; d < 3; ++d) r2 += (p.r[d][j] - p.r[d][i]) * (p.r[d][j] - p.r[d][i]);
      min_gap = std::min(min_gap, std::sqrt(r2) - p.radius[i] - p.radius[j]);
    }
  }
  EXPECT_GE(min_gap, 0.0);
  EXPECT_THROW(fill_random({b}, {5000}, {0, 0, 0}, {0.04, 0.04, 0.006}, 5), InputError);
}

TEST(DpmFill, LatticeCount) {
  Species a{"a", 2e-3, 2500.0};
  // Centres from R to L - R in steps of the spacing: floor((L - d) / s) + 1 per axis.
  const auto p = fill_lattice(a, 0, {0, 0, 0}, {0.0205, 0.0105, 0.0045}, 2.5e-3);
  EXPECT_EQ(p.size(), 8u * 4u * 2u);
  EXPECT_EQ(fill_lattice(a, 0, {0, 0, 0}, {0.0205, 0.0105, 0.0045}, 2.5e-3, 10).size(), 10u);
}

}  // namespace
}  // namespace mlfb::dpm
