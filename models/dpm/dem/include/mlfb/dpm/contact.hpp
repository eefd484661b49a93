#pragma once
/// Coefficients of the linear spring-dashpot contact (thesis Table 3.1, after Cundall & Strack 1979)
/// from the collision parameters (k_n, e, beta_0, mu) of a pair, and the analytic results of the
/// verification cases (normal rebound, oblique impact in gross sliding).
#include "mlfb/dpm/dem.hpp"

namespace mlfb::dpm {

/// Dimensional coefficients of one contact pair with effective mass m_eff = m_a m_b / (m_a + m_b)
/// (a wall: m_eff = m_a). Force on a: F_n = (-k_n xi_n - eta_n v_n) n_ab, F_t = -k_t xi_t - eta_t v_t.
struct ContactCoefficients {
  double k_n = 0.0;        ///< [N/m] normal stiffness
  double eta_n = 0.0;      ///< [kg/s] normal damping coefficient
  double k_t = 0.0;        ///< [N/m] tangential stiffness
  double eta_t = 0.0;      ///< [kg/s] tangential damping coefficient
  double mu = 0.0;         ///< [-] Coulomb friction coefficient
  double t_contact = 0.0;  ///< [s] duration of a normal contact (undamped limit: pi sqrt(m_eff / k_n))
};

/// Table 3.1: B_2 = 1/m_eff, t_contact,n = sqrt((pi^2 + ln^2 e) / (B_2 k_n)), eta_n = -2 ln e / (B_2 t_c),
/// k_t = 2/7 (pi^2 + ln^2 beta_0) / (pi^2 + ln^2 e) k_n, B_1 = 7/2 B_2, eta_t = -2 ln beta_0 / (B_1 t_c,t)
/// (with this k_t, t_c,t = t_c,n). Explicit k_t, gamma_n, gamma_t of `p` replace the Table 3.1 values
/// (eta = gamma m_eff, as LIGGGHTS hooke/stiffness without absolute_damping); the contact time is then
/// the half period pi / sqrt(k_n / m_eff - gamma_n^2 / 4) of the damped oscillator. Throws InputError
/// for k_n <= 0, e or beta_0 outside (0, 1], mu < 0 or an overdamped contact; `where` names the pair.
ContactCoefficients contact_coefficients(const ContactParams& p, double m_eff, const std::string& where);

/// Rebound ratio of the damped linear oscillator m_eff x'' + eta_n x' + k_n x = 0 started at x = 0
/// with unit speed, ended when x returns to 0: exp(-eta_n t_c / (2 m_eff)) (equal to e for Table 3.1).
double normal_rebound_ratio(const ContactCoefficients& c, double m_eff);

/// Gross-sliding oblique impact of a sphere (radius R, solid: I = 2/5 m R^2) on a wall, no initial spin,
/// incidence `angle_deg` from the normal, speed v (Chung & Ooi 2011 test 4 analytic solution). With the
/// normal impulse J_n = m (1 + e) v_n and the Coulomb impulse J_t = mu J_n throughout the contact:
/// v_t' = v_t - mu (1 + e) v_n, omega = -5 mu (1 + e) v_n / (2 R) (sign: spin about the axis n x t),
/// contact-point rebound tangent tan(theta') = (v_t - 7/2 mu (1 + e) v_n) / (e v_n).
struct ObliqueImpact {
  double tangential_restitution = 0.0;  ///< [-] v_t' / v_t of the centre
  double omega = 0.0;                   ///< [rad/s] spin after impact (negative: rolling direction)
  double rebound_angle_deg = 0.0;       ///< [deg] of the contact-point velocity from the normal
  double sliding_limit_deg = 0.0;       ///< [deg] incidence above which the contact slides throughout
};

/// Analytic gross-sliding solution (valid for angle_deg > sliding_limit_deg).
ObliqueImpact oblique_impact_sliding(double angle_deg, double v, double radius, double e, double mu);

}  // namespace mlfb::dpm
