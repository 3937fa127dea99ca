// Recordings from other software, analysed in one command each with mesh orders in m/s^2:
// a header-less CSV, a Dewesoft-style CSV (title lines, tab + decimal comma, a units row, g),
// a float64 WAV, MAT v5 (scipy) and v7.3 (laid out as MATLAB does, through h5py), UFF dataset
// 58 and an N x 3 HDF5 array. The files are written by Debian's python3, not by damprig. Then
// the clipping rule per storage, empty CSV cells, --skip-rows/--time-column, and float64 kept
// from source to HDF5 and MAT outputs, checked with h5py and scipy.io.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace damprig::test;

namespace foreign_files {

// 20 s at 5120 Hz of a 310 Hz mesh line (31 teeth at 600 rpm), peak 1 / 0.5 / 0.1 m/s^2 on
// x / y / z (times `scale` where a file says so), bin-centred in the profile's 10 s segment.
const char* kMakeFiles = R"(
import sys, struct, json, numpy as np, h5py, scipy.io, scipy.io.wavfile as wavfile
d = sys.argv[1]
fs = 5120
n = 20 * fs
t = np.arange(n) / fs
s = np.sin(2 * np.pi * 310 * t)
x = np.stack([s, 0.5 * s, 0.1 * s], axis=1)
g = x / 9.80665
np.savetxt(d + "/headerless.csv", x, delimiter=",", fmt="%.17g")
with open(d + "/dewesoft.csv", "w") as f:
    f.write("Dewesoft X3 data export\nSetup file:\tgearbox_run_12.dxs\n"
            "Start time:\t21.12.2026 09:00:00\nSample rate:\t5120 Hz\n\n")
    f.write("Time\tAcc X\tAcc Y\tAcc Z\ns\tg\tg\tg\n")
    for i in range(n):
        f.write(("%.10f\t%.15e\t%.15e\t%.15e\n" % (t[i], *g[i])).replace(".", ","))
wavfile.write(d + "/f64.wav", fs, 1.82 * x)
wavfile.write(d + "/f32.wav", fs, (1.82 * x).astype(np.float32))
c = np.round(x / 2.0 * 32767)
c[5 * fs:5 * fs + 400, 0] = 32767
wavfile.write(d + "/clip16.wav", fs, c.astype(np.int16))
wavfile.write(d + "/clip16_sidecar.wav", fs, c.astype(np.int16))
json.dump({"channels": [{"name": a, "unit": "m/s^2", "pcm_full_scale": 2.0}
                        for a in ("ax", "ay", "az")]},
          open(d + "/clip16_sidecar.wav.json", "w"))
scipy.io.savemat(d + "/v5.mat", {"acc": x, "fs": float(fs)})
def matlab_class(obj, name):
    # MATLAB writes the class as a NULLTERM string exactly as long as the name.
    tid = h5py.h5t.C_S1.copy(); tid.set_size(len(name)); tid.set_strpad(h5py.h5t.STR_NULLTERM)
    at = h5py.h5a.create(obj.id, b"MATLAB_class", tid, h5py.h5s.create(h5py.h5s.SCALAR))
    at.write(np.array(name.encode(), dtype="S%d" % len(name)), mtype=tid)
with h5py.File(d + "/v73.mat", "w", userblock_size=512) as f:
    matlab_class(f.create_dataset("acc", data=x.T), "double")   # column-major: C x N
    matlab_class(f.create_dataset("fs", data=np.array([[float(fs)]])), "double")
with open(d + "/v73.mat", "r+b") as f:
    hdr = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Dec 21 09:00:00 2026 HDF5 schema 1.00 ."
    f.write(hdr.ljust(116, b" ") + b" " * 8 + struct.pack("<H", 0x0200) + b"IM")
with open(d + "/rig.uff", "w") as f:
    for k in range(3):
        f.write("    -1\n    58\nPoint1 accel\nNONE\n21-Dec-26 09:00:00\nNONE\nNONE\n")
        f.write("%5d%10d%5d%10d %-10s%10d%4d %-10s%10d%4d\n" % (1, 1, 0, 0, "NONE", 1, k + 1, "NONE", 0, 0))
        f.write("%10d%10d%10d%13.5E%13.5E%13.5E\n" % (2, n, 1, 0.0, 1.0 / fs, 0.0))
        for typ, label, unit in ((17, "Time", "s"), (12, "Acceleration", "g"),
                                 (0, "NONE", "NONE"), (0, "NONE", "NONE")):
            f.write("%10d%5d%5d%5d %-20s %-20s\n" % (typ, 0, 0, 0, label, unit))
        for i in range(0, n, 6):
            f.write("".join("%13.5E" % y for y in g[i:i + 6, k]) + "\n")
        f.write("    -1\n")
with h5py.File(d + "/bare.h5", "w") as f:
    f.create_dataset("accel", data=x).attrs["fs"] = 5120.0
# An empty cell 8 s in (inside the segment), and a 1 kN-scale offset under a 1 mm/s^2 line.
with open(d + "/holes.csv", "w") as f:
    f.write("t_s,x,y,z\n")
    for i in range(n):
        row = ["%.10f" % t[i]] + ["%.17g" % v for v in x[i]]
        if i == 8 * fs: row[2] = ""
        f.write(",".join(row) + "\n")
np.savetxt(d + "/offset.csv", 1000.0 + 1e-3 * x, delimiter=",", fmt="%.17g")
json.dump({"sample_rate_hz": 5120.0}, open(d + "/offset.csv.json", "w"))
# Two numeric title lines (a serial number, a channel count) that look like data, and the time
# in the last column under a German name.
with open(d + "/titled.csv", "w") as f:
    f.write("4711\n3\nX;Y;Z;Zeit\n")
    for i in range(n):
        f.write(("%.12e;%.12e;%.12e;%.10f\n" % (*x[i], t[i])).replace(".", ","))
print("ok")
)";

