// Files from other software, with their metadata on the command line: HDF5 written by h5py
// (either orientation, the rate from an attribute or a time dataset), values in g or mV.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

namespace {

// Three files written by h5py, none in damprig's layout: 20 s at 5120 Hz of a 310 Hz mesh line
// (31 teeth at 600 rpm) of amplitude 1 / 0.5 / 0.1 m/s^2 on x / y / z.
void write_foreign_files(const std::filesystem::path& dir) {
  const char* script = R"(
import h5py, numpy as np, sys
d = sys.argv[1]
fs = 5120
t = np.arange(20 * fs) / fs
s = np.sin(2 * np.pi * 310 * t)
x = np.stack([s, 0.5 * s, 0.1 * s], axis=1)
with h5py.File(d + "/columns_fs.h5", "w") as f:        # N x 3, fs attribute
    f.create_dataset("accel", data=x).attrs["fs"] = 5120.0
with h5py.File(d + "/rows_time_g.h5", "w") as f:       # 3 x N in g, a time dataset
    a = f.create_dataset("data/acc", data=(x / 9.80665).T)
    a.attrs["units"] = "g"
    a.attrs["columns"] = [b"ax", b"ay", b"az"]
    f.create_dataset("time", data=t)
with h5py.File(d + "/two.h5", "w") as f:               # two candidates, no rate
    f.create_dataset("a", data=x)
    f.create_dataset("b", data=2 * x)
with h5py.File(d + "/ambiguous_rate.h5", "w") as f:    # two rates that disagree
    a = f.create_dataset("accel", data=x)
    a.attrs["fs"] = 5120.0
    a.attrs["dt"] = 1.0 / 5000
print("ok")
)";
  std::ofstream(dir / "make.py") << script;
  const auto py = run_process({system_python(), (dir / "make.py").string(), dir.string()});
  INFO(py.err);
  REQUIRE(py.exit_code == 0);
}

nlohmann::json analyze(const std::vector<std::string>& args, int expect = 0,
                       std::string* err = nullptr) {
  std::vector<std::string> a = {cli_path().string(), "-q", "--json", "analyze"};
  a.insert(a.end(), args.begin(), args.end());
  const auto r = run_process(a);
  INFO(r.err);
  REQUIRE(r.exit_code == expect);
  if (err) *err = r.err;
  return expect == 0 ? nlohmann::json::parse(r.out) : nlohmann::json();
}

