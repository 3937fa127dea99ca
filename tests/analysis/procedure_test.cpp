#include "damprig/analysis/procedure.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "damprig/common/errors.hpp"
#include "test_support.hpp"
#include "damprig/common/numbers.hpp"

using namespace damprig;
using namespace damprig::analysis;

namespace {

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
  // The 315 Hz third-octave band holds the GMF tone of both channels: radial = sqrt(h^2 + v^2).
  const auto metrics = r.scalar_metrics();
  const auto band = std::find_if(metrics.begin(), metrics.end(), [](const auto& m) {
    return m.first == "third_octave.315hz.radial";
  });
  REQUIRE(band != metrics.end());
  double ms = 0.0;
  for (int c = 0; c < 2; ++c) {
    for (const auto& b : r.channels[static_cast<std::size_t>(c)].bands)
      if (nominal_label(b) == "315") ms += b.mean_square;
  }
  CHECK(band->second == Approx(std::sqrt(ms)).epsilon(1e-12));
  CHECK(band->second == Approx(std::sqrt(5.0 / 2)).epsilon(2e-2));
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

namespace {
// A 20 s gear tone record at `fs` with its own rpm and damper, for the semantics tests below.
Recording tone_record(double fs, double rpm, const std::string& damper, double a,
                      double seconds = 20) {
  Recording r;
  const auto n = static_cast<std::size_t>(std::llround(seconds * fs));
  r.data = SignalBlock(triaxial_channels(), n, fs);
  r.meta.operating_point.rpm = rpm;
  r.meta.gears.pinion_teeth = 31;
  r.meta.gears.gear_teeth = 37;
  r.meta.damper.kind = damper;
  const double gmf = std::isfinite(rpm) ? 31 * rpm / 60 : 310.0;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 0.01);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / fs;
    r.data.channel(0)[i] = a * std::sin(2 * kPi * gmf * t) + g(rng);
    r.data.channel(1)[i] = 0.5 * a * std::sin(2 * kPi * gmf * t) + g(rng);
    r.data.channel(2)[i] = g(rng);
  }
  return r;
}
}  // namespace

TEST_CASE("procedure: baselines at another speed are noted, no rpm gets no reduction") {
  const auto p = chung2023_profile();
  std::vector<RecordingResult> rs;
  rs.push_back(analyze_recording(p, tone_record(5120, 600, "equivalent_mass", 2.0), "b600"));
  rs.push_back(analyze_recording(p, tone_record(5120, 400, "particles", 1.0), "p400"));
  // One trial per condition (the profile expects 5) and the other-speed baseline both warn.
  const test::ExpectWarnings warned;
  auto none = tone_record(5120, std::numeric_limits<double>::quiet_NaN(), "particles", 1.0);
  rs.push_back(analyze_recording(p, std::move(none), "p_unknown"));
  const auto rep = summarize(p, rs, {});
  const ConditionResult* p400 = nullptr;
  const ConditionResult* unk = nullptr;
  for (const auto& c : rep.conditions) {
    if (c.recordings.front() == 1) p400 = &c;
    if (c.recordings.front() == 2) unk = &c;
  }
  REQUIRE(p400);
  REQUIRE(unk);
  // The only baseline runs at 600 rpm: used, with a note naming both speeds.
  CHECK(p400->baseline_id == rep.conditions[0].id);
  REQUIRE(p400->notes.size() == 1);
  CHECK(p400->notes[0].find("at 600 rpm, not at this condition's 400 rpm") != std::string::npos);
  // No rpm: never a reduction (it printed -2860 % before).
  CHECK(unk->baseline_id.empty());
  for (const auto& m : unk->metrics) CHECK_FALSE(m.has_reduction);
  REQUIRE(unk->notes.size() == 1);
  CHECK(unk->notes[0].find("no rpm") != std::string::npos);
  // Two baselines, neither at 400 rpm: no reduction, and a note.
  rs.push_back(analyze_recording(p, tone_record(5120, 800, "equivalent_mass", 2.0), "b800"));

  const auto rep2 = summarize(p, rs, {});
  for (const auto& c : rep2.conditions) {
    if (c.recordings.front() != 1) continue;
    CHECK(c.baseline_id.empty());
    REQUIRE(c.notes.size() == 1);
    CHECK(c.notes[0].find("no baseline condition at 400 rpm") != std::string::npos);
  }
}

TEST_CASE("procedure: rpm <= 0 is refused, harmonics outside the band are listed empty") {
  const auto p = chung2023_profile();
  CHECK_THROWS_AS(analyze_recording(p, tone_record(5120, 0.0, "particles", 1.0), "zero"),
                  DataError);
  CHECK_THROWS_WITH(analyze_recording(p, tone_record(5120, -600, "particles", 1.0), "neg"),
                    Catch::Contains("must be > 0"));
  // 3000 rpm: GMF 1550 Hz; 2x-4x (3100-6200 Hz) lie above the 2 kHz band.
  const auto r = analyze_recording(p, tone_record(5120, 3000, "particles", 1.0), "fast");
  int outside = 0;
  for (const auto& l : r.radial_gmf) {
    if (l.sideband != 0) continue;
    if (l.order == 1) {
      CHECK_FALSE(l.outside_band);
      // The tone at 1550 Hz through the zero-phase 2 kHz low pass: |H|^2 = 0.9961.
      const double gain = std::norm(frequency_response(r.filters[0].sos, 1550.0, 5120));
      CHECK(l.amplitude == Approx(std::hypot(1.0, 0.5) * gain).epsilon(1e-3));
    } else {
      CHECK(l.outside_band);
      CHECK(std::isnan(l.amplitude));
      ++outside;
    }
  }
  CHECK(outside == 3);
  bool noted = false;
  for (const auto& n : r.notes)
    noted = noted || n.find("outside the 2000 Hz analysis band") != std::string::npos;
  CHECK(noted);
}