void make_files(const std::filesystem::path& dir) {
  std::ofstream(dir / "make.py") << kMakeFiles;
  const auto py = run_process({system_python(), (dir / "make.py").string(), dir.string()});
  INFO(py.err);
  REQUIRE(py.exit_code == 0);
}

struct Run {
  int exit_code = 0;
  std::string err;
  nlohmann::json json;
};

Run analyze(const std::vector<std::string>& args) {
  std::vector<std::string> a = {cli_path().string(), "-q", "--json", "analyze"};
  a.insert(a.end(), args.begin(), args.end());
  const auto r = run_process(a);
  Run out{r.exit_code, r.err, {}};
  if (r.exit_code == 0) out.json = nlohmann::json::parse(r.out);
  return out;
}

bool has(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

}  // namespace foreign_files

TEST_CASE("cli import: one command each analyses other software's files, orders in m/s^2",
          "[cli][io][scipy]") {
  namespace ff = foreign_files;
  TempDir dir;
  ff::make_files(dir.path());
  struct Case {
    std::string file;
    std::vector<std::string> extra;
    double scale;
    double tolerance;  // relative, set by the digits the file keeps
  };
  const Case cases[] = {
      {"headerless.csv", {"--rate", "5120"}, 1.0, 1e-9},
      {"dewesoft.csv", {}, 1.0, 1e-9},
      {"f64.wav", {}, 1.82, 1e-9},
      {"v5.mat", {}, 1.0, 1e-9},
      {"v73.mat", {}, 1.0, 1e-9},
      {"rig.uff", {}, 1.0, 2e-5},  // E13.5: six significant digits
      {"bare.h5", {}, 1.0, 1e-9},
  };
  for (const auto& c : cases) {
    INFO(c.file);
    std::vector<std::string> args = {(dir / c.file).string(), "--rpm", "600", "--pinion-teeth",
                                     "31"};
    args.insert(args.end(), c.extra.begin(), c.extra.end());
    const auto r = ff::analyze(args);
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    const auto& rec = r.json["recordings"][0];
    CHECK(rec["sample_rate_hz"] == 5120.0);
    for (const char* axis : {"x", "y", "z"}) CHECK(rec["channels"][axis]["unit"] == "m/s^2");
    CHECK(rec["channels"]["x"]["rms"].get<double>() ==
          Approx(c.scale * std::sqrt(0.5)).epsilon(c.tolerance));
    CHECK(rec["channels"]["z"]["rms"].get<double>() ==
          Approx(c.scale * 0.1 * std::sqrt(0.5)).epsilon(c.tolerance));
    REQUIRE(!rec["gmf_harmonics"].empty());
    CHECK(rec["gmf_harmonics"][0]["freq_hz"].get<double>() == Approx(310.0).margin(1e-6));
    CHECK(rec["gmf_harmonics"][0]["amplitude"].get<double>() ==
          Approx(c.scale * std::sqrt(1.25)).epsilon(std::max(c.tolerance, 1e-6)));
  }
}

