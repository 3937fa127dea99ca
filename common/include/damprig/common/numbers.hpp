#pragma once
// Constants every library spells the same way, defined once so that no source file keeps a
// private copy (private copies collide when several sources are compiled as one unit).
#include <limits>
#include <numbers>

namespace damprig {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;
inline constexpr double kStandardGravity = 9.80665;  ///< m/s^2 per g (CGPM 1901)

}  // namespace damprig
