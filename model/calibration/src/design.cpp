#include "damprig/calibration/design.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

#include "damprig/common/errors.hpp"

namespace damprig::calibration {

std::uint64_t SplitMix64::next() noexcept {
  std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double SplitMix64::normal() noexcept {
  // 1 - u keeps the logarithm finite.
  const double u1 = 1.0 - uniform();
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

std::uint64_t derive_seed(std::uint64_t base, std::uint64_t index) noexcept {
  SplitMix64 a(base ^ (index * 0xd1b54a32d192ed03ULL + 0x8cb92ba72f3d8dd7ULL));
  return a.next();
}

std::vector<double> latin_hypercube(int n, int d, std::uint64_t seed, int candidates) {
  DAMPRIG_CHECK(n >= 1 && d >= 1, "latin_hypercube needs n >= 1 and d >= 1");
  SplitMix64 rng(seed);
  std::vector<double> best;
  double best_score = -1.0;
  std::vector<int> perm(static_cast<std::size_t>(n));
  for (int c = 0; c < std::max(1, candidates); ++c) {
    std::vector<double> pts(static_cast<std::size_t>(n * d));
    for (int k = 0; k < d; ++k) {
      std::iota(perm.begin(), perm.end(), 0);
      // Fisher-Yates with our own generator (std::shuffle is not portable across libraries).
      for (int i = n - 1; i > 0; --i) {
        const int j = static_cast<int>(rng.next() % static_cast<std::uint64_t>(i + 1));
        std::swap(perm[static_cast<std::size_t>(i)], perm[static_cast<std::size_t>(j)]);
      }
      for (int i = 0; i < n; ++i) {
        pts[static_cast<std::size_t>(i * d + k)] =
            (perm[static_cast<std::size_t>(i)] + rng.uniform()) / n;
      }
    }
    double min_d2 = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        double d2 = 0.0;
        for (int k = 0; k < d; ++k) {
          const double diff =
              pts[static_cast<std::size_t>(i * d + k)] - pts[static_cast<std::size_t>(j * d + k)];
          d2 += diff * diff;
        }
        min_d2 = std::min(min_d2, d2);
      }
    }
    if (min_d2 > best_score) {
      best_score = min_d2;
      best = std::move(pts);
    }
  }
  return best;
}

}  // namespace damprig::calibration
