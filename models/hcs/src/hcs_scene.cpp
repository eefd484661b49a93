// Scene schema of the cooling model: the one list of keys, units, defaults and ranges that the standalone
// program (mlfb-hcs run/synth), the campaign worker (mlfb-hcs --worker) and docs/scene-hcs.md share.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "mlfb/core/error.hpp"
#include "mlfb/hcs/hcs.hpp"

namespace mlfb::hcs {

Schema hcs_schema() {
  const Params d;  // the defaults live in one place: the Params initialisers
  Schema s;
  s.real("hcs.e", "1", d.e, 0.0, 1.0, "normal restitution coefficient of the particles")
      .real("hcs.eps_s", "1", d.eps_s, 1e-6, 0.6, "solids volume fraction")
      .real("hcs.d_p", "m", d.d_p, 1e-7, 1.0, "particle diameter")
      .real("hcs.rho_s", "kg/m3", d.rho_s, 1.0, 1e5, "particle density")
      .real("hcs.theta0", "m2/s2", d.theta0, 1e-12, 1e4, "initial granular temperature")
      .real("hcs.mu_g", "Pa s", d.mu_g, 0.0, 1.0,
            "gas viscosity of the Stokes gas damping J = 3 beta theta, beta = 18 mu_g eps_s / d_p^2 (0: dry)")
      .real("hcs.t_end_star", "1", d.t_end_star, 1e-9, 1e9,
            "end time in units of d_p / sqrt(theta0) (used when hcs.t_out_star is empty)")
      .integer("hcs.n_out", d.n_out, 2, 10000000,
               "number of output times, linear in t* from 0 to hcs.t_end_star (the first, t* = 0, is not "
               "written); used when hcs.t_out_star is empty")
      .reals("hcs.t_out_star", "1", d.t_out_star, 0.0, 1e9, 0, 10000000,
             "explicit output times in units of d_p / sqrt(theta0), positive and strictly ascending")
      .choice("hcs.g0", {"carnahan_starling", "ma_ahmadi"}, d.g0,
              "radial distribution function at contact: Carnahan & Starling (1969) or Ma & Ahmadi (1986)")
      .choice("hcs.dissipation", {"ktgf", "closure"}, d.dissipation,
              "collisional dissipation: ktgf (Jenkins & Savage 1983) or closure (the cooling-time law "
              "hcs.closure_name read from hcs.closure_file)")
      .text(
          "hcs.closure_file", d.closure_file,
          "closure database (HDF5) with the cooling-time law; needed by dissipation = 'closure'; a relative "
          "path is relative to the working directory")
      .text("hcs.closure_name", d.closure_name,
            "closure of form hcs_inverse_cooling_time in hcs.closure_file")
      .real("hcs.rtol", "1", d.rtol, 1e-15, 1e-2, "CVODE relative tolerance")
      .real("hcs.atol", "m2/s2", d.atol, 1e-30, 1.0, "CVODE absolute tolerance")
      .real("hcs.time_limit_s", "s", d.time_limit_s, 0.0, 1e7,
            "wall-clock limit of the integration (0: none); a campaign task's time_limit_s replaces it")
      .integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max(),
               "seed of the noise of `mlfb-hcs synth` (the cooling model itself is deterministic)");
  return s;
}

Params params_from_scene(const Scene& scene) {
  const std::string& where = scene.source_name();
  Params p;
  p.e = scene.real("hcs.e");
  p.eps_s = scene.real("hcs.eps_s");
  p.d_p = scene.real("hcs.d_p");
  p.rho_s = scene.real("hcs.rho_s");
  p.theta0 = scene.real("hcs.theta0");
  p.mu_g = scene.real("hcs.mu_g");
  p.t_end_star = scene.real("hcs.t_end_star");
  p.n_out = static_cast<int>(scene.integer("hcs.n_out"));
  p.t_out_star = scene.reals("hcs.t_out_star");
  p.g0 = scene.text("hcs.g0");
  p.dissipation = scene.text("hcs.dissipation");
  p.closure_file = scene.text("hcs.closure_file");
  p.closure_name = scene.text("hcs.closure_name");
  p.rtol = scene.real("hcs.rtol");
  p.atol = scene.real("hcs.atol");
  p.time_limit_s = scene.real("hcs.time_limit_s");

  double prev = 0.0;
  for (std::size_t i = 0; i < p.t_out_star.size(); ++i) {
    MLFB_CHECK(p.t_out_star[i] > prev,
               "{}: key 'hcs.t_out_star': element {} = {} is not above the previous output time {}; allowed "
               "positive, strictly ascending times",
               where, i, p.t_out_star[i], prev);
    prev = p.t_out_star[i];
  }
  MLFB_CHECK(p.dissipation != "closure" || !p.closure_file.empty(),
             "{}: key 'hcs.closure_file': missing; allowed the path of a closure database (needed by "
             "hcs.dissipation = 'closure')",
             where);
  MLFB_CHECK(!p.closure_name.empty(), "{}: key 'hcs.closure_name': empty; allowed the name of a closure",
             where);
  return p;
}

}  // namespace mlfb::hcs
