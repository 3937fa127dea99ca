#include "damprig/analysis/window.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"
#include "scipy_bridge.hpp"

using namespace damprig;
using namespace damprig::analysis;

TEST_CASE("window: every window equals scipy, periodic and symmetric", "[scipy]") {
  const std::vector<std::string> names = {"boxcar",   "hann",           "hamming",
                                          "blackman", "blackmanharris", "flattop"};
  const std::vector<std::size_t> lengths = {1, 2, 3, 7, 8, 1001, 8192};
  test::ScipyJob job;
  for (const auto& w : names) {
    for (std::size_t n : lengths) {
      for (int p = 0; p < 2; ++p) {
        job.task({{"op", "window"},
                  {"name", w},
                  {"n", n},
                  {"periodic", p == 1},
                  {"out", w + std::to_string(n) + "_" + std::to_string(p)}});
      }
    }
  }
  job.run();
  CHECK(job.scipy_version().rfind("1.", 0) == 0);
  for (const auto& w : names) {
    for (std::size_t n : lengths) {
      for (int p = 0; p < 2; ++p) {
        INFO(w << " n=" << n << " periodic=" << p);
        const auto mine = make_window(window_kind_from_string(w), n, p == 1);
        const auto ref = job.output(w + std::to_string(n) + "_" + std::to_string(p));
        // Values are O(1) and some are exactly 0 at the ends, so the bound is absolute:
        // 1e-14 is ~50 ulp, room for libm's cos vs numpy's at the same arguments.
        REQUIRE(mine.size() == ref.size());
        double d = 0;
        for (std::size_t i = 0; i < n; ++i) d = std::max(d, std::abs(mine[i] - ref[i]));
        CHECK(d < 1e-14);
      }
    }
  }
}

TEST_CASE("window: coherent gain, ACF, ECF and ENBW of the periodic Hann") {
  const auto f = window_factors(make_window(WindowKind::kHann, 8192, true));
  // Closed forms for the periodic Hann: S1 = M/2, S2 = 3M/8. 1e-12: pairwise sums of 8192 terms.
  CHECK(f.coherent_gain == Approx(0.5).epsilon(1e-12));
  CHECK(f.amplitude_correction == Approx(2.0).epsilon(1e-12));
  CHECK(f.energy_correction == Approx(std::sqrt(8.0 / 3.0)).epsilon(1e-12));
  CHECK(f.enbw_bins == Approx(1.5).epsilon(1e-12));
  const auto r = window_factors(make_window(WindowKind::kRectangular, 100, true));
  CHECK(r.enbw_bins == 1.0);
  // The flat top's published ENBW (scipy coefficients) is 3.77 bins.
  CHECK(window_factors(make_window(WindowKind::kFlatTop, 8192)).enbw_bins ==
        Approx(3.770).margin(1e-3));
  CHECK_THROWS_AS(window_kind_from_string("hanning"), ConfigError);
}

TEST_CASE("WindowGenerator: pieces equal make_window, every window, both symmetries") {
  for (const auto kind :
       {WindowKind::kRectangular, WindowKind::kHann, WindowKind::kHamming, WindowKind::kBlackman,
        WindowKind::kBlackmanHarris, WindowKind::kFlatTop}) {
    for (const bool periodic : {true, false}) {
      for (const std::size_t n : {1u, 2u, 3u, 7u, 4096u, 4097u, 51200u}) {
        const auto w = make_window(kind, n, periodic);
        const WindowGenerator g(kind, n, periodic);
        // Pieces of 1000 with an odd start: the generator's state restarts at every piece.
        std::vector<double> v(n);
        for (std::size_t i = 0; i < n; i += 1000) {
          const std::size_t k = std::min<std::size_t>(1000, n - i);
          g.fill(i, std::span<double>(v.data() + i, k));
        }
        double worst = 0;
        for (std::size_t i = 0; i < n; ++i) worst = std::max(worst, std::fabs(v[i] - w[i]));
        INFO(to_string(kind) << (periodic ? " periodic" : " symmetric") << " n = " << n);
        // Both evaluate cosines of angles in [0, 2 pi] to within an ulp or two; the
        // coefficients are O(1): 1e-15 absolute (observed <= 4.5e-16).
        CHECK(worst <= 1e-15);
        const auto f = window_factors(w), fg = g.factors();
        CHECK(fg.sum == Approx(f.sum).epsilon(1e-14));
        CHECK(fg.sum_squares == Approx(f.sum_squares).epsilon(1e-14));
      }
    }
  }
}
