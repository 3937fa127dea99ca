#include <fstream>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

namespace {
std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
// Built with += : GCC 12 warns falsely (-Wrestrict) on "literal" + std::string.
std::string name(const char* prefix, int t) {
  std::string s(prefix);
  s += std::to_string(t);
  s += ".h5";
  return s;
}
void generate(const std::filesystem::path& out, double duration, const std::string& damper,
              double mesh_amplitude, int seed, int trial) {
  auto r = run_process({cli_path().string(), "-q", "generate", "-o", out.string(), "--duration",
                        std::to_string(duration), "--rpm", "600", "--teeth", "31", "--damper",
                        damper, "--mesh-amplitude", std::to_string(mesh_amplitude), "--seed",
                        std::to_string(seed), "--trial", std::to_string(trial)});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
}
}  // namespace

TEST_CASE("cli analyze: five trials against an equivalent-mass baseline", "[cli][io]") {
  TempDir dir("damprig-analyze");
  std::vector<std::string> args = {cli_path().string(), "analyze"};
  std::vector<std::string> base;
  for (int t = 1; t <= 5; ++t) {
    generate(dir / name("p", t), 20, "particles", 1.0, 10 + t, t);
    generate(dir / name("eq", t), 20, "equivalent_mass", 2.0, 20 + t, t);
    args.push_back((dir / name("p", t)).string());
    base.push_back((dir / name("eq", t)).string());
  }
  args.push_back("--baseline");
  args.insert(args.end(), base.begin(), base.end());
  args.insert(args.end(),
              {"--json", (dir / "out.json").string(), "--csv", (dir / "out.csv").string()});
  auto r = run_process(args);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("radial rms") != std::string::npos);  // the terminal table

  const auto j = nlohmann::json::parse(slurp(dir / "out.json"));
  CHECK(j["schema"] == "damprig.analysis/1");
  REQUIRE(j["recordings"].size() == 10);
  const auto& r0 = j["recordings"][0];
  CHECK(r0["sample_rate_hz"] == 5120.0);
  CHECK(r0["segment_s"][0] == 5.0);
  CHECK(r0["segment_s"][1] == 15.0);
  CHECK(r0["gmf_hz"] == 310.0);
  CHECK(r0["channels"]["x"]["rms"].get<double>() > 0);
  CHECK(r0["velocity_rms_mm_s"]["z"].get<double>() > 0);
  CHECK(r0["gmf_harmonics"][0]["order"] == 1);
  CHECK(r0["gmf_harmonics"][0]["freq_hz"] == 310.0);
  REQUIRE(j["conditions"].size() == 2);
  const auto& c =
      j["conditions"][0]["is_baseline"] == false ? j["conditions"][0] : j["conditions"][1];
  CHECK(c["n_trials"] == 5);
  const auto& m = c["metrics"]["gmf.h1.amplitude.radial"];
  // The generator's mesh tone is halved against the baseline: 50 % reduction of its amplitude,
  // to the noise's effect on the nearest-bin reading (observed < 0.1 %).
  CHECK(m["reduction_percent"].get<double>() == Approx(50.0).margin(1.0));
  CHECK(m["trimmed"] == true);
  CHECK(slurp(dir / "out.csv").find("condition,") != std::string::npos);

  // The shipped profile file gives the same numbers as the built-in default.
  auto f = run_process({cli_path().string(), "--json", "analyze", base[0], "--profile",
                        (source_dir() / "configs/analysis/chung2023.toml").string()});
  auto d = run_process({cli_path().string(), "--json", "analyze", base[0]});
  REQUIRE(f.exit_code == 0);
  REQUIRE(d.exit_code == 0);
  const auto jf = nlohmann::json::parse(f.out), jd = nlohmann::json::parse(d.out);
  CHECK(jf["recordings"][0]["radial_rms"] == jd["recordings"][0]["radial_rms"]);
  CHECK(jf["recordings"][0]["filters"] == jd["recordings"][0]["filters"]);
}

TEST_CASE("cli analyze: exit codes for bad data and bad profiles", "[cli][io]") {
  TempDir dir("damprig-analyze-bad");
  generate(dir / "short.h5", 5, "particles", 1.0, 1, 1);
  auto r = run_process({cli_path().string(), "analyze", (dir / "short.h5").string()});
  CHECK(r.exit_code == 5);  // DataError: shorter than the 10 s segment
  CHECK(r.err.find("shorter") != std::string::npos);
  generate(dir / "ok.h5", 20, "particles", 1.0, 1, 1);
  auto bad = run_process(
      {cli_path().string(), "analyze", (dir / "ok.h5").string(), "--set", "welch.npersegg=4096"});
  CHECK(bad.exit_code == 3);  // ConfigError with the misspelt key
  CHECK(bad.err.find("npersegg") != std::string::npos);
  auto missing = run_process({cli_path().string(), "analyze", (dir / "nope.h5").string()});
  CHECK(missing.exit_code == 2);  // CLI11 rejects a missing file at parse time
}
