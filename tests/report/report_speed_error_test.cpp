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
