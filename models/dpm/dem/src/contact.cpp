// Linear spring-dashpot coefficients (thesis Table 3.1) and analytic impact results.
#include "mlfb/dpm/contact.hpp"

#include <cmath>
#include <numbers>

#include "mlfb/core/error.hpp"

namespace mlfb::dpm {

ContactCoefficients contact_coefficients(const ContactParams& p, double m_eff, const std::string& where) {
  MLFB_CHECK(p.k_n > 0.0 && std::isfinite(p.k_n), "{}: k_n = {} N/m must be > 0", where, p.k_n);
  MLFB_CHECK(p.e > 0.0 && p.e <= 1.0, "{}: e = {} must lie in (0, 1]", where, p.e);
  MLFB_CHECK(p.beta_0 > 0.0 && p.beta_0 <= 1.0, "{}: beta_0 = {} must lie in (0, 1]", where, p.beta_0);
  MLFB_CHECK(p.mu >= 0.0 && std::isfinite(p.mu), "{}: mu = {} must be >= 0", where, p.mu);
  MLFB_CHECK(m_eff > 0.0 && std::isfinite(m_eff), "{}: effective mass {} kg must be > 0", where, m_eff);
  constexpr double pi2 = std::numbers::pi * std::numbers::pi;
  const double ln_e = std::log(p.e);
  const double ln_b = std::log(p.beta_0);
  ContactCoefficients c;
  c.k_n = p.k_n;
  c.mu = p.mu;
  const double b2 = 1.0 / m_eff;  // Table 3.1: B_2 = 1/m_a + 1/m_b
  const double b1 = 3.5 * b2;     // Table 3.1: B_1 = 7/2 (1/m_a + 1/m_b)
  if (p.gamma_n >= 0.0) {
    const double w2 = p.k_n / m_eff - 0.25 * p.gamma_n * p.gamma_n;
    MLFB_CHECK(w2 > 0.0, "{}: gamma_n = {} 1/s overdamps the contact (must be < 2 sqrt(k_n / m_eff) = {})",
               where, p.gamma_n, 2.0 * std::sqrt(p.k_n / m_eff));
    c.eta_n = p.gamma_n * m_eff;
    c.t_contact = std::numbers::pi / std::sqrt(w2);
  } else {
    c.t_contact = std::sqrt((pi2 + ln_e * ln_e) / (b2 * p.k_n));  // Table 3.1: t_contact,n
    c.eta_n = -2.0 * ln_e / (b2 * c.t_contact);                   // Table 3.1: eta_n
  }
  if (p.k_t > 0.0) {
    c.k_t = p.k_t;
  } else {
    c.k_t = 2.0 / 7.0 * (pi2 + ln_b * ln_b) / (pi2 + ln_e * ln_e) * p.k_n;  // Table 3.1: k_t
  }
  if (p.gamma_t >= 0.0) {
    c.eta_t = p.gamma_t * m_eff;
  } else {
    const double t_ct = std::sqrt((pi2 + ln_b * ln_b) / (b1 * c.k_t));  // Table 3.1: t_contact,t
    c.eta_t = -2.0 * ln_b / (b1 * t_ct);                                // Table 3.1: eta_t
  }
  return c;
}

double normal_rebound_ratio(const ContactCoefficients& c, double m_eff) {
  return std::exp(-c.eta_n * c.t_contact / (2.0 * m_eff));
}

ObliqueImpact oblique_impact_sliding(double angle_deg, double v, double radius, double e, double mu) {
  const double theta = angle_deg * std::numbers::pi / 180.0;
  const double v_n = v * std::cos(theta);
  const double v_t = v * std::sin(theta);
  ObliqueImpact r;
  const double dv_t = mu * (1.0 + e) * v_n;  // J_t / m with J_t = mu J_n, J_n = m (1 + e) v_n
  r.tangential_restitution = (v_t - dv_t) / v_t;
  r.omega = -2.5 * dv_t / radius;  // I d(omega) = R J_t, I = 2/5 m R^2
  r.rebound_angle_deg = std::atan((v_t - 3.5 * dv_t) / (e * v_n)) * 180.0 / std::numbers::pi;
  r.sliding_limit_deg = std::atan(3.5 * mu * (1.0 + e)) * 180.0 / std::numbers::pi;
  return r;
}

}  // namespace mlfb::dpm
