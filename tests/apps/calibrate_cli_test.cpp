// damprig calibrate end to end on the analytic rig: synthetic twin -> calibration ->
// RESULT.json with the fields the HTML report reads -> calibrated scene; resume after a stop.
#include <fstream>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

namespace {

std::string scene() { return (source_dir() / "configs/calibrated/synthetic_rig.toml").string(); }

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("calibrate recovers the truth of a synthetic twin and writes the report fields",
          "[cli][io][slow]") {
  TempDir dir;
  const auto measured = (dir / "measured.json").string();
  auto r = run_process({cli_path().string(), "calibrate", "--scene", scene(), "--emit-measured",
                        "restitution_pw=0.6,friction_pw=0.35", "--trials", "5", "-o", measured});
  REQUIRE(r.exit_code == 0);
  const auto result = (dir / "result.json").string();
  const auto scene_out = (dir / "calibrated.toml").string();
  r = run_process({cli_path().string(), "--json", "calibrate", "--scene", scene(), "--measured",
                   measured, "--fit", "restitution_pw,friction_pw", "--evaluations", "120",
                   "--threads", "2", "-o", result, "--scene-out", scene_out});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto summary = nlohmann::json::parse(r.out);
  CHECK(summary["model_level"] == "synthetic");

  const auto j = read_json(result);
  CHECK(j["model_level"] == "synthetic");
  REQUIRE(j["parameters"].size() == 2);
  for (const auto& p : j["parameters"]) {
    const double truth = p["name"] == "restitution_pw" ? 0.6 : 0.35;
    // The truth inside the credible interval; with this scene's 2 % scatter the 90 % interval
    // of e is about 0.35 wide, so the median is only required within 0.1 (the 0.05 bound is
    // tested at 1 % scatter in calibrator_test.cpp).
    CHECK(std::abs(p["estimate"].get<double>() - truth) < 0.1);
    CHECK(p["ci_low"].get<double>() <= truth);
    CHECK(truth <= p["ci_high"].get<double>());
    CHECK(p["ci_low"].get<double>() <= p["estimate"].get<double>());
    CHECK(p["estimate"].get<double>() <= p["ci_high"].get<double>());
    CHECK(p["identifiable"] == true);
  }
  CHECK(j["correlation"]["matrix"].size() == 2);
  CHECK(j["correlation"]["names"][0] == "restitution_pw");
  CHECK(j["landscape"]["x_name"] == "restitution_pw");
  CHECK(j["landscape"]["value"].size() == j["landscape"]["y"].size());
  CHECK(j["landscape"]["value"][0].size() == j["landscape"]["x"].size());
  REQUIRE(j["features"].size() == 9);
  for (const auto& f : j["features"]) {
    CHECK(f.contains("condition"));
    CHECK(f["measured"].get<double>() > 0);
    CHECK(f["measured_sd"].get<double>() > 0);
    CHECK(f["simulated"].get<double>() > 0);
  }
  // Provenance: the measured file and its hash.
  REQUIRE(j["provenance"]["measured"].size() >= 1);
  CHECK(j["provenance"]["measured"][0]["sha256"].get<std::string>().size() == 64);
  CHECK(j["provenance"]["scene_sha256"].get<std::string>().size() == 64);
  CHECK(j["evaluations"]["total"].get<int>() <= 120);

  // The calibrated scene carries the estimates and can itself be calibrated against.
  const auto text = read_text(scene_out);
  CHECK(text.find("restitution_pw = 0.") != std::string::npos);
  r = run_process({cli_path().string(), "-q", "calibrate", "--scene", scene_out, "--emit-measured",
                   "friction_pw=0.5", "--trials", "2", "-o", (dir / "m2.json").string()});
  CHECK(r.exit_code == 0);
}

// [slow]: it runs the coupled rig model for real (about 3 min under the sanitizers); the resume
// logic itself is checked under them by the calibrator's own resume test.
TEST_CASE("calibrate stops, resumes from its log and redoes nothing", "[cli][io][slow]") {
  TempDir dir;
  const auto measured = (dir / "measured.json").string();
  REQUIRE(run_process({cli_path().string(), "-q", "calibrate", "--scene", scene(),
                       "--emit-measured", "restitution_pw=0.3,friction_pw=0.7", "-o", measured})
              .exit_code == 0);
  const std::vector<std::string> base = {cli_path().string(),
                                         "-q",
                                         "calibrate",
                                         "--scene",
                                         scene(),
                                         "--measured",
                                         measured,
                                         "--evaluations",
                                         "70",
                                         "--scene-out",
                                         (dir / "s.toml").string()};
  auto with = [&](std::vector<std::string> extra) {
    auto a = base;
    a.insert(a.end(), extra.begin(), extra.end());
    return run_process(a);
  };
  REQUIRE(with({"-o", (dir / "whole.json").string()}).exit_code == 0);
  const auto out = (dir / "part.json").string();
  REQUIRE(with({"-o", out, "--stop-after", "25"}).exit_code == 0);
  CHECK_FALSE(std::filesystem::exists(out));
  REQUIRE(with({"-o", out, "--resume"}).exit_code == 0);
  const auto whole = read_json(dir / "whole.json");
  const auto part = read_json(out);
  CHECK(part["evaluations"]["reused"] == 25);
  CHECK(part["parameters"] == whole["parameters"]);
  CHECK(part["features"] == whole["features"]);
  // A resumed complete log runs nothing new.
  REQUIRE(with({"-o", out, "--resume"}).exit_code == 0);
  CHECK(read_json(out)["evaluations"]["new"] == 0);
}

TEST_CASE("calibrate refuses bad arguments with the config exit code", "[cli]") {
  TempDir dir;
  auto r = run_process({cli_path().string(), "calibrate", "--scene", scene(), "--fit", "stiffness",
                        "--measured", "x.json", "-o", (dir / "r.json").string()});
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("stiffness") != std::string::npos);
  r = run_process({cli_path().string(), "calibrate", "--scene", scene(), "--bounds",
                   "friction_pw=0.9:0.1", "--measured", "x.json", "-o", (dir / "r.json").string()});
  CHECK(r.exit_code == 3);
}
