// damprig calibrate end to end on the analytic rig: synthetic twin -> calibration ->
// RESULT.json with the fields the HTML report reads -> calibrated scene; resume after a stop.
#include <algorithm>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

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

// The committed pendulum-level rig scene as text that works from any folder: its relative
// paths made absolute.
std::string pendulum_scene_copy() {
  std::string text = read_text(source_dir() / "configs/calibrated/chung_pendulum.toml");
  const std::string configs = (source_dir() / "configs").string() + "/";
  for (std::size_t at = text.find("\"../"); at != std::string::npos; at = text.find("\"../", at))
    text.replace(at, 4, "\"" + configs);
  return text;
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
  // The spread check belongs to a two-level fit; the synthetic rig fits at one level.
  const auto measured = (dir / "m.json").string();
  r = run_process({cli_path().string(), "calibrate", "--scene", scene(), "--emit-measured",
                   "restitution_pw=0.6,friction_pw=0.35", "--trials", "3", "-o", measured});
  REQUIRE(r.exit_code == 0);
  r = run_process({cli_path().string(), "calibrate", "--scene", scene(), "--measured", measured,
                   "--verify-spread", "2", "-o", (dir / "r.json").string()});
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("--verify-spread") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "r.json"));
}

TEST_CASE(
    "calibrate with two levels: runs per level, regimes, ranking, and a SIGKILL loses nothing",
    "[cli][io][slow]") {
  TempDir dir;
  // The analytic rig with 40 ms per run, so that a kill lands mid-search.
  auto text = read_text(scene());
  text.replace(text.find("cost_s = 0.0"), 12, "cost_s = 0.04");
  const auto slow_scene = (dir / "slow_rig.toml").string();
  std::ofstream(slow_scene) << text;
  const auto measured = (dir / "measured.json").string();
  REQUIRE(run_process({cli_path().string(), "calibrate", "--scene", slow_scene, "--emit-measured",
                       "restitution_pw=0.62,friction_pw=0.34", "-o", measured})
              .exit_code == 0);
  const std::vector<std::string> common{cli_path().string(),
                                        "calibrate",
                                        "--scene",
                                        slow_scene,
                                        "--measured",
                                        measured,
                                        "--low-level",
                                        "synthetic_friction_only",
                                        "--evaluations",
                                        "40",
                                        "--high-evaluations",
                                        "10",
                                        "--threads",
                                        "2"};
  auto with = [&](std::vector<std::string> extra) {
    auto argv = common;
    argv.insert(argv.end(), extra.begin(), extra.end());
    return run_process(argv);
  };
  const auto whole = (dir / "whole.json").string();
  auto r = with({"-o", whole, "--scene-out", (dir / "whole.toml").string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("level synthetic_friction_only") != std::string::npos);
  CHECK(r.out.find("identified from") != std::string::npos);
  CHECK(r.out.find("features that carried the fit") != std::string::npos);
  CHECK(r.out.find("the model fits the measurement") != std::string::npos);
  const auto jw = read_json(whole);
  REQUIRE(jw["levels"].size() == 2);
  CHECK(jw["levels"][0]["level"] == "synthetic_friction_only");
  CHECK(jw["levels"][1]["level"] == "synthetic");
  CHECK(jw["levels"][1]["runs"].get<int>() >= 6);
  CHECK(jw["emulators"][0].contains("rho"));

  // Killed with SIGKILL after about a second: every run in the log is reused, none redone.
  const auto killed = (dir / "killed.json").string();
  std::string cmd = "exec timeout -s KILL 1.0";
  for (const auto& a : common) cmd += " '" + a + "'";
  cmd += " -o '" + killed + "' --scene-out '" + (dir / "killed.toml").string() + "'";
  r = run_process({"bash", "-c", cmd});
  CHECK(r.exit_code == 137);
  int logged = 0;
  {
    std::ifstream log(killed + ".evaluations.jsonl");
    std::string line;
    while (std::getline(log, line)) logged += line.find("\"evaluation\"") != std::string::npos;
  }
  CHECK(logged > 0);
  r = with({"-o", killed, "--scene-out", (dir / "killed.toml").string(), "--resume"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto jk = read_json(killed);
  CHECK(jk["evaluations"]["reused"].get<int>() == logged);
  CHECK(jk["evaluations"]["total"] == jw["evaluations"]["total"]);
  CHECK(jk["parameters"] == jw["parameters"]);
}

TEST_CASE("calibrate refuses restitution at a level that cannot see it", "[cli]") {
  TempDir dir;
  auto r = run_process({cli_path().string(), "calibrate", "--scene", scene(), "--level",
                        "synthetic_friction_only", "--measured", "x.json", "-o",
                        (dir / "r.json").string()});
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("cannot see restitution_pw") != std::string::npos);
  // The rig scene: the pendulum level has no impacts; the selector's reason is quoted.
  r = run_process({cli_path().string(), "calibrate", "--scene",
                   (source_dir() / "configs/calibrated/chung_pendulum.toml").string(), "--level",
                   "pendulum", "--fit", "restitution_pw", "--measured", "x.json", "-o",
                   (dir / "r.json").string()});
  INFO(r.err);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("level pendulum cannot see restitution_pw") != std::string::npos);
  CHECK(r.err.find("must depend on restitution (calibration): dem3d") != std::string::npos);
  CHECK(r.err.find("--low-level pendulum --level dem2d") != std::string::npos);
}

TEST_CASE("calibrate --propose ranks candidate speeds for the next campaign", "[cli][io]") {
  TempDir dir;
  const auto measured = (dir / "m.json").string();
  REQUIRE(run_process({cli_path().string(), "calibrate", "--scene", scene(), "--emit-measured",
                       "restitution_pw=0.6,friction_pw=0.35", "-o", measured})
              .exit_code == 0);
  const auto result = (dir / "r.json").string();
  auto r = run_process({cli_path().string(), "-q", "calibrate", "--scene", scene(), "--measured",
                        measured, "--evaluations", "40", "-o", result, "--scene-out",
                        (dir / "s.toml").string()});
  REQUIRE(r.exit_code == 0);
  const auto out = (dir / "p.json").string();
  r = run_process({cli_path().string(), "calibrate", "--scene", scene(), "--propose", result,
                   "--candidate-rpm", "300,900", "-o", out});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("what to record next") != std::string::npos);
  const auto j = read_json(out);
  CHECK(j["format"] == "damprig-proposals");
  REQUIRE(j["proposals"].size() == 2);
  for (const auto& p : j["proposals"]) {
    CHECK(p["shrinkage"].contains("restitution_pw"));
    CHECK(p["mean_shrinkage"].get<double>() >= 0.0);
  }
  CHECK(j["proposals"][0]["mean_shrinkage"].get<double>() >=
        j["proposals"][1]["mean_shrinkage"].get<double>());
  r = run_process({cli_path().string(), "calibrate", "--scene", scene(), "--propose", result, "-o",
                   (dir / "p2.json").string()});
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("--candidate-rpm") != std::string::npos);
}

