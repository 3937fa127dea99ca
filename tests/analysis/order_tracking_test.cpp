#include "damprig/analysis/order_tracking.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"
#include "scipy_bridge.hpp"

using namespace damprig;
using namespace damprig::analysis;

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kFs = 5120.0;

// Shaft revolutions of a linear run-up from rpm0 to rpm1 over `span` seconds.
double run_up_revs(double t, double rpm0, double rpm1, double span) {
  return (rpm0 * t + 0.5 * (rpm1 - rpm0) / span * t * t) / 60.0;
}

// A key-phasor: one smooth pulse per revolution, a Gaussian in shaft angle (so its crossing of
// the half level is at a fixed angle whatever the speed).
double key_phasor(double revs) {
  double frac = revs - std::floor(revs);
  if (frac > 0.5) frac -= 1.0;
  return std::exp(-(frac / 0.01) * (frac / 0.01));
}
}  // namespace

TEST_CASE("tacho pulses of a constant speed give the speed to 1e-6") {
  const std::size_t n = static_cast<std::size_t>(10 * kFs);
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = 5.0 * key_phasor(600.0 / 60.0 * i / kFs);
  const auto t = tacho_pulse_times(x, kFs);
  REQUIRE(t.size() >= 99);
  const ShaftAngle a(t, 1.0);
  // 99+ revolutions of 0.1 s; crossings interpolated linearly on a pulse 60 samples wide:
  // 1e-6 relative (observed 2e-9).
  CHECK(a.mean_rpm(t.front(), t.back()) == Approx(600.0).epsilon(1e-6));
  for (const auto& [tm, rpm] : a.speed_track()) CHECK(rpm == Approx(600.0).epsilon(1e-4));
  CHECK_THROWS_AS(ShaftAngle({0.0, 0.1}, 1.0), DataError);
}

TEST_CASE("order tracking of a 300 -> 900 rpm run-up recovers the order amplitudes") {
  const double span = 20.0;
  const std::size_t n = static_cast<std::size_t>(span * kFs);
  std::vector<double> tacho(n), vib(n);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 0.01);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / kFs;
    const double r = run_up_revs(t, 300, 900, span);
    tacho[i] = key_phasor(r);
    // Orders 31 and 62 (a 31-tooth pinion's mesh and its 2nd harmonic) at fixed amplitudes:
    // their frequency sweeps 155-465 Hz and 310-930 Hz, smeared over hundreds of bins in a
    // plain spectrum.
    vib[i] = 1.0 * std::sin(2 * kPi * 31 * r) + 0.5 * std::sin(2 * kPi * 62 * r + 0.7) + g(rng);
  }
  const ShaftAngle angle(tacho_pulse_times(tacho, kFs), 1.0);
  const AngleSignal s = resample_to_angle(vib, kFs, angle, 5.0, 15.0, 1024);
  // 10 s from 450 to 750 rpm is 100 revolutions; whole ones only.
  CHECK(s.revolutions >= 98);
  CHECK(s.revolutions <= 100);
  const auto amp = order_amplitude_spectrum(s);
  const auto at = [&](double order) {
    return amp[static_cast<std::size_t>(std::llround(order * s.revolutions))];
  };
  // 1e-3: the interpolator's passband (flat to 1e-4 at 0.18 fs, the 930 Hz top of order 62),
  // the angle's quadratic fit (exact for a linear run-up) and the noise (0.01 in 100 revs).
  CHECK(at(31) == Approx(1.0).epsilon(1e-3));
  CHECK(at(62) == Approx(0.5).epsilon(1e-3));
  CHECK(at(45) < 1e-3);  // nothing at an order that is not there
}

TEST_CASE("time-synchronous average keeps the shaft's orders and attenuates the rest as theory says") {
  const std::size_t n = static_cast<std::size_t>(20 * kFs);
  std::vector<double> tacho(n), vib(n), sync(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = 600.0 / 60.0 * static_cast<double>(i) / kFs;
    tacho[i] = key_phasor(r);
    sync[i] = std::sin(2 * kPi * 31 * r) + 0.3 * std::cos(2 * kPi * 62 * r);
    // The other shaft's mesh at order 37.3 of this one: not synchronous.
    vib[i] = sync[i] + 0.8 * std::sin(2 * kPi * 37.3 * r + 0.2);
  }
  const ShaftAngle angle(tacho_pulse_times(tacho, kFs), 1.0);
  const AngleSignal s = resample_to_angle(vib, kFs, angle, 2.0, 18.0, 512);
  const AngleSignal ref = resample_to_angle(sync, kFs, angle, 2.0, 18.0, 512);
  REQUIRE(s.revolutions == ref.revolutions);
  const auto tsa = synchronous_average(s);
  const auto tsa_ref = synchronous_average(ref);
  // The residual is the order-37.3 tone averaged over R revolutions: amplitude
  // 0.8 |sin(pi 0.3 R) / (R sin(pi 0.3))|, RMS that over sqrt(2).
  const int R = s.revolutions;
  const double kept = 0.8 * std::fabs(std::sin(kPi * 0.3 * R) / (R * std::sin(kPi * 0.3)));
  double ss = 0.0;
  for (std::size_t j = 0; j < tsa.size(); ++j) ss += (tsa[j] - tsa_ref[j]) * (tsa[j] - tsa_ref[j]);
  const double residual_rms = std::sqrt(ss / static_cast<double>(tsa.size()));
  INFO("R = " << R << ", predicted residual amplitude " << kept);
  // 2e-4 absolute: the interpolator's error on a 0.8 tone (1e-4 relative) and the revolutions'
  // sampling of the residual's phase.
  CHECK(residual_rms == Approx(kept / std::sqrt(2.0)).margin(2e-4));
  // The synchronous part itself is kept: orders 31 and 62 of one revolution.
  double ms = 0.0;
  for (const double v : tsa_ref) ms += v * v;
  CHECK(std::sqrt(ms / static_cast<double>(tsa_ref.size())) ==
        Approx(std::sqrt(0.5 + 0.045)).epsilon(1e-3));
}

TEST_CASE("envelope equals scipy.signal.hilbert's magnitude; an AM tone's envelope spectrum") {
  const std::size_t n = 10240;  // 2 s
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / kFs;
    x[i] = (1.0 + 0.5 * std::cos(2 * kPi * 10 * t)) * std::cos(2 * kPi * 1000 * t);
  }
  test::ScipyJob job;
  job.input("x", x);
  job.task({{"op", "hilbert_envelope"}, {"x", "x"}, {"out", "env"}});
  job.run();
  const auto ref = job.output("env");
  const auto e = envelope(x);
  REQUIRE(ref.size() == e.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < n; ++i) worst = std::max(worst, std::fabs(e[i] - ref[i]));
  // Both are one FFT pair of 10240 points in float64: 1e-12 absolute on values of 1.5.
  CHECK(worst < 1e-12);
  // The 10 Hz modulation of depth 0.5 reads 0.5 at bin 10 Hz / 0.5 Hz = 20.
  const auto es = envelope_spectrum(x, kFs);
  CHECK(es[20] == Approx(0.5).epsilon(1e-9));
}
