#pragma once
/// CFD-DEM: the DEM particles with the volume-averaged gas of the flow solver (thesis eqs. 3.1-3.3, 3.9).
/// One flow step: porosity and momentum exchange coefficient beta from the particles mapped to the gas
/// cells, the gas solved with implicit drag, then the fluid force on each particle (drag + pressure
/// gradient) held while the DEM takes its sub-steps. Pseudo-2D beds: the gas grid is the x-y plane,
/// one cell over the bed depth z.
#include <memory>
#include <string>
#include <vector>

#include "mlfb/dpm/dem.hpp"
#include "mlfb/flow/flow.hpp"

namespace mlfb::dpm {

/// Central jet at the distributor (thesis Table 3.6: single bubble injection).
struct Jet {
  double width = 0.0;     ///< [m] jet width (centred in x); 0: no jet
  double velocity = 0.0;  ///< [m/s] superficial gas velocity in the jet
  double start = 0.0;     ///< [s] time the jet opens
  double duration = 0.0;  ///< [s] how long it stays open
};

/// The gas phase and its coupling.
struct GasSpec {
  int nx = 0, ny = 0;          ///< gas cells over the width (x) and height (y)
  double width = 0.0;          ///< [m] bed width (x)
  double height = 0.0;         ///< [m] bed height (y)
  double depth = 0.0;          ///< [m] bed depth (z), one gas cell
  double mu_g = 1.8e-5;        ///< [Pa s] gas viscosity
  double temperature = 293.15;  ///< [K] gas temperature (ideal gas, weakly compressible)
  double p_top = 101325.0;     ///< [Pa] pressure at the outlet (top)
  double molar_mass = 0.02897;  ///< [kg/mol] air
  std::string drag = "ergun_wen_yu";  ///< drag law from the closure registry (dimensionless F form)
  double u_background = 0.0;   ///< [m/s] uniform superficial inflow velocity at the distributor
  Jet jet;                     ///< optional central jet
  double inflow_fluctuation = 0.0;  ///< relative random fluctuation of the inflow per cell and step (5.3.1: 0.05)
  std::uint64_t seed = 1;           ///< seed of the inflow fluctuation stream
  double dt_flow = 1e-4;            ///< [s] flow time step; the DEM takes dt_flow / dem.dt() sub-steps
  bool pressure_gradient_force = true;  ///< the -V_p grad p term of eq. 3.9
  flow::SolverSpec solver;              ///< pressure/momentum solver settings (defaults sensible)
};

/// The coupled model. Owns the DEM and the flow solver.
class CfdDem {
 public:
  /// Throws InputError for an unknown drag name (listing the valid ones), a jet wider than the bed,
  /// dt_flow not a whole multiple of the DEM step, particles outside the gas grid.
  CfdDem(GasSpec gas, Dem dem);
  ~CfdDem();
  CfdDem(CfdDem&&) noexcept;
  CfdDem& operator=(CfdDem&&) noexcept;

  /// One flow step with its DEM sub-steps. Throws NumericalError (naming the cell or particle).
  void step();
  double time() const;
  double dt_flow() const;

  /// Changes the background superficial velocity (stages: mix, change, ramp).
  void set_background_velocity(double u);
  double background_velocity() const;

  Dem& dem();
  const Dem& dem() const;
  flow::FlowSolver& flow();
  const flow::FlowSolver& flow() const;
  const GasSpec& spec() const;

  /// Porosity per gas cell (interior cells, index i + nx * j) as last mapped from the particles.
  std::vector<double> porosity() const;
  /// Area-averaged pressure just above the distributor minus at the top of the bed domain [Pa].
  double pressure_drop() const;

  /// State for a bitwise restart (DEM state + flow state + time + RNG position).
  struct State {
    DemState dem;
    flow::FlowState flow;
    double time = 0.0;
    double u_background = 0.0;
    std::uint64_t rng_draws = 0;
  };
  State state() const;
  void set_state(const State& s);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace mlfb::dpm
