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
