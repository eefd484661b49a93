// Species constants and the structure-of-arrays particle container.
#include "mlfb/dpm/particles.hpp"

#include <numbers>

#include "mlfb/core/error.hpp"

namespace mlfb::dpm {

double Species::volume() const {
  return std::numbers::pi / 6.0 * diameter * diameter * diameter;
}
double Species::mass() const {
  return density * volume();
}
double Species::inertia() const {
  return 0.4 * mass() * 0.25 * diameter * diameter;
}  // thesis eq. 3.6

void Particles::add(const Species& sp, int species_index, const Vec3& position, const Vec3& velocity,
                    int tag_) {
  // Ids stay a permutation of 0..N-1 under permute(), so size() is the next free one (Dem checks uniqueness).
  const std::uint64_t next = id.size();
  for (int d = 0; d < 3; ++d) {
    r[d].push_back(position[d]);
    v[d].push_back(velocity[d]);
    omega[d].push_back(0.0);
    f[d].push_back(0.0);
    torque[d].push_back(0.0);
    f_ext[d].push_back(0.0);
  }
  radius.push_back(0.5 * sp.diameter);
  mass.push_back(sp.mass());
  inertia.push_back(sp.inertia());
  species.push_back(species_index);
  tag.push_back(tag_);
  id.push_back(next);
}

namespace {
template <class T>
void apply(std::vector<T>& a, const std::vector<std::size_t>& order) {
  if (a.empty()) return;
  std::vector<T> b(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) b[k] = a[order[k]];
  a.swap(b);
}
}  // namespace

void Particles::permute(const std::vector<std::size_t>& order) {
  MLFB_CHECK(order.size() == size(), "Particles::permute: order has {} entries for {} particles",
             order.size(), size());
  for (int d = 0; d < 3; ++d) {
    apply(r[d], order);
    apply(v[d], order);
    apply(omega[d], order);
    apply(f[d], order);
    apply(torque[d], order);
    apply(f_ext[d], order);
  }
  apply(radius, order);
  apply(mass, order);
  apply(inertia, order);
  apply(species, order);
  apply(tag, order);
  apply(id, order);
}

double Particles::total_volume() const {
  double s = 0.0;
  for (const double R : radius) s += 4.0 / 3.0 * std::numbers::pi * R * R * R;
  return s;
}

}  // namespace mlfb::dpm
