#pragma once
// The one random-number generator of damprig: xoshiro256** (Blackman & Vigna 2018), seeded
// through SplitMix64 (Steele, Lea & Flood 2014), with Box-Muller normals. The sequence is the
// same on every platform and standard library (std:: distributions are not), and the
// generator is a plain value: copying it copies the stream, so a run's state that holds one
// can be snapshotted and resumed bit for bit.
#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>

namespace damprig {

/// SplitMix64: a tiny, well-mixed 64-bit generator. Seeds Rng and derives independent seeds;
/// use Rng for the draws themselves.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) noexcept : state_(seed) {}
  std::uint64_t next() noexcept {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }

 private:
  std::uint64_t state_;
};

/// Mixes two integers into one seed, e.g. derive_seed(base, evaluation id): streams of
/// neighbouring indices are unrelated.
inline std::uint64_t derive_seed(std::uint64_t base, std::uint64_t index) noexcept {
  SplitMix64 a(base ^ (index * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull));
  return a.next();
}

/// xoshiro256** with a cached Box-Muller pair.
class Rng {
 public:
  Rng() noexcept : Rng(0) {}
  /// The four state words are four SplitMix64 outputs from `seed`.
  explicit Rng(std::uint64_t seed) noexcept {
    SplitMix64 sm(seed);
    for (auto& w : s_) w = sm.next();
  }

  std::uint64_t next_u64() noexcept {
    const std::uint64_t result = std::rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = std::rotl(s_[3], 45);
    return result;
  }
  std::uint64_t operator()() noexcept { return next_u64(); }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() noexcept { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

  /// Standard normal. Box-Muller on two 53-bit uniforms, u1 in (0, 1] so the logarithm is
  /// finite; the pair's second value is returned by the next call.
  double normal() noexcept {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = (static_cast<double>(next_u64() >> 11) + 1.0) * 0x1.0p-53;
    const double u2 = static_cast<double>(next_u64() >> 11) * 0x1.0p-53;
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double th = 2.0 * std::numbers::pi * u2;
    spare_ = r * std::sin(th);
    has_spare_ = true;
    return r * std::cos(th);
  }

  friend bool operator==(const Rng&, const Rng&) = default;

 private:
  std::uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace damprig
