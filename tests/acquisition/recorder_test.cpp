#include "damprig/acquisition/recorder.hpp"

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <thread>

#include <catch2/catch.hpp>

#include "damprig/acquisition/block_ring.hpp"
#include "damprig/acquisition/drivers.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/acquisition/signal_generator.hpp"
#include "damprig/acquisition/udp_sensor.hpp"
#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::acquisition;

namespace {
DriverRegistry registry() {
  DriverRegistry r;
  register_acquisition_drivers(r);
  return r;
}

// The siggen driver with these URI options produces exactly SignalGenerator(spec) samples.
SignalSpec siggen_spec(std::uint64_t seed) {
  SignalSpec s;
  s.mesh.rpm = 600;
  s.mesh.teeth = 31;
  s.mesh.harmonic_amplitudes_m_per_s2 = {1.0, 0.5, 0.25};
  s.seed = seed;
  for (auto& a : s.axes) a.white_noise_rms_m_per_s2 = 0.05;
  return s;
}

bool samples_match_generator(const Recording& rec, std::uint64_t seed) {
  SignalGenerator gen(siggen_spec(seed));
  const SignalBlock ref = gen.next(rec.data.n_samples());
  for (std::size_t c = 0; c < 3; ++c)
    for (std::size_t i = 0; i < rec.data.n_samples(); ++i)
      // float32 storage: compare at float32 precision, which is what the file holds.
      if (static_cast<float>(ref.channel(c)[i]) != static_cast<float>(rec.data.channel(c)[i]))
        return false;
  return true;
}
}  // namespace

TEST_CASE("recorder: a trial of exact duration with metadata and summary", "[recorder][io]") {
  test::TempDir dir;
  auto d = registry().open("siggen://?seed=5");
  RecordingMeta meta;
  meta.operating_point.rpm = 600;
  meta.condition_id = "c600";
  meta.trial = 2;
  meta.gears.pinion_teeth = 31;
  RecorderOptions opt;
  opt.duration_s = 3.0;
  int progress_calls = 0;
  opt.progress_period_s = 0.0;
  opt.on_progress = [&](const RecorderProgress& p) {
    ++progress_calls;
    CHECK(p.level.size() == 3);
  };
  auto r = record(*d, dir / "t.h5", meta, opt);
  CHECK(r.stop == RecorderStop::kDuration);
  CHECK(r.frames == 3 * 5120);
  CHECK(r.frames_lost == 0);
  CHECK(progress_calls > 0);
  auto rec = read_recording(dir / "t.h5");
  CHECK(rec.data.n_samples() == 3 * 5120);
  CHECK(rec.meta.condition_id == "c600");
  CHECK(rec.meta.trial == 2);
  CHECK(rec.meta.gears.pinion_teeth == 31);
  CHECK(rec.meta.source == "siggen://?seed=5");
  CHECK(samples_match_generator(rec, 5));
}

TEST_CASE("recorder: device overruns become exact gaps with NaN rows", "[recorder][io]") {
  test::TempDir dir;
  auto d = registry().open("siggen://?seed=5&block=512&drop_every=4&drop_frames=77");
  RecorderOptions opt;
  opt.duration_s = 2.0;
  auto r = record(*d, dir / "g.h5", {}, opt);
  auto rec = read_recording(dir / "g.h5");
  REQUIRE(!rec.gaps.empty());
  CHECK(rec.gaps == r.gaps);
  // Every 4th block is preceded by 77 dropped frames: the gaps sit at exact positions.
  CHECK(rec.gaps[0] == Gap{3 * 512, 77, GapCause::kDeviceOverrun});
  CHECK(rec.gaps[1] == Gap{7 * 512 + 77, 77, GapCause::kDeviceOverrun});
  for (const auto& g : rec.gaps)
    for (std::int64_t i = g.start_index; i < g.start_index + g.length; ++i)
      CHECK(std::isnan(rec.data.channel(0)[static_cast<std::size_t>(i)]));
  CHECK(rec.data.n_samples() == 2 * 5120);
}

