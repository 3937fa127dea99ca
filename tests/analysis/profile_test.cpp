#include "damprig/analysis/profile.hpp"

#include <fstream>
#include <sstream>

#include <catch2/catch.hpp>

#include "damprig/analysis/butterworth.hpp"
#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::analysis;

TEST_CASE("profile: the built-in chung2023 profile is the shipped file") {
  std::ifstream in(test::source_dir() / "configs" / "analysis" / "chung2023.toml");
  std::stringstream ss;
  ss << in.rdbuf();
  CHECK(ss.str() == std::string(builtin_chung2023_text()));
  const auto p = chung2023_profile();
  CHECK(p.name == "chung2023");
  CHECK(p.sample_rate_hz == 5120.0);
  CHECK(p.segment.mode == "middle");
  CHECK(p.segment.duration_s == 10.0);
  REQUIRE(p.filters.size() == 2);
  CHECK(p.filters[0].band == FilterBand::kHighPass);
  CHECK(p.filters[0].corners_hz[0] == 2.0);
  CHECK(p.filters[1].corners_hz[0] == 2000.0);
  CHECK(p.welch.nperseg == 8192);
  CHECK(p.gmf_band_bins == 2);
  CHECK(p.expected_trials == 5);
  const auto f = design_filters(p, 5120);
  REQUIRE(f.size() == 1);  // cascade
  CHECK(f[0].sos.n_sections() == 4);
  // Per-pass corners: the zero-phase gain at 2 Hz is 0.5 times the LP's (~1) gain.
  CHECK(std::norm(frequency_response(f[0].sos, 2.0, 5120)) == Approx(0.5).epsilon(1e-6));
}

TEST_CASE("profile: strict reading names the file, key and range") {
  std::string text(builtin_chung2023_text());
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const auto pos = t.find(from);
    REQUIRE(pos != std::string::npos);
    t.replace(pos, from.size(), to);
    return parse_config(t, "bad.toml");
  };
  try {
    load_profile(with("nperseg = 8192", "npersegg = 8192"));
    FAIL("no throw");
  } catch (const ConfigError& e) {
    CHECK_THAT(e.what(), Catch::Contains("bad.toml") && Catch::Contains("npersegg") &&
                             Catch::Contains("nperseg"));
  }
  CHECK_THROWS_AS(load_profile(with("noverlap = 4096", "noverlap = 8192")), ConfigError);
  CHECK_THROWS_AS(load_profile(with("policy = \"refuse\"", "policy = \"ignore\"")), ConfigError);
  // The -3 dB option moves the per-pass corner of the high pass to 1.7914 Hz.
  const auto p = load_profile(with("corner_definition = \"per_pass\"   # per_pass",
                                   "corner_definition = \"zero_phase_minus3db\" #"));
  const auto f = design_filters(p, 5120);
  CHECK(f[0].design_corners_hz[0][0] == Approx(1.7914).margin(1e-4));
  CHECK(std::norm(frequency_response(f[0].sos, 2.0, 5120)) == Approx(std::sqrt(0.5)).epsilon(1e-6));
}
