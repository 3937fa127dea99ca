#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

namespace {
using damprig::test::slurp;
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
  args.insert(args.end(), {"-o", (dir / "out.json").string(), "-o", (dir / "out.csv").string()});
  auto r = run_process(args);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("radial rms") != std::string::npos);  // the terminal table

  const auto j = nlohmann::json::parse(slurp(dir / "out.json"));
  CHECK(j["schema"] == "damprig.analysis/2");
  REQUIRE(j["recordings"].size() == 10);
  const auto& r0 = j["recordings"][0];
  CHECK(r0["sample_rate_hz"] == 5120.0);
  CHECK(r0["segment_s"][0] == 5.0);
  CHECK(r0["segment_s"][1] == 15.0);
  CHECK(r0["nominal_gmf_hz"] == 310.0);
  CHECK(r0["gmf_hz"].get<double>() == Approx(310.0).margin(1e-4));
  CHECK(r0["channels"]["x"]["rms"].get<double>() > 0);
  CHECK(r0["velocity_rms_mm_s"]["z"].get<double>() > 0);
  CHECK(r0["gmf_harmonics"][0]["order"] == 1);
  CHECK(r0["gmf_harmonics"][0]["nominal_freq_hz"] == 310.0);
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
  // Named by the option that set it, not by a line of the profile it overrides.
  CHECK(bad.err.find("builtin:chung2023 (--set welch.npersegg=4096): welch.npersegg: unknown key") !=
        std::string::npos);
  auto missing = run_process({cli_path().string(), "analyze", (dir / "nope.h5").string()});
  CHECK(missing.exit_code == 4);  // file I/O, as info and every reader report it
  CHECK(missing.err.find("nope.h5: no such file") != std::string::npos);
}

TEST_CASE("cli: no command writes over an input or a recording", "[cli][io]") {
  TempDir dir("damprig-no-destroy");
  const auto a = (dir / "a.h5").string(), b = (dir / "b.h5").string();
  generate(dir / "a.h5", 20, "particles", 1.0, 1, 1);
  generate(dir / "b.h5", 20, "particles", 1.0, 2, 2);
  const std::string a_bytes = slurp(a), b_bytes = slurp(b);
  const auto cli = cli_path().string();

  // `--json` is the global flag: JSON on stdout, both files analysed, neither touched.
  auto j = run_process({cli, "analyze", "--json", a, b});
  INFO(j.err);
  REQUIRE(j.exit_code == 0);
  CHECK(nlohmann::json::parse(j.out)["recordings"].size() == 2);
  // A report path after --json was meant as an output: refused, naming -o.
  auto jp = run_process({cli, "analyze", a, "--json", (dir / "out.json").string()});
  CHECK(jp.exit_code == 2);
  CHECK(jp.err.find("-o") != std::string::npos);
  CHECK(!std::filesystem::exists(dir / "out.json"));
  // The removed --csv option fails loudly instead of taking the next path.
  auto csv = run_process({cli, "analyze", "--csv", a, b});
  CHECK(csv.exit_code == 2);
  CHECK(csv.err.find("-o FILE.csv") != std::string::npos);
  // An output that is an input, or a recording, is refused even with --force (exit 4, file);
  // a recording named as a report is refused by its extension first (exit 2, usage).
  for (const auto& [args, code] : std::vector<std::pair<std::vector<std::string>, int>>{
           {{cli, "analyze", a, "-o", a}, 2},
           {{cli, "analyze", a, "-o", b, "--force"}, 2},
           {{cli, "report", a, "-o", b, "--force"}, 4},
           {{cli, "report", a, "-o", a}, 4},
           {{cli, "convert", a, a, "--force"}, 4},
           {{cli, "generate", "-o", a, "--duration", "1"}, 4},
       }) {
    auto r = run_process(args);
    std::string line;
    for (const auto& w : args) line += w + " ";
    INFO(line << "\n" << r.err);
    CHECK(r.exit_code == code);
  }
  // A CSV report path that holds a recording's CSV is still caught by identity when it is an
  // input.
  REQUIRE(run_process({cli, "-q", "convert", a, (dir / "a.csv").string()}).exit_code == 0);
  CHECK(run_process(
            {cli, "analyze", (dir / "a.csv").string(), "-o", (dir / "a.csv").string(), "--force"})
            .exit_code == 4);
  CHECK(slurp(a) == a_bytes);
  CHECK(slurp(b) == b_bytes);

  // A report file of the same kind is replaced only with --force.
  const auto out = (dir / "r.json").string();
  REQUIRE(run_process({cli, "-q", "analyze", a, "-o", out}).exit_code == 0);
  auto again = run_process({cli, "-q", "analyze", a, "-o", out});
  CHECK(again.exit_code == 4);
  CHECK(again.err.find("--force") != std::string::npos);
  CHECK(run_process({cli, "-q", "analyze", a, "-o", out, "--force"}).exit_code == 0);
}