TEST_CASE("calibrate takes the scene's cheap level under a DEM level, or none", "[cli]") {
  TempDir dir;
  const auto reduced = (source_dir() / "configs/calibrated/chung_reduced.toml").string();
  const std::string text = read_text(reduced);
  REQUIRE(text.find("cheap_level = \"dem2d\"") != std::string::npos);
  // A bad cheap level names the file, the key and the levels there are; a cheap_set without
  // a cheap level names its key.
  auto write_scene = [&](const std::string& name, const std::string& from, const std::string& to) {
    std::string t = text;
    const auto at = t.find(from);
    REQUIRE(at != std::string::npos);
    t.replace(at, from.size(), to);
    std::ofstream(dir / name) << t;
    return (dir / name).string();
  };
  const auto bad = write_scene("bad.toml", "cheap_level = \"dem2d\"", "cheap_level = \"dem4d\"");
  auto r = run_process({cli_path().string(), "calibrate", "--scene", bad, "--fit",
                        "restitution_pw,friction_pw", "--measured", "x.json", "-o",
                        (dir / "r.json").string()});
  INFO(r.err);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("bad.toml: calibration.cheap_level = \"dem4d\": must be one of") !=
        std::string::npos);
  const auto orphan = write_scene("orphan.toml", "cheap_level = \"dem2d\"", "");
  r = run_process({cli_path().string(), "calibrate", "--scene", orphan, "--fit", "friction_pw",
                   "--measured", "x.json", "-o", (dir / "r.json").string()});
  INFO(r.err);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("cheap_set") != std::string::npos);
  // The committed scene: two levels by default at dem2d (said before any run; the missing
  // measurement then stops it), one level with --low-level none.
  r = run_process({cli_path().string(), "calibrate", "--scene", reduced, "--fit",
                   "restitution_pw,friction_pw", "--level", "dem2d", "--measured",
                   (dir / "x.json").string(), "-o", (dir / "r.json").string()});
  INFO(r.err);
  CHECK(r.exit_code == 4);
  CHECK(r.err.find("two levels: the scene's cheap level dem2d "
                   "(dem:damper.time_step.steps_per_contact=10) under dem2d") != std::string::npos);
  r = run_process({cli_path().string(), "calibrate", "--scene", reduced, "--fit",
                   "restitution_pw,friction_pw", "--level", "dem2d", "--low-level", "none",
                   "--measured", (dir / "x.json").string(), "-o", (dir / "r.json").string()});
  INFO(r.err);
  CHECK(r.exit_code == 4);
  CHECK(r.err.find("two levels") == std::string::npos);
  r = run_process({cli_path().string(), "calibrate", "--scene", reduced, "--fit", "friction_pw",
                   "--low-level", "none", "--low-set", "dem:damper.time_step.steps_per_contact=10",
                   "--measured", (dir / "x.json").string(), "-o", (dir / "r.json").string()});
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("--low-level none") != std::string::npos);
}

