#include "damprig/analysis/mesh_speed.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include <catch2/catch.hpp>

#include "damprig/common/thread_pool.hpp"

#include "damprig/analysis/procedure.hpp"
#include "damprig/analysis/spectrum.hpp"
#include "damprig/analysis/window.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/numbers.hpp"

using namespace damprig;
using namespace damprig::analysis;

namespace {

const WindowKind kWindows[] = {WindowKind::kRectangular,    WindowKind::kHann,
                               WindowKind::kHamming,        WindowKind::kBlackman,
                               WindowKind::kBlackmanHarris, WindowKind::kFlatTop};

// 20 s at 5120 Hz of a gear signal whose shaft really turns at `true_rpm`, stamped `meta_rpm`:
// mesh harmonics 1-3 of peak amplitude a, a/2, a/4 on x (half of each on y), sidebands of a/5
// at +-1 shaft order around each, white noise of `noise` m/s^2 RMS.
Recording gear_record(double true_rpm, double meta_rpm, double a, double noise,
                      std::uint64_t seed) {
  Recording r;
  const double fs = 5120;
  const std::size_t n = 20 * 5120;
  r.data = SignalBlock(triaxial_channels(), n, fs);
  r.meta.operating_point.rpm = meta_rpm;
  r.meta.gears.pinion_teeth = 31;
  r.meta.gears.gear_teeth = 37;
  r.meta.damper.kind = "particles";
  const double gmf = 31 * true_rpm / 60, shaft = true_rpm / 60;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, noise);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / fs;
    double s = 0.0;
    for (int h = 1; h <= 3; ++h) {
      const double ah = a / (1 << (h - 1));
      s += ah * std::sin(2 * kPi * h * gmf * t + 0.3 * h);
      s += 0.2 * ah * std::sin(2 * kPi * (h * gmf + shaft) * t);
      s += 0.2 * ah * std::sin(2 * kPi * (h * gmf - shaft) * t + 1.0);
    }
    r.data.channel(0)[i] = s + g(rng);
    r.data.channel(1)[i] = 0.5 * s + g(rng);
    r.data.channel(2)[i] = g(rng);
  }
  return r;
}

const HarmonicLine& line(const ChannelResult& c, int order, int sideband = 0) {
  for (const auto& l : c.gmf) {
    if (l.order == order && l.sideband == sideband) return l;
  }
  FAIL("no line " << order << " / " << sideband);
  return c.gmf.front();
}
}  // namespace

TEST_CASE("window_kernel: the cosine-sum DTFT against a direct sum") {
  // A periodic window of N = 8192 points; the kernel is the large-N limit, so the direct DTFT
  // differs by O(1/N^2) ~ 1e-8 (observed < 3e-8); 1e-6 leaves room and still catches a wrong
  // coefficient (a 1e-3 error in a_1 moves W(0.5) by 1e-3).
  const std::size_t n = 8192;
  for (const auto kind : kWindows) {
    const auto w = make_window(kind, n, true);
    double sum = 0.0;
    for (const double v : w) sum += v;
    for (const double x : {0.0, 0.1, 0.25, 0.5, 0.77, 1.0, 1.5, 2.3}) {
      std::complex<double> z = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        z += w[i] * std::polar(1.0, -2 * kPi * x * static_cast<double>(i) / static_cast<double>(n));
      }
      INFO(to_string(kind) << " x = " << x);
      CHECK(window_kernel(kind, x) == Approx(std::abs(z) / sum).margin(1e-6));
    }
  }
  // The textbook scalloping losses half a bin off: Hann -1.42 dB, rectangle 2/pi.
  CHECK(20 * std::log10(window_kernel(WindowKind::kHann, 0.5)) == Approx(-1.4236).margin(1e-4));
  CHECK(window_kernel(WindowKind::kRectangular, 0.5) == Approx(2 / kPi).epsilon(1e-12));
}