TEST_CASE("cli: --version, help, global flags anywhere, did you mean", "[cli]") {
  const auto cli = cli_path().string();
  auto v = run_process({cli, "--version"});
  CHECK(v.exit_code == 0);
  CHECK(v.out.find("damprig ") == 0);
  auto h = run_process({cli, "help", "analyze"});
  CHECK(h.exit_code == 0);
  CHECK(h.out.find("--baseline") != std::string::npos);
  auto typo = run_process({cli, "analyse", "x.h5"});
  CHECK(typo.exit_code == 2);
  CHECK(typo.err.find("did you mean 'analyze'") != std::string::npos);
  auto late = run_process({cli, "version", "--json"});
  CHECK(late.exit_code == 0);
  CHECK(nlohmann::json::parse(late.out).contains("version"));
}

TEST_CASE("cli analyze --export: spectra per recording and condition, CSV with units and HDF5",
          "[cli][io]") {
  TempDir dir("damprig-export");
  const auto cli = cli_path().string();
  for (int t = 1; t <= 3; ++t) {
    auto g = run_process({cli, "-q", "generate", "-o", (dir / name("p", t)).string(), "--duration",
                          "20", "--rpm", "600", "--teeth", "31", "--tacho", "1", "--seed",
                          std::to_string(t), "--condition", "c1", "--trial", std::to_string(t)});
    REQUIRE(g.exit_code == 0);
  }
  const auto out = dir / "exp";
  auto r = run_process({cli, "-q", "analyze", (dir / "p1.h5").string(), (dir / "p2.h5").string(),
                        (dir / "p3.h5").string(), "--set", "trials.expected=3", "--export",
                        out.string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto psd = slurp(out / "conditions_c1_psd.csv");
  // The order column is the frequency over the input shaft's rate at the measured speed.
  CHECK(psd.rfind("frequency [Hz],order_input [1/rev],x [(m/s^2)^2/Hz]", 0) == 0);
  CHECK(std::filesystem::exists(out / "recordings_p1_envelope.csv"));
  CHECK(std::filesystem::exists(out / "conditions_c1_envelope.csv"));
  CHECK(std::filesystem::exists(out / "recordings_p1_amplitude.csv"));
  CHECK(std::filesystem::exists(out / "recordings_p2_orders.csv"));
  CHECK(std::filesystem::exists(out / "conditions_c1_third_octave.csv"));
  // The condition's PSD is the bin-by-bin trimmed mean of three trials: their median here.
  const char* check = R"(
import h5py, numpy as np, sys
f = h5py.File(sys.argv[1], "r")
trials = np.stack([f["recordings/p%d/psd" % t][:, 2] for t in (1, 2, 3)])
cond = f["conditions/c1/psd"][:, 2]
assert np.array_equal(np.median(trials, axis=0), cond), "trimmed mean of 3 is the median"
assert list(f["conditions/c1/orders"].attrs["units"])[0] == "1/rev"
# The speed travels with every table: the tacho's, 600 rpm to its 1-sigma, and the order
# column is frequency / 10 Hz at that speed.
a = f["recordings/p1/amplitude"]
assert a.attrs["speed_source"] == "tacho", a.attrs["speed_source"]
rpm = a.attrs["rpm"]
assert abs(rpm - 600) < 5 * a.attrs["rpm_sigma"] + 1e-9, (rpm, a.attrs["rpm_sigma"])
assert np.allclose(a[:, 1], a[:, 0] / (rpm / 60), rtol=1e-14, atol=0)
e = f["recordings/p1/envelope"]
assert list(e.attrs["columns"])[:2] == ["frequency", "order_input"], list(e.attrs["columns"])
assert e.attrs["band_lo_hz"] == 500.0 and e.attrs["band_hi_hz"] == 2000.0
assert abs(f["conditions/c1/psd"].attrs["rpm"] - 600) < 0.01
print("ok")
)";
  std::ofstream(dir / "check.py") << check;
  auto py =
      run_process({system_python(), (dir / "check.py").string(), (out / "spectra.h5").string()});
  INFO(py.err);
  CHECK(py.exit_code == 0);
  CHECK(py.out.find("ok") != std::string::npos);
  // Not into a folder that holds inputs: its spectra.h5 would be read as a recording next time.
  auto inside = run_process(
      {cli, "-q", "analyze", (dir / "p1.h5").string(), "--export", dir.path().string()});
  CHECK(inside.exit_code == 2);
  // The global --json before a command's own output path is no report file name.
  auto conv = run_process(
      {cli, "-q", "convert", (dir / "p1.h5").string(), "--json", (dir / "p1.csv").string()});
  CHECK(conv.exit_code == 0);
  // Exported files are outputs like any other: not replaced without --force.
  auto again =
      run_process({cli, "-q", "analyze", (dir / "p1.h5").string(), "--export", out.string()});
  CHECK(again.exit_code == 4);
}