bool has_note(const nlohmann::json& rec, const std::string& text) {
  for (const auto& n : rec["notes"])
    if (n.get<std::string>().find(text) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("cli import: HDF5 from other software, with rpm and teeth on the command line",
          "[cli][io]") {
  TempDir dir;
  write_foreign_files(dir.path());
  const std::string mesh[] = {"--rpm", "600", "--pinion-teeth", "31"};
  {
    const auto j = analyze({(dir / "columns_fs.h5").string(), mesh[0], mesh[1], mesh[2], mesh[3]});
    const auto& r = j["recordings"][0];
    // Bin-centred line of peak 1 and 0.5 on x and y: radial sqrt(1.25), RMS 1/sqrt(2) on x.
    CHECK(r["sample_rate_hz"] == 5120.0);
    CHECK(r["channels"]["x"]["rms"].get<double>() == Approx(std::sqrt(0.5)).epsilon(1e-9));
    CHECK(r["gmf_harmonics"][0]["amplitude"].get<double>() ==
          Approx(std::sqrt(1.25)).epsilon(1e-6));
    CHECK(r["speed"]["rpm"].get<double>() == Approx(600).margin(1e-6));
    CHECK(has_note(r, "metadata given on the command line: rpm 600; pinion teeth 31"));
    CHECK(has_note(r, "5120 Hz from attribute fs of /accel"));
    CHECK(has_note(r, "x, y, z assumed in column order"));
    CHECK(has_note(r, "m/s^2 assumed"));
  }
  {
    // Channels in rows, in g: converted to m/s^2 (the same numbers as above), the rate from
    // the time axis, the names from the columns attribute.
    const auto j = analyze({(dir / "rows_time_g.h5").string(), mesh[0], mesh[1], mesh[2], mesh[3]});
    const auto& r = j["recordings"][0];
    CHECK(r["channels"]["x"]["name"] == "ax");
    CHECK(r["channels"]["x"]["unit"] == "m/s^2");
    CHECK(r["channels"]["x"]["rms"].get<double>() == Approx(std::sqrt(0.5)).epsilon(1e-9));
    CHECK(r["sample_rate_hz"].get<double>() == Approx(5120.0).epsilon(1e-12));
    CHECK(has_note(r, "ax from g (x 9.80665)"));
    CHECK(has_note(r, "from time dataset /time"));
    CHECK(has_note(r, "channels in rows"));
  }
  std::string err;
  // Two candidates: refused with both named; --dataset picks one, which still needs a rate.
  analyze({(dir / "two.h5").string()}, 4, &err);
  CHECK(err.find("/a (102400 x 3), /b (102400 x 3)") != std::string::npos);
  analyze({(dir / "two.h5").string(), "--dataset", "b"}, 4, &err);
  CHECK(err.find("give --rate") != std::string::npos);
  const auto b = analyze({(dir / "two.h5").string(), "--dataset", "/b", "--rate", "5120"});
  CHECK(b["recordings"][0]["channels"]["x"]["rms"].get<double>() ==
        Approx(2 * std::sqrt(0.5)).epsilon(1e-9));
  // Two rate attributes that disagree name both; --rate settles it.
  analyze({(dir / "ambiguous_rate.h5").string()}, 4, &err);
  CHECK(err.find("fs = 5120 Hz") != std::string::npos);
  CHECK(err.find("dt = 5000 Hz") != std::string::npos);
  CHECK(analyze({(dir / "ambiguous_rate.h5").string(), "--rate", "5120"})["recordings"][0]
               ["sample_rate_hz"] == 5120.0);
  // Axis roles must match the channel count; a tacho role makes the channel a key-phasor.
  analyze({(dir / "columns_fs.h5").string(), "--channels", "x,y"}, 3, &err);
  CHECK(err.find("names 2 roles for 3 channels") != std::string::npos);
  const auto roles = analyze({(dir / "columns_fs.h5").string(), "--channels", "y,x,-"});
  CHECK(roles["recordings"][0]["channels"]["y"]["name"] == "accel_0");
  // info reads it too, and says what was assumed.
  const auto info = run_process({cli_path().string(), "info", (dir / "columns_fs.h5").string()});
  CHECK(info.exit_code == 0);
  CHECK(info.out.find("import.sample_rate = 5120 Hz from attribute fs of /accel") !=
        std::string::npos);
}

TEST_CASE("cli import: values in g or mV become m/s^2, mV with a sensitivity", "[cli][io]") {
  TempDir dir;
  // A header-less CSV of two columns, 3 s of a 320 Hz line of 1 and 0.5 in the unit given;
  // the middle second is analysed.
  {
    std::ofstream csv(dir / "v.csv");
    csv.precision(17);
    for (int i = 0; i < 5120 * 3; ++i) {
      const double s = std::sin(2 * 3.14159265358979323846 * 320 * i / 5120.0);
      csv << s << ',' << 0.5 * s << '\n';
    }
  }
  const std::vector<std::string> seg = {"--set", "segment.duration_s=1", "--set",
                                        "welch.nperseg=1024", "--set", "welch.noverlap=512",
                                        "--rate", "5120", "--channels", "x,y"};
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> a = {(dir / "v.csv").string()};
    a.insert(a.end(), seg.begin(), seg.end());
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  // The same file read as m/s^2 is the reference: the conversion is one exact factor.
  const double native =
      analyze(with({"--unit", "m/s^2"}))["recordings"][0]["channels"]["x"]["rms"].get<double>();
  CHECK(native == Approx(std::sqrt(0.5)).epsilon(1e-5));  // the profile's filters, 1 s of 320 Hz
  const auto g = analyze(with({"--unit", "g"}));
  const auto& gx = g["recordings"][0]["channels"]["x"];
  CHECK(gx["unit"] == "m/s^2");
  CHECK(gx["rms"].get<double>() == Approx(9.80665 * native).epsilon(1e-12));
  std::string err;
  analyze(with({"--unit", "mV"}), 3, &err);
  CHECK(err.find("give --sensitivity") != std::string::npos);
  const auto mv = analyze(with({"--unit", "mV", "--sensitivity", "100"}));
  CHECK(mv["recordings"][0]["channels"]["x"]["rms"].get<double>() ==
        Approx(9.80665 / 100 * native).epsilon(1e-12));
  CHECK(has_note(mv["recordings"][0], "sensitivity 100 mV/g"));
}
