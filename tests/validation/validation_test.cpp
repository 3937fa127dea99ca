#include "damprig/validation/validation.hpp"

#include <algorithm>
#include <cmath>
#include <vector>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "damprig/analysis/procedure.hpp"
#include "damprig/analysis/profile.hpp"
#include "damprig/common/config.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/gear/scene_spec.hpp"
#include "damprig/scene/coupled_scene.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::validation;
using damprig::test::TempDir;

namespace {

std::string chung_scene() {
  return (damprig::test::source_dir() / "configs" / "scenes" / "chung2023.toml").string();
}

// A validation file on the Chung scene with short runs; `rows` are [[rows]] tables.
std::filesystem::path write_file(const TempDir& dir, const std::string& rows,
                                 const std::string& name = "v.toml") {
  const auto p = dir / name;
  std::ofstream f(p);
  f << "[validation]\nname = \"t\"\nscene = \"" << chung_scene()
    << "\"\nduration_s = 0.3\nseed = 3\nprofile_set = [\"segment.duration_s=0.25\", \"welch.nperseg=1024\", \"welch.noverlap=512\"]\n"
    << rows;
  return p;
}

const char* kEmRow = R"(
[[rows]]
id = "em"
unit = "m/s^2"
paper = 10.0
source = "test"
condition = { rpm = 600, set = ["damper.kind=\"equivalent_mass\""] }
)";

// Four beads a hole keep the particle runs short.
const char* kParticleRows = R"(
[[rows]]
id = "red"
quantity = "reduction"
unit = "%"
paper = 30.0
damper = true
source = "test"
condition = { rpm = 600, set = ["damper.kind=\"particles\""], damper_set = ["damper.cavities[0].fill_ratio=0.02"] }
control = { rpm = 600, set = ["damper.kind=\"equivalent_mass\""] }

[[rows]]
id = "same"
quantity = "ratio"
metric = "gmf.h1.band_rms.radial"
exponent = 2
unit = "1"
paper = 1.0
source = "test"
condition = { rpm = 600, set = ["damper.kind=\"equivalent_mass\""] }
control = { rpm = 600, set = ["damper.kind=\"equivalent_mass\""] }
)";

