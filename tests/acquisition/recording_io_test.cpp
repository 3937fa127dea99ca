#include "damprig/acquisition/recording_io.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "acquisition_test_support.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::acquisition;
using damprig::test::TempDir;

namespace {

using damprig::test::slurp;

void spit(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

// Files in `dir` other than `keep`: catches temporary files left behind.
std::vector<std::string> listing(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

// Captures info messages while alive (the strict sink ignores them).
struct CaptureLog {
  std::vector<std::string> lines;
  LogSink previous;
  CaptureLog() {
    previous = set_log_sink([this](LogLevel level, std::string_view m) {
      if (level >= LogLevel::kWarning) FAIL_CHECK("unexpected warning: " << std::string(m));
      lines.emplace_back(m);
    });
    set_log_level(LogLevel::kDebug);
  }
  ~CaptureLog() {
    set_log_level(LogLevel::kWarning);
    set_log_sink(previous);
  }
  bool contains(const std::string& s) const {
    for (const auto& l : lines) {
      if (l.find(s) != std::string::npos) return true;
    }
    return false;
  }
};

Recording finite_recording() {
  Recording r = damprig::test::sample_recording(3000);
  for (std::size_t c = 0; c < 3; ++c) {
    for (std::size_t i = 100; i < 150; ++i) r.data.channel(c)[i] = 0.0;
  }
  return r;
}

}  // namespace

TEST_CASE("format from extension", "[acquisition]") {
  CHECK(format_from_path("a/b.H5") == FileFormat::kHdf5);
  CHECK(format_from_path("x.hdf5") == FileFormat::kHdf5);
  CHECK(format_from_path("x.wav") == FileFormat::kWav);
  CHECK(format_from_path("x.flac") == FileFormat::kFlac);
  CHECK(format_from_path("x.txt") == FileFormat::kCsv);
  CHECK(format_from_path("x.mat") == FileFormat::kMat);
  CHECK(format_from_path("x.UFF") == FileFormat::kUff);
  CHECK(format_from_path("x.unv") == FileFormat::kUff);
  CHECK_THROWS_AS(format_from_path("x.tdms"), IoError);
}

TEST_CASE("HDF5 round trip keeps float32 samples, NaN gaps and all metadata", "[acquisition][io]") {
  TempDir dir;
  const auto path = dir / "trial.h5";
  Recording in = damprig::test::sample_recording();
  in.data.channel(1)[7] = std::numeric_limits<double>::infinity();
  write_recording(path, in);
  CHECK(listing(dir.path()) == std::vector<std::string>{"trial.h5"});
  const Recording out = read_recording(path);
  damprig::test::check_same_meta(in.meta, out.meta);
  damprig::test::check_same_data(in.data, out.data);
  CHECK(out.gaps == in.gaps);
  CHECK(std::isinf(out.data.channel(1)[7]));
}

TEST_CASE("HDF5 metadata defaults: unknown numbers stay NaN, empty strings stay empty",
          "[acquisition][io]") {
  TempDir dir;
  Recording in;
  in.data = SignalBlock(triaxial_channels(), 10, 5120.0);
  write_recording(dir / "a.h5", in);
  const Recording out = read_recording(dir / "a.h5");
  damprig::test::check_same_meta(in.meta, out.meta);
  CHECK(std::isnan(out.meta.operating_point.rpm));
  CHECK(out.meta.software_version.empty());
  CHECK(out.meta.start_time_utc.empty());
  CHECK(out.gaps.empty());
}

TEST_CASE("h5py and the documented loader read what damprig wrote", "[acquisition][io][scipy]") {
  TempDir dir;
  const auto path = dir / "trial.h5";
  const Recording in = damprig::test::sample_recording();
  write_recording(path, in);
  const auto r = damprig::test::run_process(
      {damprig::test::system_python(),
       (damprig::test::source_dir() / "docs/examples/load_recording.py").string(), path.string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["n_frames"] == in.data.n_samples());
  CHECK(j["n_channels"] == 3);
  CHECK(j["dtype"] == "float32");
  CHECK(j["sample_rate_hz"] == 5120.0);
  CHECK(j["first_sample_index"] == 1000);
  CHECK(j["start_time_utc"] == in.meta.start_time_utc);
  CHECK(j["channel_names"] == std::vector<std::string>{"acc_x", "acc_y", "acc_z"});
  CHECK(j["clean_close"] == true);
  for (std::size_t c = 0; c < 3; ++c) {
    const auto x = in.data.channel(c);
    double sum = 0;
    int nan = 0;
    for (double v : x) {
      if (std::isnan(v)) {
        ++nan;
      } else {
        sum += v;
      }
    }
    // numpy sums pairwise, C++ sequentially: 6000 terms of |x| < 8 differ by ~1e-12.
    CHECK(j["sum"][c].get<double>() == Approx(sum).epsilon(1e-10));
    CHECK(j["nan_count"][c] == nan);
    CHECK(j["first_row"][c].get<double>() == x[0]);
    CHECK(j["last_row"][c].get<double>() == x[x.size() - 1]);
  }
  const auto& m = j["meta"];
  CHECK(m["rig_id"] == in.meta.rig_id);
  CHECK(m["notes"] == in.meta.notes);
  CHECK(m["rpm"] == 1500.0);
  CHECK(m["load_n_m"] == 20.5);
  CHECK(m["damper_kind"] == "particles");
  CHECK(m["damper_bead_diameter_m"] == 0.002);
  CHECK(m["pinion_teeth"] == 23);
  CHECK(m["trial"] == 3);
  CHECK(m["config_toml"] == in.meta.config_toml);
  CHECK(m["extra"]["bearing"] == "6204");
  REQUIRE(j["gaps"].size() == 1);
  CHECK(j["gaps"][0]["start_index"] == 1100);
  CHECK(j["gaps"][0]["length"] == 50);
  CHECK(j["gaps"][0]["cause"] == "sequence_gap");
}

TEST_CASE("a recording that stores the load as load_nm (before the unit rename) still reads",
          "[acquisition][io][scipy]") {
  TempDir dir;
  const auto path = dir / "old.h5";
  const Recording in = damprig::test::sample_recording();
  write_recording(path, in);
  const auto r = damprig::test::run_process({damprig::test::system_python(), "-c",
                                             "import h5py, sys\n"
                                             "g = h5py.File(sys.argv[1], 'r+')['recording']\n"
                                             "g.attrs['load_nm'] = g.attrs['load_n_m']\n"
                                             "del g.attrs['load_n_m']\n",
                                             path.string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const Recording out = read_recording(path);
  CHECK(out.meta.operating_point.load_n_m == 20.5);
}

TEST_CASE("float WAV round trip is exact, with metadata from the sidecar", "[acquisition][io]") {
  TempDir dir;
  const auto path = dir / "trial.wav";
  const Recording in = damprig::test::sample_recording();
  write_recording(path, in);
  CHECK(listing(dir.path()) == std::vector<std::string>{"trial.wav", "trial.wav.json"});
  const Recording out = read_recording(path);
  damprig::test::check_same_meta(in.meta, out.meta);
  damprig::test::check_same_data(in.data, out.data);
  CHECK(out.gaps == in.gaps);
}

TEST_CASE("PCM WAV and FLAC round trip within half an LSB of the stored full scale",
          "[acquisition][io]") {
  TempDir dir;
  const Recording in = finite_recording();
  for (const auto& [ext, pcm, bits] : {std::tuple{"wav", "pcm16", 16},
                                       {"wav", "pcm24", 24},
                                       {"flac", "pcm16", 16},
                                       {"flac", "pcm24", 24}}) {
    for (double fs : {0.0, 10.0}) {
      INFO(ext << " " << pcm << " full scale " << fs);
      const auto path = dir / fmt::format("t_{}_{}_{}.{}", pcm, fs, bits, ext);
      WriteOptions opt;
      opt.pcm = pcm;
      opt.pcm_full_scale = fs;
      write_recording(path, in, opt);
      const auto sc = nlohmann::json::parse(slurp(path.string() + ".json"));
      const Recording out = read_recording(path);
      damprig::test::check_same_meta(in.meta, out.meta);
      CHECK(out.gaps == in.gaps);
      REQUIRE(out.data.n_samples() == in.data.n_samples());
      for (std::size_t c = 0; c < 3; ++c) {
        const double full = sc["channels"][c]["pcm_full_scale"].get<double>();
        // PCM clips at its integer limits whatever was declared: the channel's full scale is
        // the stored one (docs/signal-conventions.md "Bad data").
        auto expect = in.data.info(c);
        expect.full_scale = full;
        CHECK(out.data.info(c) == expect);
        const double lsb = sc["channels"][c]["pcm_lsb"].get<double>();
        CHECK(lsb == std::ldexp(full, -(bits - 1)));
        if (fs > 0) CHECK(full == fs);
        double worst = 0;
        for (std::size_t i = 0; i < in.data.n_samples(); ++i) {
          worst = std::max(worst, std::abs(out.data.channel(c)[i] - in.data.channel(c)[i]));
        }
        // Rounding to the nearest count: at most half an LSB (plus double rounding).
        CHECK(worst <= 0.5 * lsb * (1 + 1e-9));
        CHECK(worst > 0.0);  // PCM really quantised: the test can fail.
      }
    }
  }
}

TEST_CASE("FLAC refuses float storage, PCM refuses NaN, nothing is left behind",
          "[acquisition][io]") {
  TempDir dir;
  const Recording with_nan = damprig::test::sample_recording();
  CHECK_THROWS_AS(write_recording(dir / "a.flac", with_nan), ConfigError);
  WriteOptions opt;
  opt.pcm = "pcm24";
  try {
    write_recording(dir / "a.wav", with_nan, opt);
    FAIL("NaN written to PCM");
  } catch (const DataError& e) {
    CHECK_THAT(e.what(),
               Catch::Contains("a.wav") && Catch::Contains("sample 100") && Catch::Contains("nan"));
  }
  CHECK_THROWS_AS(write_recording(dir / "a.h5", with_nan, opt), ConfigError);
  CHECK(listing(dir.path()).empty());
  CHECK_THROWS_AS(write_recording(dir / "missing-folder" / "a.h5", with_nan), IoError);
}

TEST_CASE("PCM values beyond a given full scale are clipped with a warning", "[acquisition][io]") {
  TempDir dir;
  const Recording in = finite_recording();
  WriteOptions opt;
  opt.pcm = "pcm16";
  opt.pcm_full_scale = 1.0;
  {
    damprig::test::ExpectWarnings w;
    write_recording(dir / "c.wav", in, opt);
    REQUIRE(w.messages().size() == 1);
    CHECK_THAT(w.messages()[0], Catch::Contains("clipped"));
  }
  const Recording out = read_recording(dir / "c.wav");
  double peak = 0;
  for (double v : out.data.channel(0)) peak = std::max(peak, std::abs(v));
  CHECK(peak <= 1.0);
  CHECK(peak >= 1.0 - std::ldexp(1.0, -15) * 1.0001);
}

TEST_CASE("WAV without sidecar reads with defaults and says so", "[acquisition][io]") {
  TempDir dir;
  const Recording in = finite_recording();
  write_recording(dir / "f.wav", in);
  WriteOptions opt;
  opt.pcm = "pcm16";
  opt.pcm_full_scale = 10.0;
  write_recording(dir / "p.wav", in, opt);
  std::filesystem::remove(dir / "f.wav.json");
  std::filesystem::remove(dir / "p.wav.json");
  CaptureLog log;
  const Recording f = read_recording(dir / "f.wav");
  CHECK(log.contains("no sidecar"));
  CHECK(f.data.sample_rate_hz() == 5120.0);
  CHECK(f.data.info(0).name == "acc_x");
  CHECK(f.data.channel(2)[17] == in.data.channel(2)[17]);
  const Recording p = read_recording(dir / "p.wav");
  CHECK(p.data.info(0).unit == "FS");
  // Fraction of full scale: x / 10 within one 16-bit LSB of 1.0.
  CHECK(p.data.channel(0)[40] == Approx(in.data.channel(0)[40] / 10.0).margin(1.0 / 32768));
}

TEST_CASE("sidecar and WAV header disagreeing on the rate is a DataError", "[acquisition][io]") {
  TempDir dir;
  write_recording(dir / "r.wav", finite_recording());
  auto sc = nlohmann::json::parse(slurp(dir / "r.wav.json"));
  sc["sample_rate_hz"] = 4800.0;
  spit(dir / "r.wav.json", sc.dump());
  try {
    read_recording(dir / "r.wav");
    FAIL("mismatch not detected");
  } catch (const DataError& e) {
    CHECK_THAT(e.what(), Catch::Contains("r.wav") && Catch::Contains("5120 Hz") &&
                             Catch::Contains("4800 Hz"));
  }
  sc["sample_rate_hz"] = 5120.0;
  sc["channels"].erase(2);
  spit(dir / "r.wav.json", sc.dump());
  CHECK_THROWS_AS(read_recording(dir / "r.wav"), DataError);
}

TEST_CASE("CSV round trip is float32-exact with metadata in the sidecar", "[acquisition][io]") {
  TempDir dir;
  const Recording in = damprig::test::sample_recording();
  for (bool time_col : {true, false}) {
    const auto path = dir / (time_col ? "t.csv" : "n.csv");
    WriteOptions opt;
    opt.csv_time_column = time_col;
    write_recording(path, in, opt);
    const Recording out = read_recording(path);
    damprig::test::check_same_meta(in.meta, out.meta);
    damprig::test::check_same_data(in.data, out.data);
    CHECK(out.gaps == in.gaps);
  }
}

TEST_CASE("CSV without sidecar: rate and first index from the time column", "[acquisition][io]") {
  TempDir dir;
  write_recording(dir / "a.csv", finite_recording());
  std::filesystem::remove(dir / "a.csv.json");
  const Recording out = read_recording(dir / "a.csv");
  CHECK(out.data.sample_rate_hz() == 5120.0);
  CHECK(out.data.first_sample_index() == 1000);
  CHECK(out.data.info(1).name == "acc_y");
  CHECK(out.data.info(1).axis == 'y');
  // Without the sidecar the %.9g text is read as printed; as float32 it is exact.
  CHECK(static_cast<float>(out.data.channel(1)[5]) == finite_recording().data.channel(1)[5]);
}

TEST_CASE("CSV exports of DAQ software", "[acquisition][io]") {
  TempDir dir;
  SECTION("semicolons, decimal commas, Time (s) and units in the header") {
    spit(dir / "a.csv",
         "\xEF\xBB\xBF# exported by a DAQ\r\nTime (s);X (m/s^2);Y (m/s^2);Z (m/s^2)\r\n"
         "0,000;1,5;-2;3e-1\r\n0,001;1,25;-2,5;0\r\n0,002;1;-3;0,5\r\n");
    const Recording r = read_recording(dir / "a.csv");
    CHECK(r.data.sample_rate_hz() == 1000.0);
    CHECK(r.data.n_samples() == 3);
    CHECK(r.data.info(0).name == "X");
    CHECK(r.data.info(0).unit == "m/s^2");
    CHECK(r.data.info(2).axis == 'z');
    CHECK(r.data.channel(1)[1] == -2.5);
  }
  SECTION("tabs, rate from a comment, no time column") {
    spit(dir / "b.txt", "% Sample Rate: 2000 Hz\nax\tay\n1\t2\n3\t4\n");
    const Recording r = read_recording(dir / "b.txt");
    CHECK(r.data.sample_rate_hz() == 2000.0);
    CHECK(r.data.n_channels() == 2);
    CHECK(r.data.info(0).axis == 'x');
    CHECK(r.data.channel(1)[1] == 4.0);
  }
  SECTION("whitespace columns without a header") {
    spit(dir / "c.txt", "# sample_rate_hz = 5120\n  1.0   2.0  3.0\n 4 5 6\n");
    const Recording r = read_recording(dir / "c.txt");
    CHECK(r.data.n_channels() == 3);
    CHECK(r.data.info(0).name == "ch0");
    CHECK(r.data.channel(2)[1] == 6.0);
  }
  SECTION("t_s with printed-rounded times still gives the integer rate") {
    std::string text = "t_s,acc\n";
    for (int i = 0; i < 5120; ++i) text += fmt::format("{:.6f},{}\n", i / 5120.0, i);
    spit(dir / "d.csv", text);
    CHECK(read_recording(dir / "d.csv").data.sample_rate_hz() == 5120.0);
  }
}

TEST_CASE("CSV errors name file, line and column", "[acquisition][io]") {
  TempDir dir;
  auto message = [&](const std::string& name, const std::string& text) {
    spit(dir / name, text);
    try {
      read_recording(dir / name);
    } catch (const DataError& e) {
      return std::string(e.what());
    }
    return std::string("no DataError");
  };
  CHECK_THAT(message("a.csv", "t_s,x,y\n0,1,2\n0.5,1,abc\n"),
             Catch::Contains("a.csv:3: column 3 ('y'): 'abc' is not a number"));
  CHECK_THAT(message("b.csv", "t_s,x,y\n0,1,2\n0.5,1\n"),
             Catch::Contains("b.csv:3: 2 columns, expected 3"));
  CHECK_THAT(message("c.csv", "t_s,x\n0,1\n0.5,1\n1.5,1\n2.0,1\n"),
             Catch::Contains("sample-rate mismatch") && Catch::Contains("row 3"));
  CHECK_THAT(message("d.csv", "x,y\n1,2\n"), Catch::Contains("sample rate unknown"));
  CHECK_THAT(message("e.csv", "# only a comment\n"), Catch::Contains("no data rows"));
}

TEST_CASE("bad recording files give one clear IoError naming the file", "[acquisition][io]") {
  TempDir dir;
  auto io_message = [](const std::filesystem::path& p) {
    try {
      read_recording(p);
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("no IoError");
  };
  CHECK_THAT(io_message(dir / "none.h5"), Catch::Contains("none.h5: no such file"));
  spit(dir / "text.h5", "this is not HDF5\n");
  CHECK_THAT(io_message(dir / "text.h5"), Catch::Contains("text.h5: not an HDF5 file"));
  spit(dir / "text.wav", "RIFF????WAVEjunk");
  CHECK_THAT(io_message(dir / "text.wav"), Catch::Contains("text.wav: not a readable WAV"));

  const auto good = dir / "good.h5";
  write_recording(good, damprig::test::sample_recording());
  const std::string bytes = slurp(good);
  SECTION("truncated") {
    spit(dir / "cut.h5", bytes.substr(0, bytes.size() / 2));
    CHECK_THAT(io_message(dir / "cut.h5"),
               Catch::Contains("cut.h5") && Catch::Contains("truncated"));
  }
  SECTION("corrupt superblock bytes") {
    std::string bad = bytes;
    for (std::size_t i = 12; i < 40; ++i) bad[i] = static_cast<char>(0xA5);
    spit(dir / "bad.h5", bad);
    CHECK_THAT(io_message(dir / "bad.h5"), Catch::Contains("bad.h5: not a readable HDF5"));
  }
  SECTION("corrupt object-header bytes") {
    // Every object header (OHDR) of a superblock-v3 file carries a checksum.
    std::string bad = bytes;
    const auto at = bad.find("OHDR", 48);
    REQUIRE(at != std::string::npos);
    for (std::size_t i = at + 8; i < at + 24; ++i) bad[i] = static_cast<char>(bad[i] ^ 0x5A);
    spit(dir / "ohdr.h5", bad);
    CHECK_THAT(io_message(dir / "ohdr.h5"), Catch::StartsWith((dir / "ohdr.h5").string()));
  }
  SECTION("an HDF5 file that is not a recording") {
    // A damprig file with the marker removed stands in for foreign HDF5 files.
    std::string other = bytes;
    const auto at = other.find("damprig-recording");
    REQUIRE(at != std::string::npos);
    other.replace(at, 7, "xxxxxxx");
    spit(dir / "other.h5", other);
    CHECK_THAT(io_message(dir / "other.h5"), Catch::Contains("not a damprig recording"));
  }
}

// Found by bench/fuzz.sh (hdf5 target): the foreign-file reader allocated whatever extent a
// dataset's header claims, so a file of a few kilobytes ended in std::bad_alloc (or, with the
// element count wrapping around, a buffer too small for the read).
TEST_CASE("an HDF5 dataset whose values the file does not store is refused, not allocated",
          "[acquisition][io][scipy]") {
  TempDir dir;
  spit(dir / "make.py", R"(import sys, h5py
def accel(f, **kw):
    d = f.create_dataset("accel", **kw)
    d.attrs["fs"] = 5120.0
    return d
with h5py.File(sys.argv[1] + "/never_written.h5", "w") as f:
    accel(f, shape=(2**40, 3), dtype="f4")
with h5py.File(sys.argv[1] + "/resized.h5", "w") as f:
    accel(f, data=[[1.0, 2.0, 3.0]] * 8, maxshape=(None, 3), chunks=(8, 3)).resize(2**40, axis=0)
with h5py.File(sys.argv[1] + "/one_chunk_unwritten.h5", "w") as f:
    accel(f, data=[[1.0, 2.0, 3.0]] * 8, maxshape=(None, 3), chunks=(8, 3)).resize(16, axis=0)
)");
  const auto r = damprig::test::run_process(
      {damprig::test::system_python(), (dir / "make.py").string(), dir.path().string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  for (const char* name : {"never_written.h5", "resized.h5"}) {
    const auto p = dir / name;
    std::string what = "no IoError";
    try {
      read_recording(p);
    } catch (const IoError& e) {
      what = e.what();
    }
    CHECK_THAT(what, Catch::Contains(p.string()) && Catch::Contains("1099511627776 x 3") &&
                         Catch::Contains("never written"));
  }
  // Unwritten chunks of a dataset that is mostly stored read as the fill value, as before.
  const Recording rec = read_recording(dir / "one_chunk_unwritten.h5");
  CHECK(rec.data.n_samples() == 16);
  CHECK(rec.data.channel(2)[7] == 3.0);
  CHECK(rec.data.channel(2)[8] == 0.0);
}

// Found by bench/fuzz.sh (hdf5 target): a damprig recording whose /data/accel claims more
// columns than its channel attributes list made read_meta allocate a default pulses_per_rev
// list for every claimed column before it compared the counts.
TEST_CASE("a recording whose sample dataset claims more columns than it has channels is refused",
          "[acquisition][io][scipy]") {
  TempDir dir;
  const auto path = dir / "columns.h5";
  spit(dir / "make.py", R"(import sys, h5py, numpy as np
with h5py.File(sys.argv[1], "w") as f:
    f.attrs["format"] = "damprig-recording"
    f.attrs["schema_version"] = np.int64(1)
    d = f.create_dataset("data/accel", shape=(0, 2**33), maxshape=(None, 2**33), chunks=(1, 4096),
                         dtype="f4")
    d.attrs["sample_rate_hz"] = 5120.0
    d.attrs["first_sample_index"] = np.int64(0)
    for key in ("channel_names", "axis_names", "units", "sensor_id"):
        d.attrs[key] = ["x", "y", "z"]
    for key in ("sensitivity_mv_per_g", "scale", "offset", "full_scale"):
        d.attrs[key] = [1.0, 1.0, 1.0]
    f.create_group("summary").attrs["clean_close"] = np.int64(1)
)");
  const auto r = damprig::test::run_process(
      {damprig::test::system_python(), (dir / "make.py").string(), path.string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  std::string what = "no IoError";
  try {
    read_recording(path);
  } catch (const IoError& e) {
    what = e.what();
  }
  CHECK_THAT(what, Catch::Contains(path.string()) &&
                       Catch::Contains("channel attributes list 3 entries for 8589934592 columns"));
}

// Found by bench/fuzz.sh (mat target): the MAT reader took a variable's dimensions from its
// header and allocated the recording for them; libmatio reads a v5 variable whose data is
// shorter than its dimensions without an error, so a damaged header also gave samples made of
// the bytes that follow (here the fs variable) and zeros.
TEST_CASE("a MAT variable claiming more values than the file holds is refused",
          "[acquisition][io][scipy]") {
  TempDir dir;
  const auto path = dir / "damaged.mat";
  spit(dir / "make.py", R"(import sys, numpy as np, scipy.io
scipy.io.savemat(sys.argv[1], {"samples": np.arange(192.0).reshape(64, 3), "fs": 5120.0})
)");
  const auto r = damprig::test::run_process(
      {damprig::test::system_python(), (dir / "make.py").string(), path.string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK(read_recording(path).data.n_samples() == 64);
  // The dimensions element of `samples` (miINT32, 8 bytes: 64, 3), its rows made 2490371.
  std::string bytes = slurp(path);
  const std::string dims("\x05\0\0\0\x08\0\0\0\x40\0\0\0\x03\0\0\0", 16);
  const auto at = bytes.find(dims);
  REQUIRE(at != std::string::npos);
  const std::string rows("\x03\x00\x26\x00", 4);  // 2490371, little endian
  bytes.replace(at + 8, 4, rows);
  spit(path, bytes);
  std::string what = "no IoError";
  try {
    read_recording(path);
  } catch (const IoError& e) {
    what = e.what();
  }
  CHECK_THAT(what, Catch::Contains(path.string()) &&
                       Catch::Contains("variable samples claims 2490371 x 3 values"));
}

// Found by bench/fuzz.sh (mat target, a crash inside libmatio): a MAT v5 export cut short in
// the damprig struct's field names leaves libmatio with a struct of 20 fields and no names,
// and its field lookup then dereferenced the missing names (a segmentation fault).
TEST_CASE("a MAT export cut short in its damprig struct is refused, not looked into",
          "[acquisition][io]") {
  TempDir dir;
  WriteOptions v5;
  v5.mat_version = "5";
  write_recording(dir / "whole.mat", damprig::test::sample_recording(), v5);
  const std::string bytes = slurp(dir / "whole.mat");
  // The struct's field names, each padded to the longest: "format" comes first.
  const auto names = bytes.find(std::string("format\0", 7));
  REQUIRE(names != std::string::npos);
  const auto path = dir / "cut.mat";
  spit(path, bytes.substr(0, names + 100));
  std::string what = "no IoError";
  try {
    read_recording(path);
  } catch (const IoError& e) {
    what = e.what();
  }
  CHECK_THAT(what, Catch::Contains(path.string()) &&
                       Catch::Contains("the damprig struct is damaged"));
}

// Found by bench/fuzz.sh (mat target): a damprig export whose sidecar_json_utf8 field claims
// more bytes than the file holds was converted to doubles at 8 bytes a byte (512 MB for a
// 6 kB file) from what libmatio filled in beyond the field's data.
TEST_CASE("a damprig MAT field claiming more values than the file holds is refused",
          "[acquisition][io]") {
  TempDir dir;
  WriteOptions v5;
  v5.mat_version = "5";
  const auto path = dir / "field.mat";
  write_recording(path, damprig::test::sample_recording(), v5);
  std::string bytes = slurp(path);
  // The field is a uint8 row (array flags: class 9) whose dimensions element (miINT32, 8
  // bytes) follows: 1 x <length of the JSON text>, the length made 2^24.
  const std::string uint8_row("\x06\0\0\0\x08\0\0\0\x09\0\0\0\0\0\0\0\x05\0\0\0\x08\0\0\0\x01\0\0\0",
                              28);
  const auto at = bytes.rfind(uint8_row);
  REQUIRE(at != std::string::npos);
  bytes.replace(at + 28, 4, std::string("\0\0\0\x01", 4));
  spit(path, bytes);
  std::string what = "no IoError";
  try {
    read_recording(path);
  } catch (const IoError& e) {
    what = e.what();
  }
  CHECK_THAT(what, Catch::Contains(path.string()) && Catch::Contains("claims 1 x 16777216 values"));
}

// Found by bench/fuzz.sh (sidecar target): a number beyond a double's range escaped the
// sidecar reader as an internal error (exit 1) without naming the file.
TEST_CASE("a sidecar number beyond a double's range is an IoError naming the sidecar",
          "[acquisition][io]") {
  TempDir dir;
  spit(dir / "x.csv", "t_s,x\n0,1\n0.5,2\n1.0,3\n");
  spit(dir / "x.csv.json", "{\"sample_rate_hz\": 1e999}");
  std::string what = "no IoError";
  try {
    read_recording(dir / "x.csv");
  } catch (const IoError& e) {
    what = e.what();
  }
  CHECK_THAT(what, Catch::Contains("x.csv.json") && Catch::Contains("not valid JSON"));
}
