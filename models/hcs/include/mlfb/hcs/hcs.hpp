#pragma once
/// 0D homogeneous cooling of a granular gas (HCS): the granular energy balance of the kinetic theory of
/// granular flow without gradients,
///   3/2 eps_s rho_s dtheta/dt = -gamma(eps_s, theta) - J_gas(theta),
/// integrated with SUNDIALS CVODE. Dry, it follows Haff's law theta/theta0 = (1 + t/tau)^-2.
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mlfb/core/scene.hpp"

namespace mlfb::hcs {

using Json = nlohmann::ordered_json;

/// Parameters of one cooling run (SI units). The defaults are those of the scene schema (hcs_schema());
/// a scene sets them through the keys `hcs.NAME` (docs/scene-hcs.md).
struct Params {
  double e = 0.8;                  ///< normal restitution coefficient [-], (0, 1]
  double eps_s = 0.0101;           ///< solids volume fraction [-], (0, 0.6)
  double d_p = 1.0e-3;             ///< particle diameter [m]
  double rho_s = 2500.0;           ///< particle density [kg/m3]
  double theta0 = 1.0e-2;          ///< initial granular temperature [m2/s2]
  double mu_g = 0.0;               ///< gas viscosity for Stokes gas damping [Pa s]; 0 = dry
  double t_end_star = 100.0;       ///< end time in units of d_p / sqrt(theta0) [-]
  int n_out = 101;                 ///< number of output times (linear in t*), used when t_out_star is empty
  std::vector<double> t_out_star;  ///< explicit output times in t* (ascending), optional
  std::string g0 = "carnahan_starling";  ///< radial distribution function at contact
  std::string dissipation = "ktgf";      ///< "ktgf" (Jenkins-Savage) or "closure" (published tau law)
  std::string closure_file;              ///< closure database (HDF5) with the law (dissipation = "closure")
  std::string closure_name = "hcs_cooling_time";  ///< closure of form hcs_inverse_cooling_time
  double rtol = 1.0e-10;                          ///< CVODE relative tolerance
  double atol = 1.0e-16;                          ///< CVODE absolute tolerance [m2/s2]
  double time_limit_s = 0.0;                      ///< wall-clock limit of the run [s]; 0 = none
};

/// What a run produced.
struct Result {
  std::vector<double> t_star;       ///< output times t sqrt(theta0)/d_p [-]
  std::vector<double> theta_ratio;  ///< theta/theta0 at t_star [-]
  double tau_quarter =
      0.0;                ///< time at which theta = theta0/4 [s] (= Haff's tau when dry); NaN if not reached
  double tau_haff = 0.0;  ///< Haff's tau from the initial dissipation rate [s]
  double g0 = 0.0;        ///< radial distribution value used [-]
  long n_steps = 0;       ///< CVODE internal steps
  long n_rhs = 0;         ///< right-hand-side evaluations
};

/// Scene keys of the model, all in table `[hcs]` (`hcs.e`, `hcs.eps_s`, ...): type, SI unit, default,
/// allowed range and one line of documentation each. The key reference docs/scene-hcs.md is generated
/// from it (`mlfb-hcs schema --markdown`).
Schema hcs_schema();

/// Params of a scene validated against hcs_schema(). Conditions between keys (closure dissipation needs
/// a closure file; output times positive and ascending) are InputErrors naming the scene and the key.
Params params_from_scene(const Scene& scene);

/// Radial distribution function at contact by name: "carnahan_starling" (Carnahan & Starling 1969,
/// g0 = (1 - eps_s/2)/(1 - eps_s)^3) or "ma_ahmadi" (Ma & Ahmadi 1986).
double radial_distribution(const std::string& name, double eps_s);

/// Collisional dissipation of granular energy [W/m3], Jenkins & Savage (1983) / Lun et al. (1984),
/// thesis Table 3.4: gamma = 3 (1 - e^2) eps_s^2 rho_s g0 theta (4/d_p sqrt(theta/pi) - div u).
double ktgf_dissipation(double e, double eps_s, double rho_s, double d_p, double g0, double theta,
                        double div_u);

/// Analytic dry solution (Haff 1983): tau = 2 / (A sqrt(theta0)), A = 8 (1 - e^2) eps_s g0 / (d_p sqrt(pi)).
double haff_tau(const Params& p, double g0);

/// Analytic solution with Stokes gas damping B = 36 mu_g / (rho_s d_p^2):
/// theta^-1/2 = (theta0^-1/2 + A/B) exp(B t / 2) - A/B; reduces to Haff's law for B -> 0.
double analytic_theta_ratio(const Params& p, double g0, double t);

/// Called between output times with the fraction done; may throw to abort the run.
using ProgressFn = std::function<void(double fraction)>;

/// Integrates the cooling curve with CVODE (BDF, dense 1x1 Newton) to the output times. Throws
/// NumericalError if theta becomes non-positive or not finite or CVODE fails, InputError for bad
/// parameters or an unreadable closure file, and mlfb::hcs::TimeLimitError past time_limit_s.
Result run(const Params& p, const ProgressFn& progress = {});

/// The run exceeded its wall-clock limit.
class TimeLimitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Observables of a run as JSON (summary): tau_quarter, tau_haff, final ratio, steps.
Json summary_json(const Params& p, const Result& r);

}  // namespace mlfb::hcs
