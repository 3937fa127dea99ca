#include "damprig/analysis/procedure.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::analysis;

namespace {
constexpr double kPi = std::numbers::pi;

// 20 s at 5120 Hz: a 1e3 DC offset on x (a sensor bias the 2 Hz HP must remove), a GMF tone
// of amplitude `a` on x and a/2 on y, its 2nd harmonic, a little noise.
Recording make_recording(double rpm, int teeth, double a, std::uint64_t seed,
                         const std::string& damper = "particles", int trial = 1) {
  Recording r;
  const double fs = 5120;
  const std::size_t n = 20 * 5120;
  r.data = SignalBlock(triaxial_channels(), n, fs);
  r.meta.operating_point.rpm = rpm;
  r.meta.gears.pinion_teeth = teeth;
  r.meta.gears.gear_teeth = teeth + 10;
  r.meta.damper.kind = damper;
  r.meta.trial = trial;
  const double gmf = teeth * rpm / 60;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 0.01);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / fs;
    const double s1 = std::sin(2 * kPi * gmf * t), s2 = std::sin(2 * kPi * 2 * gmf * t);
    r.data.channel(0)[i] = 1e3 + a * s1 + 0.2 * a * s2 + g(rng);
    r.data.channel(1)[i] = 0.5 * a * s1 + g(rng);
    r.data.channel(2)[i] = 0.1 * a * std::cos(2 * kPi * gmf * t) + g(rng);
  }
  return r;
}
}  // namespace

TEST_CASE("procedure: chung2023 on a synthetic trial") {
  const auto p = chung2023_profile();
  auto rec = make_recording(600, 31, 2.0, 1);
  const auto r = analyze_recording(p, std::move(rec), "trial1.h5");
  CHECK(r.segment_begin == 25600);
  CHECK(r.segment_end == 76800);
  CHECK(r.segment_start_s == 5.0);
  CHECK(r.nominal_gmf_hz == 310.0);
  // Read at the speed the mesh lines give: the tone is exactly at 310 Hz (observed 4e-6 Hz off,
  // from the noise; the stated 1-sigma covers it).
  CHECK(r.gmf_hz == Approx(310.0).margin(1e-4));
  CHECK(std::fabs(r.speed.rpm - 600.0) <= 3 * r.speed.rpm_sigma + 1e-9);
  REQUIRE(r.channels.size() == 3);
  const double gain = std::norm(frequency_response(r.filters[0].sos, 310.0, 5120));
  const double noise_ms = 1e-4 * (2000.0 / 2560.0);  // noise variance passed by the 2 kHz LP
  const double ex = std::sqrt((4.0 * (1 + 0.04)) / 2 * gain + noise_ms);
  // 2e-3: the noise's own sampling scatter (51200 samples of a 1e-4 variance: +-1 % of a term
  // that is 1e-4 of the total) plus the LP's gain at 620 Hz (1 - 3e-6).
  CHECK(r.channels[0].filtered.rms == Approx(ex).epsilon(2e-3));
  CHECK(r.channels[0].raw_mean == Approx(1e3).epsilon(1e-6));
  // The HP removed the 1e3 offset: what is left is the 10 s mean of band-passed noise
  // (observed 2e-6); 1e-4 is 1e-7 of the offset.
  CHECK(std::abs(r.channels[0].filtered.mean) < 1e-4);
  CHECK(r.radial_rms == Approx(std::hypot(r.channels[0].filtered.rms, r.channels[1].filtered.rms)));
  REQUIRE(!r.radial_gmf.empty());
  // GMF bin-centred at 310 Hz in the 0.1 Hz spectrum: amplitude sqrt(2^2 + 1^2), 1e-3 for noise.
  CHECK(r.radial_gmf[0].order == 1);
  CHECK(r.radial_gmf[0].sideband == -1);
  bool saw = false;
  for (const auto& l : r.radial_gmf) {
    if (l.order == 1 && l.sideband == 0) {
      saw = true;
      CHECK(l.amplitude == Approx(std::sqrt(5.0)).epsilon(1e-3));
      CHECK(l.band_rms == Approx(std::sqrt(5.0 / 2)).epsilon(1e-3));
    }
  }
  CHECK(saw);
  // Welch PSD integrates to the filtered mean square (Parseval with Hann, density scaling),
  // to the estimator's leakage and tail-drop: 1 %.
  CHECK(r.channels[0].welch_mean_square == Approx(ex * ex).epsilon(1e-2));
  const double v_expect = 2.0 / std::sqrt(2.0) / (2 * kPi * 310) * 1e3;
  CHECK(r.channels[1].velocity_rms_mm_s == Approx(0.5 * v_expect).epsilon(5e-3));
}