TEST_CASE("recorder: UDP loss, duplication and reordering give the injected gap table exactly",
          "[recorder][udp]") {
  test::TempDir dir;
  auto d = registry().open("udp://127.0.0.1:0");
  const std::string uri = d->describe().uri;
  const int port = std::stoi(uri.substr(uri.rfind(':') + 1));
  EmulatorConfig cfg;
  cfg.port = port;
  cfg.faults.loss = 0.05;
  cfg.faults.duplicate = 0.05;
  cfg.faults.reorder = 0.05;
  cfg.faults.seed = 11;
  EmulatorReport rep;
  const std::int64_t total = 500 * 100;  // whole generator blocks of 500 frames
  // The first message must arrive for the recording index to equal the emulator's frame
  // count; seed 11 keeps it (checked below).
  std::thread sensor([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));  // let the recorder start
    const SignalSpec default_spec;
    SignalGenerator gen(default_spec);
    std::int64_t n = 0;
    rep = run_sensor_emulator(
        cfg,
        [&](SignalBlock& b) {
          if (n >= total) return false;
          b = gen.next(500);
          n += 500;
          return true;
        },
        gen.channels(), 5120.0);
  });
  RecorderOptions opt;
  opt.duration_s = 0;  // until the sensor's end-of-stream
  auto r = record(*d, dir / "udp.h5", {}, opt);
  sensor.join();
  REQUIRE(!rep.lost.empty());
  REQUIRE(rep.lost.front().start_index > 0);
  CHECK(r.stop == RecorderStop::kEndOfStream);
  CHECK(r.frames == total);
  CHECK(r.duplicates == rep.duplicated);
  auto rec = read_recording(dir / "udp.h5");
  // One table row per data chunk; rows and gaps tile the recording; the sensor's clock
  // travels in every row.
  const BlockTable table = read_block_table(dir / "udp.h5");
  CHECK(static_cast<std::int64_t>(table.blocks.size()) == r.blocks);
  CHECK(table.source_paced);
  std::int64_t next = 0;
  std::size_t gi = 0;
  bool tiled = true;
  for (const auto& b : table.blocks) {
    while (gi < rec.gaps.size() && rec.gaps[gi].start_index == next) next += rec.gaps[gi++].length;
    tiled &= b.start_index == next && b.has_device_time();
    next = b.start_index + b.length;
  }
  while (gi < rec.gaps.size() && rec.gaps[gi].start_index == next) next += rec.gaps[gi++].length;
  CHECK(tiled);
  CHECK(next == total);
  REQUIRE(rec.gaps.size() == rep.lost.size());
  for (std::size_t i = 0; i < rep.lost.size(); ++i) {
    CHECK(rec.gaps[i].start_index == rep.lost[i].start_index);
    CHECK(rec.gaps[i].length == rep.lost[i].length);
  }
  // Samples are never shifted to close a gap: each sample sits at its generator index.
  const SignalSpec default_spec;
  SignalGenerator gen(default_spec);
  const SignalBlock ref = gen.next(static_cast<std::size_t>(total));
  bool placed = true;
  std::size_t g = 0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(total); ++i) {
    while (g < rec.gaps.size() &&
           static_cast<std::int64_t>(i) >= rec.gaps[g].start_index + rec.gaps[g].length)
      ++g;
    const bool in_gap =
        g < rec.gaps.size() && static_cast<std::int64_t>(i) >= rec.gaps[g].start_index;
    const double v = rec.data.channel(1)[i];
    placed &=
        in_gap ? std::isnan(v) : static_cast<float>(ref.channel(1)[i]) == static_cast<float>(v);
  }
  CHECK(placed);
}

TEST_CASE("recorder: kill -9 mid-recording keeps every committed sample", "[recorder][io][crash]") {
  test::TempDir dir;
  const auto path = dir / "killed.h5";
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    try {
      auto d = registry().open("siggen://?seed=9&paced=1&block=256");
      RecorderOptions opt;
      opt.duration_s = 60;
      record(*d, path, {}, opt);
    } catch (...) {
    }
    std::_Exit(0);
  }
  // Paced at 5120 Hz, 2.6 s of recording means at least two 1 s commits have happened.
  std::this_thread::sleep_for(std::chrono::milliseconds(2600));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  Recording rec;
  {
    test::ExpectWarnings expected;  // "not closed cleanly"
    rec = read_recording(path);
  }
  CHECK(rec.data.n_samples() >= 2 * 5120);
  CHECK(rec.data.n_samples() % 5120 == 0);  // commits happen at 1 s chunk boundaries
  CHECK(samples_match_generator(rec, 9));
  // The block table survives the same way: 256-sample blocks end on every commit boundary,
  // so its committed rows cover the committed samples exactly, in read order.
  const BlockTable t = read_block_table(path);
  CHECK(t.source_paced);
  REQUIRE(t.blocks.size() == rec.data.n_samples() / 256);
  bool contiguous = true;
  for (std::size_t k = 0; k < t.blocks.size(); ++k) {
    contiguous &= t.blocks[k].start_index == static_cast<std::int64_t>(256 * k) &&
                  t.blocks[k].length == 256 && t.blocks[k].time.host_mono_ns > 0 &&
                  (k == 0 || t.blocks[k].time.host_mono_ns >= t.blocks[k - 1].time.host_mono_ns);
  }
  CHECK(contiguous);
  // Debian's h5py reads it too (a crashed SWMR file must be opened with swmr=True).
  auto py =
      test::run_process({test::system_python(), "-c",
                         "import h5py,sys; f=h5py.File(sys.argv[1],'r',libver='latest',swmr=True); "
                         "n=int(f['acq/counters'][0]); print(n, f['data/accel'][:n].shape[1])",
                         path.string()});
  INFO(py.err);
  CHECK(py.exit_code == 0);
  CHECK(py.out == std::to_string(rec.data.n_samples()) + " 3\n");
}

