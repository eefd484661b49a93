#pragma once
// Helpers for the registration lines of the closure-law families (private to the library).
#include <string>

#include "mlfb/closures/law.hpp"

namespace mlfb::closures::detail {

using closures::kInf;

/// A required input (no default).
inline LawInput required(std::string name, std::string unit, std::string doc, double lo, double hi) {
  return LawInput{std::move(name), std::move(unit), std::move(doc), lo, hi, kRequired};
}

/// An input with a default value.
inline LawInput optional(std::string name, std::string unit, std::string doc, double lo, double hi,
                         double default_value) {
  return LawInput{std::move(name), std::move(unit), std::move(doc), lo, hi, default_value};
}

}  // namespace mlfb::closures::detail
