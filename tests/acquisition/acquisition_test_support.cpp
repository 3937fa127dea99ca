#include "acquisition_test_support.hpp"

#include <cmath>

#include <catch2/catch.hpp>

#include "damprig/acquisition/recording_io.hpp"

namespace damprig::test {
namespace {
// As the CLI's main() does, before any test touches HDF5: the tests that damage files on
// purpose leave handles HDF5 cannot close, and its teardown at exit would print about them.
const bool kHdf5Prepared = (acquisition::prepare_hdf5_for_process(), true);

bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }
}  // namespace

Recording sample_recording(std::size_t n_frames) {
  Recording r;
  auto& m = r.meta;
  m.start_time_utc = "2026-03-04T05:06:07.123456Z";
  m.start_time_unix_ns = 1772600767123456789LL;
  m.rig_id = "rig-2";
  m.campaign = "bead-sweep";
  m.condition_id = "rpm1500_load20_steel2mm";
  m.trial = 3;
  m.operator_name = "A. Tester";
  m.notes = "line one\nline two, with \"quotes\" and ünïcode";
  m.source = "siggen://default";
  m.operating_point = {1500.0, 20.5, 3220.0};
  m.damper = {"particles", "steel", 0.002, 0.6, 4};
  m.gears = {23, 41, "output"};
  m.axes = {'y', 'z', 'x'};
  m.software_version = "0.1.0";
  m.git_hash = "abcdef123456";
  m.config_toml = "[rig]\nname = \"rig-2\"\nsample_rate_hz = 5120\n";
  m.extra = {{"room_temperature_c", "21.5"}, {"bearing", "6204"}};
  auto ch = triaxial_channels("SN-1234", 100.0);
  ch[0].full_scale = 490.0;
  ch[1].offset = 0.25;
  ch[2].scale = 0.5;
  r.data = SignalBlock(ch, n_frames, 5120.0, 1000);
  for (std::size_t c = 0; c < 3; ++c) {
    auto x = r.data.channel(c);
    for (std::size_t i = 0; i < n_frames; ++i) {
      // float32-representable values so every float format can be exact.
      x[i] = static_cast<float>(std::sin(0.01 * static_cast<double>(i) * (c + 1)) * (5.0 + c) +
                                0.1 * static_cast<double>(c));
    }
  }
  // Samples [1100, 1150) lost: NaN rows plus a gap entry.
  if (n_frames < 150) return r;
  for (std::size_t c = 0; c < 3; ++c) {
    for (std::size_t i = 100; i < 150; ++i) r.data.channel(c)[i] = kNaN;
  }
  r.gaps.push_back({1100, 50, GapCause::kSequenceGap});
  return r;
}

void check_same_meta(const RecordingMeta& a, const RecordingMeta& b) {
  CHECK(a.start_time_utc == b.start_time_utc);
  CHECK(a.start_time_unix_ns == b.start_time_unix_ns);
  CHECK(a.rig_id == b.rig_id);
  CHECK(a.campaign == b.campaign);
  CHECK(a.condition_id == b.condition_id);
  CHECK(a.trial == b.trial);
  CHECK(a.operator_name == b.operator_name);
  CHECK(a.notes == b.notes);
  CHECK(a.source == b.source);
  CHECK(same(a.operating_point.rpm, b.operating_point.rpm));
  CHECK(same(a.operating_point.load_n_m, b.operating_point.load_n_m));
  CHECK(same(a.operating_point.power_w, b.operating_point.power_w));
  CHECK(a.damper.kind == b.damper.kind);
  CHECK(a.damper.material == b.damper.material);
  CHECK(same(a.damper.bead_diameter_m, b.damper.bead_diameter_m));
  CHECK(same(a.damper.fill_ratio, b.damper.fill_ratio));
  CHECK(a.damper.holes == b.damper.holes);
  CHECK(a.gears.pinion_teeth == b.gears.pinion_teeth);
  CHECK(a.gears.gear_teeth == b.gears.gear_teeth);
  CHECK(a.gears.rpm_shaft == b.gears.rpm_shaft);
  CHECK(a.axes.horizontal == b.axes.horizontal);
  CHECK(a.axes.vertical == b.axes.vertical);
  CHECK(a.axes.axial == b.axes.axial);
  CHECK(a.software_version == b.software_version);
  CHECK(a.git_hash == b.git_hash);
  CHECK(a.config_toml == b.config_toml);
  CHECK(a.extra == b.extra);
}

void check_same_data(const SignalBlock& a, const SignalBlock& b) {
  REQUIRE(a.n_channels() == b.n_channels());
  REQUIRE(a.n_samples() == b.n_samples());
  CHECK(a.sample_rate_hz() == b.sample_rate_hz());
  CHECK(a.first_sample_index() == b.first_sample_index());
  for (std::size_t c = 0; c < a.n_channels(); ++c) {
    CHECK(a.info(c) == b.info(c));
    std::size_t mismatches = 0;
    for (std::size_t i = 0; i < a.n_samples(); ++i) {
      if (!same(a.channel(c)[i], b.channel(c)[i])) ++mismatches;
    }
    CHECK(mismatches == 0);
  }
}

}  // namespace damprig::test

// HDF5 1.10.8 cannot release a file whose root object header failed its checksum (it says
// "infinite loop closing library" at exit): the one allocation it then leaks is the
// library's, not damprig's. The corrupt-header test provokes exactly that.
extern "C" const char* __lsan_default_suppressions() { return "leak:libhdf5_serial.so\n"; }
