#include "damprig/analysis/order_tracking.hpp"
#include "damprig/analysis/procedure.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"
#include "scipy_bridge.hpp"
#include "damprig/common/numbers.hpp"

using namespace damprig;
using namespace damprig::analysis;

namespace {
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

TEST_CASE(
    "time-synchronous average keeps the shaft's orders and attenuates the rest as theory says") {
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

TEST_CASE("envelope equals scipy.signal.hilbert's magnitude, an AM tone's envelope spectrum") {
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

namespace {
// 20 s at 5120 Hz: x, y vibration at orders 31 and 62 of the input shaft, z noise, and a
// key-phasor channel (axis 't', 1 pulse per revolution); the shaft turns `revs(t)`.
template <class Revs>
Recording tacho_record(Revs revs, double meta_rpm) {
  Recording r;
  auto ch = triaxial_channels();
  ChannelInfo t = ch[0];  // copied strings: assigning a literal trips GCC 12's false -Wrestrict
  t.name.replace(0, t.name.size(), "tacho");
  t.unit.replace(0, t.unit.size(), "V");
  t.axis = 't';
  t.pulses_per_rev = 1;
  ch.push_back(t);
  const std::size_t n = static_cast<std::size_t>(20 * kFs);
  r.data = SignalBlock(ch, n, kFs);
  r.meta.operating_point.rpm = meta_rpm;
  r.meta.gears.pinion_teeth = 31;
  r.meta.gears.gear_teeth = 37;
  r.meta.damper.kind = "particles";
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0.0, 0.01);
  for (std::size_t i = 0; i < n; ++i) {
    const double rv = revs(static_cast<double>(i) / kFs);
    const double s = std::sin(2 * kPi * 31 * rv) + 0.5 * std::sin(2 * kPi * 62 * rv + 0.7);
    r.data.channel(0)[i] = s + g(rng);
    r.data.channel(1)[i] = 0.5 * s + g(rng);
    r.data.channel(2)[i] = g(rng);
    r.data.channel(3)[i] = 5.0 * key_phasor(rv);
  }
  return r;
}
}  // namespace

TEST_CASE("procedure with a tacho: speed from the tacho, orders tracked through a run-up") {
  const auto p = chung2023_profile();
  // Constant 600.4 rpm stamped 600: the tacho gives the speed, the table is read there.
  const auto r = analyze_recording(p, tacho_record([](double t) { return 600.4 / 60 * t; }, 600.0),
                                   "tacho.h5");
  CHECK(r.tacho_channel == "tacho");
  CHECK(r.channels.size() == 3);  // the tacho is no vibration channel
  CHECK(r.speed.source == "tacho");
  CHECK(r.speed.rpm == Approx(600.4).margin(1e-3));
  // The stated sigma is the bound of two end pulses good to 0.3 samples each (5e-3 rpm over
  // 10 s); the smooth pulse does far better, and the error stays inside it.
  CHECK(r.speed.rpm_sigma < 1e-2);
  CHECK(std::fabs(r.speed.rpm - 600.4) <= r.speed.rpm_sigma);
  for (const auto& l : r.channels[0].gmf) {
    if (l.sideband == 0 && l.order == 1) CHECK(l.amplitude == Approx(1.0).epsilon(1e-3));
  }
  REQUIRE(r.orders);
  CHECK(r.orders->teeth == 31);
  REQUIRE(r.orders->radial_mesh_amplitude.size() >= 2);
  CHECK(r.orders->radial_mesh_amplitude[0] == Approx(std::hypot(1.0, 0.5)).epsilon(1e-3));

  // A run-up 300 -> 900 rpm: the mean speed over the middle 10 s is 600 rpm, and the tracked
  // orders hold their amplitudes where the plain spectrum smears them over 150 Hz.
  const auto up = analyze_recording(
      p, tacho_record([](double t) { return run_up_revs(t, 300, 900, 20); }, 600.0), "up.h5");
  CHECK(up.speed.source == "tacho");
  CHECK(up.speed.rpm == Approx(600.0).margin(1e-3));
  REQUIRE(up.orders);
  CHECK(up.orders->rpm_min == Approx(450).margin(2));
  CHECK(up.orders->rpm_max == Approx(750).margin(2));
  const auto& x = up.orders->channels[0];
  CHECK(x.mesh_amplitude[0] == Approx(1.0).epsilon(1e-3));
  CHECK(x.mesh_amplitude[1] == Approx(0.5).epsilon(1e-3));
  // Orders 31 and 62 are the shaft's own: the TSA holds them (RMS sqrt(0.625)), the noise is
  // what is left (0.01, barely reduced by the 2 kHz band).
  CHECK(x.tsa_rms == Approx(std::sqrt(0.625)).epsilon(2e-3));
  CHECK(x.residual_rms == Approx(0.01 * std::sqrt(2000.0 / 2560.0)).epsilon(0.1));
  for (const auto& l : up.radial_gmf) {
    if (l.sideband == 0 && l.order == 1) CHECK(l.amplitude < 0.3);  // the smeared plain reading
  }
}

TEST_CASE("procedure: a tacho that missed a pulse is not used") {
  const auto p = chung2023_profile();
  auto rec = tacho_record([](double t) { return 600.4 / 60 * t; }, 600.0);
  // Blank the pulse nearest 10 s: every later angle would be a revolution short.
  auto t = rec.data.channel(3);
  const auto mid = static_cast<std::size_t>(10.0 * kFs);
  for (std::size_t i = mid - 300; i < mid + 300; ++i) t[i] = 0.0;
  const auto r = analyze_recording(p, std::move(rec), "missed.h5");
  CHECK(r.speed.source == "signal");  // the mesh lines still give the speed
  CHECK(r.speed.rpm == Approx(600.4).margin(1e-3));
  CHECK_FALSE(r.orders);
  bool noted = false;
  for (const auto& n : r.notes) noted = noted || n.find("missed pulse") != std::string::npos;
  CHECK(noted);
}

TEST_CASE("procedure: orders tracked through a run-up without a tacho, from the mesh line") {
  auto p = chung2023_profile();
  p.orders_speed_track = "mesh_lines";
  auto rec = tacho_record([](double t) { return run_up_revs(t, 300, 900, 20); }, 600.0);
  // The same run-up with its tacho channel removed.
  std::vector<ChannelInfo> three(rec.data.channels().begin(), rec.data.channels().begin() + 3);
  SignalBlock vib(three, rec.data.n_samples(), kFs);
  for (std::size_t c = 0; c < 3; ++c) {
    const auto x = rec.data.channel(c);
    std::copy(x.begin(), x.end(), vib.channel(c).begin());
  }
  rec.data = std::move(vib);
  const auto r = analyze_recording(p, std::move(rec), "up_no_tacho.h5");
  REQUIRE(r.orders);
  CHECK(r.orders->source == "mesh_lines");
  // The speed track's first and last pulses sit within the phase smoothing (0.2 s) of the
  // segment's ends: 10 rpm of the 450-750 rpm range.
  CHECK(r.orders->rpm_min == Approx(450).margin(10));
  CHECK(r.orders->rpm_max == Approx(750).margin(10));
  const auto& x = r.orders->channels[0];
  // The angle comes from the mesh line's phase, so the orders are as sharp as with a tacho
  // (observed 3e-5 and 2e-4); 2e-3 leaves room for the phase noise of other seeds.
  CHECK(x.mesh_amplitude[0] == Approx(1.0).epsilon(2e-3));
  CHECK(x.mesh_amplitude[1] == Approx(0.5).epsilon(2e-3));
}

TEST_CASE("envelope spectrum: a bin-centred modulation reads its depth, the carrier its mean") {
  // (1 + 0.5 cos 2 pi 10 t) cos 2 pi 1000 t: the envelope is 1 + 0.5 cos 2 pi 10 t exactly, and
  // 4 s blocks hold whole cycles of both, so bin 40 (10 Hz / 0.25 Hz) reads 0.5.
  const std::size_t n = 20 * static_cast<std::size_t>(kFs);
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / kFs;
    x[i] = (1.0 + 0.5 * std::cos(2 * kPi * 10 * t)) * std::cos(2 * kPi * 1000 * t);
  }
  EnvelopeSpec spec;  // 500-2000 Hz, 20480-sample blocks, half overlap, kept to 500 Hz
  EnvelopeEstimator est(spec, kFs);
  const auto e = est.compute(x);
  CHECK(e.n_blocks == 9);  // starts 0, 10240, ..., 81920: the last ends at sample 102400
  CHECK(e.df_hz == 0.25);
  REQUIRE(e.amplitude.size() == 2001);
  CHECK(e.amplitude[40] == Approx(0.5).epsilon(1e-10));
  CHECK(e.mean == Approx(1.0).epsilon(1e-10));
  double off = 0.0;
  for (std::size_t k = 0; k < e.amplitude.size(); ++k)
    if (k < 38 || k > 42) off = std::max(off, e.amplitude[k]);
  CHECK(off < 1e-10);
  // A carrier outside the band leaves nothing to demodulate.
  EnvelopeSpec low = spec;
  low.band_lo_hz = 1200.0;
  EnvelopeEstimator est_low(low, kFs);
  CHECK(est_low.compute(x).mean < 1e-10);
  // A masked sample drops the blocks that hold it.
  std::vector<std::uint8_t> mask(n, 0);
  mask[15000] = 1;
  const auto m = est.compute(x, mask);
  CHECK(m.n_blocks == 7);
  CHECK(m.n_blocks_skipped == 2);
  CHECK(m.amplitude[40] == Approx(0.5).epsilon(1e-10));
  // Too short for a block: no spectrum, and no exception.
  CHECK(est.compute(std::span<const double>(x).first(20479)).n_blocks == 0);
  CHECK_THROWS_AS(EnvelopeEstimator(EnvelopeSpec{500.0, 3000.0, 20480, 10240, 500.0}, kFs),
                  ConfigError);
  CHECK_THROWS_AS(EnvelopeEstimator(EnvelopeSpec{500.0, 2000.0, 1024, 1024, 500.0}, kFs),
                  ConfigError);
}

TEST_CASE("envelope spectrum: impacts at 7.3 Hz on a 1500 Hz resonance match scipy") {
  // Decaying 1500 Hz bursts at a non-bin rate plus noise: every bin of every block counts.
  const std::size_t n = 12 * static_cast<std::size_t>(kFs);
  std::vector<double> x(n, 0.0);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 0.05);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / kFs;
    const double since = std::fmod(t, 1.0 / 7.3);
    x[i] = std::exp(-since * 60.0) * std::sin(2 * kPi * 1500 * t) +
           0.3 * std::sin(2 * kPi * 310 * t) + g(rng);
  }
  EnvelopeSpec spec{800.0, 2000.0, 8192, 6144, 400.0};
  EnvelopeEstimator est(spec, kFs);
  const auto e = est.compute(x);
  test::ScipyJob job;
  job.input("x", x);
  job.task({{"op", "envelope_spectrum"},
            {"x", "x"},
            {"fs", kFs},
            {"nperseg", 8192},
            {"noverlap", 6144},
            {"band_lo_hz", 800.0},
            {"band_hi_hz", 2000.0},
            {"f_max_hz", 400.0},
            {"out", "es"}});
  job.run();
  const auto ref = job.output("es");
  REQUIRE(ref.size() == e.amplitude.size());
  double worst = 0.0, top = 0.0;
  for (std::size_t k = 0; k < ref.size(); ++k) {
    worst = std::max(worst, std::fabs(e.amplitude[k] - ref[k]));
    top = std::max(top, ref[k]);
  }
  // FFTW against numpy's pocketfft on 8192 points, three transforms deep: 1e-12 of the peak.
  CHECK(worst < 1e-12 * top);
  // The 7.3 Hz impact rate is the strongest line (bin 11.7 of 0.625 Hz).
  std::size_t kmax = 1;
  for (std::size_t k = 2; k < e.amplitude.size(); ++k)
    if (e.amplitude[k] > e.amplitude[kmax]) kmax = k;
  CHECK(std::fabs(static_cast<double>(kmax) * e.df_hz - 7.3) < e.df_hz);
}