TEST_CASE("peak_offset_bins: a tone's fractional bin from three amplitudes, every window") {
  const std::size_t n = 51200;
  const double fs = 5120;  // df = 0.1 Hz
  for (const auto kind : kWindows) {
    SegmentSpectrum spec(n, kind, true, fs);
    for (const double offset : {-0.45, -0.2, 0.0, 0.13, 0.31, 0.5}) {
      const double f = (3100 + offset) * 0.1;
      std::vector<double> x(n);
      for (std::size_t i = 0; i < n; ++i) x[i] = 2.0 * std::cos(2 * kPi * f * i / fs + 0.4);
      spec.transform(x);
      std::size_t k = 3100;
      if (spec.amplitude(3101) > spec.amplitude(k)) k = 3101;
      if (spec.amplitude(3099) > spec.amplitude(k)) k = 3099;
      const double d =
          peak_offset_bins(kind, spec.amplitude(k - 1), spec.amplitude(k), spec.amplitude(k + 1));
      INFO(to_string(kind) << " offset " << offset);
      // 1e-3 bin: the tone's negative-frequency image and the kernel's finite-N error (a
      // rectangle's far sidelobes are the largest: observed 4e-4 bin); 1e-3 bin is 0.1 mHz here.
      CHECK(static_cast<double>(k) + d == Approx(3100 + offset).margin(1e-3));
      // The amplitude at the found frequency, corrected by the kernel, is the tone's 2.0.
      CHECK(spec.amplitude(k) / window_kernel(kind, d) == Approx(2.0).epsilon(1e-3));
    }
  }
}

TEST_CASE("procedure: a record at 600.4 rpm stamped 600 rpm is read at its own speed") {
  const auto p = chung2023_profile();
  const auto r = analyze_recording(p, gear_record(600.4, 600, 1.0, 0.02, 7), "drift.h5");
  CHECK(r.speed.source == "signal");
  // 600.4 rpm puts the mesh line 2.07 bins (0.207 Hz) above the nominal 310 Hz. Three harmonics
  // on two axes, 0.02 noise against a 1.0 line (SNR ~ 60 dB): the estimate is within 1e-4 rpm
  // (observed 2e-6), and its stated 1-sigma is below 1e-3 rpm.
  CHECK(r.speed.rpm == Approx(600.4).margin(1e-4));
  CHECK(r.speed.rpm_sigma < 1e-3);
  CHECK(r.speed.offset_bins == Approx(2.0667).margin(1e-3));
  CHECK(r.gmf_hz == Approx(31 * 600.4 / 60).margin(1e-5));
  CHECK(r.nominal_gmf_hz == 310.0);
  const auto& x = r.channels[0];
  // The required precision: amplitude right to 1e-3. The filters' gain at 310 Hz is
  // 1 - 1e-9 (zero-phase 4th-order pair), the noise adds < 1e-4.
  CHECK(line(x, 1).amplitude == Approx(1.0).epsilon(1e-3));
  CHECK(line(x, 2).amplitude == Approx(0.5).epsilon(1e-3));
  CHECK(line(x, 3).amplitude == Approx(0.25).epsilon(1e-3));
  // The sidebands move with the speed: shaft 10.00667 Hz.
  CHECK(line(x, 1, 1).freq_hz == Approx(31 * 600.4 / 60 + 600.4 / 60).margin(1e-5));
  CHECK(line(x, 1, 1).amplitude == Approx(0.2).epsilon(2e-3));
  // The band energy centred on the found line holds the tone's mean square a^2/2.
  CHECK(line(x, 1).band_rms == Approx(1.0 / std::sqrt(2.0)).epsilon(1e-3));
  // The nominal bin, 2 bins off the line, reads the Hann kernel's skirt: W(2.07) ~ 0, the
  // published procedures' number, kept for comparison.
  CHECK(line(x, 1).nominal_amplitude < 0.05);
  CHECK(line(x, 1).nominal_freq_hz == 310.0);
  REQUIRE(!r.notes.empty());
  bool noted = false;
  for (const auto& n : r.notes)
    noted = noted || n.find("speed from the mesh lines") != std::string::npos;
  CHECK(noted);
}

TEST_CASE("procedure: gmf.speed_source = nominal keeps the nominal-bin reading") {
  auto p = chung2023_profile();
  p.gmf_speed_source = "nominal";
  const auto r = analyze_recording(p, gear_record(600.4, 600, 1.0, 0.02, 7), "drift.h5");
  CHECK(r.speed.source == "nominal");
  CHECK(r.gmf_hz == 310.0);
  const auto& l = line(r.channels[0], 1);
  CHECK(l.amplitude == l.nominal_amplitude);
  CHECK(l.amplitude < 0.05);
}

