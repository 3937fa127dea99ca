// damprig identify end to end: a baseline campaign simulated with a hidden structure, the
// structure recovered from it, a held-out speed predicted, and the inputs it must refuse.
#include <cmath>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

namespace identify_test {

std::string chung() { return (source_dir() / "configs/scenes/chung2023.toml").string(); }

// Short segments for 1 s trials, for the campaign and the identification alike.
const std::vector<std::string> kProfile = {
    "--profile-set", "segment.duration_s=1.0", "--profile-set", "welch.nperseg=2048",
    "--profile-set", "welch.noverlap=1024",    "--profile-set", "envelope.resolution_hz=2"};

// A baseline campaign at `rpms`, 3 trials of 1 s, on the Chung scene with `set` as the truth.
// With `particles` the conditions are logged as particle-damper runs (the model behind them
// stays the scene's equivalent mass: only the metadata matters to what refuses them).
std::string record_campaign(const TempDir& dir, const std::vector<int>& rpms,
                            const std::string& set, bool particles = false, int trials = 3) {
  const auto toml = (dir / "campaign.toml").string();
  std::ofstream f(toml);
  f << "name = \"truth\"\nsource = \"rig://" << chung() << "?rpm={rpm}&trial={trial}&seed={trial}"
    << set << "\"\ntrials = " << trials << "\ntrial_duration_s = 1\noperator = \"simulated\"\n"
    << "[rig]\nid = \"sim\"\npinion_teeth = 31\ngear_teeth = 37\nrpm_shaft = \"input\"\n"
    << "horizontal_axis = \"x\"\nvertical_axis = \"y\"\naxial_axis = \"z\"\n";
  for (int r : rpms) {
    f << "[[conditions]]\nid = \"eq_" << r << "\"\nrpm = " << r << "\nbaseline = "
      << (particles ? "false" : "true") << "\n"
      << "[conditions.damper]\nkind = \"" << (particles ? "particles" : "equivalent_mass")
      << "\"\nmaterial = \"steel\"\n"
      << "bead_diameter_m = 0.003\nfill_ratio = 0.36\nholes = 6\n";
  }
  f.close();
  const auto out = dir / "rec";
  const auto r = run_process({cli_path().string(), "--quiet", "record", "--campaign", toml, "-o",
                              out.string(), "--unattended"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  return (out / "campaign.json").string();
}

std::vector<std::string> identify_args(const std::string& campaign, const std::string& result) {
  std::vector<std::string> a = {cli_path().string(), "identify", "--scene", chung(), "--measured",
                                campaign, "--duration", "1", "-o", result};
  a.insert(a.end(), kProfile.begin(), kProfile.end());
  return a;
}

}  // namespace identify_test
using namespace identify_test;

TEST_CASE("identify recovers a hidden transmission error, says what it cannot see, and predicts "
          "a held-out speed",
          "[cli][slow]") {
  TempDir dir;
  const auto campaign =
      record_campaign(dir, {400, 600, 800, 1000}, "&set=errors.te_amplitudes_um[0]=2.5");
  const auto result = (dir / "result.json").string();
  const auto scene_out = (dir / "identified.toml").string();
  auto args = identify_args(campaign, result);
  for (const char* a : {"--fit", "te_h1_um,isolator_stiffness_scale", "--hold-out", "1000",
                        "--evaluations", "60", "--threads", "2", "--credible", "0.99",
                        "--scene-out"}) {
    args.emplace_back(a);
  }
  args.push_back(scene_out);
  const auto r = run_process(args);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  std::ifstream in(result);
  const auto j = nlohmann::json::parse(in);
  CHECK(j["kind"] == "identify");
  CHECK(j["identified_from_rpm"] == nlohmann::json({400.0, 600.0, 800.0}));
  CHECK(j["held_out_rpm"] == nlohmann::json({1000.0}));
  REQUIRE(j["parameters"].size() == 2);
  for (const auto& p : j["parameters"]) {
    INFO(p.dump());
    const double truth = p["name"] == "te_h1_um" ? 2.5 : 1.0;
    // The truth inside the 99 % interval.
    CHECK(p["ci_low"].get<double>() <= truth);
    CHECK(truth <= p["ci_high"].get<double>());
    if (p["name"] == "te_h1_um") {
      CHECK(p["identifiable"] == true);
      CHECK(std::abs(p["estimate"].get<double>() - truth) < 0.3);
    } else {
      // Isolators tuned far below the mesh frequencies: the box moves as a free mass there,
      // and no feature sees their stiffness.
      CHECK(p["identifiable"] == false);
      CHECK(p["verdict"].get<std::string>().find("not identified") != std::string::npos);
    }
  }
  // The held-out speed is predicted, never fitted, and lands near the measurement.
  REQUIRE(j["held_out"].size() == 4);
  for (const auto& h : j["held_out"]) {
    CHECK(h["condition"] == "rpm1000");
    CHECK(h["kind"] == "predicted");
    CHECK(h["ratio"].get<double>() > 0.7);
    CHECK(h["ratio"].get<double>() < 1.4);
  }
  for (const auto& f : j["features"]) CHECK(f["condition"] != "rpm1000");
  // The identified scene carries the estimate and keeps the unidentified value.
  std::ifstream s(scene_out);
  const std::string text((std::istreambuf_iterator<char>(s)), std::istreambuf_iterator<char>());
  CHECK(text.find("# te_h1_um = ") != std::string::npos);
  CHECK(text.find("isolator_stiffness_scale is not identified") != std::string::npos);
  const auto info = run_process({cli_path().string(), "simulate", scene_out, "--duration", "0.2",
                                 "-o", (dir / "check.h5").string()});
  CHECK(info.exit_code == 0);
}

TEST_CASE("identify refuses a damper recording, an unknown name and a speed it has not got",
          "[cli]") {
  TempDir dir;
  // One trial at one speed, logged as a particle-damper run.
  const auto campaign = record_campaign(dir, {600}, "", true, 1);
  const auto result = (dir / "result.json").string();
  auto args = identify_args(campaign, result);
  args.insert(args.end(), {"--fit", "te_h1_um"});
  auto r = run_process(args);
  CHECK(r.exit_code == 5);
  CHECK(r.err.find("particle-damper recording") != std::string::npos);
  CHECK(r.err.find(".h5") != std::string::npos);

  TempDir dir2;
  const auto base = record_campaign(dir2, {600}, "", false, 1);
  args = identify_args(base, result);
  args.insert(args.end(), {"--fit", "stiffness"});
  r = run_process(args);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("--fit stiffness: not an unknown of the scene") != std::string::npos);
  CHECK(r.err.find("te_h1_um") != std::string::npos);
  args = identify_args(base, result);
  args.insert(args.end(), {"--fit", "te_h1_um", "--hold-out", "900"});
  r = run_process(args);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("--hold-out 900: no recording at that speed (the campaign has 600 rpm)") !=
        std::string::npos);
}