TEST_CASE("cli import: PCM clips at its integer limits, float data only at a declared range",
          "[cli][io]") {
  namespace ff = foreign_files;
  TempDir dir;
  ff::make_files(dir.path());
  const std::vector<std::string> mesh = {"--rpm", "600", "--pinion-teeth", "31"};
  auto run = [&](const std::string& file, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {(dir / file).string()};
    args.insert(args.end(), mesh.begin(), mesh.end());
    args.insert(args.end(), extra.begin(), extra.end());
    return ff::analyze(args);
  };
  // 400 samples at +32767 counts 5 s in: refused (exit 5) with and without a sidecar, also
  // when the sidecar gives the PCM full scale but no channel full scale.
  for (const char* file : {"clip16.wav", "clip16_sidecar.wav"}) {
    INFO(file);
    const auto r = run(file);
    CHECK(r.exit_code == 5);
    CHECK(ff::has(r.err, "400 clipped in 1 run"));
    const auto parts = run(file, {"--set", "quality.policy=valid_parts"});
    INFO(parts.err);
    REQUIRE(parts.exit_code == 0);
    bool noted = false;
    for (const auto& n : parts.json["recordings"][0]["notes"])
      noted = noted || ff::has(n.get<std::string>(), "400 clipped");
    CHECK(noted);
  }
  // With the sidecar the counts are m/s^2 (full scale 2); without it, fractions of full scale.
  CHECK(run("clip16_sidecar.wav", {"--set", "quality.policy=valid_parts"})
            .json["recordings"][0]["channels"]["y"]["unit"] == "m/s^2");
  // Float WAVs (32 and 64 bit) peak at 1.82 m/s^2 and have no full scale: nothing clips...
  for (const char* file : {"f32.wav", "f64.wav"}) {
    INFO(file);
    CHECK(run(file).exit_code == 0);
  }
  // ...unless a sensor range is declared, and the signal reaches it.
  const auto ranged = run("f64.wav", {"--sensor-range", "1.5"});
  CHECK(ranged.exit_code == 5);
  CHECK(ff::has(ranged.err, "clipped"));
  CHECK(run("f64.wav", {"--sensor-range", "2.5"}).exit_code == 0);
}

TEST_CASE("cli import: empty CSV cells are bad samples, title lines and the time column by option",
          "[cli][io]") {
  namespace ff = foreign_files;
  TempDir dir;
  ff::make_files(dir.path());
  const std::vector<std::string> mesh = {"--rpm", "600", "--pinion-teeth", "31"};
  auto run = [&](const std::string& file, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {(dir / file).string()};
    args.insert(args.end(), mesh.begin(), mesh.end());
    args.insert(args.end(), extra.begin(), extra.end());
    return ff::analyze(args);
  };
  // An empty cell inside the segment: NaN, so the default policy refuses with exit 5...
  const auto refused = run("holes.csv");
  CHECK(refused.exit_code == 5);
  CHECK(ff::has(refused.err, "channel y: 1 NaN"));
  // ...and valid_parts analyses the rest, saying so.
  const auto parts = run("holes.csv", {"--set", "quality.policy=valid_parts"});
  INFO(parts.err);
  REQUIRE(parts.exit_code == 0);
  const auto& rec = parts.json["recordings"][0];
  bool empty_noted = false;
  for (const auto& n : rec["notes"]) empty_noted = empty_noted || ff::has(n.get<std::string>(), "1 empty cell(s) read as NaN");
  CHECK(empty_noted);
  CHECK(rec["channels"]["y"]["rms"].get<double>() == Approx(0.5 * std::sqrt(0.5)).epsilon(1e-3));
  CHECK(rec["channels"]["x"]["rms"].get<double>() == Approx(std::sqrt(0.5)).epsilon(1e-9));

  // Numeric title lines read as data: the header then is a row of words among numbers.
  CHECK(run("titled.csv").exit_code != 0);
  const auto titled = run("titled.csv", {"--skip-rows", "2", "--time-column", "Zeit"});
  INFO(titled.err);
  REQUIRE(titled.exit_code == 0);
  const auto& t = titled.json["recordings"][0];
  CHECK(t["sample_rate_hz"] == 5120.0);
  CHECK(t["channels"]["x"]["rms"].get<double>() == Approx(std::sqrt(0.5)).epsilon(1e-9));
  // The time column by number gives the same.
  const auto by_number = run("titled.csv", {"--skip-rows", "2", "--time-column", "4"});
  REQUIRE(by_number.exit_code == 0);
  CHECK(by_number.json["recordings"][0]["channels"]["x"]["rms"] == t["channels"]["x"]["rms"]);
  // --skip-rows and --time-column are CSV options.
  const auto r = run_process({cli_path().string(), "analyze", (dir / "f64.wav").string(),
                              "--skip-rows", "1"});
  CHECK(r.exit_code == 3);
  CHECK(ff::has(r.err, "--skip-rows"));
}

