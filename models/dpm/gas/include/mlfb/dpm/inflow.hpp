#pragma once
/// Distributor inflow of the CFD-DEM bed: the superficial gas velocity of each bottom gas cell, from a
/// uniform background, an optional central jet and an optional random fluctuation per cell and step
/// (thesis sections 3.5 and 5.3.1).
#include <cstdint>
#include <vector>

#include "mlfb/dpm/coupled.hpp"

namespace mlfb::dpm {

/// The velocity profile along the distributor (bottom row of nx gas cells over the bed width).
class Distributor {
 public:
  /// Throws InputError for a jet wider than the bed, a negative width,
  /// duration or start, and a fluctuation outside [0, 1).
  Distributor(int nx, double width, const Jet& jet, double fluctuation, std::uint64_t seed);

  /// Fraction of bottom cell i covered by the jet, in [0, 1] (the jet is centred in the bed).
  double jet_fraction(int i) const;
  /// Whether the jet is open at time t (start <= t < start + duration).
  bool jet_open(double t) const;

  /// Superficial velocities [m/s] of the nx bottom cells for the flow step whose mid-point time is
  /// `t_mid`, with background `u_background`: u_i = u_bg + f_i (u_jet - u_bg) while the jet is open
  /// (f_i = jet_fraction(i), so the jet's volume flow is exact for any grid), then, if the fluctuation
  /// a > 0, u_i (1 + a xi_i) with xi_i uniform in [-1, 1) from the counter-based stream (seed, draw, i),
  /// rescaled so that the total inflow stays sum_i u_i (the fluctuation moves gas between cells; the
  /// bed sees the set superficial velocity on average and at every step).
  std::vector<double> profile(double t_mid, double u_background, std::uint64_t draw) const;

 private:
  int nx_;
  double dx_;
  Jet jet_;
  double fluctuation_;
  std::uint64_t seed_;
  std::vector<double> frac_;
};

/// Uniform double in [0, 1) from the counter (seed, a, b) (SplitMix64 finaliser, Steele et al. 2014):
/// the same value on every run and after a restart, with no stream state to save.
double counter_uniform(std::uint64_t seed, std::uint64_t a, std::uint64_t b);

}  // namespace mlfb::dpm
