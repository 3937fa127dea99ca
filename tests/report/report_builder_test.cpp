#include "damprig/report/report_builder.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <regex>
#include <set>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "damprig/analysis/procedure.hpp"
#include "damprig/common/errors.hpp"
#include "test_support.hpp"
#include "damprig/common/numbers.hpp"

using namespace damprig;
using namespace damprig::analysis;
using namespace damprig::report;
using nlohmann::json;

namespace {
constexpr double kFs = 5120.0;

// 20 s, 5120 Hz, a GMF tone (31 teeth) whose amplitude depends on the damper and the trial.
Recording make_trial(double rpm, const std::string& damper, int trial, std::uint64_t seed) {
  Recording r;
  const std::size_t n = static_cast<std::size_t>(20 * kFs);
  r.data = SignalBlock(triaxial_channels("S1", 10.2), n, kFs);
  r.meta.rig_id = "test-rig";
  r.meta.operating_point.rpm = rpm;
  r.meta.gears.pinion_teeth = 31;
  r.meta.gears.gear_teeth = 31;
  r.meta.damper.kind = damper;
  if (damper == "particles") {
    r.meta.damper.material = "steel";
    r.meta.damper.fill_ratio = 0.48;
  }
  r.meta.trial = trial;
  const double gmf = 31 * rpm / 60;
  const double a = (damper == "particles" ? 1.0 : 1.6) * (1.0 + 0.05 * trial) * rpm / 600;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 0.05);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / kFs;
    const double s = std::sin(2 * kPi * gmf * t);
    r.data.channel(0)[i] = a * s + g(rng);
    r.data.channel(1)[i] = 0.6 * a * s + g(rng);
    r.data.channel(2)[i] = 0.2 * a * std::cos(2 * kPi * gmf * t) + g(rng);
  }
  return r;
}

AnalysisProfile test_profile() {
  auto p = chung2023_profile();
  p.expected_trials = 3;  // fewer trials keep the suite fast; 3 still trims one max and one min
  return p;
}

std::vector<std::pair<Recording, std::string>> campaign(const std::vector<double>& rpms) {
  std::vector<std::pair<Recording, std::string>> out;
  std::uint64_t seed = 1;
  for (double rpm : rpms) {
    for (const char* d : {"equivalent_mass", "particles"}) {
      for (int t = 1; t <= 3; ++t) {
        out.emplace_back(make_trial(rpm, d, t, seed++),
                         fmt::format("{}_{}_{}.h5", d, static_cast<int>(rpm), t));
      }
    }
  }
  return out;
}

