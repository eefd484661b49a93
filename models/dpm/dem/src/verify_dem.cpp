// Verification cases of the DEM (`mlfb verify dpm_normal_impact | dpm_oblique_impact | dpm_energy`):
// single contacts against the analytic linear spring-dashpot solution (thesis Table 3.1), the gross-
// sliding oblique impact of Chung & Ooi (2011, test 4; VALIDATION.md) and energy conservation of an
// elastic frictionless gas of spheres in a box.
#include <cmath>
#include <numbers>

#include "mlfb/core/error.hpp"
#include "mlfb/core/rng.hpp"
#include "mlfb/core/verify.hpp"
#include "mlfb/dpm/contact.hpp"
#include "mlfb/dpm/dem.hpp"
#include "mlfb/dpm/verify_cases.hpp"

namespace mlfb::dpm {
namespace {

Wall plane(const std::string& name, const Vec3& point, const Vec3& normal, const ContactParams& cp) {
  return Wall{name, point, normal, {cp}};
}

}  // namespace

NormalImpactResult normal_impact(const NormalImpactSetup& s) {
  MLFB_CHECK(s.e > 0.0 && s.e <= 1.0, "dpm_normal_impact: e = {} must lie in (0, 1]", s.e);
  MLFB_CHECK(s.dt_ratio > 0.0 && s.dt_ratio <= 0.2, "dpm_normal_impact: dt_ratio = {} must lie in (0, 0.2]",
             s.dt_ratio);
  Species sp{"glass", s.diameter, s.density};
  ContactParams cp;
  cp.k_n = s.k_n;
  cp.e = s.e;
  DemConfig cfg;
  cfg.species = {sp};
  cfg.pair = {cp};
  cfg.gravity = {0.0, 0.0, 0.0};
  const double L = 10.0 * s.diameter;
  cfg.domain_min = {-L, -L, -L};
  cfg.domain_max = {L, L, L};
  cfg.contact_time_ratio = s.dt_ratio;
  cfg.max_overlap_fraction = 0.5;
  const double R = 0.5 * s.diameter;
  const double gap = 0.25 * R;  // initial surface gap
  Particles p;
  double m_eff = sp.mass();
  if (s.wall) {
    cfg.walls.push_back(plane("floor", {0.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, cp));
    cfg.domain_min[1] = 0.0;
    p.add(sp, 0, {0.0, R + gap, 0.0}, {0.0, -s.v, 0.0});
  } else {
    m_eff = 0.5 * sp.mass();
    p.add(sp, 0, {-R - 0.5 * gap, 0.0, 0.0}, {0.5 * s.v, 0.0, 0.0});
    p.add(sp, 0, {R + 0.5 * gap, 0.0, 0.0}, {-0.5 * s.v, 0.0, 0.0});
  }
  Dem dem(cfg, p);
  const auto coef = contact_coefficients(cp, m_eff, "dpm_normal_impact");
  auto overlap = [&]() {
    const auto& q = dem.particles();
    if (s.wall) return R - q.r[1][0];
    return 2.0 * R - std::fabs(q.r[0][1] - q.r[0][0]);
  };
  auto rel_speed = [&]() {
    const auto& q = dem.particles();
    if (s.wall) return q.v[1][0];
    // particle order may change with sorting: use ids
    const std::size_t a = q.id[0] == 0 ? 0 : 1, b = 1 - a;
    return q.v[0][b] - q.v[0][a];
  };
  const double v0 = std::fabs(rel_speed());
  double t_in = -1.0, t_out = -1.0;
  double ov_prev = overlap();
  const auto max_steps = static_cast<std::uint64_t>(20.0 / s.dt_ratio) + 1000;
  for (std::uint64_t k = 0; k < max_steps && t_out < 0.0; ++k) {
    const double t_prev = dem.time();
    dem.step();
    const double ov = overlap();
    // Entry and exit times interpolated linearly between steps where the overlap changes sign.
    if (t_in < 0.0 && ov_prev <= 0.0 && ov > 0.0) t_in = t_prev + dem.dt() * (-ov_prev) / (ov - ov_prev);
    if (t_in >= 0.0 && ov_prev > 0.0 && ov <= 0.0) t_out = t_prev + dem.dt() * ov_prev / (ov_prev - ov);
    ov_prev = ov;
  }
  MLFB_CHECK(t_out > 0.0, "dpm_normal_impact: the contact did not end within {} steps", max_steps);
  NormalImpactResult r;
  r.e_measured = std::fabs(rel_speed()) / v0;
  r.contact_time = t_out - t_in;
  r.contact_time_ref = coef.t_contact;
  r.dt = dem.dt();
  return r;
}

ObliqueImpactResult oblique_impact(const ObliqueImpactSetup& s) {
  MLFB_CHECK(s.angle_deg > 0.0 && s.angle_deg < 90.0,
             "dpm_oblique_impact: angle_deg = {} must lie in (0, 90)", s.angle_deg);
  Species sp{"sphere", 2.0 * s.radius, s.density};
  ContactParams cp;
  cp.k_n = s.k_n;
  cp.e = s.e;
  cp.beta_0 = s.beta_0;
  cp.mu = s.mu;
  DemConfig cfg;
  cfg.species = {sp};
  cfg.pair = {cp};
  cfg.walls.push_back(plane("floor", {0.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, cp));
  cfg.gravity = {0.0, 0.0, 0.0};
  cfg.contact_time_ratio = s.dt_ratio;
  cfg.max_overlap_fraction = 0.5;
  const double th = s.angle_deg * std::numbers::pi / 180.0;
  const double v_t = s.v * std::sin(th), v_n = s.v * std::cos(th);
  const double R = s.radius;
  const double gap = 0.05 * R;
  const double t_fly = gap / v_n;  // time to the wall
  const double x0 = -v_t * t_fly;
  const double L = 4.0 * R + 4.0 * v_t * (t_fly + 1e-3);
  cfg.domain_min = {x0 - L, 0.0, -2.0 * R};
  cfg.domain_max = {L, 2.0 * L, 2.0 * R};
  Particles p;
  p.add(sp, 0, {x0, R + gap, 0.0}, {v_t, -v_n, 0.0});
  Dem dem(cfg, p);
  bool touched = false;
  const auto max_steps = static_cast<std::uint64_t>(40.0 / s.dt_ratio) + 100000;
  for (std::uint64_t k = 0; k < max_steps; ++k) {
    dem.step();
    const bool in = dem.particles().r[1][0] < R;
    if (in) touched = true;
    if (touched && !in) break;
  }
  MLFB_CHECK(touched && dem.particles().r[1][0] >= R, "dpm_oblique_impact: the contact did not end");
  const auto& q = dem.particles();
  ObliqueImpactResult r;
  r.tangential_restitution = q.v[0][0] / v_t;
  r.omega = q.omega[2][0];
  // Contact-point velocity: v + omega x (-R e_y) = (v_x + R omega_z, v_y, v_z - R omega_x).
  const double vcp_t = q.v[0][0] + R * q.omega[2][0];
  r.rebound_angle_deg = std::atan2(vcp_t, q.v[1][0]) * 180.0 / std::numbers::pi;
  r.analytic = oblique_impact_sliding(s.angle_deg, s.v, s.radius, s.e, s.mu);
  return r;
}

double total_energy(const Dem& dem) {
  const auto& p = dem.particles();
  const auto& cfg = dem.config();
  const std::size_t n = p.size(), ns = cfg.species.size();
  double e = dem.kinetic_energy();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      double r2 = 0.0;
      for (int d = 0; d < 3; ++d) r2 += (p.r[d][j] - p.r[d][i]) * (p.r[d][j] - p.r[d][i]);
      const double ov = p.radius[i] + p.radius[j] - std::sqrt(r2);
      const auto si = static_cast<std::size_t>(p.species[i]), sj = static_cast<std::size_t>(p.species[j]);
      if (ov > 0.0) e += 0.5 * cfg.pair[si * ns + sj].k_n * ov * ov;
    }
    for (const auto& w : cfg.walls) {
      double dist = 0.0;
      for (std::size_t d = 0; d < 3; ++d) dist += (p.r[d][i] - w.point[d]) * w.normal[d];
      const double ov = p.radius[i] - dist;
      if (ov > 0.0) e += 0.5 * w.params[static_cast<std::size_t>(p.species[i])].k_n * ov * ov;
    }
  }
  return e;
}

EnergyResult energy_box(const EnergySetup& s) {
  MLFB_CHECK(s.n >= 2 && s.n <= 2000, "dpm_energy: n = {} must lie in [2, 2000]", s.n);
  Species sp{"glass", s.diameter, s.density};
  ContactParams cp;
  cp.k_n = s.k_n;
  cp.e = 1.0;
  DemConfig cfg;
  cfg.species = {sp};
  cfg.pair = {cp};
  // Box with a solids fraction of 5% (dilute): side L from n, six elastic walls.
  const double L = std::cbrt(static_cast<double>(s.n) * sp.volume() / 0.05);
  cfg.domain_min = {0.0, 0.0, 0.0};
  cfg.domain_max = {L, L, L};
  cfg.walls = {plane("x_low", {0, 0, 0}, {1, 0, 0}, cp), plane("x_high", {L, 0, 0}, {-1, 0, 0}, cp),
               plane("y_low", {0, 0, 0}, {0, 1, 0}, cp), plane("y_high", {0, L, 0}, {0, -1, 0}, cp),
               plane("z_low", {0, 0, 0}, {0, 0, 1}, cp), plane("z_high", {0, 0, L}, {0, 0, -1}, cp)};
  cfg.gravity = {0.0, 0.0, 0.0};
  cfg.contact_time_ratio = s.dt_ratio;
  Particles p = fill_random({sp}, {static_cast<std::size_t>(s.n)}, {0, 0, 0}, {L, L, L}, s.seed);
  auto rng = make_stream(s.seed, "dpm_energy velocities");
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int d = 0; d < 3; ++d)
      p.v[d][i] = s.v * (2.0 * (static_cast<double>(rng() >> 11) * 0x1.0p-53) - 1.0);
  Dem dem(cfg, p);
  EnergyResult r;
  r.e0 = total_energy(dem);
  std::uint64_t in_contact = 0;
  auto count = [&]() {
    const std::uint64_t c = dem.stats().contacts + dem.stats().wall_contacts;
    if (c > in_contact) r.collisions += c - in_contact;
    in_contact = c;
  };
  for (std::uint64_t k = 0; k < s.steps; ++k) {
    dem.step();
    count();
  }
  // Finish the contacts in progress: the comparison is at a contact-free instant (all energy kinetic).
  for (int k = 0; k < 100000 && in_contact > 0; ++k) {
    dem.step();
    count();
  }
  r.e1 = total_energy(dem);
  r.rel_error = std::fabs(r.e1 - r.e0) / r.e0;
  r.steps = dem.stats().steps;
  r.dt = dem.dt();
  return r;
}

