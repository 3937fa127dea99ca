// Every driver passes the same contract: its descriptor matches its blocks, the sample
// index is contiguous or the gap is reported, stop() is idempotent, overruns surface.
#include <fstream>
#include <functional>
#include <thread>

#include <catch2/catch.hpp>

#include "damprig/acquisition/drivers.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/acquisition/signal_generator.hpp"
#include "damprig/acquisition/udp_sensor.hpp"
#include "damprig/common/errors.hpp"
#include "driver_contract.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::acquisition;

namespace {

using Stream = test::DrainedStream;
using test::drain;

struct Case {
  std::string name;
  std::string uri;                                      // clean stream
  std::string lossy_uri;                                // stream with injected overruns ("" = none)
  std::function<std::thread(const std::string&)> feed;  // starts a producer for udp
};

void check_contract(const Case& c, const test::TempDir& dir) {
  (void)dir;
  const DriverRegistry reg = [] {
    DriverRegistry r;
    register_acquisition_drivers(r);
    return r;
  }();
  INFO("driver " << c.name);
  {
    auto d = reg.open(c.uri);
    d->stop();  // stop before start is harmless
    const auto desc = d->describe();
    CHECK(desc.sample_rate_hz > 0);
    CHECK(!desc.channels.empty());
    d->start();
    std::thread feeder;
    if (c.feed) feeder = c.feed(d->describe().uri);
    Stream s = drain(*d, 5120 * 2);
    if (feeder.joinable()) feeder.join();
    d->stop();
    d->stop();  // idempotent
    CHECK(s.consistent);
    CHECK(s.contiguous);
    CHECK(s.lost == 0);
    CHECK(s.frames >= 5120);
  }
  if (!c.lossy_uri.empty()) {
    auto d = reg.open(c.lossy_uri);
    d->start();
    std::thread feeder;
    if (c.feed) feeder = c.feed(d->describe().uri + "#lossy");
    Stream s = drain(*d, 5120 * 2);
    if (feeder.joinable()) feeder.join();
    d->stop();
    CHECK(s.consistent);
    CHECK(s.contiguous);
    CHECK(s.lost > 0);  // the overrun surfaced as gaps
  }
}

std::thread udp_feeder(const std::string& uri) {
  const bool lossy = uri.find("#lossy") != std::string::npos;
  const std::string target = uri.substr(6, uri.find('#') - 6);  // after "udp://"
  return std::thread([target, lossy] {
    EmulatorConfig cfg;
    cfg.host = target.substr(0, target.rfind(':'));
    cfg.port = std::stoi(target.substr(target.rfind(':') + 1));
    cfg.faults.loss = lossy ? 0.1 : 0.0;
    cfg.faults.seed = 3;
    const SignalSpec default_spec;
    SignalGenerator gen(default_spec);
    std::int64_t n = 0;
    run_sensor_emulator(
        cfg,
        [&](SignalBlock& b) {
          if (n >= 5120 * 2) return false;
          b = gen.next(512);
          n += 512;
          return true;
        },
        gen.channels(), 5120.0);
  });
}

}  // namespace

TEST_CASE("driver conformance: siggen", "[driver][conformance]") {
  test::TempDir dir;
  check_contract({"siggen",
                  "siggen://?duration_s=2",
                  "siggen://?duration_s=2&drop_every=3&drop_frames=100",
                  {}},
                 dir);
}

TEST_CASE("driver conformance: file replay, gaps replayed as gaps", "[driver][conformance][io]") {
  test::TempDir dir;
  const SignalSpec default_spec;
  SignalGenerator gen(default_spec);
  Recording clean;
  clean.data = gen.next(5120 * 2);
  write_recording(dir / "clean.h5", clean);
  Recording holed = clean;
  for (std::size_t c = 0; c < 3; ++c)
    for (std::size_t i = 1000; i < 1300; ++i) holed.data.channel(c)[i] = kNaN;
  holed.gaps = {{1000, 300, GapCause::kSequenceGap}};
  write_recording(dir / "holed.h5", holed);
  check_contract({"file",
                  "file://" + (dir / "clean.h5").string(),
                  "file://" + (dir / "holed.h5").string(),
                  {}},
                 dir);
}

TEST_CASE("driver conformance: udp with the sensor emulator", "[driver][conformance]") {
  test::TempDir dir;
  check_contract({"udp", "udp://127.0.0.1:0", "udp://127.0.0.1:0", udp_feeder}, dir);
}

TEST_CASE("driver conformance: alsa through a file PCM, bit-exact", "[driver][conformance][io]") {
  test::TempDir dir;
  const std::int64_t frames = 5120 * 2;
  std::vector<std::int32_t> raw(static_cast<std::size_t>(frames) * 3);
  for (std::size_t i = 0; i < raw.size(); ++i)
    raw[i] = static_cast<std::int32_t>(i * 977) - (1 << 30);
  std::ofstream(dir / "in.raw", std::ios::binary)
      .write(reinterpret_cast<const char*>(raw.data()),
             static_cast<std::streamsize>(raw.size() * 4));
  // A private ALSA configuration: a file PCM reading in.raw, with no sound card at all.
  std::ofstream(dir / "asound.conf")
      << "pcm.replay {\n type file\n slave.pcm { type null }\n"
      << " file \"/dev/null\"\n infile \"" << (dir / "in.raw").string() << "\"\n format raw\n}\n";
  const std::string uri = "alsa://replay?config=" + (dir / "asound.conf").string() +
                          "&frames=" + std::to_string(frames) +
                          "&sensitivity_mv_per_g=100&full_scale_v=5";
  // No overrun can be provoked without a real device: the xrun path is exercised on hardware.
  check_contract({"alsa", uri, "", {}}, dir);

  DriverRegistry reg;
  register_acquisition_drivers(reg);
  auto d = reg.open(uri);
  d->start();
  SignalBlock b;
  std::int64_t pos = 0;
  bool exact = true;
  // counts / 2^31 * 5 V / 0.1 V/g * 9.80665 m/s^2 per g
  const double scale = 5.0 / 2147483648.0 / 0.1 * 9.80665;
  while (pos < frames) {
    auto r = d->read(b, std::chrono::milliseconds(200));
    if (r.status == ReadStatus::kEndOfStream) break;
    for (std::size_t i = 0; i < b.n_samples(); ++i)
      for (std::size_t c = 0; c < 3; ++c)
        exact &= b.channel(c)[i] == scale * raw[(static_cast<std::size_t>(pos) + i) * 3 + c];
    pos += static_cast<std::int64_t>(b.n_samples());
  }
  CHECK(pos == frames);
  CHECK(exact);
  CHECK(d->describe().channels[0].sensitivity_mv_per_g == 100.0);
}

TEST_CASE("driver URIs are checked strictly", "[driver]") {
  DriverRegistry reg;
  register_acquisition_drivers(reg);
  CHECK_THROWS_AS(reg.open("siggen://?rmp=600"), ConfigError);
  CHECK_THROWS_AS(reg.open("udp://127.0.0.1:99999"), ConfigError);
  CHECK_THROWS_AS(reg.open("alsa://no_such_pcm_anywhere"), DeviceError);
  CHECK_THROWS_AS(reg.open("file:///no/such/file.h5"), IoError);
}