std::string error_of(const std::filesystem::path& p) {
  try {
    (void)load_validation_file(p);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("validation: a row's model value is the scene's run through the paper's analysis",
          "[validation]") {
  TempDir dir("validation");
  const ValidationSpec spec = load_validation_file(write_file(dir, kEmRow));
  const ValidationResult res = run_validation(spec);
  REQUIRE(res.rows.size() == 1);
  REQUIRE(res.conditions.size() == 1);
  REQUIRE(res.conditions[0].status.ok());
  CHECK(res.rows[0].kind == "predicted");
  CHECK(res.identified_from.empty());

  // The same run by hand: overrides, compile, run, analyse with the built-in profile.
  ConfigDocument doc = load_config_file(chung_scene());
  gear::SceneOverrides ov;
  ov.set = {"damper.kind=\"equivalent_mass\""};
  ov.rpm = 600;
  ov.duration_s = 0.3;
  ov.seed = 3;
  gear::apply_scene_overrides(doc, ov);
  const scene::SceneModel model(gear::load_scene(doc));
  scene::SceneRun run(model);
  gear::SimulationResult r = run.run();
  REQUIRE(r.status.ok());
  Recording rec;
  rec.meta = scene::scene_recording_meta(model, doc);
  rec.data = std::move(r.acceleration);
  ConfigDocument pd = parse_config(analysis::builtin_chung2023_text(), "p");
  apply_override(pd, "segment.duration_s=0.25");
  apply_override(pd, "welch.nperseg=1024");
  apply_override(pd, "welch.noverlap=512");
  const auto ar = analysis::analyze_recording(analysis::load_profile(pd), std::move(rec), "x");
  CHECK(res.rows[0].model == ar.radial_rms);
  CHECK(res.rows[0].ratio == ar.radial_rms / 10.0);
  CHECK(ar.radial_rms > 0.1);
}

TEST_CASE("validation: rows share runs, reductions read condition against control",
          "[validation]") {
  TempDir dir("validation");
  const ValidationSpec spec =
      load_validation_file(write_file(dir, std::string(kEmRow) + kParticleRows));
  RunOptions two_threads;
  two_threads.threads = 2;
  const ValidationResult res = run_validation(spec, two_threads);
  // em, red's control and both sides of "same" are one run; red's beads another.
  REQUIRE(res.conditions.size() == 2);
  REQUIRE(res.rows.size() == 3);
  for (const auto& c : res.conditions) REQUIRE(c.status.ok());
  const RowResult& red = res.rows[1];
  REQUIRE(red.control);
  CHECK(red.condition != *red.control);
  const ConditionResult& beads = res.conditions[red.condition];
  const ConditionResult& em = res.conditions[*red.control];
  CHECK(beads.damper_kind == "particles");
  CHECK(em.damper_kind == "equivalent_mass");
  CHECK_FALSE(beads.level.empty());
  CHECK(beads.bead_mass_kg > 0);
  CHECK(red.model == 100.0 * (1.0 - beads.metric("radial_rms") / em.metric("radial_rms")));
  // Beads in the driven gear only against equivalent mass in both gears: not zero.
  CHECK(red.model != 0.0);
  // The mechanism's share of the dissipation and the one-mode bound it implies.
  REQUIRE(beads.structure_dissipated_j > 0);
  CHECK(red.dissipation_ratio == beads.damper_dissipated_j / beads.structure_dissipated_j);
  CHECK(red.mechanism_bound_pct ==
        100.0 * red.dissipation_ratio / (1.0 + red.dissipation_ratio));
  CHECK(red.verdict == (30.0 > red.mechanism_bound_pct ? "model-form discrepancy" : ""));
  CHECK(std::isnan(res.rows[0].mechanism_bound_pct));  // a baseline row has none
  const RowResult& same = res.rows[2];
  CHECK(same.model == 1.0);
  CHECK(res.rows[0].model == em.metric("radial_rms"));

  const auto j = nlohmann::json::parse(to_json(spec, res));
  REQUIRE(j["rows"].size() == 3);
  CHECK(j["rows"][1]["id"] == "red");
  CHECK(j["rows"][1]["kind"] == "predicted");
  CHECK(j["rows"][1]["paper"] == 30.0);
  CHECK(j["rows"][1]["model"].get<double>() == red.model);
  CHECK(j["rows"][1]["source"] == "test");
  CHECK(j["rows"][1].contains("slip_number"));
  CHECK(j["identified_from"].empty());
  const std::string table = to_table(spec, res);
  CHECK(table.find("red") != std::string::npos);
  CHECK(table.find("slip number") != std::string::npos);
  CHECK(table.find("no row (the scene's structure is assumed") != std::string::npos);

  // Only some rows: only their runs.
  RunOptions only;
  only.only = {"em"};
  CHECK(run_validation(spec, only).conditions.size() == 1);
}

TEST_CASE("validation: an argmin row sweeps a key and reports the value of the lowest metric",
          "[validation]") {
  TempDir dir("validation");
  const ValidationSpec spec = load_validation_file(write_file(dir, R"(
[[rows]]
id = "best_fill"
quantity = "argmin"
unit = "1"
paper = 0.3
source = "test"
condition = { rpm = 600, set = ["damper.kind=\"equivalent_mass\""] }
sweep = { key = "damper.fill_ratio", in = "scene", values = [0.1, 0.3, 0.6] }
)"));
  const ValidationResult res = run_validation(spec);
  REQUIRE(res.conditions.size() == 3);
  const RowResult& row = res.rows[0];
  REQUIRE(row.sweep.size() == 3);
  std::size_t best = 0;
  double lo = 1e300, hi = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const ConditionResult& c = res.conditions[row.sweep[i]];
    REQUIRE(c.status.ok());
    CHECK(c.condition.scene_set.back() ==
          std::string("damper.fill_ratio=") + (i == 0 ? "0.1" : i == 1 ? "0.3" : "0.6"));
    const double m = c.metric("radial_rms");
    if (m < lo) {
      lo = m;
      best = i;
    }
    hi = std::max(hi, m);
  }
  CHECK(row.model == std::vector<double>{0.1, 0.3, 0.6}[best]);
  CHECK(row.sweep_spread == (hi - lo) / lo);
  CHECK(hi > lo);  // the added mass changes the response
  const auto j = nlohmann::json::parse(to_json(spec, res));
  CHECK(j["rows"][0]["sweep"]["points"].size() == 3);
  CHECK(j["rows"][0]["sweep"]["in"] == "scene");
  CHECK(to_table(spec, res).find("sweeps (value: metric)") != std::string::npos);
}

TEST_CASE("validation: damper rows never identify structure", "[validation]") {
  TempDir dir("validation");
  const ValidationSpec spec =
      load_validation_file(write_file(dir, std::string(kEmRow) + kParticleRows));
  RunOptions o;
  o.identified_from = {"red"};
  CHECK_THROWS_WITH(run_validation(spec, o),
                    Catch::Contains("row 'red' measures the beads' effect"));
  o.identified_from = {"nope"};
  CHECK_THROWS_WITH(run_validation(spec, o), Catch::Contains("'nope' is not a row"));
  o.identified_from = {};
  o.only = {"nope"};
  CHECK_THROWS_WITH(run_validation(spec, o), Catch::Contains("no row 'nope'"));
}

TEST_CASE("validation: a bad file names the file and the key", "[validation]") {
  TempDir dir("validation");
  const auto base = std::string(kEmRow);
  SECTION("a reduction without its control") {
    const auto e = error_of(write_file(dir, R"(
[[rows]]
id = "r"
quantity = "reduction"
unit = "%"
paper = 1
source = "s"
condition = { rpm = 600 }
)"));
    CHECK_THAT(e, Catch::Contains("v.toml") && Catch::Contains("rows[0].control") &&
                      Catch::Contains("compares against a [rows.control] run"));
  }
  SECTION("an id used twice") {
    const auto e = error_of(write_file(dir, base + base));
    CHECK_THAT(e, Catch::Contains("'em' is used twice"));
  }
  SECTION("a misspelt key") {
    const auto e = error_of(write_file(dir, base + "papr = 3\n"));
    CHECK_THAT(e, Catch::Contains("papr"));
  }
  SECTION("a negative speed") {
    const auto e = error_of(write_file(dir, R"(
[[rows]]
id = "r"
unit = "1"
paper = 1
source = "s"
condition = { rpm = -5 }
)"));
    CHECK_THAT(e, Catch::Contains("rpm") && Catch::Contains("must be > 0"));
  }
  SECTION("an argmin row without its sweep, a sweep of one value") {
    CHECK_THAT(error_of(write_file(dir, R"(
[[rows]]
id = "r"
quantity = "argmin"
unit = "1"
paper = 1
source = "s"
condition = { rpm = 600 }
)")),
               Catch::Contains("needs a [rows.sweep]"));
    CHECK_THAT(error_of(write_file(dir, R"(
[[rows]]
id = "r"
quantity = "argmin"
unit = "1"
paper = 1
source = "s"
condition = { rpm = 600 }
sweep = { key = "a", values = [1] }
)")),
               Catch::Contains("at least two values"));
  }
  SECTION("no rows") {
    CHECK_THAT(error_of(write_file(dir, "")), Catch::Contains("at least one [[rows]]"));
  }
  SECTION("a metric the analysis does not produce") {
    const auto p = write_file(dir, R"(
[[rows]]
id = "r"
metric = "radial_rsm"
unit = "1"
paper = 1
source = "s"
condition = { rpm = 600, set = ["damper.kind=\"equivalent_mass\""] }
)");
    CHECK_THROWS_WITH(run_validation(load_validation_file(p)),
                      Catch::Contains("metric 'radial_rsm' is not a metric"));
  }
}

TEST_CASE("validation: the shipped Chung file loads and cites every row", "[validation]") {
  const ValidationSpec spec = load_validation_file(damprig::test::source_dir() / "configs" /
                                                   "validation" / "chung2023.toml");
  CHECK(spec.rows.size() >= 15);
  int baseline = 0;
  for (const auto& r : spec.rows) {
    INFO(r.id);
    CHECK(r.source.find("section") != std::string::npos);
    if (!r.damper) ++baseline;
    CHECK((r.quantity == Quantity::kMetric) == !r.control.has_value());
  }
  CHECK(baseline == 8);  // the speed sweep with the paper's bolted control and with locked beads
}

TEST_CASE("validation: the shipped Xiao file sweeps Table 4's restitutions", "[validation]") {
  const ValidationSpec spec = load_validation_file(damprig::test::source_dir() / "configs" /
                                                   "validation" / "xiao2021.toml");
  REQUIRE(spec.rows.size() == 2);
  for (const auto& r : spec.rows) {
    INFO(r.id);
    CHECK(r.quantity == Quantity::kArgmin);
    REQUIRE(r.sweep);
    CHECK(r.sweep->values == std::vector<double>{0.80, 0.70, 0.56, 0.4, 0.21, 0.10});
    CHECK(r.condition.needs_restitution);
    CHECK(r.damper);
  }
}
