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
