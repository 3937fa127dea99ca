// Hammer tests end to end: `damprig frf` on a recording with a force channel, `damprig model
// frf`, and `identify --frf` recovering a hidden structure from the model's own FRF.
#include <cmath>
#include <complex>
#include <map>
#include <fstream>
#include <numbers>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/common/recording.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::test;

namespace frf_cli_test {

std::string chung_scene_path() { return (source_dir() / "configs/scenes/chung2023.toml").string(); }

// Four one-sample hammer hits on a digital resonance y = b / a x at 300 Hz.
Recording hammer_recording(bool with_force) {
  const double fs = 5120.0;
  const std::size_t n = 6 * 4096;
  std::vector<ChannelInfo> ch(2);
  ch[0].name = "hammer";
  ch[0].unit = with_force ? "N" : "m/s^2";
  ch[1].name = "acc_y";
  ch[1].axis = 'y';
  Recording rec;
  rec.data = SignalBlock(ch, n, fs);
  auto f = rec.data.channel(0);
  for (std::size_t at : {300u, 5000u, 10000u, 15000u}) f[at] = 150.0;
  const double w0 = 2 * std::numbers::pi * 300.0 / fs, r = 0.99;
  const double a1 = -2 * r * std::cos(w0), a2 = r * r;
  auto y = rec.data.channel(1);
  for (std::size_t i = 0; i < n; ++i) {
    y[i] = 0.4 * f[i] - (i >= 1 ? a1 * y[i - 1] : 0.0) - (i >= 2 ? a2 * y[i - 2] : 0.0);
  }
  rec.meta.axes.horizontal = 'x';
  rec.meta.axes.vertical = 'y';
  rec.meta.axes.axial = 'z';
  return rec;
}

std::complex<double> exact(double f_hz) {
  const double fs = 5120.0, w0 = 2 * std::numbers::pi * 300.0 / fs, r = 0.99;
  const std::complex<double> zi = std::exp(std::complex<double>(0, -2 * std::numbers::pi * f_hz / fs));
  return 0.4 / (1.0 - 2 * r * std::cos(w0) * zi + r * r * zi * zi);
}

// A single-DOF accelerance, m = 1.2 kg, k = 4e6 N/m, 2 % damping (f_n = 290.6 Hz), in
// (m/s^2)/N: A = -w^2 / (k - m w^2 + i c w). The UFF files below hold it in g/N.
std::complex<double> accelerance(double f_hz) {
  const double m = 1.2, k = 4e6, c = 2 * 0.02 * std::sqrt(k * m);
  const double w = 2 * std::numbers::pi * f_hz;
  return -w * w / std::complex<double>(k - m * w * w, c * w);
}

// The coherence the files carry with the driving-point FRF.
double coherence(double f_hz) { return 0.99 - 0.1 * (f_hz / 1000) * (f_hz / 1000); }

// UFF files as a modal package exports them, written by Debian's python3 in the SDRC fixed
// formats (ASCII dataset 58, complex double ordinates in 4E20.12, even abscissa 0-1000 Hz
// in 1.25 Hz steps), behind a dataset 151 header and a 164 units dataset:
//  two.uff: the driving-point FRF n1_+y / n1_+y with its coherence, and a cross FRF
//           n2_-y / n1_+y holding -0.5 A (the +y response is 0.5 A);
//  one.UNV: the driving-point FRF alone;
//  lbf.uff: an FRF per lbf; trans.uff: a transmissibility only; unsorted.uff: an FRF on an
//  uneven abscissa whose frequencies go back;
//  hammer.uff: no FRF but the time histories of a hammer test (hammer_recording's hits).
void write_uff_files(const std::filesystem::path& dir) {
  const char* script = R"(
import math, sys
d = sys.argv[1]
m, k = 1.2, 4e6
c = 2 * 0.02 * math.sqrt(k * m)
g = 9.80665
df, n = 1.25, 801
freqs = [i * df for i in range(n)]

def acc(f):
    w = 2 * math.pi * f
    return -w * w / complex(k - m * w * w, c * w)

def header151():
    return ("    -1\n   151\nsdof model\nNONE\nsynthetic modal export\n"
            "01-Mar-24 10:00:00\n01-Mar-24 10:00:00\n    -1\n")

def units164():
    return ("    -1\n   164\n         1SI - mks (Newton)      2\n"
            "    1.00000000000000000D+00    1.00000000000000000D+00    1.00000000000000000D+00\n"
            "    2.73150000000000000D+02\n    -1\n")

def axis(t, label, unit):
    return "%10d%5d%5d%5d %-20s %-20s\n" % (t, 0, 0, 0, label, unit)

def ds58(id1, ftype, node, dirn, ref, refdir, values, complex_values=True,
         ordinate=(12, "Acceleration", "g"), denominator=(13, "Force", "N"), x=None):
    s = "    -1\n    58\n%s\nNONE\n01-Mar-24 10:00:00\nNONE\nNONE\n" % id1
    s += "%5d%10d%5d%10d %-10s%10d%4d %-10s%10d%4d\n" % (
        ftype, 1, 0, 0, "NONE", node, dirn, "NONE", ref, refdir)
    even = x is None
    s += "%10d%10d%10d%13.5E%13.5E%13.5E\n" % (
        6 if complex_values else 4, len(values), 1 if even else 0, 0.0, df if even else 0.0, 0.0)
    s += axis(18, "Frequency", "Hz") + axis(*ordinate) + axis(*denominator)
    s += axis(0, "NONE", "NONE")
    if even:
        flat = []
        for v in values:
            flat += [v.real, v.imag] if complex_values else [v]
        for i in range(0, len(flat), 4):
            s += "".join("%20.12E" % v for v in flat[i:i + 4]) + "\n"
    else:
        for xi, v in zip(x, values):   # E13.5,2E20.12 per point
            s += "%13.5E%20.12E%20.12E\n" % (xi, v.real, v.imag)
    return s + "    -1\n"

driving = ds58("Driving point H1", 4, 1, 2, 1, 2, [acc(f) / g for f in freqs])
coh = ds58("Driving point coherence", 6, 1, 2, 1, 2,
           [0.99 - 0.1 * (f / 1000) ** 2 for f in freqs], complex_values=False,
           ordinate=(0, "Coherence", "NONE"), denominator=(0, "NONE", "NONE"))
cross = ds58("Cross point H1", 4, 2, -2, 1, 2, [-0.5 * acc(f) / g for f in freqs])
open(d + "/two.uff", "w").write(header151() + units164() + driving + coh + cross)
open(d + "/one.UNV", "w").write(header151() + driving)
open(d + "/lbf.uff", "w").write(
    ds58("Per pound", 4, 1, 2, 1, 2, [acc(f) / g for f in freqs], denominator=(13, "Force", "lbf")))
open(d + "/trans.uff", "w").write(
    ds58("Transmissibility", 5, 2, 2, 1, 2, [complex(0.5, 0.0)] * n,
         ordinate=(12, "Acceleration", "g"), denominator=(12, "Acceleration", "g")))
xs = [10.0, 20.0, 15.0, 30.0]
open(d + "/unsorted.uff", "w").write(
    ds58("Unsorted", 4, 1, 2, 1, 2, [acc(f) / g for f in xs], x=xs))

# A hammer test as time histories (function type 1): the hits of hammer_recording() in N at
# n1_+y, the response of its digital resonance in g at n2_+y.
fs, ns = 5120, 6 * 4096
force = [0.0] * ns
for at in (300, 5000, 10000, 15000):
    force[at] = 150.0
w0, r = 2 * math.pi * 300 / fs, 0.99
a1, a2 = -2 * r * math.cos(w0), r * r
y = [0.0] * ns
for i in range(ns):
    y[i] = 0.4 * force[i] - (a1 * y[i - 1] if i >= 1 else 0.0) - (a2 * y[i - 2] if i >= 2 else 0.0)

def time58(id1, node, values, ordinate):
    s = "    -1\n    58\n%s\nNONE\n01-Mar-24 10:00:00\nNONE\nNONE\n" % id1
    s += "%5d%10d%5d%10d %-10s%10d%4d %-10s%10d%4d\n" % (1, 1, 0, 0, "NONE", node, 2, "NONE", 0, 0)
    s += "%10d%10d%10d%13.5E%13.5E%13.5E\n" % (4, ns, 1, 0.0, 1.0 / fs, 0.0)
    s += axis(17, "Time", "s") + axis(*ordinate) + axis(0, "NONE", "NONE") + axis(0, "NONE", "NONE")
    for i in range(0, ns, 4):
        s += "".join("%20.12E" % v for v in values[i:i + 4]) + "\n"
    return s + "    -1\n"

open(d + "/hammer.uff", "w").write(time58("Hammer", 1, force, (13, "Force", "N")) +
                                   time58("Response", 2, [v / g for v in y],
                                          (12, "Acceleration", "g")))
print("ok")
)";
  std::ofstream(dir / "make_uff.py") << script;
  const auto py = damprig::test::run_process(
      {damprig::test::system_python(), (dir / "make_uff.py").string(), dir.string()});
  INFO(py.err);
  REQUIRE(py.exit_code == 0);
}

