// Constants several of aero::app's sources share (private to apps/src, not installed), defined
// once so that the sources can also be compiled together as unity translation units
// (apps/CMakeLists.txt).
#pragma once

#include <limits>

namespace aero::app {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace aero::app
