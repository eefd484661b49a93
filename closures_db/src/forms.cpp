// Generic forms for fitting closures to observations, registered in the closure-law registry next to
// the physical laws. They are empirical fitting forms, not physics: a fitted closure names one of them
// (or any physical law) and fixes its coefficients to the fitted parameters.
#include <cmath>

#include "mlfb/closures/law.hpp"

namespace mlfb::closuredb {
namespace {

using closures::ClosureLaw;
using closures::kInf;
using closures::kRequired;
using closures::LawInput;
using closures::LawRegistrar;

// y = a x^b (e.g. the Richardson-Zaki hindered-settling law u = u_t eps_f^n, Richardson & Zaki 1954,
// Trans. Inst. Chem. Eng. 32, 35, with a = u_t, b = n, x = eps_f).
const LawRegistrar power_law{
    "form_power_law", ClosureLaw{"fitting form y = a * x^b",
                                 "generic power law (least-squares fitting form)",
                                 "1",
                                 {LawInput{"a", "1", "prefactor", -kInf, kInf, kRequired},
                                  LawInput{"b", "1", "exponent", -kInf, kInf, kRequired},
                                  LawInput{"x", "1", "argument (x > 0)", 0.0, kInf, kRequired}},
                                 [](std::span<const double> in) { return in[0] * std::pow(in[2], in[1]); }}};

// y = a + b x
const LawRegistrar linear{"form_linear",
                          ClosureLaw{"fitting form y = a + b * x",
                                     "generic straight line (least-squares fitting form)",
                                     "1",
                                     {LawInput{"a", "1", "intercept", -kInf, kInf, kRequired},
                                      LawInput{"b", "1", "slope", -kInf, kInf, kRequired},
                                      LawInput{"x", "1", "argument", -kInf, kInf, kRequired}},
                                     [](std::span<const double> in) { return in[0] + in[1] * in[2]; }}};

// y = a exp(b x)
const LawRegistrar exponential{
    "form_exponential",
    ClosureLaw{"fitting form y = a * exp(b * x)",
               "generic exponential (least-squares fitting form)",
               "1",
               {LawInput{"a", "1", "prefactor", -kInf, kInf, kRequired},
                LawInput{"b", "1", "rate", -kInf, kInf, kRequired},
                LawInput{"x", "1", "argument", -kInf, kInf, kRequired}},
               [](std::span<const double> in) { return in[0] * std::exp(in[1] * in[2]); }}};

}  // namespace
}  // namespace mlfb::closuredb