// Every numeric table cell of the page: (condition, metric, field, file) -> value.
std::map<std::tuple<std::string, std::string, std::string, std::string>, json> cells(
    const std::string& html) {
  std::map<std::tuple<std::string, std::string, std::string, std::string>, json> out;
  const std::regex re(
      R"re(data-cond="([^"]*)" data-metric="([^"]*)" data-field="([^"]*)"(?: data-file="([^"]*)")?[^>]*data-value="([^"]*)")re");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), re); it != std::sregex_iterator();
       ++it) {
    out[{(*it)[1], (*it)[2], (*it)[3], (*it)[4]}] = json::parse((*it)[5].str());
  }
  return out;
}

}  // namespace

TEST_CASE("report builder: tables equal the analysis of the same recordings") {
  const auto profile = test_profile();
  ReportBuilder b(profile);
  std::vector<RecordingResult> expected;
  for (auto& [rec, label] : campaign({600})) {
    expected.push_back(analyze_recording(profile, rec, label));
    b.add(std::move(rec), label, false);
  }
  const auto report = std::move(b).finish();
  const auto ref = summarize(profile, std::move(expected), std::vector<bool>(6, false));
  // Same code path, so the analysis JSON is identical byte for byte.
  CHECK(report_to_json(report.analysis) == report_to_json(ref));

  const auto html = render_report_html(report);
  const auto c = cells(html);
  const auto j = json::parse(report_to_json(ref));
  std::size_t checked = 0;
  for (const auto& cond : j["conditions"]) {
    const std::string id = cond["id"];
    for (const auto& [name, m] : cond["metrics"].items()) {
      for (const char* field : {"trimmed_mean", "trimmed_sem", "std", "reduction_percent",
                                "reduction_uncertainty_percent"}) {
        if (!m.contains(field)) continue;
        const auto it = c.find({id, name, field, ""});
        REQUIRE(it != c.end());
        // Exact: the page prints the double with the same shortest round-trip digits.
        CHECK(it->second == m[field]);
        ++checked;
      }
    }
  }
  CHECK(checked > 40);
  // The reduction of the particle condition against the equivalent mass is 1 - 1/1.6.
  const auto red =
      c.find({"rpm600_particles_steel_fill0.48", "radial_rms", "reduction_percent", ""});
  REQUIRE(red != c.end());
  // 37.5 % from the tone amplitudes; the 0.05 m/s^2 noise moves it by well under 1 %.
  CHECK(red->second.get<double>() == Approx(37.5).margin(1.0));
  // Trial cells carry each recording's own value.
  const auto t1 =
      c.find({"rpm600_equivalent_mass", "radial_rms", "trial", "equivalent_mass_600_1.h5"});
  REQUIRE(t1 != c.end());
  CHECK(t1->second == j["recordings"][0]["radial_rms"]);
}

TEST_CASE("report builder: charts, markers and the self-contained page") {
  ReportBuilder b(test_profile());
  for (auto& [rec, label] : campaign({600, 1200})) b.add(std::move(rec), label, false);
  const auto report = std::move(b).finish();
  const auto doc = json::parse(report_data_json(report));
  const auto plots = report_plots(report);
  // 4 conditions x (trials, trace, amplitude, PSD, envelope, spectrogram) + RMS and reduction
  // vs speed.
  REQUIRE(plots.size() == 4 * 6 + 2);
  CHECK(plots[0].id == "trend-rms-rpm");
  std::set<std::string> ids;
  for (const auto& p : doc["plots"]) {
    ids.insert(p["id"].get<std::string>());
    if (p["kind"] == "heatmap") {
      CHECK(p["z"].size() == p["x"].size() * p["y"].size());
      continue;
    }
    for (const auto& s : p["series"]) CHECK(s["values"].size() == p["x"].size());
  }
  CHECK(ids.size() == plots.size());
  const auto& amp = *std::find_if(doc["plots"].begin(), doc["plots"].end(),
                                  [](const json& p) { return p["id"] == "c0-amplitude"; });
  // GMF of 31 teeth at 600 rpm is 310 Hz; the peak-decimated spectrum keeps its height.
  // The marker stands at the speed the record's mesh lines give (exact 310 Hz here, to the
  // noise's 1e-4 Hz).
  CHECK(amp["markers"][0]["x"].get<double>() == Approx(310.0).margin(1e-3));
  double top = 0;
  for (const auto& v : amp["series"][0]["values"])
    if (!v.is_null()) top = std::max(top, v.get<double>());
  // Bin-centred tone of amplitude 1.6 x 1.05 (trial 1 of the baseline), 2 kHz LP gain ~1.
  CHECK(top == Approx(1.68).epsilon(2e-3));
  const auto& trace = *std::find_if(doc["plots"].begin(), doc["plots"].end(),
                                    [](const json& p) { return p["id"] == "c0-trace"; });
  CHECK(trace["shades"][0]["x0"] == 5.0);
  CHECK(trace["shades"][0]["x1"] == 15.0);
  CHECK(trace["warnings"].empty());
  const auto& rms_rpm = doc["plots"][0];
  CHECK(rms_rpm["x"] == json::array({600, 1200}));
  CHECK(rms_rpm["series"].size() == 2);  // with and without the damper

  const auto html = render_report_html(report);
  CHECK(html.find("Content-Security-Policy") != std::string::npos);
  CHECK(html.find("<script src") == std::string::npos);
  CHECK(html.find("<link") == std::string::npos);
  CHECK(html.find("uPlot") != std::string::npos);
  std::size_t placeholders = 0;
  for (auto p = html.find("class=\"plot\" data-plot="); p != std::string::npos;
       p = html.find("class=\"plot\" data-plot=", p + 1))
    ++placeholders;
  CHECK(placeholders == plots.size());
  CHECK(html.find("−6 dB") != std::string::npos);  // the filter convention is stated
}

TEST_CASE("report builder: envelope spectra over the baseline, and overlays of chosen trials") {
  ReportOptions ro;
  ro.overlays.push_back({{"equivalent_mass_600_1.h5", "particles_600_1"}, "x"});
  ro.overlays.push_back({{"particles_600_2.h5", "particles_600_3.h5", "equivalent_mass_600_3"}, ""});
  ReportBuilder b(test_profile(), ro);
  for (auto& [rec, label] : campaign({600})) b.add(std::move(rec), label, false);
  const auto report = std::move(b).finish();
  REQUIRE(report.overlay_recordings.size() == 2);
  CHECK(report.overlay_recordings[0] == std::vector<std::size_t>{0, 3});
  const auto doc = json::parse(report_data_json(report));
  const auto plot = [&](const std::string& id) -> const json& {
    const auto it = std::find_if(doc["plots"].begin(), doc["plots"].end(),
                                 [&](const json& p) { return p["id"] == id; });
    REQUIRE(it != doc["plots"].end());
    return *it;
  };
  // The damper condition's envelope over its baseline's: 3 channels each, baseline dashed, and
  // the shaft-order markers at 10 Hz (input) and 10 Hz (output: 31/31 teeth).
  const auto& env = plot("c1-envelope");
  REQUIRE(env["series"].size() == 6);
  CHECK(env["series"][3]["style"] == "dash");
  CHECK(env["series"][3]["label"] == "acc_x baseline");
  CHECK(env["markers"][0]["x"].get<double>() == Approx(10.0).margin(1e-3));
  CHECK(env["markers"][0]["label"] == "1×fin");
  CHECK(env["x"].back().get<double>() == Approx(500.0));
  // Overlay 0: channel x of two trials of different conditions, on one grid.
  REQUIRE(doc["overlays"].size() == 2);
  CHECK(doc["overlays"][0]["plots"] == json::array({"ov0-amplitude", "ov0-psd", "ov0-envelope"}));
  const auto& amp = plot("ov0-amplitude");
  REQUIRE(amp["series"].size() == 2);
  CHECK(amp["series"][0]["label"] == "equivalent_mass_600_1.h5 acc_x");
  const auto top = [](const json& s) {
    double m = 0;
    for (const auto& v : s["values"])
      if (!v.is_null()) m = std::max(m, v.get<double>());
    return m;
  };
  // Tone amplitudes 1.6 x 1.05 and 1.0 x 1.05 (trial 1 of each), as in the condition charts.
  CHECK(top(amp["series"][0]) == Approx(1.68).epsilon(2e-3));
  CHECK(top(amp["series"][1]) == Approx(1.05).epsilon(2e-3));
  CHECK(plot("ov1-psd")["series"].size() == 9);  // every channel of three recordings
  const auto html = render_report_html(report);
  CHECK(html.find("<section id=\"overlays\"><h2>Overlays</h2>") != std::string::npos);
  CHECK(html.find("href=\"#overlays\"") != std::string::npos);

  // Names that are not in the report, a lone recording and an unknown channel are refused.
  for (const OverlaySpec& bad :
       {OverlaySpec{{"equivalent_mass_600_1", "nope.h5"}, ""},
        OverlaySpec{{"equivalent_mass_600_1"}, ""},
        OverlaySpec{{"equivalent_mass_600_1", "particles_600_1"}, "q"}}) {
    ReportOptions o;
    o.overlays = {bad};
    auto one_trial = test_profile();
    one_trial.expected_trials = 1;
    ReportBuilder bb(one_trial, o);
    bb.add(make_trial(600, "equivalent_mass", 1, 1), "equivalent_mass_600_1.h5", false);
    bb.add(make_trial(600, "particles", 1, 4), "particles_600_1.h5", false);
    CHECK_THROWS_AS(std::move(bb).finish(), ConfigError);
  }
}

TEST_CASE("report builder: data quality findings stand at the affected trace") {
  auto profile = test_profile();
  profile.quality_policy = "valid_parts";
  ReportBuilder b(profile);
  auto trials = campaign({600});
  // 50 NaN samples 1 s into trial 2 of the baseline (a dropout the recorder marked as NaN).
  for (std::size_t i = 5120; i < 5170; ++i) trials[1].first.data.channel(0)[i] = std::nan("");
  const std::string bad_label = trials[1].second;
  for (auto& [rec, label] : trials) b.add(std::move(rec), label, false);
  const auto report = std::move(b).finish();
  const auto doc = json::parse(report_data_json(report));
  const auto& trace = *std::find_if(doc["plots"].begin(), doc["plots"].end(),
                                    [](const json& p) { return p["id"] == "c0-trace"; });
  CHECK(trace["title"].get<std::string>().find(bad_label) != std::string::npos);
  REQUIRE_FALSE(trace["warnings"].empty());
  CHECK(trace["warnings"][0].get<std::string>().find("50 NaN") != std::string::npos);
  bool shaded = false;
  for (const auto& s : trace["shades"]) {
    if (s["kind"] == "bad") {
      shaded = true;
      CHECK(s["x0"] == 1.0);
      CHECK(s["x1"].get<double>() == Approx(5170.0 / kFs));
    }
  }
  CHECK(shaded);
  // The other condition's trace is clean.
  const auto& other = *std::find_if(doc["plots"].begin(), doc["plots"].end(),
                                    [](const json& p) { return p["id"] == "c1-trace"; });
  CHECK(other["warnings"].empty());
  const auto html = render_report_html(report);
  CHECK(html.find("class=\"warnings\" role=\"alert\"") != std::string::npos);
}

TEST_CASE("report builder: calibration and speed-vs-error sections", "[io]") {
  ReportBuilder b(test_profile());
  b.set_calibration(
      load_calibration_result(test::source_dir() / "tests/report/data/calibration_result.json"));
  b.set_speed_vs_error(
      load_speed_error_table(test::source_dir() / "tests/report/data/speed_vs_error.json"));
  const auto report = std::move(b).finish();
  const auto plots = report_plots(report);
  REQUIRE(plots.size() == 3);
  CHECK(plots[0].id == "cal-landscape");
  CHECK(plots[1].id == "cal-features");
  CHECK(plots[2].id == "speed-error");
  const auto doc = json::parse(report_data_json(report));
  const auto& land = doc["plots"][0];
  // Column-major over x: z[i * ny + j] is value[j][i]; value[1][2] = -0.2 at (0.6, 0.3).
  CHECK(land["z"][2 * 3 + 1] == -0.2);
  CHECK(land["points"][0]["x"] == 0.62);
  const auto& se = doc["plots"][2];
  CHECK(se["series"].size() == 2);  // dem and equivalent_mass
  CHECK(se["x_log"] == true);
  const auto html = render_report_html(report);
  CHECK(html.find("data-param=\"restitution\" data-field=\"estimate\" data-value=\"0.62\"") !=
        std::string::npos);
  CHECK(html.find("no (flat posterior)") != std::string::npos);
  CHECK(html.find("calibration-verification") == std::string::npos);  // no check in that file
  CHECK_THROWS_AS(ReportBuilder(test_profile()).finish(), DataError);

  // A failed emulator check is shown as such, and the table says why nothing is identified.
  {
    std::ifstream in(test::source_dir() / "tests/report/data/calibration_result.json");
    json j = json::parse(in);
    j["verification"] = {{"passed", false}, {"message", "the emulator disagrees with level dem2d"}};
    for (auto& p : j["parameters"]) {
      p["identifiable"] = false;
      p["verdict"] = "not verified: identified (contraction 0.7) by the emulator";
    }
    test::TempDir dir;
    std::ofstream(dir / "r.json") << j.dump();
    ReportBuilder c(test_profile());
    c.set_calibration(load_calibration_result(dir / "r.json"));
    const auto h = render_report_html(std::move(c).finish());
    CHECK(h.find("<p class=\"bad\" id=\"calibration-verification\">the emulator disagrees") !=
          std::string::npos);
    CHECK(h.find("no (emulator not verified at the estimate)") != std::string::npos);
    // A parameter bounded on one side says which, from its bound.
    j["verification"] = {{"passed", true}, {"message", "the emulator agrees"}};
    j["parameters"][0]["verdict"] = "not identified: the posterior is nearly as wide";
    j["parameters"][0]["bound"] = {{"side", "below"}, {"value", 0.2}, {"level", 0.99}};
    std::ofstream(dir / "b.json") << j.dump();
    ReportBuilder d(test_profile());
    d.set_calibration(load_calibration_result(dir / "b.json"));
    const auto hb = render_report_html(std::move(d).finish());
    CHECK(hb.find("no (bounded below)") != std::string::npos);
    CHECK(hb.find("<p class=\"muted\" id=\"calibration-verification\">") != std::string::npos);
  }

  // A validation result alone makes a report: its table, notes and paper-against-model chart.
  ReportBuilder v(test_profile());
  v.set_validation(parse_validation_json(
      R"({"validation": "t", "rows": [{"id": "a", "unit": "m/s^2", "paper": 2, "model": 3,
          "ratio": 1.5, "kind": "predicted"}], "identified_from": ["a"]})",
      "v.json"));
  const auto vr = std::move(v).finish();
  const auto vp = report_plots(vr);
  REQUIRE(vp.size() == 1);
  CHECK(vp[0].id == "validation");
  const auto vhtml = render_report_html(vr);
  CHECK(vhtml.find("<section id=\"validation\">") != std::string::npos);
  CHECK(vhtml.find("href=\"#validation\"") != std::string::npos);
  CHECK(vhtml.find("Identified from: a.") != std::string::npos);
  CHECK(vhtml.find("<td class=\"num\">3.00</td>") != std::string::npos);
}