TEST_CASE("procedure: any rate carrying the band, Welch keeps its resolution") {
  const auto p = chung2023_profile();
  for (const double fs : {10240.0, 25600.0}) {
    const auto r = analyze_recording(p, tone_record(fs, 600, "particles", 1.0), "fast.h5");
    INFO(fs << " Hz");
    // The profile's 8192 points at 5120 Hz: df = 0.625 Hz at every rate.
    CHECK(r.welch_df_hz == Approx(0.625).epsilon(1e-12));
    CHECK(r.channels[0].psd.df_hz == Approx(0.625).epsilon(1e-12));
    // A tone of 1 at 310 Hz: RMS 1/sqrt(2) plus the noise passed by the 2 kHz band (variance
    // 1e-4 x 2000 / (fs/2)); 1e-3 covers the noise's sampling scatter.
    const double noise_ms = 1e-4 * 2000.0 / (fs / 2);
    CHECK(r.channels[0].filtered.rms == Approx(std::sqrt(0.5 + noise_ms)).epsilon(1e-3));
    CHECK(r.radial_gmf[0].order == 1);
    for (const auto& l : r.radial_gmf) {
      if (l.order == 1 && l.sideband == 0) {
        CHECK(l.amplitude == Approx(std::hypot(1.0, 0.5)).epsilon(1e-3));
      }
    }
  }
  // Below 2.56 x 2000 Hz the band cannot be carried: refused with the numbers.
  CHECK_THROWS_WITH(analyze_recording(p, tone_record(4096, 600, "particles", 1.0), "slow.h5"),
                    Catch::Contains("below 2.56 x the 2000 Hz"));
}

TEST_CASE("procedure: a segment inside the filters' settling is noted, or refused by policy") {
  auto p = chung2023_profile();
  // 10 s record, 10 s segment: no room for the 2 Hz high pass to settle.
  const auto r = analyze_recording(p, tone_record(5120, 600, "particles", 1.0, 10.0), "short.h5");
  bool noted = false;
  for (const auto& n : r.notes) noted = noted || n.find("take") != std::string::npos;
  CHECK(noted);
  p.segment.short_record = "refuse";
  CHECK_THROWS_WITH(
      analyze_recording(p, tone_record(5120, 600, "particles", 1.0, 10.0), "short.h5"),
      Catch::Contains("to settle"));
  // The published procedure's 20 s with the middle 10 s settles.
  const auto ok = analyze_recording(p, tone_record(5120, 600, "particles", 1.0), "ok.h5");
  CHECK(ok.segment_begin == 25600);
}

TEST_CASE("procedure: the sidebands of a mesh harmonic summed into one metric") {
  // Shaft modulation: tones of amplitude b at GMF -+ the input shaft's 10 Hz on x, b/2 on y.
  const auto p = chung2023_profile();
  auto rec = make_recording(600, 31, 2.0, 3);
  const double fs = rec.data.sample_rate_hz(), b = 0.3;
  for (std::size_t i = 0; i < rec.data.n_samples(); ++i) {
    const double t = static_cast<double>(i) / fs;
    const double sb = std::sin(2 * kPi * 300.0 * t) + std::sin(2 * kPi * 320.0 * t);
    rec.data.channel(0)[i] += b * sb;
    rec.data.channel(1)[i] += 0.5 * b * sb;
  }
  const auto r = analyze_recording(p, std::move(rec), "modulated.h5");
  double ms = 0.0;
  int lines = 0;
  for (const auto& l : r.radial_gmf) {
    if (l.order == 1 && l.sideband != 0) {
      ms += l.band_rms * l.band_rms;
      ++lines;
    }
  }
  REQUIRE(lines == 2);
  const auto metrics = r.scalar_metrics();
  const auto it = std::find_if(metrics.begin(), metrics.end(), [](const auto& m) {
    return m.first == "gmf.h1.sidebands.band_rms.radial";
  });
  REQUIRE(it != metrics.end());
  CHECK(it->second == Approx(std::sqrt(ms)).epsilon(1e-12));
  // Two tones of radial amplitude b sqrt(1.25), each a band RMS of that over sqrt(2), through
  // the band-pass (gain 1 to 1e-5 at 300-320 Hz); 1e-3 for the noise.
  CHECK(it->second == Approx(b * std::sqrt(1.25)).epsilon(1e-3));

  // A 0.4 s segment (df 2.5 Hz) puts the 10 Hz sidebands four bins from the harmonic, where
  // its +-2-bin band meets theirs: no sideband metric, and a note that says what resolves them.
  auto short_p = chung2023_profile();
  short_p.segment.duration_s = 0.4;
  short_p.welch.nperseg = 1024;
  short_p.welch.noverlap = 512;
  short_p.envelope_enabled = false;
  auto rec2 = make_recording(600, 31, 2.0, 3);
  const auto r2 = analyze_recording(short_p, std::move(rec2), "short_segment.h5");
  for (const auto& l : r2.radial_gmf) {
    if (l.sideband != 0) {
      CHECK(l.unresolved);
      CHECK(std::isnan(l.band_rms));
    }
  }
  const auto m2 = r2.scalar_metrics();
  const auto it2 = std::find_if(m2.begin(), m2.end(), [](const auto& m) {
    return m.first == "gmf.h1.sidebands.band_rms.radial";
  });
  REQUIRE(it2 != m2.end());
  CHECK(std::isnan(it2->second));
  bool noted = false;
  for (const auto& n : r2.notes) noted = noted || n.find("unresolved") != std::string::npos;
  CHECK(noted);
}