TEST_CASE("calibrate runs the bench's speed and load scatter when the scene states it", "[cli]") {
  TempDir dir;
  // Raw features, so that the scatter is not divided out by the baseline that shares its draw.
  std::string text = pendulum_scene_copy();
  const std::string ratio = "ratio_to_baseline = true";
  REQUIRE(text.find(ratio) != std::string::npos);
  auto emit = [&](const std::string& name, const std::string& keys, bool ratios = false) {
    std::string t = text;
    t.replace(t.find(ratio), ratio.size(),
              std::string("ratio_to_baseline = ") + (ratios ? "true\n" : "false\n") + keys);
    std::ofstream(dir / (name + ".toml")) << t;
    const auto out = dir / (name + ".json");
    const auto r = run_process({cli_path().string(), "-q", "calibrate", "--scene",
                                (dir / (name + ".toml")).string(), "--level", "pendulum", "--fit",
                                "friction_pw", "--emit-measured", "friction_pw=0.3", "--trials",
                                "3", "-o", out.string()});
    return std::make_pair(r, out);
  };
  auto radial = [](const std::filesystem::path& p) {
    std::vector<std::vector<double>> v;
    const auto j = read_json(p);
    for (const auto& f : j["features"]) {
      if (f["name"].get<std::string>().find("radial_rms") != std::string::npos)
        v.push_back(f["trials"].get<std::vector<double>>());
    }
    return v;
  };
  const auto [r0, nominal] = emit("nominal", "");
  INFO(r0.err);
  REQUIRE(r0.exit_code == 0);
  const auto [rz, zero] = emit("zero", "speed_scatter = 0.0\nload_scatter = 0.0");
  REQUIRE(rz.exit_code == 0);
  const auto [rs, scattered] = emit("scattered", "speed_scatter = 0.05\nload_scatter = 0.1");
  INFO(rs.err);
  REQUIRE(rs.exit_code == 0);
  const auto a = radial(nominal), b = radial(zero), c = radial(scattered);
  REQUIRE(a.size() == 2);  // 400 and 600 rpm
  CHECK(a == b);           // no scatter stated: the nominal operating point, as before
  auto spread = [](const std::vector<double>& x) {
    return *std::max_element(x.begin(), x.end()) - *std::min_element(x.begin(), x.end());
  };
  for (std::size_t k = 0; k < a.size(); ++k) {
    // Each run at its own speed and load: the housing RMS spreads far beyond the sensor
    // noise and bead packing that alone spread the nominal runs.
    CHECK(a[k] != c[k]);
    CHECK(spread(c[k]) > 3.0 * spread(a[k]));
  }
  // The baseline shares each run's draw, as a trial shares it with its control: the ratios
  // scatter far less than the raw values.
  const auto [rr, ratio_out] = emit("ratios", "speed_scatter = 0.05\nload_scatter = 0.1", true);
  INFO(rr.err);
  REQUIRE(rr.exit_code == 0);
  const auto q = radial(ratio_out);
  REQUIRE(q.size() == 2);
  for (std::size_t k = 0; k < q.size(); ++k) {
    const double raw_rel = spread(c[k]) / c[k][0], ratio_rel = spread(q[k]) / q[k][0];
    CHECK(ratio_rel < 0.1 * raw_rel);
  }
  const auto [rb, bad_out] = emit("bad", "speed_scatter = 0.2");
  CHECK(rb.exit_code == 3);
  CHECK(rb.err.find("bad.toml") != std::string::npos);
  CHECK(rb.err.find("calibration.speed_scatter = 0.2: must be in [0, 0.05]") != std::string::npos);
  (void)bad_out;
}

