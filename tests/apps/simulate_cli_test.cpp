#include <cmath>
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

TEST_CASE("cli simulate: a particle-damper scene runs coupled at the chosen level",
          "[cli][io][slow]") {
  TempDir dir("simulate-particles");
  const auto out = dir / "beads.h5";
  auto r = run_process({cli_path().string(), "--json", "simulate", scene("chung2023.toml"),
                        "--duration", "0.1", "--rpm", "600", "--set", "damper.kind=\"particles\"",
                        "-o", out.string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  // The DEM file's friction 0.44 at 600 rpm: intermittent slip, so the selector picks the
  // friction pendulum and says it measured that with a locked-bed probe.
  REQUIRE(j.contains("damper"));
  // Both gears' holes: 2250 beads in the driven gear's six, 3780 in the pinion's larger six.
  CHECK(j["damper"]["beads"] == 2250 + 3780);
  CHECK(j["damper"]["level"] == "pendulum");
  CHECK(j["damper"]["reasons"].dump().find("locked-bed probe") != std::string::npos);
  auto forced =
      run_process({cli_path().string(), "--json", "simulate", scene("chung2023.toml"), "--duration",
                   "0.1", "--rpm", "600", "--set", "damper.kind=\"particles\"", "--level",
                   "locked_bed", "-o", (dir / "p.h5").string()});
  INFO(forced.err);
  REQUIRE(forced.exit_code == 0);
  const auto f = nlohmann::json::parse(forced.out);
  CHECK(f["damper"]["level"] == "locked_bed");
  CHECK(f["damper"]["reasons"].dump().find("override") != std::string::npos);
  CHECK(f["energy"]["relative_residual"].get<double>() < 0.01);
  auto info = run_process({cli_path().string(), "--json", "info", (dir / "p.h5").string()});
  REQUIRE(info.exit_code == 0);
  const std::string dump = nlohmann::json::parse(info.out).dump();
  CHECK(dump.find("model.damper_level") != std::string::npos);
  CHECK(dump.find("chung_pair.toml") != std::string::npos);
  CHECK(dump.find("\"model.damper_body\":\"both\"") != std::string::npos);
  // The escalation check runs the next level once on the same seed and reports the gap:
  // locked bed -> pendulum here, whose beds slip intermittently at 600 rpm.
  auto esc = run_process({cli_path().string(), "--json", "simulate", scene("chung2023.toml"),
                          "--duration", "0.1", "--rpm", "600", "--set", "damper.kind=\"particles\"",
                          "--level", "locked_bed", "--escalate", "-o", (dir / "e.h5").string()});
  INFO(esc.err);
  REQUIRE(esc.exit_code == 0);
  const auto e = nlohmann::json::parse(esc.out)["escalation"];
  CHECK(e["level"] == "locked_bed");
  CHECK(e["next"] == "pendulum");
  const auto rms = nlohmann::json::parse(esc.out)["rms_m_per_s2"];
  CHECK(e["radial_rms_m_per_s2"].get<double>() ==
        Approx(std::hypot(rms["x"].get<double>(), rms["y"].get<double>())).epsilon(1e-12));
  CHECK(e["radial_rms_next_m_per_s2"].get<double>() != e["radial_rms_m_per_s2"].get<double>());
  CHECK(e["relative_difference"].get<double>() > 0.0);
  CHECK(e["within_tolerance"] == (e["relative_difference"].get<double>() <= 0.05));
  auto plain = run_process({cli_path().string(), "simulate", scene("minimal.toml"), "--escalate",
                            "-o", (dir / "m.h5").string()});
  CHECK(plain.exit_code == 3);
  // An unknown level is a config error (exit code 3) naming the option and the choices.
  auto bad =
      run_process({cli_path().string(), "simulate", scene("chung2023.toml"), "--set",
                   "damper.kind=\"particles\"", "--level", "dem4d", "-o", (dir / "x.h5").string()});
  CHECK(bad.exit_code == 3);
  CHECK(bad.err.find("--level") != std::string::npos);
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

TEST_CASE("cli model selector-check and convergence --damper: bad beds and scenes are refused",
          "[cli]") {
  const std::string particles = "damper.kind=\"particles\"";
  const std::string set_file = "damper.dem=\"../dampers/chung_gear_set.toml\"";
  auto unknown =
      run_process({cli_path().string(), "model", "selector-check", scene("chung2023.toml"), "--set",
                   particles, "--set", set_file, "--bed", "glass:0.2"});
  CHECK(unknown.exit_code == 3);
  CHECK(unknown.err.find("no material 'glass'") != std::string::npos);
  auto malformed =
      run_process({cli_path().string(), "model", "selector-check", scene("chung2023.toml"), "--set",
                   particles, "--bed", "steel_bead"});
  CHECK(malformed.exit_code == 3);
  CHECK(malformed.err.find("MATERIAL:FILL") != std::string::npos);
  auto full = run_process({cli_path().string(), "model", "selector-check", scene("chung2023.toml"),
                           "--set", particles, "--bed", "steel_bead:0.9"});
  CHECK(full.exit_code == 3);
  CHECK(full.err.find("(0, 0.74]") != std::string::npos);
  auto bare = run_process(
      {cli_path().string(), "model", "convergence", scene("chung2023.toml"), "--damper"});
  CHECK(bare.exit_code == 3);
  CHECK(bare.err.find("damper.kind = \"particles\"") != std::string::npos);
}

TEST_CASE("cli dem: a damper file on its own drive, with the selector's verdict and the audit",
          "[cli]") {
  auto r = run_process({cli_path().string(), "--json", "dem",
                        (source_dir() / "configs/dampers/chung_single_hole.toml").string(),
                        "--duration", "0.0005", "--set", "damper.cavities[0].fill_ratio=0.1"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["dimension"] == 3);
  CHECK(j["beads"].get<int>() > 50);
  CHECK(j["holes"].size() == 1);
  CHECK_FALSE(j["selector"]["reasons"].empty());
  CHECK(j["steps"].get<long>() ==
        static_cast<long>(std::ceil(0.0005 / j["dt_s"].get<double>() - 1e-9)));
  const auto& e = j["energy"];
  // The audit closes: residual far below the work and dissipation scale.
  const double scale = std::abs(e["work_walls_j"].get<double>()) +
                       std::abs(e["work_field_j"].get<double>()) + e["kinetic_j"].get<double>();
  CHECK(std::abs(e["residual_j"].get<double>()) < 1e-4 * scale);
  auto bad = run_process({cli_path().string(), "dem",
                          (source_dir() / "configs/dampers/chung_single_hole.toml").string(),
                          "--set", "damper.cavities[0].fill_ratio=0.9"});
  CHECK(bad.exit_code == 3);
  CHECK(bad.err.find("fill_ratio") != std::string::npos);
}
