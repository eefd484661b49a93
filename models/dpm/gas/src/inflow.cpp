// Distributor inflow: background, central jet, random fluctuation (see inflow.hpp).
#include "mlfb/dpm/inflow.hpp"

#include <algorithm>
#include <cmath>

#include "mlfb/core/error.hpp"

namespace mlfb::dpm {

double counter_uniform(std::uint64_t seed, std::uint64_t a, std::uint64_t b) {
  // SplitMix64 finaliser (Steele, Lea & Flood 2014) over a combination of the three counters
  auto mix = [](std::uint64_t z) {
    z += 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  };
  const std::uint64_t z = mix(mix(mix(seed) ^ a) ^ b);
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

Distributor::Distributor(int nx, double width, const Jet& jet, double fluctuation, std::uint64_t seed)
    : nx_(nx), dx_(width / nx), jet_(jet), fluctuation_(fluctuation), seed_(seed) {
  MLFB_CHECK(nx >= 1 && width > 0.0, "gas: distributor needs nx >= 1 and width > 0 (got {}, {} m)", nx,
             width);
  MLFB_CHECK(jet.width >= 0.0 && jet.width <= width,
             "gas: jet.width = {} m must be in [0, bed width = {} m] (a jet wider than the bed)", jet.width,
             width);
  MLFB_CHECK(jet.start >= 0.0 && jet.duration >= 0.0,
             "gas: jet.start and jet.duration must be >= 0 s, got {} and {}", jet.start, jet.duration);
  MLFB_CHECK(std::isfinite(jet.velocity), "gas: jet.velocity must be finite, got {}", jet.velocity);
  MLFB_CHECK(fluctuation >= 0.0 && fluctuation < 1.0, "gas: inflow_fluctuation must be in [0, 1), got {}",
             fluctuation);
  frac_.assign(static_cast<std::size_t>(nx), 0.0);
  const double jlo = 0.5 * (width - jet.width), jhi = 0.5 * (width + jet.width);
  for (int i = 0; i < nx; ++i) {
    const double lo = i * dx_, hi = lo + dx_;
    const double ov = std::max(0.0, std::min(hi, jhi) - std::max(lo, jlo));
    frac_[static_cast<std::size_t>(i)] = std::clamp(ov / dx_, 0.0, 1.0);
  }
}

double Distributor::jet_fraction(int i) const {
  return frac_.at(static_cast<std::size_t>(i));
}

bool Distributor::jet_open(double t) const {
  return jet_.width > 0.0 && t >= jet_.start && t < jet_.start + jet_.duration;
}

std::vector<double> Distributor::profile(double t_mid, double u_background, std::uint64_t draw) const {
  std::vector<double> u(static_cast<std::size_t>(nx_), u_background);
  if (jet_open(t_mid))
    for (std::size_t i = 0; i < u.size(); ++i) u[i] += frac_[i] * (jet_.velocity - u_background);
  if (fluctuation_ > 0.0) {
    double total = 0.0, total_f = 0.0;
    for (std::size_t i = 0; i < u.size(); ++i) {
      total += u[i];
      const double xi = 2.0 * counter_uniform(seed_, draw, i) - 1.0;
      u[i] *= 1.0 + fluctuation_ * xi;
      total_f += u[i];
    }
    if (total_f != 0.0)
      for (double& v : u) v *= total / total_f;
  }
  return u;
}

}  // namespace mlfb::dpm