// The rows of an FRF file damprig wrote: frequency, H1 and, when present, coherence.
struct FrfRows {
  bool has_coherence = false;
  std::vector<double> f, coh;
  std::vector<std::complex<double>> h;
};

FrfRows read_rows(const std::filesystem::path& path) {
  FrfRows r;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line.starts_with("frequency_hz")) {
      r.has_coherence = line.find("coherence") != std::string::npos;
      continue;
    }
    double f, re, im, mag, ph, coh = 0.0;
    const int n =
        std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &f, &re, &im, &mag, &ph, &coh);
    REQUIRE(n == (r.has_coherence ? 6 : 5));
    r.f.push_back(f);
    r.h.emplace_back(re, im);
    r.coh.push_back(coh);
  }
  return r;
}

}  // namespace frf_cli_test


TEST_CASE("damprig frf: hammer hits in a recording give the system's FRF file, and a recording "
          "without a force channel is refused",
          "[cli]") {
  TempDir dir("damprig-frf-cli");
  acquisition::write_recording(dir / "hammer.h5", frf_cli_test::hammer_recording(true));
  const auto r = run_process({cli_path().string(), "--json", "frf", (dir / "hammer.h5").string(),
                              "--record", "0.8", "--pre-trigger", "0.002", "--force-window",
                              "0.005", "-o", (dir / "h.csv").string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["averages"] == 4);
  CHECK(j["rejected"] == 0);
  REQUIRE(!j["peaks"].empty());
  CHECK(j["peaks"][0]["frequency_hz"].get<double>() == Approx(300.0).margin(2.0));
  // The file's rows agree with the exact response of the digital system.
  std::ifstream in(dir / "h.csv");
  std::string line;
  int rows = 0;
  double worst = 0.0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || line.starts_with("frequency_hz")) continue;
    double f, re, im;
    REQUIRE(std::sscanf(line.c_str(), "%lf,%lf,%lf", &f, &re, &im) == 3);
    worst = std::max(worst, std::abs(std::complex<double>(re, im) - frf_cli_test::exact(f)) / std::abs(frf_cli_test::exact(f)));
    ++rows;
  }
  CHECK(rows == 4096 / 2 + 1);
  // The recording stores float32 samples: agreement to their precision.
  CHECK(worst < 1e-5);

  acquisition::write_recording(dir / "no_force.h5", frf_cli_test::hammer_recording(false));
  const auto bad = run_process({cli_path().string(), "frf", (dir / "no_force.h5").string()});
  CHECK(bad.exit_code == 5);
  CHECK_THAT(bad.err, Catch::Contains("no_force.h5") && Catch::Contains("no force channel"));
}