namespace {

VerifyResult run_normal(const VerifyParams& prm) {
  NormalImpactSetup s;
  s.e = prm.number("e", 0.01, 1.0);
  s.wall = prm.choice("target", {"particle", "wall"}) == "wall";
  s.dt_ratio = prm.number("dt_ratio", 1e-4, 0.2);
  s.k_n = prm.number("k_n", 1.0, 1e12);
  s.v = prm.number("v", 1e-4, 100.0);
  const auto r = normal_impact(s);
  VerifyResult out;
  const double de = std::fabs(r.e_measured - s.e);
  const double dtc = std::fabs(r.contact_time / r.contact_time_ref - 1.0);
  out.metrics["e_measured"] = r.e_measured;
  out.metrics["contact_time"] = r.contact_time;
  out.metrics["e_abs_error"] = de;
  out.metrics["contact_time_rel_error"] = dtc;
  out.metrics["dt"] = r.dt;
  out.reference["e"] = Json{{"value", s.e}, {"tol", 1e-3}};
  out.reference["contact_time"] = Json{{"value", r.contact_time_ref},
                                       {"rel_tol", 0.01},
                                       {"formula", "Table 3.1: sqrt((pi^2 + ln^2 e) m_eff / k_n)"}};
  out.passed = de < 1e-3 && dtc < 0.01;
  return out;
}

VerifyResult run_oblique(const VerifyParams& prm) {
  ObliqueImpactSetup s;
  s.angle_deg = prm.number("angle_deg", 0.1, 89.0);
  s.v = prm.number("v", 1e-3, 100.0);
  s.radius = prm.number("radius", 1e-5, 1.0);
  s.density = prm.number("density", 1.0, 1e5);
  s.e = prm.number("e", 0.01, 1.0);
  s.mu = prm.number("mu", 0.0, 10.0);
  s.dt_ratio = prm.number("dt_ratio", 1e-4, 0.2);
  const auto r = oblique_impact(s);
  VerifyResult out;
  out.metrics["tangential_restitution"] = r.tangential_restitution;
  out.metrics["omega"] = r.omega;
  out.metrics["rebound_angle_deg"] = r.rebound_angle_deg;
  const bool sliding = s.angle_deg > r.analytic.sliding_limit_deg;
  auto rel = [](double a, double b) { return std::fabs(a / b - 1.0); };
  out.metrics["sliding_regime"] = sliding;
  out.reference["tangential_restitution"] =
      Json{{"value", r.analytic.tangential_restitution}, {"rel_tol", 5e-3}};
  out.reference["omega"] = Json{{"value", r.analytic.omega}, {"rel_tol", 5e-3}};
  out.reference["rebound_angle_deg"] = Json{{"value", r.analytic.rebound_angle_deg}, {"rel_tol", 5e-3}};
  out.reference["sliding_limit_deg"] = r.analytic.sliding_limit_deg;
  out.reference["source"] = "Chung & Ooi (2011) test 4, gross sliding (VALIDATION.md)";
  // Outside the sliding regime the analytic values do not apply: the case then only reports.
  out.passed = sliding && rel(r.tangential_restitution, r.analytic.tangential_restitution) < 5e-3 &&
               rel(r.omega, r.analytic.omega) < 5e-3 &&
               rel(r.rebound_angle_deg, r.analytic.rebound_angle_deg) < 5e-3;
  return out;
}

VerifyResult run_energy(const VerifyParams& prm) {
  EnergySetup s;
  s.n = prm.integer("n", 2, 2000);
  s.steps = static_cast<std::uint64_t>(prm.integer("steps", 1, 100000000));
  s.dt_ratio = prm.number("dt_ratio", 1e-4, 0.2);
  s.seed = static_cast<std::uint64_t>(prm.integer("seed", 0, 1L << 40));
  const auto r = energy_box(s);
  VerifyResult out;
  out.metrics["rel_energy_error"] = r.rel_error;
  out.metrics["energy_start"] = r.e0;
  out.metrics["energy_end"] = r.e1;
  out.metrics["steps"] = r.steps;
  out.metrics["collisions"] = r.collisions;
  out.metrics["dt"] = r.dt;
  out.reference["rel_energy_error"] = Json{{"max", 1e-6}, {"law", "energy conservation (e = 1, mu = 0)"}};
  out.passed = r.rel_error < 1e-6 && r.collisions > 0;
  return out;
}

const VerifyRegistrar kNormal{
    "dpm_normal_impact",
    VerifyCase{
        "DEM head-on impact (particle-particle or particle-wall): rebound ratio = e to 1e-3 and contact "
        "duration = Table 3.1 t_contact,n to 1%",
        {{"e", "0.9", "coefficient of normal restitution, tested in [0.5, 1]"},
         {"target", "particle", "particle | wall"},
         {"dt_ratio", "0.001", "time step / contact time"},
         {"k_n", "10000", "normal stiffness [N/m] (2.5 mm glass beads)"},
         {"v", "1", "approach speed [m/s]"}},
        run_normal}};

const VerifyRegistrar kOblique{
    "dpm_oblique_impact",
    VerifyCase{
        "DEM oblique sphere-wall impact in gross sliding against the analytic impulse solution (Chung & Ooi "
        "2011 test 4: 50 deg -> 0.8471, -456.7 rad/s, 29.49 deg) to 0.5%",
        {{"angle_deg", "50", "incidence from the wall normal [deg]"},
         {"v", "3.9", "impact speed [m/s]"},
         {"radius", "0.0025", "sphere radius [m]"},
         {"density", "4000", "sphere density [kg/m3]"},
         {"e", "0.98", "coefficient of normal restitution"},
         {"mu", "0.092", "friction coefficient"},
         {"dt_ratio", "0.005", "time step / contact time"}},
        run_oblique}};

const VerifyRegistrar kEnergy{
    "dpm_energy",
    VerifyCase{"DEM energy conservation: elastic frictionless spheres in a box with walls, |dE|/E < 1e-6",
               {{"n", "16", "particles"},
                {"steps", "100000", "time steps"},
                {"dt_ratio", "0.001", "time step / contact time"},
                {"seed", "7", "seed of placement and velocities"}},
               run_energy}};

}  // namespace
}  // namespace mlfb::dpm