TEST_CASE("report builder: the PSD subtitle gives the Welch segment the record used") {
  // At 10240 Hz the profile's 8192 / 4096 (written for 5120 Hz) scale to 16384 / 8192, so the
  // PSD keeps its 0.625 Hz bins; the chart says what was computed, not what the file wrote.
  Recording r = make_trial(600, "none", 1, 7);
  const std::size_t n = static_cast<std::size_t>(20 * 2 * kFs);
  SignalBlock fast(triaxial_channels("S1", 10.2), n, 2 * kFs);
  for (std::size_t c = 0; c < 3; ++c) {
    for (std::size_t i = 0; i < n; ++i) {
      fast.channel(c)[i] = std::sin(2 * kPi * 310.0 * static_cast<double>(i) / (2 * kFs));
    }
  }
  r.data = fast;
  auto profile = test_profile();
  profile.expected_trials = 1;
  ReportBuilder b(profile);
  b.add(std::move(r), "fast.h5", false);
  const auto report = std::move(b).finish();
  const auto doc = json::parse(report_data_json(report));
  const auto psd = std::find_if(doc["plots"].begin(), doc["plots"].end(),
                                [](const json& p) { return p["id"] == "c0-psd"; });
  REQUIRE(psd != doc["plots"].end());
  const std::string sub = (*psd)["subtitle"];
  INFO(sub);
  CHECK(sub.find("segments of 16384 samples, 8192 overlap") != std::string::npos);
}

