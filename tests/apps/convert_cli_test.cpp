#include <filesystem>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

namespace {

nlohmann::json info(const std::filesystem::path& p) {
  auto r = run_process({cli_path().string(), "--json", "info", p.string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  return nlohmann::json::parse(r.out);
}

int convert(std::vector<std::string> args) {
  args.insert(args.begin(), {cli_path().string(), "--quiet", "convert"});
  auto r = run_process(args);
  INFO(r.err);
  return r.exit_code;
}

}  // namespace

TEST_CASE("cli: convert through every format keeps metadata, float paths keep samples",
          "[cli][io]") {
  TempDir dir;
  const auto h5 = dir / "a.h5";
  REQUIRE(run_process({cli_path().string(), "generate", "-o", h5.string(), "--duration", "1",
                       "--rig", "r1", "--damper", "particles", "--trial", "2"})
              .exit_code == 0);
  const auto ref = info(h5);
  CHECK(convert({h5.string(), (dir / "b.wav").string()}) == 0);
  CHECK(convert({(dir / "b.wav").string(), (dir / "c.csv").string()}) == 0);
  CHECK(convert({(dir / "c.csv").string(), (dir / "d.h5").string()}) == 0);
  CHECK(convert({(dir / "d.h5").string(), (dir / "e.flac").string()}) == 0);
  CHECK(convert({(dir / "d.h5").string(), (dir / "f.wav").string(), "--pcm", "pcm16",
                 "--full-scale", "20"}) == 0);
  for (const char* name : {"b.wav", "c.csv", "d.h5", "e.flac", "f.wav"}) {
    INFO(name);
    const auto j = info(dir / name);
    CHECK(j["meta"] == ref["meta"]);
    const std::string file = name;
    if (file == "e.flac" || file == "f.wav") {
      // PCM clips at its integer limits: the channels' full scale becomes the stored one (the
      // sidecar's pcm_full_scale), the rest is kept.
      const auto sc = nlohmann::json::parse(slurp(dir / (file + ".json")));
      auto expect = ref["channels"];
      for (std::size_t c = 0; c < expect.size(); ++c) {
        expect[c]["full_scale"] = sc["channels"][c]["pcm_full_scale"];
        if (file == "f.wav") CHECK(sc["channels"][c]["pcm_full_scale"] == 20.0);
      }
      CHECK(j["channels"] == expect);
    } else {
      CHECK(j["channels"] == ref["channels"]);
    }
    CHECK(j["n_frames"] == ref["n_frames"]);
    CHECK(j["sample_rate_hz"] == ref["sample_rate_hz"]);
  }
  // h5 -> float wav -> csv -> h5 is float32-exact: identical statistics.
  CHECK(info(dir / "d.h5")["channel_summary"] == ref["channel_summary"]);
  const auto flac = info(dir / "e.flac");
  const auto pcm16 = info(dir / "f.wav");
  for (int c = 0; c < 3; ++c) {
    const double rms = ref["channel_summary"][c]["rms"];
    // pcm24 with an automatic full scale of a few m/s^2: error ~1e-7 of FS.
    CHECK(flac["channel_summary"][c]["rms"].get<double>() == Approx(rms).epsilon(1e-5));
    // pcm16 over 20 m/s^2: LSB 6e-4 m/s^2, far below an RMS of ~0.7 m/s^2.
    CHECK(pcm16["channel_summary"][c]["rms"].get<double>() == Approx(rms).epsilon(1e-3));
  }
}

TEST_CASE("cli: convert refuses to overwrite, and rejects options a format cannot honour",
          "[cli][io]") {
  TempDir dir;
  const auto h5 = (dir / "a.h5").string();
  REQUIRE(run_process({cli_path().string(), "generate", "-o", h5, "--duration", "0.5"}).exit_code ==
          0);
  CHECK(convert({h5, (dir / "b.csv").string()}) == 0);
  auto r = run_process({cli_path().string(), "convert", h5, (dir / "b.csv").string()});
  CHECK(r.exit_code == 4);
  CHECK(r.err.find("--force") != std::string::npos);
  CHECK(convert({h5, (dir / "b.csv").string(), "--force"}) == 0);
  CHECK(convert({h5, h5, "--force"}) == 4);
  CHECK(convert({h5, (dir / "c.h5").string(), "--pcm", "pcm16"}) == 3);
  CHECK(convert({h5, (dir / "c.flac").string(), "--pcm", "float"}) == 3);
  CHECK_FALSE(std::filesystem::exists(dir / "c.h5"));
  CHECK_FALSE(std::filesystem::exists(dir / "c.flac"));
}
