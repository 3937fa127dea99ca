#pragma once
// Normal deviates the same on every platform (std::normal_distribution is not), for the
// simulated sensor noise and the simulated rig's trial scatter.
#include <cmath>
#include <numbers>
#include <random>

namespace damprig::gear {

/// Standard normal by Box-Muller on the engine's raw 64-bit output; never returns a
/// non-finite value (the uniforms are offset by half a step from 0).
inline double standard_normal(std::mt19937_64& rng) noexcept {
  constexpr double kScale = 1.0 / 18446744073709551616.0;
  const double u1 = (static_cast<double>(rng()) + 0.5) * kScale;
  const double u2 = (static_cast<double>(rng()) + 0.5) * kScale;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace damprig::gear
