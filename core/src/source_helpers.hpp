// Helpers several of aero::core's sources share (private to core/src, not installed): the IEEE
// constants, the plain argument check and the polynomial trim, defined once so that the sources
// can also be compiled together as unity translation units (core/CMakeLists.txt).
#pragma once

#include "aero/core/lti.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

namespace aero {

inline constexpr double kEps = std::numeric_limits<double>::epsilon();
inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Throws std::invalid_argument(message) unless `condition` holds.
inline void require(bool condition, const std::string& message) {
  if (!condition) throw std::invalid_argument(message);
}

/// p without its leading exact zeros; empty for the zero polynomial.
inline Polynomial strip_leading_zeros(const Polynomial& p) {
  const auto first = std::find_if(p.begin(), p.end(), [](double c) { return c != 0.0; });
  return {first, p.end()};
}

}  // namespace aero
