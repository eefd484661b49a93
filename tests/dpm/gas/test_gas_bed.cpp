// A small fluidised bed, two-way coupled: once fluidised, the gas carries the bed. Checked by the
// momentum balance of the particles (time-averaged vertical fluid force = weight) and of the gas
// (pressure drop over the bed, extrapolated to the distributor, minus the gas head = bed weight per
// area). Both are conservation laws of the coupled system; neither holds if the reaction of the drag
// or the pressure-gradient force is lost or double counted.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numbers>

#include "mlfb/dpm/coupled.hpp"

namespace {

using namespace mlfb::dpm;

TEST(DpmGasBed, FluidisedBedCarriesItsWeight) {
  const double W = 0.04, H = 0.12, D = 0.006, d = 2e-3, rho_p = 2526.0;
  Species sp{"glass_2mm", d, rho_p};
  DemConfig cfg;
  cfg.species = {sp};
  ContactParams pp{2000.0, 0.9, 0.33, 0.1};
  ContactParams pw{2000.0, 0.9, 1.0, 0.0};  // frictionless walls: they carry no weight
  cfg.pair = {pp};
  cfg.domain_min = {0.0, 0.0, 0.0};
  cfg.domain_max = {W, H, D};
  cfg.walls = box_walls(cfg.domain_min, cfg.domain_max, {pw});
  const std::size_t n = 900;
  Particles parts = fill_random({sp}, {n}, {0.0, 0.0, 0.0}, {W, 0.06, D}, 5);
  GasSpec gas;
  gas.nx = 8;
  gas.ny = 24;
  gas.dt_flow = 1e-4;
  gas.u_background = 1.6;  // about 1.5 u_mf of 2 mm glass beads
  CfdDem sim(gas, make_dem_for_flow(cfg, parts, gas.dt_flow));
  const double g = 9.81;
  const double vp = std::numbers::pi * d * d * d / 6.0;
  const double weight = static_cast<double>(n) * vp * rho_p * g;
  double fy = 0.0, dp0 = 0.0;
  long samples = 0;
  for (int s = 0; s < 4000; ++s) {
    sim.step();
    if (s < 2000) continue;  // 0.2 s to fluidise, 0.2 s averaged
    double f = 0.0;
    for (double x : sim.dem().particles().f_ext[1]) f += x;
    fy += f;
    const auto prof = sim.mean_pressure_profile();
    // linear extrapolation of the row means to the distributor (half a cell below row 0), minus the
    // hydrostatic head of the gas column itself (rho_g g H)
    const double p0 = prof[0] + 0.5 * (prof[0] - prof[1]);
    const double rho_g = sim.flow().rho()[sim.flow().index(1, 1)];
    const double dp_here = p0 - gas.p_top - rho_g * g * H;
    // bed_pressure_drop() is this with the row-mean gas density
    EXPECT_NEAR(sim.bed_pressure_drop(), dp_here, 1e-6 * std::abs(dp_here) + 1e-3);
    dp0 += dp_here;
    ++samples;
  }
  fy /= static_cast<double>(samples);
  dp0 /= static_cast<double>(samples);
  const double dp_weight = static_cast<double>(n) * vp * (rho_p - 1.2) * g / (W * D);
  std::cout << "fluid force / weight = " << fy / weight << ", dp / (bed weight / area) = " << dp0 / dp_weight
            << " (dp " << dp0 << " Pa, weight/area " << dp_weight << " Pa)\n";
  // a bubbling bed: the time average over 0.2 s scatters by a few per cent
  EXPECT_NEAR(fy / weight, 1.0, 0.05);
  EXPECT_NEAR(dp0 / dp_weight, 1.0, 0.05);
}

}  // namespace
