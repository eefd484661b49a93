#pragma once
/// Closure laws selectable by name. A law is a pure function of named SI inputs with a documented
/// source; it is registered in the file that defines it:
///
///   static const mlfb::closures::LawRegistrar reg{"wen_yu", ClosureLaw{...}};
///
/// Fitted closures in the closure database name a law and fix some of its inputs (the fitted
/// parameters); the remaining inputs are the table axes.
#include <functional>
#include <limits>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "mlfb/core/registry.hpp"

namespace mlfb::closures {

/// Bound of an unbounded input range: LawInput{..., -kInf, kInf, ...}.
inline constexpr double kInf = std::numeric_limits<double>::infinity();
/// LawInput::default_value of a required input (no default).
inline constexpr double kRequired = std::numeric_limits<double>::quiet_NaN();

/// One input of a law: name as the physics names it (phi, re, eps_s, d_p, ...), SI unit, one line of
/// documentation, allowed range [lo, hi] and an optional default (NaN when the input is required).
struct LawInput {
  std::string name;
  std::string unit;
  std::string doc;
  double lo;
  double hi;
  double default_value;  ///< NaN: required
};

/// A registered closure law.
struct ClosureLaw {
  std::string doc;               ///< one line: what the law gives
  std::string source;            ///< paper and equation (and the thesis equation where it appears)
  std::string unit;              ///< SI unit of the value ("1" when dimensionless)
  std::vector<LawInput> inputs;  ///< in the order `eval` receives them
  std::function<double(std::span<const double>)> eval;
};

using LawRegistry = mlfb::Registry<ClosureLaw>;
using LawRegistrar = mlfb::Registrar<ClosureLaw>;

/// Evaluates law `name` at named inputs: unknown inputs, missing required ones and values out of the
/// input's range are InputErrors naming the law, the input and the allowed range; defaults fill the rest.
double evaluate(const std::string& name, const std::map<std::string, double>& inputs);

}  // namespace mlfb::closures
