// End-to-end: `damprig record`, `sensor-sim` and `devices` as a person without hardware uses them.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <thread>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "damprig/acquisition/campaign.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "test_support.hpp"

using namespace damprig::test;
using nlohmann::json;

namespace {
// A child process running in the background, with stdout/stderr captured in files.
struct Background {
  pid_t pid = -1;
  std::filesystem::path out, err;
  int wait() {
    int status = 0;
    ::waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  std::string text(const std::filesystem::path& p) const {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
};

Background spawn(const std::vector<std::string>& argv, const TempDir& dir, const std::string& tag) {
  Background b;
  b.out = dir / (tag + ".out");
  b.err = dir / (tag + ".err");
  b.pid = ::fork();
  REQUIRE(b.pid >= 0);
  if (b.pid == 0) {
    if (!std::freopen(b.out.c_str(), "w", stdout) || !std::freopen(b.err.c_str(), "w", stderr))
      std::_Exit(126);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    std::_Exit(127);
  }
  return b;
}

std::string cli() { return cli_path().string(); }
int free_port() { return 20000 + static_cast<int>(::getpid() % 20000); }
}  // namespace

TEST_CASE("cli: devices lists every driver scheme", "[cli][acquisition]") {
  auto r = run_process({cli(), "--json", "devices"});
  REQUIRE(r.exit_code == 0);
  const auto j = json::parse(r.out);
  std::vector<std::string> schemes;
  for (const auto& d : j) schemes.push_back(d["scheme"]);
  for (const char* s : {"siggen://", "file://", "udp://", "alsa://"}) {
    CHECK(std::find(schemes.begin(), schemes.end(), s) != schemes.end());
  }
}

TEST_CASE("cli: record one trial, refuse to overwrite it", "[cli][acquisition][io]") {
  TempDir dir;
  const auto out = (dir / "t.h5").string();
  auto r =
      run_process({cli(), "--json", "record", "siggen://?seed=3", "-o", out, "--duration", "2",
                   "--rpm", "600", "--pinion-teeth", "31", "--condition", "c1", "--trial", "1"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = json::parse(r.out);
  CHECK(j["frames"] == 2 * 5120);
  CHECK(j["frames_lost"] == 0);
  auto again = run_process({cli(), "record", "siggen://", "-o", out, "--duration", "1"});
  CHECK(again.exit_code == 4);
  CHECK(again.err.find("never overwritten") != std::string::npos);
  auto info = run_process({cli(), "--json", "info", out});
  CHECK(info.exit_code == 0);
}

TEST_CASE("cli: SIGINT stops a recording cleanly and keeps it", "[cli][acquisition][io]") {
  TempDir dir;
  const auto out = (dir / "int.h5").string();
  auto b = spawn({cli(), "record", "siggen://?paced=1", "-o", out, "--duration", "60"}, dir, "rec");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  ::kill(b.pid, SIGINT);
  CHECK(b.wait() == 130);
  auto info = run_process({cli(), "--json", "info", out});
  INFO(info.err);
  REQUIRE(info.exit_code == 0);
  CHECK(info.err.find("not closed cleanly") == std::string::npos);  // it closed properly
}

TEST_CASE("cli: a file-size limit ends the recording with a message and a valid file",
          "[cli][acquisition][io]") {
  TempDir dir;
  const auto out = (dir / "lim.h5").string();
  // bash's ulimit -f counts 1024-byte blocks: 600 KiB, about 10 s of 3 x float32 at 5120 Hz.
  auto r = run_process({"bash", "-c",
                        "ulimit -f 600; exec \"$0\" record siggen:// -o \"$1\" --duration 60",
                        cli(), out});
  CHECK(r.exit_code == 4);
  CHECK(r.err.find("storage") != std::string::npos);
  auto info = run_process({cli(), "--json", "info", out});
  INFO(info.err);
  CHECK(info.exit_code == 0);
}

TEST_CASE("cli: sensor-sim over UDP with injected loss, the gap table matches",
          "[cli][acquisition][udp]") {
  TempDir dir;
  const auto out = (dir / "udp.h5").string();
  const std::string port = std::to_string(free_port());
  auto rec =
      spawn({cli(), "--json", "record", "udp://127.0.0.1:" + port, "-o", out, "--duration", "0"},
            dir, "rec");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the receiver binds first
  auto sim = run_process({cli(), "--json", "sensor-sim", "--to", "127.0.0.1:" + port, "--fast",
                          "--duration", "5", "--loss", "0.03", "--duplicate", "0.02", "--reorder",
                          "0.02", "--seed", "5"});
  INFO(sim.err);
  REQUIRE(sim.exit_code == 0);
  REQUIRE(rec.wait() == 0);
  const auto s = json::parse(sim.out);
  const auto r = json::parse(rec.text(rec.out));
  REQUIRE(!s["lost"].empty());
  REQUIRE(s["lost"][0]["start_index"].get<long>() > 0);  // the first message arrived
  CHECK(r["frames"] == 5 * 5120);
  REQUIRE(r["gaps"].size() == s["lost"].size());
  for (std::size_t i = 0; i < s["lost"].size(); ++i) {
    CHECK(r["gaps"][i]["start_index"] == s["lost"][i]["start_index"]);
    CHECK(r["gaps"][i]["length"] == s["lost"][i]["length"]);
  }
  CHECK(r["duplicates"] == s["duplicated"]);
}

TEST_CASE("cli: an unattended campaign writes every trial and its manifest",
          "[cli][acquisition][io]") {
  TempDir dir;
  std::ofstream(dir / "c.toml") << R"(name = "mini"
source = "siggen://?rpm={rpm}&seed={seed}"
trials = 2
trial_duration_s = 0.5
[rig]
pinion_teeth = 31
gear_teeth = 37
[[conditions]]
id = "r600"
rpm = 600
[[conditions]]
id = "r900"
rpm = 900
)";
  auto r = run_process({cli(), "--json", "record", "--campaign", (dir / "c.toml").string(), "-o",
                        (dir / "out").string(), "--unattended"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = json::parse(r.out);
  CHECK(j["trials"].size() == 4);
  CHECK(std::filesystem::exists(dir / "out" / "campaign.json"));
  CHECK(std::filesystem::exists(dir / "out" / "mini_r900_trial02.h5"));
}

TEST_CASE("cli: a simulated rig's campaign on two threads records the same samples as on one",
          "[cli][acquisition][io]") {
  TempDir dir;
  const auto scene = (source_dir() / "configs/scenes/chung2023.toml").string();
  std::ofstream(dir / "c.toml")
      << "name = \"par\"\nsource = \"rig://" << scene
      << "?rpm={rpm}&trial={trial}&seed={seed}&damper={damper_kind}&level=pendulum\"\n"
      << R"(trials = 2
trial_duration_s = 0.3
[rig]
pinion_teeth = 31
gear_teeth = 37
rpm_shaft = "input"
[[conditions]]
id = "eq600"
rpm = 600
baseline = true
[conditions.damper]
kind = "equivalent_mass"
[[conditions]]
id = "pd600"
rpm = 600
[conditions.damper]
kind = "particles"
material = "steel"
bead_diameter_m = 0.003
fill_ratio = 0.36
holes = 6
)";
  auto record = [&](const std::string& threads) {
    const auto out = dir / ("t" + threads);
    auto r = run_process({cli(), "record", "--campaign", (dir / "c.toml").string(), "-o",
                          out.string(), "--unattended", "--threads", threads});
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    return std::make_pair(damprig::acquisition::read_manifest(out / "campaign.json"), r.err);
  };
  const auto [one, err1] = record("1");
  const auto [two, err2] = record("2");
  CHECK(err2.find("recorded (4 of 4)") != std::string::npos);  // the parallel path ran
  REQUIRE(one.trials.size() == 4);
  REQUIRE(two.trials.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) {
    INFO(one.trials[i].file);
    CHECK(two.trials[i].file == one.trials[i].file);
    const auto a = damprig::acquisition::read_recording(one.files()[i]);
    const auto b = damprig::acquisition::read_recording(two.files()[i]);
    REQUIRE(a.data.n_samples() == b.data.n_samples());
    for (std::size_t c = 0; c < a.data.n_channels(); ++c) {
      const auto x = a.data.channel(c), y = b.data.channel(c);
      CHECK(std::equal(x.begin(), x.end(), y.begin()));
    }
  }
  // The two conditions differ: the comparison is of real model output.
  const auto eq = damprig::acquisition::read_recording(one.files()[0]);
  const auto pd = damprig::acquisition::read_recording(one.files()[2]);
  CHECK(eq.data.channel(0)[1000] != pd.data.channel(0)[1000]);
}
