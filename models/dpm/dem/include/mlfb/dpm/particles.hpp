#pragma once
/// Particles of the discrete particle model as a structure of arrays.
///
/// Coordinates (whole DPM): x = bed width, y = height (gravity along -y), z = bed depth. The 2D gas grid
/// of a pseudo-2D bed is the x-y plane of the flow solver, one cell deep in z (thesis ch. 3).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace mlfb::dpm {

using Vec3 = std::array<double, 3>;

/// One particle species: size, material and a name (used in outputs: "small", "large", "glass_2.5mm").
struct Species {
  std::string name;        ///< species name
  double diameter = 0.0;   ///< [m]
  double density = 0.0;    ///< [kg/m3]
  double volume() const;   ///< [m3] pi d^3 / 6
  double mass() const;     ///< [kg]
  double inertia() const;  ///< [kg m2] 2/5 m R^2 (thesis eq. 3.6)
};

/// Particle state as a structure of arrays. Per-particle constants (radius, mass, inertia) are stored
/// so that kernels need no species lookup. `f_ext` is the external force other than gravity (gas drag
/// and pressure-gradient force, thesis eq. 3.9) that the gas coupling sets once per flow step and the
/// DEM keeps constant over its sub-steps. `id` is stable under sorting (contact history is keyed by it).
struct Particles {
  std::array<std::vector<double>, 3> r;       ///< [m] centre position
  std::array<std::vector<double>, 3> v;       ///< [m/s] translational velocity
  std::array<std::vector<double>, 3> omega;   ///< [rad/s] angular velocity
  std::array<std::vector<double>, 3> f;       ///< [N] force of the current step (contacts + gravity + f_ext)
  std::array<std::vector<double>, 3> torque;  ///< [N m] torque of the current step
  std::array<std::vector<double>, 3> f_ext;   ///< [N] external force held over DEM sub-steps (gas)
  std::vector<double> radius;                 ///< [m]
  std::vector<double> mass;                   ///< [kg]
  std::vector<double> inertia;                ///< [kg m2]
  std::vector<int> species;                   ///< index into the species table
  std::vector<int> tag;                       ///< user tag (colour layer), 0 by default
  std::vector<std::uint64_t> id;              ///< stable particle id (0..N-1 at creation)

  std::size_t size() const { return radius.size(); }
  /// Appends one particle at rest (unless `velocity` is given) with the next free id.
  void add(const Species& sp, int species_index, const Vec3& position, const Vec3& velocity = {},
           int tag = 0);
  /// Reorders all arrays: new particle k is old particle order[k] (a permutation of 0..N-1).
  void permute(const std::vector<std::size_t>& order);
  /// Total volume of the particles [m3].
  double total_volume() const;
};

}  // namespace mlfb::dpm
