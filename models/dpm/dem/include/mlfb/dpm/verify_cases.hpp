#pragma once
/// The DEM verification experiments behind `mlfb verify dpm_normal_impact`, `dpm_oblique_impact` and
/// `dpm_energy`, callable directly (tests, benchmarks: the time-step-versus-error table).
#include <cstdint>

#include "mlfb/dpm/contact.hpp"
#include "mlfb/dpm/dem.hpp"

namespace mlfb::dpm {

/// Head-on impact of two equal spheres (or one sphere on a wall) without gravity.
struct NormalImpactSetup {
  double e = 0.9;            ///< [-] coefficient of normal restitution
  bool wall = false;         ///< sphere on a plane wall instead of two spheres
  double diameter = 2.5e-3;  ///< [m]
  double density = 2526.0;   ///< [kg/m3] glass
  double k_n = 1e4;          ///< [N/m]
  double v = 1.0;            ///< [m/s] approach speed (relative)
  double dt_ratio = 0.001;   ///< dt / t_contact (rebound error ~ dt / t_c from the dashpot jump at contact)
};
/// What the normal impact measured.
struct NormalImpactResult {
  double e_measured = 0.0;        ///< [-] separation / approach speed
  double contact_time = 0.0;      ///< [s] overlap duration (entry and exit interpolated between steps)
  double contact_time_ref = 0.0;  ///< [s] Table 3.1 t_contact,n
  double dt = 0.0;                ///< [s]
};
/// Runs the normal impact.
NormalImpactResult normal_impact(const NormalImpactSetup& s);

/// Oblique impact of a sphere without spin on a plane wall (Chung & Ooi 2011, test 4 defaults).
struct ObliqueImpactSetup {
  double angle_deg = 50.0;  ///< [deg] incidence from the wall normal
  double v = 3.9;           ///< [m/s] impact speed
  double radius = 2.5e-3;   ///< [m]
  double density = 4000.0;  ///< [kg/m3] alumina
  double e = 0.98;          ///< [-]
  double mu = 0.092;        ///< [-]
  double beta_0 = 1.0;  ///< [-] tangential restitution of the sticking spring (no effect in gross sliding)
  double k_n = 1e6;     ///< [N/m] (no effect in gross sliding)
  double dt_ratio = 0.005;  ///< dt / t_contact
};
/// Measured rebound with the analytic gross-sliding values.
struct ObliqueImpactResult {
  double tangential_restitution = 0.0;  ///< [-] v_t' / v_t of the centre
  double omega = 0.0;                   ///< [rad/s] spin about z (axis n x t)
  double rebound_angle_deg = 0.0;       ///< [deg] contact-point velocity from the normal
  ObliqueImpact analytic;               ///< oblique_impact_sliding()
};
/// Runs the oblique impact.
ObliqueImpactResult oblique_impact(const ObliqueImpactSetup& s);

/// Elastic (e = 1) frictionless spheres with random velocities in a box with six walls, no gravity.
struct EnergySetup {
  long n = 16;  ///< particles
  std::uint64_t steps = 100000;
  double diameter = 2.5e-3;  ///< [m]
  double density = 2526.0;   ///< [kg/m3]
  double k_n = 1e4;          ///< [N/m]
  double v = 2.0;            ///< [m/s] velocity components uniform in [-v, v]
  double dt_ratio = 0.001;   ///< dt / t_contact (energy error per collision ~ (dt/t_c)^2)
  std::uint64_t seed = 7;    ///< placement and velocities
};
/// Energies at the start and at the end (a contact-free instant).
struct EnergyResult {
  double e0 = 0.0;         ///< [J]
  double e1 = 0.0;         ///< [J]
  double rel_error = 0.0;  ///< |e1 - e0| / e0
  std::uint64_t steps = 0;
  std::uint64_t collisions = 0;  ///< contacts begun (particle-particle and particle-wall)
  double dt = 0.0;               ///< [s]
};
/// Runs the energy test.
EnergyResult energy_box(const EnergySetup& s);

/// Kinetic energy plus the elastic energy 1/2 k_n xi_n^2 of the normal springs in contact [J]
/// (all-pairs loop: for small verification systems).
double total_energy(const Dem& dem);

}  // namespace mlfb::dpm
