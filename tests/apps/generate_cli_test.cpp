#include <cmath>
#include <filesystem>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

TEST_CASE("cli: generate writes every format with metadata and the expected RMS", "[cli][io]") {
  TempDir dir;
  for (const char* ext : {"h5", "wav", "flac", "csv"}) {
    INFO(ext);
    const auto out = (dir / (std::string("g.") + ext)).string();
    auto r = run_process({cli_path().string(), "--json", "generate", "-o", out, "--duration", "2",
                          "--rpm", "1200", "--teeth", "25", "--noise", "0.1", "--seed", "5",
                          "--rig", "rig-7", "--trial", "4"});
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const auto g = nlohmann::json::parse(r.out);
    CHECK(g["n_frames"] == 10240);
    CHECK(g["mesh_frequency_hz"] == 500.0);
    auto i = run_process({cli_path().string(), "--json", "info", out});
    INFO(i.err);
    REQUIRE(i.exit_code == 0);
    const auto j = nlohmann::json::parse(i.out);
    CHECK(j["n_frames"] == 10240);
    CHECK(j["sample_rate_hz"] == 5120.0);
    CHECK(j["meta"]["rig_id"] == "rig-7");
    CHECK(j["meta"]["trial"] == 4);
    CHECK(j["meta"]["operating_point"]["rpm"] == 1200.0);
    CHECK(j["meta"]["gears"]["pinion_teeth"] == 25);
    CHECK(j["meta"]["source"] == "siggen://");
    for (int c = 0; c < 3; ++c) {
      // 10240 noise samples of RMS 0.1 move the total RMS by ~1e-3 relative; PCM24 adds
      // far less. Lines fall on whole cycles over 2 s, so the tone part is exact.
      CHECK(j["channel_summary"][c]["rms"].get<double>() ==
            Approx(g["expected_rms_m_per_s2"][c].get<double>()).epsilon(0.01));
      CHECK(j["channel_summary"][c]["nan_count"] == 0);
    }
  }
  // The same seed gives the same samples in every format.
  auto a = run_process({cli_path().string(), "--json", "info", (dir / "g.h5").string()});
  auto b = run_process({cli_path().string(), "--json", "info", (dir / "g.csv").string()});
  CHECK(nlohmann::json::parse(a.out)["channel_summary"][0]["max"] ==
        nlohmann::json::parse(b.out)["channel_summary"][0]["max"]);
}

TEST_CASE("cli: generate rejects bad options with usage/config exit codes", "[cli]") {
  TempDir dir;
  auto r = run_process(
      {cli_path().string(), "generate", "-o", (dir / "x.h5").string(), "--duration", "-1"});
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("--duration") != std::string::npos);
  r = run_process({cli_path().string(), "generate", "-o", (dir / "x.tdms").string()});
  CHECK(r.exit_code == 4);
  r = run_process(
      {cli_path().string(), "generate", "-o", (dir / "x.flac").string(), "--pcm", "float"});
  CHECK(r.exit_code == 3);
  CHECK(r.err.find("FLAC") != std::string::npos);
  r = run_process({cli_path().string(), "generate"});
  CHECK(r.exit_code == 2);
  CHECK(std::filesystem::is_empty(dir.path()));
}
