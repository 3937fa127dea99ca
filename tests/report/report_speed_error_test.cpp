#include "damprig/report/report_speed_error.hpp"

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;

using namespace damprig::report;

TEST_CASE("report speed-vs-error: JSON with columns and a chart", "[io]") {
  const auto t =
      load_speed_error_table(test::source_dir() / "tests/report/data/speed_vs_error.json");
  CHECK(t.title == "Particle-damper DEM: wall time against error");
  REQUIRE(t.columns.size() == 4);
  CHECK(t.columns[1].unit == "s");
  REQUIRE(t.rows.size() == 4);
  CHECK_FALSE(t.rows[0][0].is_number);
  CHECK(t.rows[0][0].text == "dem");
  CHECK(t.rows[1][2].is_number);
  CHECK(t.rows[1][2].number == 205.0);
  CHECK(t.plot_x == "wall_s");
  CHECK(t.plot_series == "model_level");
  CHECK(t.log_x);
}

TEST_CASE("report speed-vs-error: a markdown pipe table", "[io]") {
  const auto t = load_speed_error_table(test::source_dir() / "tests/report/data/speed_vs_error.md");
  CHECK(t.title == "Gear model: integrator against error");
  REQUIRE(t.columns.size() == 4);
  CHECK(t.columns[1].label == "dt (s)");
  REQUIRE(t.rows.size() == 3);
  CHECK(t.rows[0][1].is_number);
  CHECK(t.rows[0][1].number == 1e-5);
  CHECK_FALSE(t.rows[2][1].is_number);  // "adaptive" stays text
  CHECK(t.plot_x.empty());
}

TEST_CASE("report speed-vs-error: malformed tables are refused") {
  CHECK_THROWS_AS(parse_speed_error_json(R"({"rows": 3})", "t.json"), DataError);
  CHECK_THROWS_AS(
      parse_speed_error_json(R"({"rows": [{"a": 1}], "plot": {"x": "a", "y": "b"}})", "t.json"),
      DataError);
  CHECK_THROWS_AS(parse_speed_error_markdown("no table here\n", "t.md"), DataError);
  CHECK_THROWS_AS(parse_speed_error_markdown("| a | b |\n|---|---|\n| 1 |\n", "t.md"), DataError);
  CHECK_THROWS_AS(load_speed_error_table("table.csv"), IoError);
  // Columns default to the first row's keys, in the order written.
  const auto t = parse_speed_error_json(R"({"rows": [{"z": 1, "a": "x"}]})", "t.json");
  REQUIRE(t.columns.size() == 2);
  CHECK(t.columns[0].key == "z");
}

TEST_CASE("report validation: a damprig validate result as a table, notes and a chart", "[io]") {
  const char* text = R"({"validation": "chung2023", "identified_from": [],
    "rows": [
      {"id": "em_rms_800", "quantity": "metric", "metric": "radial_rms", "unit": "m/s^2",
       "paper": 12.48, "model": 31.48, "ratio": 2.5224, "kind": "predicted", "damper": false},
      {"id": "red_600", "quantity": "reduction", "unit": "%", "paper": 30.4, "model": -11.72,
       "ratio": -0.3855, "kind": "predicted", "damper": true, "level": "pendulum",
       "slip_number": 0.59, "lift_number": 0.265, "mechanism_bound_pct": 0.0,
       "verdict": "model-form discrepancy"},
      {"id": "dia6", "quantity": "reduction", "unit": "%", "paper": 29.8, "model": null,
       "ratio": null, "kind": "predicted", "damper": true, "note": "cannot be modelled (x): y"}
    ]})";
  const auto t = parse_validation_json(text, "v.json");
  CHECK(t.title == "Model against the published rig: chung2023");
  REQUIRE(t.columns.size() == 8);
  REQUIRE(t.rows.size() == 3);
  CHECK(t.rows[0][0].text == "em_rms_800");
  CHECK(t.rows[0][1].text == "radial_rms");
  CHECK(t.rows[0][3].number == 12.48);
  CHECK(t.rows[0][4].text == "31.48");
  CHECK(t.rows[1][1].text == "reduction");
  CHECK(t.rows[1][4].text == "-11.7");
  CHECK(t.rows[1][5].text == "-0.386");
  CHECK_FALSE(t.rows[2][4].is_number);
  CHECK(t.rows[2][4].text == "—");
  CHECK(t.plot_x == "paper");
  CHECK(t.plot_y == "model");
  REQUIRE(t.notes.size() == 3);
  CHECK(t.notes[0].find("Every row is predicted") != std::string::npos);
  CHECK(t.notes[1] == "dia6: cannot be modelled (x): y");
  CHECK(t.notes[2].find("red_600 S 0.59 L 0.265 bound 0 % (model-form discrepancy)") !=
        std::string::npos);
  CHECK_THROWS_WITH(parse_validation_json(R"({"rows": [{"paper": 1}]})", "v.json"),
                    Catch::Contains("v.json: $.rows[0]"));
  CHECK_THROWS_WITH(parse_validation_json("[1]", "v.json"), Catch::Contains("$.rows"));
}
