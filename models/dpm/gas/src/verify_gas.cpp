// Verification cases of the CFD-DEM gas coupling (`mlfb verify CASE`):
//   dpm_terminal_velocity: a single sphere settling from rest in still air reaches the terminal velocity
//     of the same drag law's single-particle limit (phi -> 0);
//   dpm_ergun_bed: gas through a fixed packed bed of particles; pressure gradient against Ergun (1952)
//     at the bed's own porosity.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "mlfb/closures/drag.hpp"
#include "mlfb/core/error.hpp"
#include "mlfb/core/verify.hpp"
#include "mlfb/dpm/coupled.hpp"

namespace mlfb::dpm {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kGasConstant = 8.314462618;  // [J/(mol K)]

/// Ideal-gas density at the outlet pressure of a GasSpec [kg/m3].
double gas_density(const GasSpec& g) {
  return g.p_top * g.molar_mass / (kGasConstant * g.temperature);
}

/// Terminal velocity of a lone sphere from the force balance (rho_p - rho_g) V g = 3 pi mu d F(0, Re) v
/// with Re = rho_g d v / mu (the drag law at phi -> 0, eps -> 1; the buoyancy is the -V grad p of the
/// hydrostatic gas), by bisection [m/s].
double terminal_velocity(closures::DragLaw law, double d, double rho_p, double rho_g, double mu, double g) {
  const double vol = kPi * d * d * d / 6.0;
  const double weight = (rho_p - rho_g) * vol * g;
  auto excess = [&](double v) { return 3.0 * kPi * mu * d * law(0.0, rho_g * d * v / mu) * v - weight; };
  double lo = 0.0, hi = 1.0;
  while (excess(hi) < 0.0) hi *= 2.0;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (excess(mid) < 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

DemConfig dem_box(const Species& sp, const Vec3& hi, double k_n) {
  DemConfig c;
  c.species = {sp};
  ContactParams cp;
  cp.k_n = k_n;
  cp.e = 0.9;
  cp.beta_0 = 1.0;
  cp.mu = 0.0;
  c.pair = {cp};
  c.domain_min = {0.0, 0.0, 0.0};
  c.domain_max = hi;
  c.walls = box_walls(c.domain_min, hi, {cp}, /*with_top=*/false);
  return c;
}

// ---------------------------------------------------------------------------------------------
VerifyResult run_terminal_velocity(const VerifyParams& prm) {
  const double d = prm.number("d", 1e-5, 1e-3);
  const double rho_p = prm.number("density", 100.0, 20000.0);
  const std::string drag = prm.text("drag");
  const double dt_flow = prm.number("dt_flow", 1e-5, 1e-2);
  const double tol = prm.number("tol", 0.0, 1.0);
  double t_end = prm.number("t_end", 0.0, 100.0);
  const double cell = prm.number("cell", 1e-3, 0.1);
  GasSpec gas;
  gas.drag = drag;
  gas.dt_flow = dt_flow;
  const closures::DragLaw law = closures::drag_law(drag);
  const double rho_g = gas_density(gas), g = 9.81;
  const double v_t = terminal_velocity(law, d, rho_p, rho_g, gas.mu_g, g);
  const double re_t = rho_g * d * v_t / gas.mu_g;
  // relaxation time at the terminal state: m / (3 pi mu d F) (the slip relaxes as exp(-t / tau) near it)
  const double tau = rho_p * kPi * d * d * d / 6.0 / (3.0 * kPi * gas.mu_g * d * law(0.0, re_t));
  if (t_end == 0.0) t_end = 10.0 * tau;
  // box: 4 gas cells wide and deep, the sphere on the centreline. In the unresolved (volume-averaged)
  // CFD-DEM the walls act on the sphere only through the cell-averaged gas velocity, which the sphere's
  // own drag raises by F_d / (v_t rho_g dx dz) ~ 1e-5 m/s (reported as max_gas_velocity), and the
  // porosity of its cell is 1 - V_p / V_cell ~ 1 - 1e-7: both far below the 1% tolerance. The box is
  // tall enough for the fall plus 10 cells of gas above the start.
  const double W = 4.0 * cell;
  const double fall = 1.2 * v_t * t_end;
  const int ny = static_cast<int>(std::ceil((fall + 10.0 * cell) / cell));
  const double H = ny * cell;
  Species sp{"sphere", d, rho_p};
  Particles parts;
  parts.add(sp, 0, {0.5 * W, H - 5.0 * cell, 0.5 * W});
  // no contacts happen: a soft spring (k_n = 0.01 N/m) only sets the DEM step (about 25 per flow step)
  Dem dem = make_dem_for_flow(dem_box(sp, {W, H, W}, 0.01), parts, dt_flow);
  gas.nx = 4;
  gas.ny = ny;
  gas.u_background = 0.0;  // closed bottom: still gas
  CfdDem sim(gas, std::move(dem));
  const auto nsteps = static_cast<long>(std::ceil(t_end / dt_flow));
  double v_half = 0.0;
  for (long s = 0; s < nsteps; ++s) {
    sim.step();
    if (s == nsteps / 2) v_half = -sim.dem().particles().v[1][0];
  }
  const Particles& P = sim.dem().particles();
  const double v_meas = -P.v[1][0];
  // gas velocity the particle's own drag induced in its cells (volume-averaged, at the particle)
  const auto eps = sim.porosity();
  double eps_min = 1.0;
  for (double e : eps) eps_min = std::min(eps_min, e);
  const auto& vg = sim.flow().v();
  double v_gas = 0.0;
  for (double x : vg) v_gas = std::max(v_gas, std::abs(x));
  const double err = std::abs(v_meas - v_t) / v_t;
  VerifyResult out;
  out.metrics["v_terminal"] = v_meas;
  out.metrics["v_terminal_rel_error"] = err;
  out.metrics["v_at_half_time"] = v_half;
  out.metrics["re_terminal"] = re_t;
  out.metrics["relaxation_time_s"] = tau;
  out.metrics["t_end_s"] = nsteps * dt_flow;
  out.metrics["fall_m"] = (H - 5.0 * cell) - P.r[1][0];
  out.metrics["max_gas_velocity"] = v_gas;
  out.metrics["min_cell_porosity"] = eps_min;
  out.metrics["dem_substeps"] = sim.substeps();
  out.metrics["wall_gas_s"] = sim.timings().gas;
  out.metrics["wall_dem_s"] = sim.timings().dem;
  out.reference["source"] =
      "force balance (rho_p - rho_g) V g = 3 pi mu d F(phi -> 0, Re) v of the same drag law (thesis eqs. "
      "3.9-3.13; for ergun_wen_yu / wen_yu the Schiller-Naumann C_D of Table 3.2)";
  out.reference["v_terminal"] = v_t;
  out.reference["tolerance"] = tol;
  out.passed = err <= tol;
  return out;
}

const VerifyRegistrar terminal_reg{
    "dpm_terminal_velocity",
    VerifyCase{"single sphere settling from rest in still air (CFD-DEM, two-way coupled): terminal velocity "
               "against the drag law's single-particle limit",
               {{"d", "1e-4", "particle diameter [m] (1e-5 .. 1e-3)"},
                {"density", "2526", "particle density [kg/m3]"},
                {"drag", "ergun_wen_yu", "drag law (closure registry name)"},
                {"dt_flow", "1e-3", "flow time step [s]"},
                {"t_end", "0", "simulated time [s]; 0: 10 relaxation times"},
                {"cell", "0.01", "gas cell size [m]"},
                {"tol", "0.01", "accepted relative error of the terminal velocity"}},
               run_terminal_velocity}};

// ---------------------------------------------------------------------------------------------
VerifyResult run_ergun_bed(const VerifyParams& prm) {
  const double U = prm.number("u", 1e-3, 20.0);
  const double d = prm.number("d", 1e-4, 1e-2);
  const double ratio = prm.number("spacing", 1.0, 2.0);
  const long layers = prm.integer("layers", 8, 400);
  const std::string mapping = prm.choice("mapping", {"sphere", "cube"});
  const std::string drag = prm.text("drag");
  const double tol = prm.number("tol", 0.0, 1.0);
  MLFB_CHECK(layers % 4 == 0,
             "dpm_ergun_bed: layers must be a multiple of 4 (4 lattice layers per gas cell), got {}", layers);
  // simple cubic lattice of spacing s = ratio d: 16 x layers x 4 particles, gas cells of 4 s x 4 s, so
  // every cell inside the bed holds the same whole number of particles (exact porosity with either
  // mapping), 5 empty cells above the bed
  const double s = ratio * d;
  const int px = 16, pz = 4;
  const double W = px * s, D = pz * s, L = static_cast<double>(layers) * s;
  const int nb = static_cast<int>(layers / 4);
  const int ny = nb + 5;
  const double H = ny * 4.0 * s;
  Species sp{"bead", d, 2500.0};
  Particles parts;
  for (long b = 0; b < layers; ++b)
    for (int a = 0; a < px; ++a)
      for (int c = 0; c < pz; ++c)
        parts.add(sp, 0, {(a + 0.5) * s, (static_cast<double>(b) + 0.5) * s, (c + 0.5) * s});
  const std::size_t n = parts.size();
  GasSpec gas;
  gas.nx = 4;
  gas.ny = ny;
  gas.drag = drag;
  gas.mapping = mapping;
  gas.u_background = U;
  gas.dt_flow = 2e-3;
  Dem dem = make_dem_for_flow(dem_box(sp, {W, H, D}, 1e4), parts, gas.dt_flow);
  CfdDem sim(gas, std::move(dem));
  // gas to steady state with the particles held: until dp changes by < 1e-9 relative over 10 steps
  double dp_old = 0.0;
  int steps = 0;
  bool steady = false;
  while (steps < 3000) {
    sim.step_gas_only(10);
    steps += 10;
    const double dp = sim.pressure_drop();
    if (steps > 20 && std::abs(dp - dp_old) <= 1e-9 * std::abs(dp)) {
      steady = true;
      break;
    }
    dp_old = dp;
  }
  const auto prof = sim.mean_pressure_profile();
  const double dy = 4.0 * s;
  // gradient inside the bed away from its bottom and top rows
  const int j0 = 1, j1 = nb - 2;
  const double dpdy =
      (prof[static_cast<std::size_t>(j1)] - prof[static_cast<std::size_t>(j0)]) / ((j1 - j0) * dy);
  // gas density and superficial velocity at mid-bed: the mass flux rho_in U is the same in every row
  // at steady state (weakly compressible gas: rho changes by dp / p ~ 1e-3 over the bed)
  const auto& rho = sim.flow().rho();
  const int jm = nb / 2;
  double rho_mid = 0.0, rho_in = 0.0;
  for (int I = 1; I <= gas.nx; ++I) {
    rho_mid += rho[sim.flow().index(I, jm + 1)] / gas.nx;
    rho_in += rho[sim.flow().index(I, 1)] / gas.nx;
  }
  const double U_mid = rho_in * U / rho_mid;
  const double eps_bed = 1.0 - static_cast<double>(n) * kPi * d * d * d / 6.0 / (W * D * L);
  const double phi = 1.0 - eps_bed, mu = gas.mu_g;
  // Ergun (1952): -dp/dz = 150 mu phi^2 U / (eps^3 d^2) + 1.75 rho phi U^2 / (eps^3 d)
  const double ergun = 150.0 * mu * phi * phi * U_mid / (eps_bed * eps_bed * eps_bed * d * d) +
                       1.75 * rho_mid * phi * U_mid * U_mid / (eps_bed * eps_bed * eps_bed * d);
  // the gas carries its own weight too: -dp/dy = drag / eps + rho g
  const double g = 9.81;
  const double measured = -dpdy - rho_mid * g;
  const double err = std::abs(measured - ergun) / ergun;
  const auto eps = sim.porosity();
  double e_lo = 1.0, e_hi = 0.0;
  for (int j = 0; j < nb; ++j)
    for (int i = 0; i < gas.nx; ++i) {
      const double e = eps[static_cast<std::size_t>(i + gas.nx * j)];
      e_lo = std::min(e_lo, e);
      e_hi = std::max(e_hi, e);
    }
  VerifyResult out;
  out.metrics["steady"] = steady;
  out.metrics["flow_steps"] = steps;
  out.metrics["particles"] = n;
  out.metrics["eps_bed"] = eps_bed;
  out.metrics["eps_cells_min"] = e_lo;
  out.metrics["eps_cells_max"] = e_hi;
  out.metrics["dpdy_drag"] = measured;
  out.metrics["dpdy_rel_error"] = err;
  out.metrics["pressure_drop"] = sim.pressure_drop();
  out.metrics["pressure_drop_ergun_bed"] = ergun * L;
  out.metrics["superficial_velocity_mid"] = U_mid;
  out.metrics["wall_gas_s"] = sim.timings().gas;
  out.metrics["wall_mapping_s"] = sim.timings().mapping;
  out.reference["source"] =
      "Ergun (1952), Chem. Eng. Prog. 48:89: -dp/dz = 150 mu phi^2 U/(eps^3 d^2) + 1.75 rho phi U^2/(eps^3 "
      "d) "
      "at the bed's porosity 1 - N V_p / V_bed";
  out.reference["dpdy_ergun"] = ergun;
  out.reference["tolerance"] = tol;
  out.passed = steady && err <= tol;
  return out;
}

const VerifyRegistrar ergun_bed_reg{
    "dpm_ergun_bed",
    VerifyCase{
        "gas through a fixed simple-cubic packed bed of DPM particles: pressure gradient against Ergun "
        "(1952) at the bed's own porosity",
        {{"u", "0.5", "superficial gas velocity [m/s]"},
         {"d", "2.5e-3", "particle diameter [m]"},
         {"spacing", "1.0", "lattice spacing / d (1: touching, eps = 1 - pi/6)"},
         {"layers", "40", "particle layers (multiple of 4)"},
         {"mapping", "sphere", "porosity mapping: sphere | cube"},
         {"drag", "ergun", "drag law (closure registry name)"},
         {"tol", "0.03", "accepted relative error of the pressure gradient"}},
        run_ergun_bed}};

}  // namespace
}  // namespace mlfb::dpm
