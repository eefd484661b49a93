// Cost of the coupled CFD-DEM per simulated second on the thesis' 15 cm single-bubble bed (Tables 3.5
// and 3.6: 0.15 x 0.45 x 0.015 m, 15 x 45 gas cells, 2.5 mm glass beads, initial bed height 0.18 m,
// background 1.25 m/s, 1 cm central jet of 20 m/s, flow step 1e-4 s) and where the time goes (mapping,
// gas solve, fluid forces, DEM sub-steps). Prints one JSON object.
//
//   dpm_gas_cost [--t-end S] [--jet-start S] [--k-n N_PER_M] [--drag NAME]
//
// The bed starts as a lattice (spacing 1.02 d) holding the particle count of a 0.18 m bed at eps = 0.4;
// the run is short (default 0.02 s); the cost per simulated second is the measured wall time divided by
// the simulated time.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <numbers>
#include <string>

#include <nlohmann/json.hpp>

#include "mlfb/core/error.hpp"
#include "mlfb/dpm/coupled.hpp"

int main(int argc, char** argv) {
  using namespace mlfb::dpm;
  try {
    double t_end = 0.02, jet_start = 0.0, k_n = 5000.0;
    std::string drag = "ergun_wen_yu";
    for (int a = 1; a + 1 < argc; a += 2) {
      const std::string k = argv[a];
      const std::string v = argv[a + 1];
      if (k == "--t-end")
        t_end = std::stod(v);
      else if (k == "--jet-start")
        jet_start = std::stod(v);
      else if (k == "--k-n")
        k_n = std::stod(v);
      else if (k == "--drag")
        drag = v;
      else
        throw mlfb::InputError("dpm_gas_cost: unknown option " + k +
                               " (--t-end, --jet-start, --k-n, --drag)");
    }
    const double W = 0.15, H = 0.45, D = 0.015, d = 2.5e-3, rho_p = 2526.0;
    Species sp{"glass_2.5mm", d, rho_p};
    DemConfig cfg;
    cfg.species = {sp};
    // Table 3.5 collision parameters (particle-particle and particle-wall)
    ContactParams pp{k_n, 0.97, 0.33, 0.10};
    ContactParams pw{k_n, 0.97, 0.33, 0.09};
    cfg.pair = {pp};
    cfg.domain_min = {0.0, 0.0, 0.0};
    cfg.domain_max = {W, H, D};
    cfg.walls = box_walls(cfg.domain_min, cfg.domain_max, {pw});
    const double vp = std::numbers::pi * d * d * d / 6.0;
    const auto n = static_cast<std::size_t>(std::floor(0.6 * W * 0.18 * D / vp));
    Particles parts = fill_lattice(sp, 0, {0.0, 0.0, 0.0}, {W, H, D}, 1.02 * d, n);
    GasSpec gas;
    gas.nx = 15;
    gas.ny = 45;
    gas.dt_flow = 1e-4;
    gas.drag = drag;
    gas.u_background = 1.25;
    gas.jet = Jet{0.01, 20.0, jet_start, 0.15};
    const auto t0 = std::chrono::steady_clock::now();
    CfdDem sim(gas, make_dem_for_flow(cfg, parts, gas.dt_flow));
    const double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto steps = static_cast<long>(std::lround(t_end / gas.dt_flow));
    int max_outer = 0;
    long not_converged = 0;
    for (long s = 0; s < steps; ++s) {
      sim.step();
      max_outer = std::max(max_outer, sim.stats().outer_iterations);
      if (!sim.stats().gas_converged) ++not_converged;
    }
    const CfdDemTimings& tm = sim.timings();
    const double total = tm.mapping + tm.gas + tm.forces + tm.dem;
    const double sim_time = steps * gas.dt_flow;
    const char* omp = std::getenv("OMP_NUM_THREADS");
    nlohmann::ordered_json out;
    out["case"] = "15 cm single-bubble bed, thesis Tables 3.5-3.6";
    out["particles"] = sim.dem().particles().size();
    out["omp_num_threads"] = omp ? omp : "default";
    out["gas_cells"] = gas.nx * gas.ny;
    out["dt_flow"] = gas.dt_flow;
    out["dt_dem"] = sim.dem().dt();
    out["dem_substeps"] = sim.substeps();
    out["simulated_s"] = sim_time;
    out["setup_s"] = setup;
    out["wall_s"] = {
        {"mapping", tm.mapping}, {"gas", tm.gas}, {"forces", tm.forces}, {"dem", tm.dem}, {"total", total}};
    out["fraction"] = {{"mapping", tm.mapping / total},
                       {"gas", tm.gas / total},
                       {"forces", tm.forces / total},
                       {"dem", tm.dem / total}};
    out["wall_per_simulated_s"] = total / sim_time;
    out["particle_steps_per_s_dem"] =
        static_cast<double>(sim.dem().particles().size()) * static_cast<double>(tm.dem_steps) / tm.dem;
    out["gas_max_outer_iterations"] = max_outer;
    out["gas_steps_not_converged"] = not_converged;
    out["pressure_drop_pa"] = sim.pressure_drop();
    out["bed_weight_per_area_pa"] = static_cast<double>(n) * vp * (rho_p - 1.2) * 9.81 / (W * D);
    std::cout << out.dump(2) << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "dpm_gas_cost: " << e.what() << "\n";
    return mlfb::exit_code(e);
  }
}