TEST_CASE("cli import: float64 sources stay float64 in HDF5 and MAT outputs, checked by h5py "
          "and scipy",
          "[cli][io][scipy]") {
  namespace ff = foreign_files;
  TempDir dir;
  ff::make_files(dir.path());
  auto convert = [&](std::vector<std::string> args) {
    std::vector<std::string> a = {cli_path().string(), "-q", "convert"};
    a.insert(a.end(), args.begin(), args.end());
    const auto r = run_process(a);
    INFO(r.err);
    return r.exit_code;
  };
  const auto csv = (dir / "offset.csv").string();
  REQUIRE(convert({csv, (dir / "o64.h5").string()}) == 0);
  REQUIRE(convert({csv, (dir / "o32.h5").string(), "--sample-type", "float32"}) == 0);
  REQUIRE(convert({(dir / "o64.h5").string(), (dir / "o5.mat").string(), "--mat-version", "5"}) ==
          0);
  REQUIRE(convert({(dir / "o64.h5").string(), (dir / "o73.mat").string()}) == 0);
  REQUIRE(convert({(dir / "o73.mat").string(), (dir / "back.h5").string()}) == 0);
  const char* check = R"(
import sys, numpy as np, h5py, scipy.io
d = sys.argv[1]
text = np.loadtxt(d + "/offset.csv", delimiter=",")
with h5py.File(d + "/o64.h5") as f:
    ds = f["/data/accel"]
    assert ds.dtype == np.float64, ds.dtype
    assert np.array_equal(ds[...], text), abs(ds[...] - text).max()
with h5py.File(d + "/o32.h5") as f:
    assert f["/data/accel"].dtype == np.float32
m = scipy.io.loadmat(d + "/o5.mat")
assert m["samples"].dtype == np.float64 and np.array_equal(m["samples"], text)
assert float(m["fs"][0, 0]) == 5120.0
meta = m["damprig"][0, 0]
assert str(meta["channel_units"][0]) == "m/s^2,m/s^2,m/s^2", meta["channel_units"]
assert float(meta["sample_rate_hz"][0, 0]) == 5120.0
with h5py.File(d + "/o73.mat") as f:
    s = f["samples"]
    assert s.attrs["MATLAB_class"] == b"double" and s.shape == (3, len(text))
    assert np.array_equal(s[...].T, text)
with h5py.File(d + "/back.h5") as f:
    assert np.array_equal(f["/data/accel"][...], text)
print("ok")
)";
  std::ofstream(dir / "check.py") << check;
  const auto py = run_process({system_python(), (dir / "check.py").string(), dir.path().string()});
  INFO(py.err);
  CHECK(py.exit_code == 0);
  // The analysis of the float64 file sees the 1 mm/s^2 line under the 1000 m/s^2 offset at
  // full precision: RMS sqrt(0.5) mm/s^2 after the high pass.
  for (const char* file : {"offset.csv", "o64.h5", "o73.mat"}) {
    INFO(file);
    const auto r = ff::analyze({(dir / file).string(), "--rpm", "600", "--pinion-teeth", "31"});
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    CHECK(r.json["recordings"][0]["channels"]["x"]["rms"].get<double>() ==
          Approx(1e-3 * std::sqrt(0.5)).epsilon(1e-7));
  }
}