TEST_CASE("validate --scene --measured: a lab's campaign against the model, condition by "
          "condition",
          "[cli]") {
  TempDir dir;
  // Recorded with a first transmission-error harmonic of 2.5 um; the scene says 4 um.
  const auto campaign =
      record_campaign(dir, {400, 800}, "&set=errors.te_amplitudes_um[0]=2.5", false, 2);
  const auto out = (dir / "val.json").string();
  std::vector<std::string> args = {cli_path().string(), "validate", "--scene", chung(),
                                   "--measured", campaign, "-o", out};
  args.insert(args.end(), kProfile.begin(), kProfile.end());
  const auto r = run_process(args);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("measured") != std::string::npos);
  CHECK(r.out.find("eq_800.gmf.h1.band_rms.radial") != std::string::npos);
  std::ifstream in(out);
  const auto j = nlohmann::json::parse(in);
  CHECK(j["reference"] == "measured");
  REQUIRE(j["rows"].size() == 8);  // 2 conditions x 4 metrics
  for (const auto& row : j["rows"]) {
    CHECK(row["kind"] == "predicted");
    if (row["id"] == "eq_800.gmf.h1.band_rms.radial") {
      // The model's 4 um against the bench's 2.5 um shows in the first mesh harmonic.
      CHECK(row["ratio"].get<double>() > 1.2);
    }
  }
  // Neither a file nor a scene and campaign: a usage error naming both ways.
  const auto bad = run_process({cli_path().string(), "validate", "--scene", chung()});
  CHECK(bad.exit_code == 3);
  CHECK(bad.err.find("--measured campaign.json") != std::string::npos);
}