TEST_CASE("calibrate resumes a rig's log only for the same scene and model files", "[cli][io]") {
  TempDir dir;
  std::string text = pendulum_scene_copy();
  const auto scene = (dir / "scene.toml").string();
  std::ofstream(scene) << text;
  const auto measured = (dir / "m.json").string(), result = (dir / "r.json").string();
  auto r = run_process({cli_path().string(), "-q", "calibrate", "--scene", scene, "--level",
                        "pendulum", "--fit", "friction_pw", "--emit-measured", "friction_pw=0.3",
                        "--trials", "2", "-o", measured});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const std::vector<std::string> fit = {cli_path().string(),
                                        "calibrate",
                                        "--scene",
                                        scene,
                                        "--level",
                                        "pendulum",
                                        "--fit",
                                        "friction_pw",
                                        "--measured",
                                        measured,
                                        "--evaluations",
                                        "4",
                                        "--initial-points",
                                        "4",
                                        "--scene-out",
                                        (dir / "cal.toml").string(),
                                        "-o",
                                        result};
  r = run_process(fit);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  auto resume = fit;
  resume.push_back("--resume");
  r = run_process(resume);
  INFO(r.out);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("4 reused") != std::string::npos);
  // The digest is of the files' contents: the same scene named relative to another working
  // folder resumes.
  std::string from_dir = "cd '" + dir.path().string() + "' && '" + cli_path().string() + "'";
  for (std::size_t k = 1; k < resume.size(); ++k)
    from_dir += " '" + (resume[k] == scene ? std::string("scene.toml") : resume[k]) + "'";
  r = run_process({"/bin/sh", "-c", from_dir});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("4 reused") != std::string::npos);
  // Another level on the same files is another model.
  auto other_level = resume;
  REQUIRE(resume[4] == "--level");
  other_level[5] = "dem2d";
  r = run_process(other_level);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("the scene and model files differ") != std::string::npos);
  // An edited damper file that the scene names.
  const std::string damper_key =
      "damper = \"" + (source_dir() / "configs").string() + "/dampers/chung_pair.toml\"";
  REQUIRE(text.find(damper_key) != std::string::npos);
  std::string damper = read_text(source_dir() / "configs/dampers/chung_pair.toml");
  const std::string rolling = "rolling_friction = 0.0";
  REQUIRE(damper.find(rolling) != std::string::npos);
  damper.replace(damper.find(rolling), rolling.size(), "rolling_friction = 0.001");
  std::ofstream(dir / "damper.toml") << damper;
  std::string edited = text;
  edited.replace(edited.find(damper_key), damper_key.size(),
                 "damper = \"" + (dir / "damper.toml").string() + "\"");
  std::ofstream(scene) << edited;
  r = run_process(resume);
  INFO(r.err);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("the scene and model files differ") != std::string::npos);
  // The same arguments on an edited scene: its runs would be another model's.
  const std::string from = "duration_s = 0.6";
  REQUIRE(text.find(from) != std::string::npos);
  text.replace(text.find(from), from.size(), "duration_s = 0.5");
  std::ofstream(scene) << text;
  r = run_process(resume);
  INFO(r.err);
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("the scene and model files differ") != std::string::npos);
}
