#include "mlfb/hcs/hcs.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "mlfb/closuredb/database.hpp"
#include "mlfb/closures/ktgf.hpp"
#include "mlfb/closures/radial_distribution.hpp"
#include "mlfb/core/error.hpp"

namespace mlfb::hcs {

double radial_distribution(const std::string& name, double eps_s) {
  if (name == "carnahan_starling") {
    // Carnahan & Starling (1969), J. Chem. Phys. 51, 635; thesis Table 3.4 (libmlfb_closures).
    return closures::g0_carnahan_starling(eps_s);
  }
  if (name == "ma_ahmadi") {
    // Ma & Ahmadi (1986), J. Chem. Phys. 84, 3449, with eps_max = 0.64356.
    const double x = eps_s / 0.64356;
    return 1.0 + (2.5 * eps_s + 4.5904 * eps_s * eps_s + 4.515439 * eps_s * eps_s * eps_s) /
                     std::pow(1.0 - x * x * x, 0.67802);
  }
  throw InputError(
      fmt::format("unknown radial distribution '{}'; valid: carnahan_starling, ma_ahmadi", name));
}

double ktgf_dissipation(double e, double eps_s, double rho_s, double d_p, double g0, double theta,
                        double div_u) {
  // Jenkins & Savage (1983), thesis Table 3.4, from the closure-law library (libmlfb_closures).
  return closures::ktgf_dissipation(eps_s, rho_s, d_p, theta, e, g0, div_u);
}

namespace {

/// dtheta/dt = -A theta^3/2 - B theta with the KTGF A (see haff_tau) and Stokes damping B.
double coefficient_a(const Params& p, double g0) {
  return 8.0 * (1.0 - p.e * p.e) * p.eps_s * g0 / (p.d_p * std::sqrt(std::numbers::pi));
}

/// Stokes drag beta = 18 mu_g eps_s / d_p^2 (dilute limit) and viscous loss J = 3 beta theta
/// (Gidaspow 1994, eq. 9.122, dilute): B = 2 * 3 beta / (3 eps_s rho_s) = 36 mu_g / (rho_s d_p^2).
double coefficient_b(const Params& p) {
  return 36.0 * p.mu_g / (p.rho_s * p.d_p * p.d_p);
}

struct Rhs {
  const Params* p;
  double g0;
  double closure_a;  ///< A from a closure file (dissipation = closure), else NaN
  long n_rhs = 0;
  std::chrono::steady_clock::time_point deadline;
  bool limited = false;
  bool timed_out = false;
};

int rhs(sunrealtype /*t*/, N_Vector y, N_Vector ydot, void* user) {
  auto* r = static_cast<Rhs*>(user);
  ++r->n_rhs;
  if (r->limited && (r->n_rhs & 255) == 0 && std::chrono::steady_clock::now() > r->deadline) {
    r->timed_out = true;
    return -1;  // unrecoverable: CVode returns and run() reports the time limit
  }
  const double theta = NV_Ith_S(y, 0);
  if (!(theta > 0.0)) {
    NV_Ith_S(ydot, 0) = 0.0;
    return 1;  // recoverable: CVODE retries with a smaller step
  }
  const Params& p = *r->p;
  double gamma_term;
  if (std::isnan(r->closure_a)) {
    gamma_term =
        ktgf_dissipation(p.e, p.eps_s, p.rho_s, p.d_p, r->g0, theta, 0.0) / (1.5 * p.eps_s * p.rho_s);
  } else {
    gamma_term = r->closure_a * theta * std::sqrt(theta);
  }
  NV_Ith_S(ydot, 0) = -gamma_term - coefficient_b(p) * theta;
  return 0;
}

int root_quarter(sunrealtype /*t*/, N_Vector y, sunrealtype* g, void* user) {
  auto* r = static_cast<Rhs*>(user);
  g[0] = NV_Ith_S(y, 0) - 0.25 * r->p->theta0;
  return 0;
}

/// A of dtheta/dt = -A theta^3/2 from the published closure 1/tau*(eps_s) in a closure database, with
/// tau* = tau sqrt(theta0) (1 - e^2) / d_p (Haff: A = 2 / (tau sqrt(theta0))). Outside the closure's
/// validity domain the lookup is an InputError naming the closure and the domain.
double closure_coefficient(const Params& p) {
  const closuredb::Database db(p.closure_file, closuredb::DomainPolicy::kError);
  const double inv_tau_star = db.closure(p.closure_name).at({{"eps_s", p.eps_s}});
  MLFB_CHECK(inv_tau_star > 0.0, "hcs: closure '{}' gives 1/tau* = {} <= 0 at eps_s = {}", p.closure_name,
             inv_tau_star, p.eps_s);
  return 2.0 * inv_tau_star * (1.0 - p.e * p.e) / p.d_p;
}

}  // namespace

double haff_tau(const Params& p, double g0) {
  return 2.0 / (coefficient_a(p, g0) * std::sqrt(p.theta0));
}

double analytic_theta_ratio(const Params& p, double g0, double t) {
  const double a = coefficient_a(p, g0), b = coefficient_b(p);
  const double u0 = 1.0 / std::sqrt(p.theta0);
  double u;
  if (b * t < 1e-8) {
    u = u0 + 0.5 * a * t + 0.5 * b * t * (u0 + 0.5 * a * t);  // series of the expression below
  } else {
    u = (u0 + a / b) * std::exp(0.5 * b * t) - a / b;
  }
  return 1.0 / (u * u * p.theta0);
}

Result run(const Params& p, const ProgressFn& progress) {
  Result res;
  res.g0 = radial_distribution(p.g0, p.eps_s);
  res.tau_haff = haff_tau(p, res.g0);
  const double t_unit = p.d_p / std::sqrt(p.theta0);
  if (p.t_out_star.empty()) {
    for (int k = 1; k < p.n_out; ++k) res.t_star.push_back(p.t_end_star * k / (p.n_out - 1));
  } else {
    res.t_star = p.t_out_star;
  }

  Rhs data{&p, res.g0, std::numeric_limits<double>::quiet_NaN(), 0, {}, false, false};
  if (p.dissipation == "closure") data.closure_a = closure_coefficient(p);
  if (p.time_limit_s > 0.0) {
    data.limited = true;
    data.deadline =
        std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                               std::chrono::duration<double>(p.time_limit_s));
  }

