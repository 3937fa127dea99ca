#include "damprig/analysis/sos_filter.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <catch2/catch.hpp>

#include "damprig/analysis/statistics.hpp"
#include "damprig/common/errors.hpp"
#include "scipy_bridge.hpp"
#include "damprig/common/numbers.hpp"

using namespace damprig;
using namespace damprig::analysis;

namespace {
std::vector<double> flat(const SosCoefficients& s) {
  std::vector<double> v;
  for (const auto& r : s.sections) v.insert(v.end(), r.begin(), r.end());
  return v;
}
SosCoefficients chung_cascade(double fs) {
  auto hp = design_butterworth(4, FilterBand::kHighPass, std::vector<double>{2.0}, fs);
  const auto lp = design_butterworth(4, FilterBand::kLowPass, std::vector<double>{2000.0}, fs);
  hp.sections.insert(hp.sections.end(), lp.sections.begin(), lp.sections.end());
  return hp;
}
}  // namespace

TEST_CASE("sos_filter: sosfilt, sosfilt_zi and sosfiltfilt equal scipy", "[scipy]") {
  const double fs = 5120;
  std::mt19937_64 rng(20231);
  std::normal_distribution<double> g(0.0, 1.0);
  const std::size_t n = 20000;
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = 3.0 + g(rng) + 2.0 * std::sin(2 * kPi * 310.0 * static_cast<double>(i) / fs);
  }
  std::vector<SosCoefficients> filters = {
      chung_cascade(fs),
      design_butterworth(8, FilterBand::kHighPass, std::vector<double>{2.0}, fs),
      design_butterworth(5, FilterBand::kLowPass, std::vector<double>{800.0},
                         fs),  // b2 = a2 = 0 section
      design_butterworth(3, FilterBand::kBandPass, std::vector<double>{100.0, 400.0}, fs),
      design_butterworth(2, FilterBand::kBandStop, std::vector<double>{45.0, 55.0}, fs),
  };
  test::ScipyJob job;
  job.input("x", x);
  for (std::size_t f = 0; f < filters.size(); ++f) {
    const auto id = std::to_string(f);
    job.input("sos" + id, flat(filters[f]));
    job.task({{"op", "sosfilt"}, {"sos", "sos" + id}, {"x", "x"}, {"out", "f" + id}});
    job.task({{"op", "sosfilt_zi"}, {"sos", "sos" + id}, {"out", "zi" + id}});
    job.task({{"op", "sosfiltfilt"}, {"sos", "sos" + id}, {"x", "x"}, {"out", "ff" + id}});
    job.task({{"op", "sosfiltfilt"},
              {"sos", "sos" + id},
              {"x", "x"},
              {"padlen", 500},
              {"out", "ffp" + id}});
  }
  job.run();
  for (std::size_t f = 0; f < filters.size(); ++f) {
    const auto id = std::to_string(f);
    INFO("filter " << f << " (" << filters[f].n_sections() << " sections)");
    // All tolerances 1e-10 relative to the largest output sample (the brief's bound). Both
    // sides run the same DF2T recurrence in float64; the observed difference is ~1e-14,
    // which comes from sosfilt_zi (Cramer's rule here, LAPACK there) near the unit circle.
    std::vector<double> y(n);
    sosfilt(filters[f], x, y);
    CHECK(test::max_rel_diff(y, job.output("f" + id)) < 1e-10);

    std::vector<double> zi;
    for (const auto& s : sosfilt_zi(filters[f])) zi.insert(zi.end(), s.begin(), s.end());
    CHECK(test::max_rel_diff(zi, job.output("zi" + id)) < 1e-10);

    std::vector<double> z = x;
    sosfiltfilt_inplace(filters[f], z);
    CHECK(test::max_rel_diff(z, job.output("ff" + id)) < 1e-10);

    std::vector<double> zp = x;
    sosfiltfilt_inplace(filters[f], zp, 500);
    CHECK(test::max_rel_diff(zp, job.output("ffp" + id)) < 1e-10);
  }
}

TEST_CASE("sos_filter: default pad length follows scipy's formula") {
  const double fs = 5120;
  CHECK(sosfiltfilt_default_padlen(chung_cascade(fs)) == 27);  // 3 (2*4 + 1)
  CHECK(sosfiltfilt_default_padlen(
            design_butterworth(4, FilterBand::kHighPass, std::vector<double>{2.0}, fs)) == 15);
  // 5th order: one section with b2 = a2 = 0 -> 3 (2*3 + 1 - 1).
  CHECK(sosfiltfilt_default_padlen(
            design_butterworth(5, FilterBand::kLowPass, std::vector<double>{800.0}, fs)) == 18);
  std::vector<double> tiny(15, 1.0);
  CHECK_THROWS_AS(
      sosfiltfilt_inplace(
          design_butterworth(4, FilterBand::kHighPass, std::vector<double>{2.0}, fs), tiny),
      DataError);
}