TEST_CASE("procedure: speed found within +-1 %, not beyond, noise alone keeps the nominal") {
  const auto p = chung2023_profile();
  // 0.9 % fast: inside the default search window.
  const auto in = analyze_recording(p, gear_record(605.4, 600, 1.0, 0.05, 3), "fast.h5");
  CHECK(in.speed.source == "signal");
  CHECK(in.speed.rpm == Approx(605.4).margin(1e-3));
  CHECK(line(in.channels[0], 1).amplitude == Approx(1.0).epsilon(1e-3));
  // Pure noise: no line 10 dB above its window, so the nominal speed is kept with a note.
  const auto none = analyze_recording(p, gear_record(600, 600, 0.0, 0.05, 4), "noise.h5");
  CHECK(none.speed.source == "nominal");
  CHECK(none.gmf_hz == 310.0);
  bool noted = false;
  for (const auto& n : none.notes)
    noted = noted || n.find("no gear-mesh line") != std::string::npos;
  CHECK(noted);
}

TEST_CASE("estimate_mesh_speed: a sideband inside one harmonic's window does not capture it") {
  // Synthetic slices on 0.1 Hz bins: nominal GMF 100 Hz, true 100.5 Hz (+0.5 %), search +-5 %
  // so harmonic 3's window (285-315 Hz) also holds a sideband at 296 Hz stronger than its own
  // line. Lines are ideal Hann kernels on a flat noise floor of 1e-6.
  const double df = 0.1, f0 = 100.0, rho = 1.005;
  ChannelSlices ch;
  ch.df_hz = df;
  ch.harmonics = 3;
  const auto add = [&](std::vector<std::pair<double, double>> tones, double centre) {
    SpectrumSlice s;
    const auto [b, e] = search_window_bins(centre, 0.05, df, 4, 100000);
    s.first_bin = b;
    for (std::size_t k = b; k < e; ++k) {
      double a = 1e-3;
      for (const auto& [f, amp] : tones)
        a += amp * window_kernel(WindowKind::kHann, static_cast<double>(k) - f / df);
      s.amplitude.push_back(a);
      s.density.push_back(a * a);
    }
    ch.slices.push_back(std::move(s));
  };
  add({{f0 * rho, 1.0}}, f0);
  add({{2 * f0 * rho, 0.5}}, 2 * f0);
  add({{3 * f0 * rho, 0.3}, {296.0, 0.6}}, 3 * f0);
  MeshSpeedSearch s;
  s.nominal_gmf_hz = f0;
  s.harmonics = 3;
  s.search_fraction = 0.05;
  const auto est = estimate_mesh_speed(s, {ch});
  REQUIRE(est.found);
  CHECK(est.lines == 3);
  // 1e-5: the 1e-3 floor added to each bin biases the three-point inversion by ~1e-3 bin,
  // 1e-6 in ratio at the fundamental; a captured sideband would give 0.98667.
  CHECK(est.ratio == Approx(rho).margin(1e-5));
}

TEST_CASE("procedure: the same numbers for every thread count, files in input order") {
  // The shared pool with three threads, whatever DAMPRIG_THREADS the test run sets.
  struct Threads {
    Threads() { damprig::ThreadPool::set_threads(3); }
    ~Threads() { damprig::ThreadPool::set_threads(0); }
  } threads_for_this_test;
  const auto p = chung2023_profile();
  std::vector<std::string> json;
  for (const int threads : {1, 2, 3}) {
    AnalyzeOptions o;
    o.threads = threads;
    const auto r = analyze_recording(p, gear_record(600.4, 600, 1.0, 0.02, 7), "t.h5", o);
    AnalysisReport rep;
    rep.recordings.push_back(r);
    json.push_back(report_to_json(rep));
  }
  CHECK(json[0] == json[1]);
  CHECK(json[0] == json[2]);
  // Several files: each worker analyses whole files; the order is the input order.
  const auto many = analyze_recordings(
      p, {}, 3, [](std::size_t i) { return gear_record(600.0 + i, 600, 1.0, 0.02, 7 + i); },
      [](std::size_t i) { return std::to_string(i); }, 2);
  REQUIRE(many.size() == 3);
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(many[i].label == std::to_string(i));
    CHECK(many[i].speed.rpm == Approx(600.0 + i).margin(1e-3));
  }
  // A failing file is reported; later ones need not run.
  CHECK_THROWS_AS(analyze_recordings(
                      p, {}, 2,
                      [](std::size_t i) {
                        auto r = gear_record(600, 600, 1.0, 0.02, 1);
                        if (i == 0) r.data.resize(100);  // shorter than the 10 s segment
                        return r;
                      },
                      [](std::size_t i) { return std::to_string(i); }, 2),
                  DataError);
}
