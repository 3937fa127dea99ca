#include <filesystem>
#include <fstream>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

namespace {
// Two short baseline rows on the Chung scene: seconds of CPU.
std::filesystem::path validation_file(const TempDir& dir) {
  const auto p = dir / "v.toml";
  std::ofstream f(p);
  f << "[validation]\nname = \"cli\"\nscene = \""
    << (source_dir() / "configs" / "scenes" / "chung2023.toml").string() << "\"\n"
    << R"(duration_s = 0.3
profile_set = ["segment.duration_s=0.25", "welch.nperseg=1024", "welch.noverlap=512"]

[[rows]]
id = "a"
unit = "m/s^2"
paper = 2.0
source = "section 1"
condition = { rpm = 600, set = ["damper.kind=\"equivalent_mass\""] }

[[rows]]
id = "b"
unit = "m/s^2"
paper = 4.0
source = "section 2"
condition = { rpm = 800, set = ["damper.kind=\"equivalent_mass\""] }
)";
  return p;
}
}  // namespace

TEST_CASE("cli validate: the table, JSON on stdout and in a file", "[cli]") {
  TempDir dir("validate");
  const auto file = validation_file(dir);
  auto r = run_process({cli_path().string(), "validate", file.string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("paper") != std::string::npos);
  CHECK(r.out.find("predicted") != std::string::npos);
  CHECK(r.out.find("identified from: no row") != std::string::npos);

  auto j = run_process({cli_path().string(), "--json", "validate", file.string(), "--rows", "b"});
  INFO(j.err);
  REQUIRE(j.exit_code == 0);
  const auto doc = nlohmann::json::parse(j.out);
  REQUIRE(doc["rows"].size() == 1);
  CHECK(doc["rows"][0]["id"] == "b");
  CHECK(doc["rows"][0]["kind"] == "predicted");
  CHECK(doc["rows"][0]["source"] == "section 2");
  const double model = doc["rows"][0]["model"].get<double>();
  CHECK(doc["rows"][0]["ratio"].get<double>() == Approx(model / 4.0).epsilon(1e-15));

  const auto out = dir / "val.json";
  auto o = run_process({cli_path().string(), "-q", "validate", file.string(), "-o", out.string()});
  INFO(o.err);
  REQUIRE(o.exit_code == 0);
  const auto saved = nlohmann::json::parse(slurp(out));
  CHECK(saved["rows"].size() == 2);
  CHECK(saved["identified_from"].empty());
}

TEST_CASE("cli validate: bad outputs and rows are refused before anything runs", "[cli]") {
  TempDir dir("validate");
  const auto file = validation_file(dir);
  const std::string before = slurp(file);
  auto same = run_process({cli_path().string(), "validate", file.string(), "-o", file.string()});
  CHECK(same.exit_code == 3);  // .toml is not the result's format: refused first
  auto in = run_process({cli_path().string(), "validate", file.string(), "-o",
                         (dir / "v.json").string()});
  REQUIRE(in.exit_code == 0);
  auto again = run_process({cli_path().string(), "validate", file.string(), "-o",
                            (dir / "v.json").string()});
  CHECK(again.exit_code == 4);  // exists: needs --force
  CHECK(again.err.find("--force") != std::string::npos);
  auto csv = run_process({cli_path().string(), "validate", file.string(), "-o",
                          (dir / "v.csv").string()});
  CHECK(csv.exit_code == 3);
  CHECK(csv.err.find("JSON (.json)") != std::string::npos);
  auto row = run_process({cli_path().string(), "validate", file.string(), "--rows", "zz"});
  CHECK(row.exit_code == 3);
  CHECK(row.err.find("no row 'zz'") != std::string::npos);
  CHECK(slurp(file) == before);
}

TEST_CASE("cli validate: a lab's campaign, its model runs written and overlaid in the report",
          "[cli]") {
  TempDir dir;
  const auto chung = (source_dir() / "configs" / "scenes" / "chung2023.toml").string();
  const auto toml = (dir / "campaign.toml").string();
  {
    std::ofstream f(toml);
    f << "name = \"lab\"\nsource = \"rig://" << chung
      << "?rpm={rpm}&trial={trial}&seed={trial}\"\ntrials = 2\ntrial_duration_s = 1\n"
      << "[rig]\nid = \"sim\"\npinion_teeth = 31\ngear_teeth = 37\nrpm_shaft = \"input\"\n"
      << "[[conditions]]\nid = \"eq_600\"\nrpm = 600\nbaseline = true\n"
      << "[conditions.damper]\nkind = \"equivalent_mass\"\nmaterial = \"steel\"\n"
      << "bead_diameter_m = 0.003\nfill_ratio = 0.36\nholes = 6\n";
  }
  const auto rec = dir / "rec";
  auto r = run_process({cli_path().string(), "--quiet", "record", "--campaign", toml, "-o",
                        rec.string(), "--unattended"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto campaign = (rec / "campaign.json").string();
  const auto runs = dir / "runs";
  const std::vector<std::string> profile = {"--profile-set", "segment.duration_s=0.5",
                                            "--profile-set", "welch.nperseg=1024",
                                            "--profile-set", "welch.noverlap=512",
                                            "--profile-set", "envelope.enabled=false"};
  std::vector<std::string> args = {cli_path().string(), "validate", "--scene", chung,
                                   "--measured", campaign, "--duration", "1", "--runs",
                                   runs.string(), "-o", (dir / "v.json").string()};
  args.insert(args.end(), profile.begin(), profile.end());
  r = run_process(args);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto model_run = runs / "eq_600_model.h5";
  REQUIRE(std::filesystem::exists(model_run));
  const auto j = nlohmann::json::parse(slurp(dir / "v.json"));
  CHECK(j["conditions"][0]["label"] == "eq_600");
  CHECK(j["conditions"][0]["run_file"] == model_run.string());
  // The report command it prints lays the model run over the first measured trial.
  CHECK(r.out.find("damprig report " + campaign + " " + runs.string()) != std::string::npos);
  const auto at = r.out.find("--overlay ");
  REQUIRE(at != std::string::npos);
  const std::string overlay = r.out.substr(at + 10, r.out.find('\n', at) - at - 10);
  CHECK(overlay.find(",eq_600_model") != std::string::npos);
  // The model run is a recording of its own condition, beside the measured one.
  const auto info = run_process({cli_path().string(), "--json", "info", model_run.string()});
  REQUIRE(info.exit_code == 0);
  CHECK(nlohmann::json::parse(info.out)["meta"]["condition_id"] == "eq_600_model");
  std::vector<std::string> rep = {cli_path().string(), "-q", "report", campaign, runs.string(),
                                  "-o", (dir / "r.html").string(), "--overlay", overlay,
                                  "--set", "segment.duration_s=0.5", "--set",
                                  "welch.nperseg=1024", "--set", "welch.noverlap=512", "--set",
                                  "envelope.enabled=false"};
  r = run_process(rep);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const std::string html = slurp(dir / "r.html");
  CHECK(html.find("eq_600_model") != std::string::npos);
  CHECK(html.find("ov0-amplitude") != std::string::npos);
  CHECK(html.find("another frequency grid") == std::string::npos);  // both lines drawn
}