TEST_CASE("procedure: bad samples are refused, or analysed around, never silently spread") {
  auto p = chung2023_profile();
  {
    // A NaN in the discarded first second: outside the contaminated reach (~3 s for the 2 Hz
    // HP to decay 1e-6), so the result is finite and the note states what was done.
    auto rec = make_recording(600, 31, 2.0, 2);
    rec.data.channel(0)[100] = std::numeric_limits<double>::quiet_NaN();
    const auto r = analyze_recording(p, std::move(rec), "early_nan.h5");
    CHECK(std::isfinite(r.channels[0].filtered.rms));
    CHECK(r.channels[0].quality.n_nan == 1);
    CHECK(r.channels[0].n_used == 51200);
    REQUIRE(!r.notes.empty());
    CHECK_THAT(r.notes.front(), Catch::Contains("bridged"));
  }
  {
    auto rec = make_recording(600, 31, 2.0, 3);
    rec.data.channel(1)[50000] = std::numeric_limits<double>::infinity();
    CHECK_THROWS_AS(analyze_recording(p, rec, "mid_inf.h5"), DataError);
    p.quality_policy = "valid_parts";
    const auto r = analyze_recording(p, std::move(rec), "mid_inf.h5");
    const auto& c = r.channels[1];
    CHECK(std::isfinite(c.filtered.rms));
    CHECK(c.n_used < 51200);
    CHECK(c.psd.n_segments_skipped > 0);
    // Valid parts only: the y RMS still equals the clean value to noise level.
    CHECK(c.filtered.rms == Approx(r.channels[1].filtered.rms));
    CHECK(c.filtered.rms == Approx(std::sqrt(0.25 * 4.0 / 2 + 1e-4 * 0.78)).epsilon(5e-3));
  }
  {
    auto q = chung2023_profile();
    auto rec = make_recording(600, 31, 2.0, 4);
    rec.gaps.push_back({40000, 512, GapCause::kDeviceOverrun});
    CHECK_THROWS_AS(analyze_recording(q, std::move(rec), "gap.h5"), DataError);
  }
  {
    auto q = chung2023_profile();
    auto rec = make_recording(600, 31, 2.0, 5);
    auto short_rec = rec;
    short_rec.data.resize(5 * 5120);
    CHECK_THROWS_AS(analyze_recording(q, short_rec, "short.h5"), DataError);
  }
}

TEST_CASE("procedure: conditions, trimmed means and reduction against the baseline") {
  const auto p = chung2023_profile();
  std::vector<RecordingResult> results;
  // Five baseline trials with GMF amplitude ~2 and five damped trials with ~1: radial GMF
  // amplitude reduction 50 %.
  for (int t = 0; t < 5; ++t) {
    const double jitter = 1.0 + 0.01 * (t - 2);
    results.push_back(analyze_recording(
        p, make_recording(600, 31, 2.0 * jitter, 10 + t, "equivalent_mass", t + 1), "b"));
    results.push_back(analyze_recording(
        p, make_recording(600, 31, 1.0 * jitter, 20 + t, "particles", t + 1), "c"));
  }
  const auto rep = summarize(p, results, std::vector<bool>(results.size(), false));
  REQUIRE(rep.conditions.size() == 2);
  const ConditionResult* c = nullptr;
  for (const auto& x : rep.conditions) {
    if (!x.is_baseline) c = &x;
  }
  REQUIRE(c != nullptr);
  CHECK(c->recordings.size() == 5);
  CHECK_FALSE(c->baseline_id.empty());
  bool saw = false;
  for (const auto& m : c->metrics) {
    if (m.name == "gmf.h1.amplitude.radial") {
      saw = true;
      REQUIRE(m.has_reduction);
      // Trimmed means of amplitudes scaled by the same jitter: exactly 50 % up to noise (1e-3).
      CHECK(m.reduction.percent == Approx(50.0).margin(0.1));
      CHECK(m.stats.trimmed);
    }
  }
  CHECK(saw);
  const auto j = nlohmann::json::parse(report_to_json(rep));
  CHECK(j["recordings"].size() == 10);
  const auto& r0 = j["recordings"][0];
  CHECK(r0["sample_rate_hz"] == 5120.0);
  CHECK(r0["segment_s"][0] == 5.0);
  CHECK(r0["channels"]["x"]["rms"].is_number());
  CHECK(r0["radial_rms"].is_number());
  CHECK(r0["nominal_gmf_hz"] == 310.0);
  CHECK(r0["gmf_hz"].get<double>() == Approx(310.0).margin(1e-4));
  CHECK(r0["speed"]["source"] == "signal");
  CHECK(r0["gmf_harmonics"][0]["order"] == 1);
  CHECK(r0["velocity_rms_mm_s"]["y"].is_number());
  CHECK(j["conditions"].size() == 2);
  CHECK(!report_to_table(rep).empty());
  CHECK(report_to_csv(rep).find("condition,") != std::string::npos);

  // Four trials: summarised, with a warning that the profile expects five.
  test::ExpectWarnings w;
  std::vector<RecordingResult> four(results.begin(), results.begin() + 8);
  const auto rep4 = summarize(p, four, {});
  CHECK(!w.messages().empty());
}
