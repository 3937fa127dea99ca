#include <filesystem>
#include <fstream>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

namespace {
std::string scene(const char* name) {
  return (source_dir() / "configs" / "scenes" / name).string();
}
}  // namespace

TEST_CASE("cli simulate: writes a recording with the scene as provenance", "[cli][io]") {
  TempDir dir("simulate");
  const auto out = dir / "sim.h5";
  auto r = run_process({cli_path().string(), "--json", "simulate", scene("minimal.toml"),
                        "--duration", "0.05", "--rpm", "700", "--seed", "7", "--set",
                        "mesh.backlash_mm=0.12", "-o", out.string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["n_samples"] == 256);  // 0.05 s at 5120 Hz
  CHECK(j["sample_rate_hz"] == 5120.0);
  CHECK(j["energy"]["relative_residual"].get<double>() < 0.01);
  REQUIRE(std::filesystem::exists(out));

  // The recording's metadata says what produced it, under which overrides.
  auto info = run_process({cli_path().string(), "--json", "info", out.string()});
  INFO(info.err);
  REQUIRE(info.exit_code == 0);
  const auto m = nlohmann::json::parse(info.out);
  const std::string dump = m.dump();
  CHECK(dump.find("sim:minimal") != std::string::npos);
  CHECK(dump.find("backlash_mm = 0.12") != std::string::npos);
  CHECK(dump.find("rpm = 700") != std::string::npos);
}

TEST_CASE("cli simulate: config errors and divergence map to exit codes", "[cli]") {
  TempDir dir("simulate-bad");
  auto bad = run_process({cli_path().string(), "simulate", scene("minimal.toml"), "--set",
                          "mesh.modul_mm=5", "-o", (dir / "x.h5").string()});
  CHECK(bad.exit_code == 3);
  CHECK(bad.err.find("module_mm") != std::string::npos);
  auto diverge = run_process({cli_path().string(), "simulate", scene("minimal.toml"), "--set",
                              "numerics.steps_per_shortest_period=1.5", "--set",
                              "numerics.steps_per_mesh_period=2", "--set",
                              "numerics.allow_unstable_step=true", "-o", (dir / "y.h5").string()});
  CHECK(diverge.exit_code == 7);
  CHECK(diverge.err.find("stopped at t = ") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "y.h5"));
}

TEST_CASE("cli model convergence: prints the sweep", "[cli][slow]") {
  auto r = run_process({cli_path().string(), "--json", "model", "convergence",
                        scene("minimal.toml"), "--duration", "0.05"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["rows"].size() == 12);
  // The finest RK4 row agrees with the DP45 reference on the housing RMS to 1 %.
  for (const auto& row : j["rows"]) {
    if (row["label"] == "rk4 T_min/40") CHECK(row["rms_rel_error"].get<double>() < 0.01);
  }
}