TEST_CASE("sos_filter: steady state makes a constant pass at its DC gain from sample 0") {
  const auto lp = design_butterworth(4, FilterBand::kLowPass, std::vector<double>{50.0}, 5120);
  SosState st(lp);
  st.set_steady_state(7.0);
  std::vector<double> x(100, 7.0), y(100);
  st.process(x, y);
  // A low pass has DC gain 1; 1e-12 covers rounding through 2 sections at |z| ~ 0.96.
  for (double v : y) CHECK(v == Approx(7.0).epsilon(1e-12));
}

TEST_CASE("sos_filter: filter the whole record, then trim (tone 1 Hz above a 2 Hz corner)") {
  const double fs = 5120;
  const std::size_t n = 20 * 5120, m = 10 * 5120, b = (n - m) / 2;
  const auto sos = chung_cascade(fs);
  for (double f : {3.0, 10.0}) {
    std::vector<double> x(n);
    // 1e3 m/s^2 of DC under a 1e-3 m/s^2 vibration: the float64 pipeline must keep the 1e-3.
    for (std::size_t i = 0; i < n; ++i) {
      x[i] = 1e3 + 1e-3 * std::sin(2 * kPi * f * static_cast<double>(i) / fs);
    }
    sosfiltfilt_inplace(sos, x);
    const double g = std::norm(frequency_response(sos, f, fs));
    const double expect = 1e-3 / std::sqrt(2.0) * g;
    // 1e-6 relative: the HP's transient from the 1e3 step has decayed by far more than 1e-12
    // 5 s into the record, and 10 s holds an integer number of periods of both tones.
    CHECK(rms(std::span<const double>(x).subspan(b, m)) == Approx(expect).epsilon(1e-6));
  }
}

TEST_CASE("sos_filter: one hour through the cascade has no drift") {
  const double fs = 5120;
  const std::size_t n = 3600 * 5120;
  const auto sos = chung_cascade(fs);
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    // Phase from the integer index modulo the period: no accumulated time.
    x[i] = 10.0 * std::sin(2 * kPi * static_cast<double>(i % 512) / 512.0);  // 10 Hz
  }
  sosfiltfilt_inplace(sos, x);
  const double g = std::norm(frequency_response(sos, 10.0, fs));
  // The last 10 minutes against the first 10 after the transient: equal to 1e-9 relative
  // (float64 recurrences do not accumulate error in a stable filter), and equal to the gain.
  const std::size_t ten_min = 600 * 5120;
  const double early = rms(std::span<const double>(x).subspan(5 * 5120, ten_min));
  const double late = rms(std::span<const double>(x).subspan(n - ten_min - 5 * 5120, ten_min));
  CHECK(late == Approx(early).epsilon(1e-9));
  CHECK(late == Approx(10.0 / std::sqrt(2.0) * g).epsilon(1e-9));
}

TEST_CASE("sosfiltfilt_inplace on many channels is bit-identical to one at a time") {
  const auto sos = design_butterworth(4, FilterBand::kHighPass, std::vector<double>{2.0}, 5120.0);
  const auto lp = design_butterworth(4, FilterBand::kLowPass, std::vector<double>{2000.0}, 5120.0);
  SosCoefficients both = sos;
  both.sections.insert(both.sections.end(), lp.sections.begin(), lp.sections.end());
  for (const std::size_t nch : {1u, 2u, 3u, 4u, 5u, 7u}) {
    std::vector<std::vector<double>> x(nch, std::vector<double>(20000));
    for (std::size_t c = 0; c < nch; ++c)
      for (std::size_t i = 0; i < x[c].size(); ++i)
        x[c][i] = std::sin(0.01 * static_cast<double>(i * (c + 1))) + 0.1 * static_cast<double>(c) +
                  1e-3 * static_cast<double>(i % 13);
    auto one = x;
    for (auto& v : one) sosfiltfilt_inplace(both, std::span<double>(v));
    std::vector<std::span<double>> spans;
    for (auto& v : x) spans.emplace_back(v);
    sosfiltfilt_inplace(both, std::span<const std::span<double>>(spans));
    INFO(nch << " channels");
    CHECK(x == one);  // exactly: the same operations per channel
  }
  // Unequal lengths fall back to one channel at a time.
  std::vector<double> a(5000, 1.0), b(4000, 2.0);
  auto a1 = a, b1 = b;
  sosfiltfilt_inplace(both, std::span<double>(a1));
  sosfiltfilt_inplace(both, std::span<double>(b1));
  std::vector<std::span<double>> ab{a, b};
  sosfiltfilt_inplace(both, std::span<const std::span<double>>(ab));
  CHECK(a == a1);
  CHECK(b == b1);
}