TEST_CASE("identify --frf recovers hidden isolator and bearing stiffness from a hammer test "
          "at the sensor, and refuses an FRF whose frequencies do not increase",
          "[cli][slow]") {
  TempDir dir("damprig-identify-frf");
  const auto truth = (dir / "truth.csv").string();
  // The truth: isolators 1.5x and bearings 1.3x the scene's values.
  auto m = run_process({cli_path().string(), "--quiet", "model", "frf", frf_cli_test::chung_scene_path(), "--f-max", "1300",
                        "--set", "gearbox.isolator_stiffness_x_n_per_m=3e6", "--set",
                        "gearbox.isolator_stiffness_y_n_per_m=3e6", "--set",
                        "gearbox.isolator_stiffness_rocking_n_m_per_rad=1.2e5", "--set",
                        "pinion.bearing_stiffness_n_per_m=2.6e8", "--set",
                        "gear.bearing_stiffness_n_per_m=1.95e8", "-o", truth});
  INFO(m.err);
  REQUIRE(m.exit_code == 0);
  const auto result = (dir / "id.json").string();
  auto r = run_process({cli_path().string(), "--quiet", "identify", "--scene", frf_cli_test::chung_scene_path(), "--frf",
                        truth, "--fit", "isolator_stiffness_scale,bearing_stiffness_scale",
                        "--frf-band", "10,1200", "--evaluations", "80",
                        "--threads", "2", "-o", result});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(slurp(result));
  REQUIRE(j["identified_from_frf"]["frequency_hz"].size() == 24);
  std::map<std::string, nlohmann::json> p;
  for (const auto& x : j["parameters"]) p[x["name"].get<std::string>()] = x;
  for (const auto& [name, value] :
       {std::pair{"isolator_stiffness_scale", 1.5}, std::pair{"bearing_stiffness_scale", 1.3}}) {
    INFO(name << " " << p[name].dump());
    CHECK(p[name]["identifiable"].get<bool>());
    CHECK(p[name]["estimate"].get<double>() == Approx(value).epsilon(0.03));
  }

  std::ofstream(dir / "bad.csv") << "frequency_hz,re,im\n10,0.1,0\n30,0.2,0\n20,0.1,0\n";
  auto bad = run_process({cli_path().string(), "identify", "--scene", frf_cli_test::chung_scene_path(), "--frf",
                          (dir / "bad.csv").string(), "-o", (dir / "bad.json").string()});
  CHECK(bad.exit_code == 5);
  CHECK_THAT(bad.err, Catch::Contains("bad.csv:4") && Catch::Contains("strictly increasing"));
}

