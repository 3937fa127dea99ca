// Each kind of bad input gives one clear message naming the file (and line/column where
// there is one) and the exit code of its error type: 4 for file problems, 5 for bad data.
#include <filesystem>
#include <fstream>
#include <sstream>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

namespace {

void spit(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

using damprig::test::slurp;

// Runs `damprig info FILE`; checks one line of error output naming the file.
std::string info_error(const std::filesystem::path& p, int expected_code) {
  auto r = run_process({cli_path().string(), "info", p.string()});
  INFO(r.err);
  CHECK(r.exit_code == expected_code);
  CHECK(r.out.empty());
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(r.err.find(p.filename().string()) != std::string::npos);
  return r.err;
}

}  // namespace

TEST_CASE("cli bad input: files that cannot be read are exit 4", "[cli][io]") {
  TempDir dir;
  const auto good = dir / "good.h5";
  REQUIRE(run_process({cli_path().string(), "generate", "-o", good.string(), "--duration", "1"})
              .exit_code == 0);
  const std::string bytes = slurp(good);

  CHECK_THAT(info_error(dir / "missing.h5", 4), Catch::Contains("no such file"));
  spit(dir / "text.h5", "just text\n");
  CHECK_THAT(info_error(dir / "text.h5", 4), Catch::Contains("not an HDF5 file"));
  spit(dir / "cut.h5", bytes.substr(0, bytes.size() - 4096));
  CHECK_THAT(info_error(dir / "cut.h5", 4), Catch::Contains("truncated"));
  std::string bad = bytes;
  for (std::size_t i = 12; i < 40; ++i) bad[i] = static_cast<char>(0xA5);
  spit(dir / "corrupt.h5", bad);
  CHECK_THAT(info_error(dir / "corrupt.h5", 4), Catch::Contains("corrupt"));
  spit(dir / "noise.wav", std::string(4000, 'x'));
  CHECK_THAT(info_error(dir / "noise.wav", 4), Catch::Contains("not a readable WAV"));
  CHECK_THAT(info_error(dir / "file.xyz", 4), Catch::Contains("unknown file extension"));
}

TEST_CASE("cli bad input: data that cannot be read faithfully is exit 5", "[cli][io]") {
  TempDir dir;
  spit(dir / "cols.csv", "t_s,x,y,z\n0,1,2,3\n0.1,1,2\n");
  CHECK_THAT(info_error(dir / "cols.csv", 5), Catch::Contains("cols.csv:3: 3 columns, expected 4"));
  spit(dir / "cell.csv", "t_s,x,y,z\n0,1,2,3\n0.1,1,2,x3\n");
  CHECK_THAT(info_error(dir / "cell.csv", 5),
             Catch::Contains("cell.csv:3: column 4 ('z'): 'x3' is not a number"));
  spit(dir / "jitter.csv", "Time (s),x\n0,1\n0.1,1\n0.2,1\n0.35,1\n0.4,1\n");
  CHECK_THAT(info_error(dir / "jitter.csv", 5), Catch::Contains("sample-rate mismatch"));

  // A WAV whose sidecar disagrees with its header on the rate.
  const auto wav = dir / "r.wav";
  REQUIRE(run_process({cli_path().string(), "generate", "-o", wav.string(), "--duration", "0.2"})
              .exit_code == 0);
  auto sc = nlohmann::json::parse(slurp(wav.string() + ".json"));
  sc["sample_rate_hz"] = 48000.0;
  spit(wav.string() + ".json", sc.dump());
  CHECK_THAT(info_error(wav, 5), Catch::Contains("sample-rate mismatch"));

  // NaN samples: read and reported, but refused by PCM output.
  spit(dir / "nan.csv", "t_s,x\n0,1\n0.5,nan\n1.0,2\n");
  auto ok = run_process({cli_path().string(), "info", (dir / "nan.csv").string()});
  CHECK(ok.exit_code == 0);
  CHECK(ok.out.find("1 NaN") != std::string::npos);
  auto r = run_process({cli_path().string(), "convert", (dir / "nan.csv").string(),
                        (dir / "nan.wav").string(), "--pcm", "pcm16"});
  CHECK(r.exit_code == 5);
  CHECK(r.err.find("nan.wav") != std::string::npos);
  CHECK(r.err.find("sample 1") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir / "nan.wav"));
  CHECK_FALSE(std::filesystem::exists(dir / "nan.wav.json"));
}

TEST_CASE("cli bad input: a missing input is exit 4 naming the path, for every command",
          "[cli]") {
  TempDir dir;
  const std::string missing = (dir / "missing.h5").string();
  const std::string scene = (dir / "missing.toml").string();
  const std::string out = (dir / "out.h5").string();
  const std::vector<std::vector<std::string>> commands = {
      {"info", missing},
      {"analyze", missing},
      {"report", missing, "-o", (dir / "r.html").string()},
      {"convert", missing, out},
      {"recover", missing, "-o", out},
      {"frf", missing},
      {"simulate", scene, "-o", out},
      {"model", "modes", scene},
      {"dem", scene},
      {"validate", scene},
  };
  for (const auto& c : commands) {
    std::vector<std::string> argv = {cli_path().string()};
    argv.insert(argv.end(), c.begin(), c.end());
    const auto r = run_process(argv);
    INFO(c[0] << ": " << r.err);
    CHECK(r.exit_code == 4);
    CHECK(r.err.find("missing.") != std::string::npos);
    CHECK(r.err.find("no such file") != std::string::npos);
  }
  CHECK(std::filesystem::is_empty(dir.path()));
}
