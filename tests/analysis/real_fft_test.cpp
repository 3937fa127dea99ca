#include "damprig/analysis/real_fft.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <thread>

#include <catch2/catch.hpp>

using namespace damprig::analysis;

TEST_CASE("real_fft: prime, odd and even lengths equal a direct DFT") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (std::size_t n : {1u, 2u, 3u, 17u, 999u, 1009u, 1024u, 3590u}) {
    std::vector<double> x(n);
    for (auto& v : x) v = u(rng);
    RealFft fft(n);
    const auto X = fft.forward(x);
    REQUIRE(X.size() == n / 2 + 1);
    double err = 0, scale = 0;
    for (std::size_t k = 0; k <= n / 2; ++k) {
      std::complex<double> s = 0;
      for (std::size_t i = 0; i < n; ++i) {
        // Index product reduced modulo n keeps the twiddle argument exact.
        const double ph =
            -2 * std::numbers::pi * static_cast<double>((k * i) % n) / static_cast<double>(n);
        s += x[i] * std::polar(1.0, ph);
      }
      err = std::max(err, std::abs(s - X[k]));
      scale = std::max(scale, std::abs(s));
    }
    INFO("n = " << n);
    // FFT error ~ eps log n, the direct sum ~ eps sqrt(n): 1e-12 relative holds both.
    CHECK(err <= 1e-12 * std::max(scale, 1.0));
  }
}

TEST_CASE("real_fft: plans are made safely from several threads") {
  std::vector<std::thread> ts;
  std::vector<double> out(4);
  for (int t = 0; t < 4; ++t) {
    ts.emplace_back([t, &out] {
      RealFft fft(4096 + static_cast<std::size_t>(t));
      auto in = fft.input();
      for (std::size_t i = 0; i < in.size(); ++i) in[i] = 1.0;
      fft.execute();
      out[static_cast<std::size_t>(t)] = fft.spectrum()[0].real();
    });
  }
  for (auto& t : ts) t.join();
  for (int t = 0; t < 4; ++t)
    CHECK(out[static_cast<std::size_t>(t)] == Approx(4096.0 + t).epsilon(1e-12));
  CHECK(next_fast_fft_size(359 * 51200) == 18432000);
  CHECK(prev_fast_fft_size(18380800) == 18375000);
}