TEST_CASE("report builder: a condition without a set point shows the speed its records measured") {
  // A record with a key-phasor at 600.4 rpm and no rpm in its metadata: the condition has no
  // set point (so no baseline and no reduction), and its cell says so instead of a bare dash.
  Recording r = make_trial(600, "none", 1, 3);
  auto ch = r.data.channels();
  ChannelInfo t = ch[0];  // copied strings: assigning a literal trips GCC 12's false -Wrestrict
  t.name.replace(0, t.name.size(), "tacho");
  t.unit.replace(0, t.unit.size(), "V");
  t.axis = 't';
  t.pulses_per_rev = 1;
  ch.push_back(t);
  SignalBlock d(ch, r.data.n_samples(), kFs);
  for (std::size_t c = 0; c < 3; ++c) {
    std::copy(r.data.channel(c).begin(), r.data.channel(c).end(), d.channel(c).begin());
  }
  for (std::size_t i = 0; i < d.n_samples(); ++i) {
    const double rv = 600.4 / 60.0 * static_cast<double>(i) / kFs;
    double frac = rv - std::floor(rv);
    if (frac > 0.5) frac -= 1.0;
    d.channel(3)[i] = 5.0 * std::exp(-(frac / 0.01) * (frac / 0.01));
  }
  r.data = d;
  r.meta.operating_point.rpm = std::numeric_limits<double>::quiet_NaN();
  auto profile = test_profile();
  profile.expected_trials = 1;
  ReportBuilder b(profile);
  b.add(std::move(r), "tacho.h5", false);
  const auto report = std::move(b).finish();
  const auto html = render_report_html(report);
  // The tacho's volts stay off the acceleration trace, and the trace says so.
  const auto doc = json::parse(report_data_json(report));
  const auto trace = std::find_if(doc["plots"].begin(), doc["plots"].end(),
                                  [](const json& p) { return p["id"] == "c0-trace"; });
  REQUIRE(trace != doc["plots"].end());
  CHECK((*trace)["series"].size() == 3);
  CHECK_THAT((*trace)["subtitle"].get<std::string>(),
             Catch::Contains("tacho channel 'tacho' not drawn"));
  CHECK(html.find("– (no set point; 600.4 measured by the tacho)") != std::string::npos);
  // The recordings table gives the tacho's speed with its uncertainty and source.
  const auto cell = html.find("data-field=\"speed\">600.4 ± ");
  REQUIRE(cell != std::string::npos);
  CHECK(html.find("(tacho, ", cell) < html.find("</td>", cell));
}

