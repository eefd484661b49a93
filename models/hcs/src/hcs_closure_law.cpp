// The cooling-time form fitted by the campaigns and read back by the model (dissipation = "closure").

#include "mlfb/closures/law.hpp"

namespace mlfb::hcs {
namespace {

using closures::ClosureLaw;
using closures::kInf;
using closures::kRequired;
using closures::LawInput;
using closures::LawRegistrar;

// 1/tau* = c1 eps_s + c2 eps_s^2 + c3 eps_s^3 + c4 eps_s^4 with tau* = tau sqrt(theta0) (1 - e^2) / d_p.
// For the Jenkins-Savage dissipation and Carnahan-Starling g0, 1/tau* = (4/sqrt(pi)) eps_s g0(eps_s),
// whose expansion is (4/sqrt(pi)) (eps + 2.5 eps^2 + 4.5 eps^3 + 7 eps^4 + ...): c1 -> 4/sqrt(pi).
const LawRegistrar reg{
    "hcs_inverse_cooling_time",
    ClosureLaw{"inverse dimensionless Haff cooling time 1/tau* versus solids fraction (fitting form)",
               "polynomial fitting form; dilute limit c1 = 4/sqrt(pi) from Jenkins & Savage (1983)",
               "1",
               {LawInput{"c1", "1", "coefficient of eps_s", -kInf, kInf, kRequired},
                LawInput{"c2", "1", "coefficient of eps_s^2", -kInf, kInf, 0.0},
                LawInput{"c3", "1", "coefficient of eps_s^3", -kInf, kInf, 0.0},
                LawInput{"c4", "1", "coefficient of eps_s^4", -kInf, kInf, 0.0},
                LawInput{"eps_s", "1", "solids volume fraction", 0.0, 0.64, kRequired}},
               [](std::span<const double> in) {
                 const double x = in[4];
                 return x * (in[0] + x * (in[1] + x * (in[2] + x * in[3])));
               }}};

}  // namespace
}  // namespace mlfb::hcs