TEST_CASE("damprig frf reads an FRF and its coherence from a UFF dataset 58 file, chosen by "
          "its response DOF, in (m/s^2)/N along +axis",
          "[cli][io]") {
  namespace t = frf_cli_test;
  TempDir dir("damprig-frf-uff");
  t::write_uff_files(dir.path());
  const auto two = (dir / "two.uff").string();

  // The driving point: g/N to (m/s^2)/N, its coherence carried.
  auto r = run_process({cli_path().string(), "--json", "frf", two, "--response-channel", "n1_+y",
                        "-o", (dir / "h.csv").string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["estimator"] == "uff58");
  CHECK(j["averages"] == 0);
  CHECK(j["bins"] == 801);
  CHECK(j["df_hz"].get<double>() == Approx(1.25).epsilon(1e-12));
  REQUIRE(!j["peaks"].empty());
  // The accelerance peaks at f_n (1 + zeta^2) = 290.7 Hz: within a bin of 1.25 Hz.
  CHECK(j["peaks"][0]["frequency_hz"].get<double>() == Approx(290.7).margin(1.25));
  const auto rows = t::read_rows(dir / "h.csv");
  REQUIRE(rows.has_coherence);
  REQUIRE(rows.f.size() == 801);
  double worst = 0.0, worst_coh = 0.0;
  for (std::size_t i = 0; i < rows.f.size(); ++i) {
    CHECK(rows.f[i] == Approx(1.25 * static_cast<double>(i)).margin(1e-9));
    const auto exact = t::accelerance(rows.f[i]);
    // A is exactly 0 at 0 Hz, where a relative error means nothing.
    if (i > 0) worst = std::max(worst, std::abs(rows.h[i] - exact) / std::abs(exact));
    worst_coh = std::max(worst_coh, std::abs(rows.coh[i] - t::coherence(rows.f[i])));
  }
  CHECK(std::abs(rows.h[0]) == 0.0);
  // The file keeps 13 digits (E20.12), the FRF file writes 10 (%.10g) per part: each part
  // within 5e-10 of itself, |H| within sqrt(2) of that.
  CHECK(worst < 1e-9);
  CHECK(worst_coh < 1e-9);

  // The cross FRF is stored along -y: read along +y it is +0.5 A, with no coherence of its own.
  r = run_process({cli_path().string(), "--quiet", "frf", two, "--response-channel", "n2_+y",
                   "-o", (dir / "cross.csv").string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto cross = t::read_rows(dir / "cross.csv");
  CHECK_FALSE(cross.has_coherence);
  REQUIRE(cross.f.size() == 801);
  for (std::size_t i = 1; i < cross.f.size(); i += 40) {
    INFO(cross.f[i] << " Hz");
    const auto exact = 0.5 * t::accelerance(cross.f[i]);
    CHECK(std::abs(cross.h[i] - exact) < 1e-9 * std::abs(exact));
  }

  // Two FRFs and no DOF named: refused, listing both.
  const auto both = run_process({cli_path().string(), "frf", two});
  CHECK(both.exit_code == 5);
  CHECK_THAT(both.err,
             Catch::Contains("two.uff") && Catch::Contains("2 FRFs") &&
                 Catch::Contains("response n1_+y reference n1_+y 'Driving point H1'") &&
                 Catch::Contains("response n2_-y reference n1_+y 'Cross point H1'") &&
                 Catch::Contains("--response-channel"));
  // A DOF the file does not have.
  const auto none = run_process({cli_path().string(), "frf", two, "--response-channel", "n3_+z"});
  CHECK(none.exit_code == 5);
  CHECK_THAT(none.err, Catch::Contains("no FRF with response n3_+z"));
}

TEST_CASE("damprig frf refuses UFF FRFs per lbf, a transmissibility and frequencies that go back",
          "[cli][io]") {
  TempDir dir("damprig-frf-uff-bad");
  frf_cli_test::write_uff_files(dir.path());
  const auto lbf = run_process({cli_path().string(), "frf", (dir / "lbf.uff").string()});
  CHECK(lbf.exit_code == 5);
  CHECK_THAT(lbf.err, Catch::Contains("lbf.uff") && Catch::Contains("force unit 'lbf'") &&
                          Catch::Contains("per N"));
  const auto trans = run_process({cli_path().string(), "frf", (dir / "trans.uff").string()});
  CHECK(trans.exit_code == 5);
  CHECK_THAT(trans.err, Catch::Contains("trans.uff") &&
                            Catch::Contains("transmissibility (type 5)") &&
                            Catch::Contains("type 4"));
  const auto unsorted = run_process({cli_path().string(), "frf", (dir / "unsorted.uff").string()});
  CHECK(unsorted.exit_code == 5);
  CHECK_THAT(unsorted.err, Catch::Contains("unsorted.uff") && Catch::Contains("15 Hz at point 3") &&
                               Catch::Contains("strictly increasing"));
}

TEST_CASE("identify --frf takes a UFF file with one FRF, and refuses one with two", "[cli][io]") {
  namespace t = frf_cli_test;
  TempDir dir("damprig-identify-uff");
  t::write_uff_files(dir.path());
  // A few evaluations: what is checked is the FRF the fit reads, not the fit.
  const auto result = (dir / "id.json").string();
  const auto r = run_process({cli_path().string(), "--quiet", "identify", "--scene",
                              t::chung_scene_path(), "--frf", (dir / "one.UNV").string(), "--fit",
                              "isolator_stiffness_scale", "--frf-band", "10,1000",
                              "--evaluations", "10", "--threads", "2", "-o", result});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(slurp(result));
  const auto& bins = j["identified_from_frf"]["frequency_hz"];
  REQUIRE(bins.size() == 24);
  std::vector<double> measured;
  for (const auto& f : j["features"]) {
    if (f["condition"] == "frf") measured.push_back(f["measured"].get<double>());
  }
  REQUIRE(measured.size() == bins.size());
  // The fitted |H| at each bin is the file's, in (m/s^2)/N: 13 digits in the file, the
  // result's JSON keeps them all.
  for (std::size_t i = 0; i < measured.size(); ++i) {
    const double f = bins[i].get<double>();
    INFO(f << " Hz");
    CHECK(measured[i] == Approx(std::abs(t::accelerance(f))).epsilon(1e-11));
  }
  const auto two = run_process({cli_path().string(), "identify", "--scene", t::chung_scene_path(),
                                "--frf", (dir / "two.uff").string(), "-o",
                                (dir / "two.json").string()});
  CHECK(two.exit_code == 5);
  CHECK_THAT(two.err, Catch::Contains("two.uff: 2 FRFs") && Catch::Contains("for identify --frf"));
}

TEST_CASE("damprig frf estimates the FRF of a hammer test stored as UFF time histories",
          "[cli][io]") {
  TempDir dir("damprig-frf-uff-time");
  frf_cli_test::write_uff_files(dir.path());
  const auto r = run_process({cli_path().string(), "--json", "frf",
                              (dir / "hammer.uff").string(), "--record", "0.8", "--pre-trigger",
                              "0.002", "--force-window", "0.005", "-o", (dir / "h.csv").string()});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const auto j = nlohmann::json::parse(r.out);
  CHECK(j["estimator"] == "impacts");
  CHECK(j["averages"] == 4);
  const auto rows = frf_cli_test::read_rows(dir / "h.csv");
  REQUIRE(rows.f.size() == 4096 / 2 + 1);
  double worst = 0.0;
  for (std::size_t i = 0; i < rows.f.size(); ++i) {
    const auto exact = frf_cli_test::exact(rows.f[i]);
    worst = std::max(worst, std::abs(rows.h[i] - exact) / std::abs(exact));
  }
  // The response went through g with 13 digits and the FRF file keeps 10.
  CHECK(worst < 1e-8);
}