TEST_CASE("report builder: a two-level calibration shows its levels, verdicts and model form",
          "[io]") {
  const std::string text = R"json({
    "model_level": "dem2d", "ci_level": 0.9,
    "parameters": [
      {"name": "restitution_pw", "estimate": 0.5, "ci_low": 0.1, "ci_high": 0.9,
       "identifiable": false, "verdict": "model-form discrepancy: the interval is of a model",
       "regimes": "identified from rpm200 (0.41); not at rpm600 (0.02)"},
      {"name": "friction_pw", "estimate": 0.3, "ci_low": 0.25, "ci_high": 0.35,
       "identifiable": false, "verdict": "model-form discrepancy: the interval is of a model"}],
    "levels": [{"level": "pendulum", "runs": 40, "run_time_s": 44.3},
               {"level": "dem2d", "runs": 22, "run_time_s": 167.9}],
    "information": [{"condition": "rpm200", "name": "radial_rms.ratio", "carried": true},
                    {"condition": "rpm600", "name": "kurtosis.x.ratio", "carried": false}],
    "model_form": {"message": "model-form discrepancy: no parameter value fits",
                   "discrepancy": true}})json";
  const auto cal = parse_calibration_result(text, "two.json");
  REQUIRE(cal.levels.size() == 2);
  CHECK(cal.levels[1].runs == 22);
  REQUIRE(cal.carried_features.size() == 1);
  CHECK(cal.carried_features[0] == "rpm200/radial_rms.ratio");
  CHECK(cal.model_form_discrepancy);
  ReportBuilder b(test_profile());
  b.set_calibration(cal);
  const auto html = render_report_html(std::move(b).finish());
  CHECK(html.find("Two levels (multi-fidelity): 40 runs at pendulum (44 s of model time); 22 runs "
                  "at dem2d (168 s of model time).") != std::string::npos);
  CHECK(html.find("id=\"calibration-model-form\">model-form discrepancy: no parameter value "
                  "fits") != std::string::npos);
  CHECK(html.find("no (model-form discrepancy)") != std::string::npos);
  CHECK(html.find("identified from rpm200 (0.41); not at rpm600 (0.02)") != std::string::npos);
  CHECK(html.find("carried the fit (Fisher information at the estimate): "
                  "rpm200/radial_rms.ratio.") != std::string::npos);
}
