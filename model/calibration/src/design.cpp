#include "damprig/calibration/design.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

#include "damprig/common/errors.hpp"

namespace damprig::calibration {

std::vector<double> latin_hypercube(int n, int d, std::uint64_t seed, int candidates) {
  DAMPRIG_CHECK(n >= 1 && d >= 1, "latin_hypercube needs n >= 1 and d >= 1");
  Rng rng(seed);
  std::vector<double> best;
  double best_score = -1.0;
  std::vector<int> perm(static_cast<std::size_t>(n));
  for (int c = 0; c < std::max(1, candidates); ++c) {
    std::vector<double> pts(static_cast<std::size_t>(n * d));
    for (int k = 0; k < d; ++k) {
      std::iota(perm.begin(), perm.end(), 0);
      // Fisher-Yates with our own generator (std::shuffle is not portable across libraries).
      for (int i = n - 1; i > 0; --i) {
        const int j = static_cast<int>(rng.next_u64() % static_cast<std::uint64_t>(i + 1));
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