TEST_CASE("procedure: envelope lines at the shaft orders of the speed the orders were read at") {
  // The second mesh harmonic (620 Hz) modulated 20 % by the input shaft and 10 % by twice the
  // output shaft, on a rig at 600.4 rpm stamped 600: the lines sit at the found speed, off the
  // bins, and read their depths through the kernel correction.
  const double rpm = 600.4, f_in = rpm / 60, f_out = f_in * 31.0 / 37.0;
  const std::size_t n = 20 * static_cast<std::size_t>(kFs);
  Recording rec;
  rec.data = SignalBlock(triaxial_channels(), n, kFs);
  rec.meta.operating_point.rpm = 600;
  rec.meta.gears.pinion_teeth = 31;
  rec.meta.gears.gear_teeth = 37;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / kFs;
    const double env =
        1.0 + 0.2 * std::cos(2 * kPi * f_in * t) + 0.1 * std::cos(2 * kPi * 2 * f_out * t);
    const double s = std::sin(2 * kPi * 31 * f_in * t) + env * std::sin(2 * kPi * 62 * f_in * t);
    rec.data.channel(0)[i] = s;
    rec.data.channel(1)[i] = 0.5 * s;
    rec.data.channel(2)[i] = 0.0;
  }
  const auto r = analyze_recording(chung2023_profile(), std::move(rec), "am.h5");
  REQUIRE(r.speed.source == "signal");
  CHECK(r.speed.rpm == Approx(rpm).margin(1e-4));
  const auto& e = r.channels[0].envelope;
  REQUIRE(e.computed);
  CHECK(e.band_lo_hz == 500.0);
  CHECK(e.band_hi_hz == 2000.0);
  REQUIRE(e.lines.size() == 6);
  const auto at = [&](const std::string& shaft, int k) {
    for (const auto& l : e.lines)
      if (l.shaft == shaft && l.order == k) return l;
    FAIL("no line " << shaft << " x" << k);
    return e.lines.front();
  };
  CHECK(at("input", 1).freq_hz == Approx(f_in).epsilon(1e-6));
  // 10.0067 Hz is 0.027 bins off bin 40; without the kernel it would read 0.4 % low.
  CHECK(at("input", 1).amplitude == Approx(0.2).epsilon(2e-3));
  CHECK(at("output", 2).amplitude == Approx(0.1).epsilon(5e-3));
  CHECK(at("output", 1).amplitude < 0.01);
  CHECK(e.spectrum.mean == Approx(1.0).epsilon(1e-3));
  CHECK(e.peak_freq_hz == Approx(f_in).margin(e.spectrum.df_hz));
  CHECK(r.channels[1].envelope.lines[0].amplitude == Approx(0.1).epsilon(2e-3));  // 0.5 x s
}
