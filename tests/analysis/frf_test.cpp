// H1, H2 and coherence from a force and a response: against scipy's csd / welch / coherence,
// against a digital system's exact response for hammer hits, and the FRF file's checks.
#include "damprig/analysis/frf.hpp"

#include <cmath>
#include <complex>
#include <fstream>
#include <numbers>
#include <random>

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"
#include "scipy_bridge.hpp"

using namespace damprig;
using namespace damprig::analysis;

namespace frf_test {

using cd = std::complex<double>;

// A lightly damped resonance at f0 as a digital biquad (poles r e^{+-j w0}): y = (b/a) x.
struct Biquad {
  double b0 = 0.4, b1 = -0.2, b2 = 0.05, a1 = 0, a2 = 0;
  Biquad(double f0, double fs, double r) {
    const double w0 = 2.0 * std::numbers::pi * f0 / fs;
    a1 = -2.0 * r * std::cos(w0);
    a2 = r * r;
  }
  std::vector<double> filter(const std::vector<double>& x) const {
    std::vector<double> y(x.size());
    double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
    for (std::size_t n = 0; n < x.size(); ++n) {
      y[n] = b0 * x[n] + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
      x2 = x1, x1 = x[n], y2 = y1, y1 = y[n];
    }
    return y;
  }
  // H(z) at z = e^{j w} / lambda^{-1}: the exponential window lambda^n scales the poles.
  cd response(double w, double lambda = 1.0) const {
    const cd zi = std::exp(cd{0.0, -w}) * lambda;  // z^-1 of the windowed system
    return (b0 + b1 * zi + b2 * zi * zi) / (1.0 + a1 * zi + a2 * zi * zi);
  }
};

}  // namespace frf_test
using namespace frf_test;

TEST_CASE("FRF: Welch H1, H2 and coherence equal scipy's csd, welch and coherence", "[scipy]") {
  const double fs = 5120.0;
  const std::size_t n = 40000;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> force(n);
  for (auto& f : force) f = 3.0 + g(rng);  // an offset the detrend removes
  const Biquad sys(420.0, fs, 0.985);
  auto response = sys.filter(force);
  for (auto& y : response) y += 0.3 * g(rng);  // noise on the response: H1 < H2
  FrfSpec spec;
  spec.welch.nperseg = 1024;
  spec.welch.noverlap = 512;
  spec.welch.detrend = Detrend::kConstant;
  const FrequencyResponse r = estimate_frf(force, response, fs, spec);
  REQUIRE(r.averages == (n - 512) / 512);

  test::ScipyJob job;
  job.input("x.f64", force);
  job.input("y.f64", response);
  job.task({{"op", "frf"}, {"x", "x.f64"}, {"y", "y.f64"}, {"fs", fs}, {"window", "hann"},
            {"nperseg", 1024}, {"noverlap", 512}, {"detrend", "constant"}, {"out", "frf.f64"}});
  job.run();
  const auto ref = job.output("frf.f64");
  const std::size_t nb = r.h1.size();
  REQUIRE(ref.size() == 5 * nb);
  // DC: the detrend leaves no force there, so both give no FRF; compare bins 1..
  std::vector<double> a, b;
  auto part = [&](int which, auto get) {
    a.clear();
    b.clear();
    for (std::size_t k = 1; k < nb; ++k) {
      a.push_back(get(k));
      b.push_back(ref[static_cast<std::size_t>(which) * nb + k]);
    }
    return test::max_rel_diff(a, b);
  };
  CHECK(part(0, [&](std::size_t k) { return r.h1[k].real(); }) < 1e-10);
  CHECK(part(1, [&](std::size_t k) { return r.h1[k].imag(); }) < 1e-10);
  CHECK(part(2, [&](std::size_t k) { return r.h2[k].real(); }) < 1e-10);
  CHECK(part(3, [&](std::size_t k) { return r.h2[k].imag(); }) < 1e-10);
  CHECK(part(4, [&](std::size_t k) { return r.coherence[k]; }) < 1e-10);
  // Near the resonance the noise is small beside the response: coherence near 1, H1 ~ H2.
  const auto k0 = static_cast<std::size_t>(std::llround(420.0 / (fs / 1024)));
  CHECK(r.coherence[k0] > 0.95);
  CHECK(std::abs(r.h1[k0]) == Approx(std::abs(sys.response(2 * std::numbers::pi * k0 / 1024.0)))
                                  .epsilon(0.05));
}

