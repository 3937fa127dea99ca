#include "damprig/report/report_calibration.hpp"

#include <cmath>
#include <string>

#include <catch2/catch.hpp>

#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;

using namespace damprig::report;

TEST_CASE("report calibration: the hand-made result is read field by field", "[io]") {
  const auto c =
      load_calibration_result(test::source_dir() / "tests/report/data/calibration_result.json");
  CHECK(c.model_level == "dem");
  CHECK(c.ci_level == 0.9);
  REQUIRE(c.parameters.size() == 2);
  CHECK(c.parameters[0].name == "restitution");
  CHECK(c.parameters[0].estimate == 0.62);
  CHECK(c.parameters[1].ci_high == 0.58);
  CHECK_FALSE(c.parameters[1].identifiable);
  REQUIRE(c.correlation.size() == 4);
  CHECK(c.correlation[1] == -0.42);
  REQUIRE(c.landscape.x.size() == 5);
  REQUIRE(c.landscape.y.size() == 3);
  REQUIRE(c.landscape.value.size() == 15);
  CHECK(c.landscape.value[1 * 5 + 2] == -0.2);  // row y = 0.3, column x = 0.6
  REQUIRE(c.features.size() == 3);
  CHECK(std::isnan(c.features[2].measured_sd));  // null = unknown
}

TEST_CASE("report calibration: malformed results name the JSON path") {
  auto fails_with = [](const std::string& text, const std::string& what) {
    try {
      parse_calibration_result(text, "r.json");
    } catch (const DataError& e) {
      INFO(e.what());
      CHECK(std::string(e.what()).find(what) != std::string::npos);
      return;
    }
    FAIL("no DataError for " << text);
  };
  fails_with("{", "not valid JSON");
  fails_with("{}", "$.parameters: required key missing");
  fails_with(R"({"parameters": []})", "needs at least one parameter");
  fails_with(R"({"parameters": [{"name": "e", "estimate": 0.9, "ci_low": 0.1, "ci_high": 0.5}]})",
             "ci_low <= estimate <= ci_high");
  fails_with(R"({"parameters": [{"name": "e", "estimate": "x", "ci_low": 0, "ci_high": 1}]})",
             "$.parameters[0].estimate: must be a number");
  const std::string p =
      R"("parameters": [{"name": "e", "estimate": 0.5, "ci_low": 0, "ci_high": 1}])";
  fails_with("{" + p + R"(, "landscape": {"x_name": "e", "y_name": "mu", "x": [0, 1],
             "y": [0, 1], "value": [[1, 2], [3]]}})",
             "$.landscape.value[1]: must have one value per x value (2)");
  fails_with("{" + p + R"(, "landscape": {"x_name": "e", "y_name": "mu", "x": [0, 0],
             "y": [0, 1], "value": [[1, 2], [3, 4]]}})",
             "strictly increasing");
  fails_with("{" + p + R"(, "correlation": {"names": ["e"], "matrix": [[1, 0]]}})",
             "$.correlation.matrix[0]: must have 1 values");
  CHECK_THROWS_AS(load_calibration_result("/nonexistent/result.json"), IoError);
}

TEST_CASE("report calibration: the calibration engine's spellings are read too") {
  const auto c = parse_calibration_result(R"({
    "format": "damprig-calibration", "complete": false, "credible_mass": 0.9,
    "parameters": [{"name": "e", "estimate": 0.5, "ci_low": 0.4, "ci_high": 0.6},
                   {"name": "mu", "estimate": null, "ci_low": null, "ci_high": null}],
    "correlation": [[1, 0.3], [0.3, 1]],
    "landscape": {"x_name": "e", "y_name": "mu", "x": [], "y": [], "value": []},
    "features": []})",
                                          "r.json");
  CHECK_FALSE(c.complete);
  CHECK(c.ci_level == 0.9);
  CHECK(std::isnan(c.parameters[1].estimate));  // unknown, shown as a dash
  CHECK(c.correlation_names == std::vector<std::string>{"e", "mu"});
  CHECK(c.correlation[1] == 0.3);
  CHECK(c.landscape.empty());
  const auto q = parse_calibration_result(R"({"parameters": [{"name": "e", "estimate": 0.5,
    "ci_low": 0.4, "ci_high": 0.6}], "landscape": {"x_name": "e", "y_name": "mu",
    "x": [0, 1], "y": [0, 1], "value": [[0, 1], [2, 3]], "quantity": "log posterior"}})",
                                          "r.json");
  CHECK(q.landscape.value_name == "log posterior");
}

TEST_CASE("report calibration: a one-parameter fit has a curve, not a map") {
  // What `damprig calibrate --fit friction_pw` writes: one row over x, no y grid.
  const auto c = parse_calibration_result(R"({"parameters": [{"name": "friction_pw",
    "estimate": 0.16, "ci_low": 0.145, "ci_high": 0.26}], "landscape": {"x_name":
    "friction_pw", "y_name": "", "x": [0.1, 0.2, 0.3], "y": [], "value": [[-2, 0, -1]],
    "quantity": "log posterior"}})",
                                          "r.json");
  REQUIRE(c.landscape.x.size() == 3);
  CHECK(c.landscape.y.empty());
  CHECK(c.landscape.value == std::vector<double>{-2, 0, -1});
  CHECK_THROWS_AS(parse_calibration_result(R"({"landscape": {"x_name": "mu", "y_name": "",
    "x": [0.1, 0.2], "y": [], "value": [[0, 1], [2, 3]]}})",
                                           "r.json"),
                  DataError);
}