namespace {
// Records siggen into `path` in a child process limited to `limit_bytes` of file size;
// returns the child's exit code: 0 clean stop for storage, 4 IoError, other = failure.
int record_with_file_limit(const std::filesystem::path& path, long limit_bytes,
                           std::int64_t reserve) {
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    // The writer's destructor reports a failed final flush; that is expected in this child.
    test::ExpectWarnings expected;
    ::signal(SIGXFSZ, SIG_IGN);
    rlimit lim{static_cast<rlim_t>(limit_bytes), static_cast<rlim_t>(limit_bytes)};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    int code = 1;
    try {
      auto d = registry().open("siggen://?seed=4");
      RecorderOptions opt;
      opt.duration_s = 60;
      opt.storage_reserve_bytes = reserve;
      auto r = record(*d, path, {}, opt);
      code = r.stop == RecorderStop::kStorageFull ? 0 : 1;
    } catch (const IoError&) {
      code = 4;
    } catch (...) {
      code = 1;
    }
    std::_Exit(code);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}
}  // namespace

TEST_CASE("recorder: near a file-size limit it stops cleanly with a valid, closed file",
          "[recorder][io]") {
  test::TempDir dir;
  const auto path = dir / "full.h5";
  // 600 KiB is about 10 s of 3 x float32 at 5120 Hz; the default reserve stops well before.
  CHECK(record_with_file_limit(path, 600 * 1024, 0) == 0);
  Recording rec = read_recording(path);  // closed cleanly: no warning expected
  CHECK(rec.data.n_samples() >= 3 * 5120);
  CHECK(rec.data.n_samples() < 10 * 5120);
  CHECK(samples_match_generator(rec, 4));
}

TEST_CASE("recorder: the stop flag ends the trial cleanly and keeps what was read",
          "[recorder][io]") {
  test::TempDir dir;
  auto d = registry().open("siggen://?seed=2&paced=1&block=512");
  std::atomic<bool> stop{false};
  RecorderOptions opt;
  opt.duration_s = 30;
  opt.stop = &stop;
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(700));
    stop = true;
  });
  auto r = record(*d, dir / "s.h5", {}, opt);
  t.join();
  CHECK(r.stop == RecorderStop::kInterrupted);
  auto rec = read_recording(dir / "s.h5");
  CHECK(rec.data.n_samples() == static_cast<std::size_t>(r.frames));
  CHECK(r.frames > 0);
  CHECK(r.frames < 30 * 5120);
  CHECK(samples_match_generator(rec, 2));
}

TEST_CASE("ring: a waiting writer is woken by the next push, not by its timeout", "[recorder]") {
  BlockRing ring(4);
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  std::thread producer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    REQUIRE(ring.begin_push() != nullptr);
    ring.end_push();
  });
  // A spurious wake-up only repeats the wait.
  while (!ring.front() && clock::now() - t0 < std::chrono::seconds(10)) {
    ring.wait_for_data(std::chrono::seconds(10));
  }
  const auto woke = clock::now() - t0;
  producer.join();
  CHECK(ring.front() != nullptr);
  CHECK(woke >= std::chrono::milliseconds(45));
  CHECK(woke < std::chrono::seconds(5));  // the push woke it, long before its timeout
  ring.pop();
  // Nothing pushed: it returns by its timeout (or earlier, spuriously), never hangs.
  const auto t1 = clock::now();
  ring.wait_for_data(std::chrono::milliseconds(30));
  CHECK(clock::now() - t1 < std::chrono::seconds(5));
  CHECK(ring.front() == nullptr);
}
