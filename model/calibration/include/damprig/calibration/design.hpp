#pragma once
// Space-filling designs on the unit hypercube and the seeded random numbers behind them.
// All randomness of a calibration comes from SplitMix64 streams keyed by explicit seeds, so
// a run is reproducible on any machine and any thread count.
#include <cstdint>
#include <vector>

namespace damprig::calibration {

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, well-mixed 64-bit generator. Used to derive
/// per-evaluation seeds and to draw designs; identical output on every platform.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() noexcept;
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Standard normal (Box-Muller; one value per call).
  double normal() noexcept;

 private:
  std::uint64_t state_;
};

/// Mixes two integers into one seed (used as derive_seed(base, evaluation id)).
std::uint64_t derive_seed(std::uint64_t base, std::uint64_t index) noexcept;

/// Maximin Latin hypercube: n points in [0, 1]^d, each coordinate stratified into n equal bins
/// (one point per bin, jittered inside it); of `candidates` random hypercubes the one with the
/// largest smallest pairwise distance is kept. Points are row-major: point i is
/// [i * d, (i + 1) * d). Precondition: n >= 1, d >= 1.
std::vector<double> latin_hypercube(int n, int d, std::uint64_t seed, int candidates = 32);

}  // namespace damprig::calibration