TEST_CASE("FRF: hammer hits of a digital resonance give its exact response, with and without "
          "the exponential window, and a double hit is refused") {
  const double fs = 5120.0;
  const std::size_t rec = 4096;
  const Biquad sys(300.0, fs, 0.99);  // decays by 0.99^4000 ~ 3e-18 inside a record
  std::vector<double> force(6 * rec + 100, 0.0);
  const std::vector<std::size_t> hits = {200, 200 + rec + 37, 200 + 2 * rec + 500,
                                         200 + 4 * rec + 11};
  const std::vector<double> height = {120.0, 95.0, 140.0, 110.0};
  for (std::size_t i = 0; i < hits.size(); ++i) force[hits[i]] = height[i];
  // A double hit: a second impact 2000 samples after the third hit's record started.
  force[hits[2] + 2000] = 60.0;
  const auto response = sys.filter(force);
  FrfSpec spec;
  spec.method = "impacts";
  spec.record_samples = rec;
  spec.pre_trigger_s = 20.0 / fs;
  spec.force_window_s = 50.0 / fs;
  const FrequencyResponse r = estimate_frf(force, response, fs, spec);
  CHECK(r.averages == 3);
  CHECK(r.rejected == 1);
  REQUIRE(r.per_average.size() == 3);
  double err = 0.0, coh = 1.0, spread = 0.0;
  for (std::size_t k = 1; k < r.h1.size(); ++k) {
    const cd exact = sys.response(2 * std::numbers::pi * static_cast<double>(k) / rec);
    err = std::max(err, std::abs(r.h1[k] - exact) / std::abs(exact));
    err = std::max(err, std::abs(r.h2[k] - exact) / std::abs(exact));
    coh = std::min(coh, r.coherence[k]);
    for (const auto& h : r.per_average) spread = std::max(spread, std::abs(h[k] - exact));
  }
  CHECK(err < 1e-9);
  CHECK(coh > 1.0 - 1e-9);
  CHECK(spread < 1e-9);

  // With the exponential window the estimate is the system with its poles scaled by
  // lambda = exp(-1 / (fs tau)): the added damping the estimate reports through tau.
  spec.response_decay = 0.01;
  const FrequencyResponse w = estimate_frf(force, response, fs, spec);
  REQUIRE(w.exponential_tau_s == Approx((rec - 20) / fs / std::log(100.0)));
  const double lambda = std::exp(-1.0 / (fs * w.exponential_tau_s));
  err = 0.0;
  for (std::size_t k = 1; k < w.h1.size(); ++k) {
    const cd exact = sys.response(2 * std::numbers::pi * static_cast<double>(k) / rec, lambda);
    err = std::max(err, std::abs(w.h1[k] - exact) / std::abs(exact));
  }
  CHECK(err < 1e-9);
}

TEST_CASE("FRF: bad input is refused with the reason") {
  std::vector<double> f(100, 0.0), y(100, 0.0);
  FrfSpec spec;
  spec.welch.nperseg = 64;
  spec.welch.noverlap = 32;
  CHECK_THROWS_AS(estimate_frf(f, y, 1000.0, spec), DataError);  // nothing excited
  f[10] = 1.0;
  CHECK_THROWS_WITH(estimate_frf(f, std::vector<double>(99, 0.0), 1000.0, spec),
                    Catch::Contains("100") && Catch::Contains("99"));
  spec.welch.nperseg = 4096;
  CHECK_THROWS_WITH(estimate_frf(f, y, 1000.0, spec), Catch::Contains("shorter than one segment"));
  spec.method = "impacts";
  spec.record_samples = 64;
  spec.force_window_s = 1.0;
  CHECK_THROWS_WITH(estimate_frf(f, y, 1000.0, spec), Catch::Contains("frf.force_window_s"));
}

TEST_CASE("FRF file: written and read back, and frequencies that do not increase name the line") {
  test::TempDir dir("damprig-frf");
  FrequencyResponse r;
  r.estimator = "impacts";
  r.averages = 5;
  r.frequency_hz = {0.0, 10.0, 20.0, 30.0};
  r.h1 = {cd{NAN, NAN}, cd{1.5, -0.25}, cd{-2.0, 0.125}, cd{0.5, 3.0}};
  r.coherence = {NAN, 0.99, 0.97, 0.5};
  write_frf_csv(dir / "h.csv", r, "test");
  const FrequencyResponse back = read_frf_csv(dir / "h.csv");
  REQUIRE(back.frequency_hz == std::vector<double>{10.0, 20.0, 30.0});
  CHECK(back.h1[1] == cd{-2.0, 0.125});
  CHECK(back.coherence[2] == 0.5);
  CHECK(back.averages == 5);

  std::ofstream(dir / "bad.csv") << "# hammer, point 3\nfrequency_hz,re,im\n10,1,0\n20,1,0\n20,2,0\n";
  CHECK_THROWS_WITH(read_frf_csv(dir / "bad.csv"),
                    Catch::Contains("bad.csv:5") && Catch::Contains("strictly increasing"));
  std::ofstream(dir / "hdr.csv") << "f,real,imag\n10,1,0\n";
  CHECK_THROWS_WITH(read_frf_csv(dir / "hdr.csv"),
                    Catch::Contains("hdr.csv:1") && Catch::Contains("frequency_hz, re and im"));
  std::ofstream(dir / "coh.csv") << "frequency_hz,re,im,coherence\n10,1,0,0.9\n20,1,x,0.9\n";
  CHECK_THROWS_WITH(read_frf_csv(dir / "coh.csv"),
                    Catch::Contains("coh.csv:3") && Catch::Contains("'x'"));
}
