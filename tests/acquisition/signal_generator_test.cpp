#include "damprig/acquisition/signal_generator.hpp"

#include <cmath>
#include <complex>
#include <numbers>

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"

using namespace damprig;
using namespace damprig::acquisition;

namespace {

// Single-bin DFT amplitude of x at frequency f (one-sided, peak units).
double tone_amplitude(std::span<const double> x, double f, double fs) {
  std::complex<double> acc = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double ph = 2 * std::numbers::pi * f * static_cast<double>(i) / fs;
    acc += x[i] * std::complex<double>(std::cos(ph), -std::sin(ph));
  }
  return 2.0 * std::abs(acc) / static_cast<double>(x.size());
}

double rms(std::span<const double> x) {
  double s = 0;
  for (double v : x) s += v * v;
  return std::sqrt(s / static_cast<double>(x.size()));
}

}  // namespace

TEST_CASE("gear-mesh lines: harmonics of z*rpm/60 with shaft-order sidebands", "[acquisition]") {
  SignalSpec s;
  s.mesh.rpm = 1200;  // f_s = 20 Hz
  s.mesh.teeth = 25;  // f_m = 500 Hz
  s.mesh.harmonic_amplitudes_m_per_s2 = {2.0, 1.0, 0.5};
  s.mesh.sidebands = 2;
  s.mesh.sideband_ratio = 0.5;
  SignalGenerator g(s);
  const auto& lines = g.tones(0);
  REQUIRE(lines.size() == 15);
  CHECK(lines[0].freq_hz == 460.0);
  CHECK(lines[2].freq_hz == 500.0);
  CHECK(lines[2].amplitude_m_per_s2 == 2.0);
  CHECK(lines[3].amplitude_m_per_s2 == 1.0);  // 520 Hz: 2.0 * 0.5
  CHECK(lines[14].freq_hz == 1540.0);
  CHECK(g.tones(1)[2].amplitude_m_per_s2 == Approx(2.0 * 0.6));  // default y mesh gain

  // One second at 5120 Hz: every line falls on an exact DFT bin (1 Hz resolution).
  const SignalBlock b = g.next(5120);
  for (const auto& l : lines) {
    // Bin-centred lines leak nothing into each other: error is summation rounding only.
    CHECK(tone_amplitude(b.channel(0), l.freq_hz, 5120.0) ==
          Approx(l.amplitude_m_per_s2).margin(1e-9));
  }
  CHECK(tone_amplitude(b.channel(0), 470.0, 5120.0) < 1e-9);  // between lines: nothing
  CHECK(rms(b.channel(0)) == Approx(g.expected_rms(0)).epsilon(1e-12));
}

TEST_CASE("mesh lines at or above Nyquist are left out", "[acquisition]") {
  SignalSpec s;
  s.sample_rate_hz = 1000;
  s.mesh.rpm = 600;
  s.mesh.teeth = 40;  // f_m = 400 Hz, 2 f_m = 800 Hz > 500 Hz
  s.mesh.sidebands = 0;
  SignalGenerator g(s);
  REQUIRE(g.tones(0).size() == 1);
  CHECK(g.tones(0)[0].freq_hz == 400.0);
}

TEST_CASE("samples depend on the index only, not on block sizes", "[acquisition]") {
  SignalSpec s;
  s.mesh.rpm = 1500;
  s.mesh.teeth = 23;
  s.axes[0].white_noise_rms_m_per_s2 = 0.3;
  s.axes[1].pink_noise_rms_m_per_s2 = 0.2;
  s.axes[2].dc_m_per_s2 = 9.81;
  s.axes[2].tones = {{17.5, 0.4, 1.0}};
  SignalGenerator a(s);
  SignalGenerator b(s);
  const SignalBlock whole = a.next(10000);
  SignalBlock parts = b.next(1);
  for (std::size_t n : {999, 4096, 13, 4891}) parts.append(b.next(n));
  CHECK(parts.first_sample_index() == 0);
  CHECK(b.next_sample_index() == 10000);
  for (std::size_t c = 0; c < 3; ++c) {
    for (std::size_t i = 0; i < 10000; i += 97) CHECK(parts.channel(c)[i] == whole.channel(c)[i]);
  }
  // A different seed changes the noise.
  s.seed = 2;
  SignalGenerator other(s);
  CHECK(other.next(10).channel(0)[5] != whole.channel(0)[5]);
}

TEST_CASE("no phase drift after hours of samples", "[acquisition]") {
  SignalSpec s;
  s.axes = {{'x', {{123.456789, 1.0, 0.3}}, 0.0}};
  const std::int64_t start = 5120LL * 3600 * 50;  // 50 h in
  SignalGenerator g(s, start);
  const SignalBlock b = g.next(64);
  for (std::size_t i = 0; i < 64; ++i) {
    // Reference in long double with the same index arithmetic.
    const long double n = static_cast<long double>(start + static_cast<std::int64_t>(i));
    const long double cyc = 123.456789L / 5120.0L * n;
    const long double ph = 2.0L * std::numbers::pi_v<long double> * (cyc - std::floor(cyc)) + 0.3L;
    // f/fs * n ~ 4.3e7 cycles: double keeps ~1e-8 cycles, i.e. < 1e-7 in amplitude.
    CHECK(b.channel(0)[i] == Approx(static_cast<double>(std::sin(ph))).margin(1e-7));
  }
  CHECK(b.first_sample_index() == start);
}

TEST_CASE("white and pink noise have the requested RMS", "[acquisition]") {
  SignalSpec s;
  s.axes = {{'x', {}, 0.0, 0.0, 0.5, 0.0}, {'y', {}, 0.0, 0.0, 0.0, 0.5}};
  s.seed = 11;
  SignalGenerator g(s);
  const SignalBlock b = g.next(1 << 17);
  // 131072 Gaussian samples: RMS standard error ~ 0.5 / sqrt(2 * 131072) = 1e-3.
  CHECK(rms(b.channel(0)) == Approx(0.5).margin(5e-3));
  // Pink rows are strongly correlated (row 15 redraws twice in this run): allow 10 %.
  CHECK(rms(b.channel(1)) == Approx(0.5).epsilon(0.1));
  // Pink has more low-frequency power than high: compare two octave bands by DFT.
  const auto x = b.channel(1);
  double lo = 0, hi = 0;
  for (double f = 10; f < 20; f += 1) lo += std::pow(tone_amplitude(x.first(51200), f, 5120), 2);
  for (double f = 1000; f < 1010; f += 1)
    hi += std::pow(tone_amplitude(x.first(51200), f, 5120), 2);
  CHECK(lo > 5 * hi);
}

TEST_CASE("invalid signal specs are ConfigError naming the field", "[acquisition]") {
  SignalSpec s;
  s.sample_rate_hz = 0;
  CHECK_THROWS_AS(SignalGenerator(s), ConfigError);
  s = {};
  s.mesh.rpm = 100;
  s.mesh.teeth = 0;
  CHECK_THROWS_WITH(SignalGenerator(s), Catch::Contains("signal.mesh.teeth"));
  s = {};
  s.axes[1].tones = {{3000.0, 1.0, 0.0}};
  CHECK_THROWS_WITH(SignalGenerator(s), Catch::Contains("signal.axes[1].tones[0].freq_hz") &&
                                            Catch::Contains("below Nyquist"));
  s = {};
  s.axes[0].white_noise_rms_m_per_s2 = -1;
  CHECK_THROWS_AS(SignalGenerator(s), ConfigError);
}