  SUNContext ctx = nullptr;
  MLFB_CHECK(SUNContext_Create(nullptr, &ctx) == 0, "hcs: SUNContext_Create failed");
  N_Vector y = N_VNew_Serial(1, ctx);
  NV_Ith_S(y, 0) = p.theta0;
  void* mem = CVodeCreate(CV_BDF, ctx);
  SUNMatrix a_mat = SUNDenseMatrix(1, 1, ctx);
  SUNLinearSolver ls = SUNLinSol_Dense(y, a_mat, ctx);
  auto cleanup = [&] {
    SUNLinSolFree(ls);
    SUNMatDestroy(a_mat);
    CVodeFree(&mem);
    N_VDestroy(y);
    SUNContext_Free(&ctx);
  };
  int flag = CVodeInit(mem, rhs, 0.0, y);
  if (flag == 0) flag = CVodeSStolerances(mem, p.rtol, p.atol);
  if (flag == 0) flag = CVodeSetUserData(mem, &data);
  if (flag == 0) flag = CVodeSetLinearSolver(mem, ls, a_mat);
  if (flag == 0) flag = CVodeSetMaxNumSteps(mem, 100000);
  if (flag == 0) flag = CVodeRootInit(mem, 1, root_quarter);
  if (flag != 0) {
    cleanup();
    throw NumericalError(fmt::format("hcs: CVODE set-up failed (flag {})", flag));
  }

  res.tau_quarter = std::numeric_limits<double>::quiet_NaN();
  res.theta_ratio.reserve(res.t_star.size());
  double t = 0.0;
  for (size_t k = 0; k < res.t_star.size(); ++k) {
    const double t_out = res.t_star[k] * t_unit;
    while (true) {
      flag = CVode(mem, t_out, y, &t, CV_NORMAL);
      if (flag == CV_ROOT_RETURN) {
        res.tau_quarter = t;
        continue;
      }
      break;
    }
    if (data.timed_out) {
      cleanup();
      throw TimeLimitError(fmt::format("hcs: time limit {} s exceeded at t* = {:.6g} of {:.6g}",
                                       p.time_limit_s, t / t_unit, res.t_star.back()));
    }
    const double theta = NV_Ith_S(y, 0);
    if (flag < 0 || !std::isfinite(theta) || theta <= 0.0) {
      cleanup();
      throw NumericalError(fmt::format(
          "hcs: integration failed at t = {:.6g} s (CVODE flag {}, theta = {:.6g})", t, flag, theta));
    }
    res.theta_ratio.push_back(theta / p.theta0);
    if (progress) progress(static_cast<double>(k + 1) / static_cast<double>(res.t_star.size()));
  }
  CVodeGetNumSteps(mem, &res.n_steps);
  res.n_rhs = data.n_rhs;
  cleanup();
  return res;
}

Json summary_json(const Params& p, const Result& r) {
  Json j;
  j["tau_quarter_s"] = r.tau_quarter;
  j["tau_haff_s"] = r.tau_haff;
  const double t_unit = p.d_p / std::sqrt(p.theta0);
  j["tau_star"] = std::isnan(r.tau_quarter) ? r.tau_quarter : r.tau_quarter / t_unit * (1.0 - p.e * p.e);
  j["g0"] = r.g0;
  j["theta_ratio_end"] = r.theta_ratio.empty() ? 1.0 : r.theta_ratio.back();
  j["t_star_end"] = r.t_star.empty() ? 0.0 : r.t_star.back();
  j["cvode_steps"] = r.n_steps;
  return j;
}

}  // namespace mlfb::hcs
