// Contact model against analytic solutions: Table 3.1 coefficients, normal impacts (rebound ratio and
// contact duration), the gross-sliding oblique impact of Chung & Ooi (2011) test 4, energy conservation.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "mlfb/core/verify.hpp"
#include "mlfb/dpm/contact.hpp"
#include "mlfb/dpm/verify_cases.hpp"

namespace mlfb::dpm {
namespace {

TEST(DpmContact, TableCoefficientsGiveRestitutionAndEqualContactTimes) {
  // Exact for the damped linear oscillator: exp(-eta_n t_c / (2 m)) = e, and the Table 3.1 k_t makes the
  // tangential contact time equal the normal one: t_c,t = sqrt((pi^2 + ln^2 b) m / (7/2 k_t)).
  for (const double e : {0.5, 0.7, 0.9, 0.97, 1.0}) {
    ContactParams p;
    p.k_n = 1e4;
    p.e = e;
    p.beta_0 = 0.4;
    const double m = 1.3e-5;
    const auto c = contact_coefficients(p, m, "test");
    EXPECT_NEAR(normal_rebound_ratio(c, m), e, 1e-14);
    const double pi2 = std::numbers::pi * std::numbers::pi;
    const double lb = std::log(0.4);
    EXPECT_NEAR(std::sqrt((pi2 + lb * lb) * m / (3.5 * c.k_t)), c.t_contact, 1e-15);
    // Undamped limit: t_c = pi sqrt(m / k_n).
    if (e == 1.0) {
      EXPECT_NEAR(c.t_contact, std::numbers::pi * std::sqrt(m / 1e4), 1e-16);
    }
    // eta_t = -2 ln(beta_0) m / (7/2 t_c).
    EXPECT_NEAR(c.eta_t, -2.0 * lb * m / (3.5 * c.t_contact), 1e-15);
  }
}

TEST(DpmContact, ExplicitDampingAsLiggghtsHookeStiffness) {
  // gamma_n per effective mass [1/s]: eta_n = gamma_n m; half period of the damped oscillator.
  ContactParams p;
  p.k_n = 1e4;
  p.gamma_n = 2000.0;
  p.k_t = 2857.14;
  p.gamma_t = 1000.0;
  const double m = 1.03e-5;
  const auto c = contact_coefficients(p, m, "test");
  EXPECT_DOUBLE_EQ(c.eta_n, 2000.0 * m);
  EXPECT_DOUBLE_EQ(c.k_t, 2857.14);
  EXPECT_NEAR(c.t_contact, std::numbers::pi / std::sqrt(1e4 / m - 1e6), 1e-15);
  EXPECT_NEAR(normal_rebound_ratio(c, m), std::exp(-1000.0 * c.t_contact), 1e-14);
}

TEST(DpmContact, BadParametersAreRefused) {
  ContactParams p;
  p.k_n = 1e4;
  p.e = 1.2;
  EXPECT_THROW(contact_coefficients(p, 1e-5, "pair (a, b)"), InputError);
  p.e = 0.9;
  p.k_n = -1.0;
  EXPECT_THROW(contact_coefficients(p, 1e-5, "pair (a, b)"), InputError);
  p.k_n = 1e4;
  p.gamma_n = 1e9;  // overdamped
  EXPECT_THROW(contact_coefficients(p, 1e-5, "pair (a, b)"), InputError);
}

// Rebound ratio to 1e-3 and contact duration to 1% over e in [0.5, 1], particle-particle and -wall.
TEST(DpmNormalImpact, ReboundEqualsRestitutionAndContactTimeFormula) {
  for (const bool wall : {false, true})
    for (const double e : {0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0}) {
      NormalImpactSetup s;
      s.e = e;
      s.wall = wall;
      const auto r = normal_impact(s);
      EXPECT_NEAR(r.e_measured, e, 1e-3) << "e " << e << " wall " << wall;
      EXPECT_NEAR(r.contact_time / r.contact_time_ref, 1.0, 0.01) << "e " << e << " wall " << wall;
    }
}

TEST(DpmNormalImpact, ErrorShrinksWithTimeStep) {
  // Convergence: the rebound error at dt = t_c / 10 exceeds the one at t_c / 1000.
  NormalImpactSetup s;
  s.e = 0.7;
  s.dt_ratio = 0.1;
  const double coarse = std::fabs(normal_impact(s).e_measured - s.e);
  s.dt_ratio = 0.001;
  const double fine = std::fabs(normal_impact(s).e_measured - s.e);
  EXPECT_LT(fine, coarse);
  EXPECT_LT(fine, 1e-3);
}

TEST(DpmNormalImpact, RegisteredCasePasses) {
  for (const char* target : {"particle", "wall"}) {
    const Json j = run_verify_case("dpm_normal_impact", {{"e", "0.5"}, {"target", target}});
    EXPECT_TRUE(j["passed"].get<bool>()) << j.dump();
  }
}

// Chung & Ooi (2011) test 4 at 50 degrees: the analytic formulas reproduce the published values
// (VALIDATION.md: 0.8471, -456.7 rad/s, 29.49 deg), and the simulation matches them to 0.5%.
TEST(DpmObliqueImpact, AnalyticValuesOfChungOoiTest4) {
  const auto a = oblique_impact_sliding(50.0, 3.9, 2.5e-3, 0.98, 0.092);
  EXPECT_NEAR(a.tangential_restitution, 0.8471, 5e-5);
  EXPECT_NEAR(a.omega, -456.7, 0.05);
  EXPECT_NEAR(a.rebound_angle_deg, 29.49, 5e-3);
  EXPECT_NEAR(a.sliding_limit_deg, 32.5, 0.1);
}

TEST(DpmObliqueImpact, SlidingRegimeMatchesAnalyticAtAnyAngle) {
  for (const double beta_0 : {1.0, 0.4})
    for (const double angle : {35.0, 40.0, 50.0, 60.0, 70.0, 80.0, 85.0}) {
      ObliqueImpactSetup s;
      s.angle_deg = angle;
      s.beta_0 = beta_0;
      const auto r = oblique_impact(s);
      const auto& a = r.analytic;
      EXPECT_NEAR(r.tangential_restitution / a.tangential_restitution, 1.0, 5e-3) << angle << " " << beta_0;
      EXPECT_NEAR(r.omega / a.omega, 1.0, 5e-3) << angle << " " << beta_0;
      EXPECT_NEAR(r.rebound_angle_deg / a.rebound_angle_deg, 1.0, 5e-3) << angle << " " << beta_0;
    }
}

TEST(DpmObliqueImpact, RegisteredCasePasses) {
  const Json j = run_verify_case("dpm_oblique_impact", {});
  EXPECT_TRUE(j["passed"].get<bool>()) << j.dump();
  EXPECT_NEAR(j["metrics"]["omega"].get<double>(), -456.7, 0.005 * 456.7);
}

// e = 1, mu = 0: the energy after 1e5 steps (at a contact-free instant) equals the initial one to 1e-6.
TEST(DpmEnergy, ElasticFrictionlessBoxConservesEnergy) {
  const Json j = run_verify_case("dpm_energy", {});
  EXPECT_TRUE(j["passed"].get<bool>()) << j.dump();
  EXPECT_GT(j["metrics"]["collisions"].get<double>(), 50.0) << j.dump();
}

}  // namespace
}  // namespace mlfb::dpm
