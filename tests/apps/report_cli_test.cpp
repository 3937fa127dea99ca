#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

namespace {
using damprig::test::slurp;
}  // namespace

TEST_CASE("cli report: a campaign folder to one self-contained page", "[cli][io]") {
  TempDir dir("report-cli");
  const auto rec = dir / "campaign";
  std::filesystem::create_directories(rec);
  for (int t = 1; t <= 3; ++t) {
    const auto g =
        run_process({cli_path().string(), "--quiet", "generate", "-o",
                     (rec / ("em_" + std::to_string(t) + ".h5")).string(), "--duration", "12",
                     "--rpm", "600", "--teeth", "31", "--damper", "equivalent_mass", "--trial",
                     std::to_string(t), "--seed", std::to_string(t), "--condition", "em600"});
    REQUIRE(g.exit_code == 0);
  }
  const auto out = dir / "r.html";
  const auto r =
      run_process({cli_path().string(), "--json", "report", rec.string(), "-o", out.string(),
                   "--set", "trials.expected=3", "--calibration",
                   (source_dir() / "tests/report/data/calibration_result.json").string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["report"] == out.string());
  CHECK(j["recordings"] == 3);
  CHECK(j["conditions"] == 1);
  CHECK(j["plots"] == 6 + 2);  // one condition's six charts, landscape and features
  CHECK(j["png"].empty());
  const auto html = slurp(out);
  CHECK(j["bytes"] == html.size());
  CHECK(html.find("<!DOCTYPE html>") == 0);
  CHECK(html.find("damprig-data") != std::string::npos);
  // No leftovers of the atomic write.
  CHECK_FALSE(std::filesystem::exists(dir / ".r.html.partial"));
  // The profile as changed by --set: its source names the change, and its prose description
  // (the file's "middle 10 s of 20 s") is marked as no longer the whole truth.
  CHECK(html.find("builtin:chung2023 with --set trials.expected=3") != std::string::npos);
  CHECK(html.find("changed by --set trials.expected=3") != std::string::npos);
  // Each recording says where its mesh orders were read: the generator runs at exactly 600 rpm,
  // found from the mesh lines within a bin of the nominal speed.
  const auto speed = html.find("data-field=\"speed\">600 ");
  REQUIRE(speed != std::string::npos);
  CHECK(html.find("(mesh lines, ", speed) < html.find("</td>", speed));

  // Overlays name recordings by path, file name or stem, one list per --overlay (positional
  // inputs may follow it); a name that is not an input is a usage error before any analysis.
  const auto ov = run_process({cli_path().string(), "--json", "report", "--overlay", "em_1,em_3.h5",
                               rec.string(), "--set", "trials.expected=3", "--overlay-channel",
                               "x", "-o", (dir / "ov.html").string()});
  INFO(ov.err);
  REQUIRE(ov.exit_code == 0);
  CHECK(nlohmann::json::parse(ov.out)["plots"] == 6 + 3);
  CHECK(slurp(dir / "ov.html").find("Amplitude spectrum: em_1.h5 vs em_3.h5") !=
        std::string::npos);
  const auto unknown = run_process({cli_path().string(), "report", rec.string(), "--overlay",
                                    "em_1,em_9", "-o", (dir / "ov2.html").string()});
  CHECK(unknown.exit_code == 2);
  CHECK(unknown.err.find("'em_9' is none of the report's recordings") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "ov2.html"));

  // Exit codes: usage, missing file, malformed calibration, bad profile key.
  CHECK(run_process({cli_path().string(), "report", rec.string()}).exit_code == 2);
  CHECK(run_process({cli_path().string(), "report", (dir / "none.h5").string(), "-o", out.string(),
                     "--force"})
            .exit_code == 4);
  {
    std::ofstream bad(dir / "bad.json");
    bad << R"({"parameters": []})";
  }
  const auto c = run_process({cli_path().string(), "report", "--calibration",
                              (dir / "bad.json").string(), "-o", out.string(), "--force"});
  CHECK(c.exit_code == 5);
  CHECK(c.err.find("needs at least one parameter") != std::string::npos);
  CHECK(run_process({cli_path().string(), "report", rec.string(), "--set", "segment.nope=1", "-o",
                     out.string(), "--force"})
            .exit_code == 3);
  // A record shorter than the profile's 10 s segment is refused as data, like analyze does.
  REQUIRE(run_process({cli_path().string(), "--quiet", "generate", "-o",
                       (dir / "short.h5").string(), "--duration", "2"})
              .exit_code == 0);
  CHECK(run_process({cli_path().string(), "report", (dir / "short.h5").string(), "-o", out.string(),
                     "--force"})
            .exit_code == 5);
}
