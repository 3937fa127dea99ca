// The per-block time table (/acq/blocks): one row per block, contiguous with the gap table,
// committed with the samples, and a rate refit that recovers a known clock drift.
#include "damprig/acquisition/block_table.hpp"

#include <cmath>
#include <random>

#include <catch2/catch.hpp>

#include "damprig/acquisition/drivers.hpp"
#include "damprig/acquisition/recorder.hpp"
#include "damprig/acquisition/recording_io.hpp"
#include "damprig/acquisition/recording_writer.hpp"
#include "damprig/common/errors.hpp"
#include "test_support.hpp"

using namespace damprig;
using namespace damprig::acquisition;

namespace {

// A source whose sample clock runs `ppm` fast against the host's: the host sees block k end
// at (end index) / (nominal * (1 + ppm)) seconds, read up to `jitter_ns` late (a reader
// thread is woken late, never early). Its device clock is exact at the nominal rate.
class DriftingDriver final : public Driver {
 public:
  DriftingDriver(double ppm, std::int64_t total, std::size_t block, std::int64_t jitter_ns)
      : ppm_(ppm), total_(total), block_(block), jitter_(0, jitter_ns) {
    desc_.channels = triaxial_channels();
    desc_.sample_rate_hz = kRate;
    desc_.uri = "drift://";
    desc_.driver = "drift";
    desc_.block_frames = block;
    desc_.paced = true;  // its host times follow its sample clock (simulated, not slept)
    desc_.finite = true;
  }
  static constexpr double kRate = 5120.0;
  StreamDescriptor describe() const override { return desc_; }
  void start() override { started_ = true; }
  void stop() noexcept override { started_ = false; }
  ReadResult read(SignalBlock& b, std::chrono::milliseconds) override {
    ReadResult r;
    if (!started_ || pos_ >= total_) {
      b.resize(0);
      r.status = started_ ? ReadStatus::kEndOfStream : ReadStatus::kTimeout;
      return r;
    }
    const auto n = static_cast<std::size_t>(
        std::min<std::int64_t>(static_cast<std::int64_t>(block_), total_ - pos_));
    b = SignalBlock(desc_.channels, n, kRate, pos_);
    for (std::size_t c = 0; c < 3; ++c)
      for (std::size_t i = 0; i < n; ++i)
        b.channel(c)[i] = std::sin(0.01 * static_cast<double>(pos_ + static_cast<std::int64_t>(i)));
    const double t_end =
        static_cast<double>(pos_ + static_cast<std::int64_t>(n)) / (kRate * (1.0 + ppm_ * 1e-6));
    r.host_mono_ns = kMono0 + std::llround(t_end * 1e9) + jitter_(rng_);
    r.host_utc_ns = r.host_mono_ns + kUtcOffset;
    r.device_time_ns = kDevice0 + std::llround(static_cast<double>(pos_) / kRate * 1e9);
    r.status = ReadStatus::kOk;
    pos_ += static_cast<std::int64_t>(n);
    return r;
  }
  static constexpr std::int64_t kMono0 = 1'000'000'000'000;
  static constexpr std::int64_t kUtcOffset = 1'700'000'000'000'000'000;
  static constexpr std::int64_t kDevice0 = 42'000'000'000;

 private:
  double ppm_;
  std::int64_t total_;
  std::size_t block_;
  StreamDescriptor desc_;
  bool started_ = false;
  std::int64_t pos_ = 0;
  std::mt19937_64 rng_{12345};
  std::uniform_int_distribution<std::int64_t> jitter_;
};

// Blocks and gaps together cover [0, n) once each, in order.
bool tiles(const BlockTable& t, const std::vector<Gap>& gaps, std::int64_t n) {
  std::int64_t next = 0;
  std::size_t g = 0;
  for (const auto& b : t.blocks) {
    while (g < gaps.size() && gaps[g].start_index == next) next += gaps[g++].length;
    if (b.start_index != next || b.length <= 0) return false;
    next += b.length;
  }
  while (g < gaps.size() && gaps[g].start_index == next) next += gaps[g++].length;
  return next == n && g == gaps.size();
}

}  // namespace

TEST_CASE("block table: one row per recorded block, contiguous, with the driver's times",
          "[acquisition][blocks]") {
  test::TempDir dir;
  DriftingDriver d(0.0, 10 * 5120 + 100, 512, 0);
  RecorderOptions opt;
  opt.duration_s = 0;  // until the source ends
  const auto r = record(d, dir / "b.h5", {}, opt);
  const BlockTable t = read_block_table(dir / "b.h5");
  CHECK(t.nominal_rate_hz == 5120.0);
  CHECK(t.source_paced);
  REQUIRE(static_cast<std::int64_t>(t.blocks.size()) == r.blocks);
  CHECK(t.blocks.size() == 101);  // 100 whole blocks and the 100-sample tail
  CHECK(tiles(t, {}, r.frames));
  CHECK(t.blocks.back().length == 100);
  for (std::size_t i = 0; i < t.blocks.size(); ++i) {
    const auto& b = t.blocks[i];
    CHECK(b.time.host_utc_ns - b.time.host_mono_ns == DriftingDriver::kUtcOffset);
    CHECK(b.has_device_time());
    CHECK(b.time.device_time_ns ==
          DriftingDriver::kDevice0 +
              std::llround(static_cast<double>(b.start_index) / 5120.0 * 1e9));
  }
}

TEST_CASE("block table: the refit recovers an injected +50 ppm drift within 1 ppm",
          "[acquisition][blocks]") {
  test::TempDir dir;
  // 60 s in 512-sample blocks, read up to 200 us late.
  DriftingDriver d(50.0, 60 * 5120, 512, 200'000);
  RecorderOptions opt;
  opt.duration_s = 0;
  opt.writer.fdatasync_every = 0;
  record(d, dir / "drift.h5", {}, opt);
  const RateFit f = fit_sample_rate(read_block_table(dir / "drift.h5"));
  REQUIRE(f.ok);
  CHECK(f.n_blocks == 600);
  CHECK(f.span_s == Approx(60.0).epsilon(0.01));
  CHECK(f.ppm == Approx(50.0).margin(1.0));
  CHECK(f.rate_hz == Approx(5120.0 * (1 + 50e-6)).margin(5120.0 * 1e-6));
  // Uniform read delay on [0, 200 us): residual RMS about 58 us.
  CHECK(f.residual_rms_s == Approx(57.7e-6).epsilon(0.2));
  CHECK(f.residual_max_s < 150e-6);
  // The device clock runs at the nominal rate.
  REQUIRE(f.device_ok);
  CHECK(f.device_ppm == Approx(0.0).margin(0.01));
}

TEST_CASE("block table: the refit of a slow clock, and of too little data",
          "[acquisition][blocks]") {
  BlockTable t;
  t.nominal_rate_hz = 5120.0;
  const double rate = 5120.0 * (1 - 30e-6);
  for (std::int64_t k = 0; k < 200; ++k) {
    const std::int64_t start = k * 256;
    t.blocks.push_back(
        {start, 256, {0, std::llround(static_cast<double>(start + 256) / rate * 1e9) + 7, 0, 0}});
  }
  RateFit f = fit_sample_rate(t);
  REQUIRE(f.ok);
  CHECK(f.ppm == Approx(-30.0).margin(1e-3));
  CHECK(f.residual_rms_s < 1e-8);
  CHECK_FALSE(f.device_ok);
  t.blocks.resize(1);
  CHECK_FALSE(fit_sample_rate(t).ok);
  CHECK_FALSE(fit_sample_rate(BlockTable{}).ok);
}

TEST_CASE("block table: rows appear with the commit that writes their samples",
          "[acquisition][blocks]") {
  test::TempDir dir;
  const auto path = dir / "w.h5";
  RecordingWriterOptions opt;
  opt.chunk_frames = 1000;
  opt.fdatasync_every = 0;
  RecordingWriter w(path, {}, triaxial_channels(), 5120.0, 0, opt);
  auto block = [](std::int64_t first, std::size_t n) {
    return SignalBlock(triaxial_channels(), n, 5120.0, first);
  };
  // What another process sees of the live file: (n_blocks counter, rows up to it).
  auto rows = [&] {
    const auto py = test::run_process(
        {test::system_python(), "-c",
         "import h5py,sys\n"
         "f=h5py.File(sys.argv[1],'r',libver='latest',swmr=True)\n"
         "n=int(f['acq/counters'][3])\n"
         "print(' '.join('%d:%d' % (b['start_index'], b['length']) for b in f['acq/blocks'][:n]))",
         path.string()});
    INFO(py.err);
    CHECK(py.exit_code == 0);
    return py.out;
  };
  w.append(block(0, 600), BlockTime{10, 1, 0, 0});
  CHECK(w.blocks_committed() == 0);
  CHECK(rows() == "\n");
  // This block's samples straddle the first commit (at 1000 rows): its row waits.
  w.append(block(600, 600), BlockTime{20, 2, 0, 0});
  CHECK(w.frames_committed() == 1000);
  CHECK(w.blocks_committed() == 1);
  CHECK(rows() == "0:600\n");
  // A block ending exactly on a commit boundary is committed with it.
  w.append(block(1200, 800), BlockTime{30, 3, 99, kFlagClipped});
  CHECK(w.frames_committed() == 2000);
  CHECK(w.blocks_committed() == 3);
  CHECK(rows() == "0:600 600:600 1200:800\n");
  // A gap is a gap, not a block; a block appended without times is not listed.
  w.add_gap({2000, 50, GapCause::kDeviceOverrun});
  w.append(block(2050, 10));
  w.append(block(2060, 0), BlockTime{40, 4, 0, 0});  // empty: nothing listed
  w.append(block(2060, 40), BlockTime{50, 5, 0, 0});
  w.close();
  const auto t = read_block_table(path);
  REQUIRE(t.blocks.size() == 4);
  CHECK(t.blocks[2] == BlockRecord{1200, 800, {30, 3, 99, kFlagClipped}});
  CHECK(t.blocks[3] == BlockRecord{2060, 40, {50, 5, 0, 0}});
  CHECK_FALSE(t.source_paced);
  // A whole-file write and the other formats have no block table.
  write_recording(dir / "copy.h5", read_recording(path));
  CHECK(read_block_table(dir / "copy.h5").blocks.empty());
  write_recording(dir / "copy.csv", read_recording(path));
  CHECK(read_block_table(dir / "copy.csv").blocks.empty());
  CHECK_THROWS_AS(read_block_table(dir / "missing.h5"), IoError);
}

TEST_CASE("block table: device overruns leave gaps between rows, never inside them",
          "[acquisition][blocks]") {
  test::TempDir dir;
  DriverRegistry reg;
  register_acquisition_drivers(reg);
  auto d = reg.open("siggen://?seed=5&block=512&drop_every=4&drop_frames=77");
  RecorderOptions opt;
  opt.duration_s = 2.0;
  const auto r = record(*d, dir / "g.h5", {}, opt);
  const auto rec = read_recording(dir / "g.h5");
  const auto t = read_block_table(dir / "g.h5");
  REQUIRE(!rec.gaps.empty());
  CHECK(static_cast<std::int64_t>(t.blocks.size()) == r.blocks);
  CHECK(tiles(t, rec.gaps, r.frames));
  CHECK_FALSE(t.source_paced);  // an unpaced generator: host times say nothing of its clock
  for (const auto& b : t.blocks) {
    CHECK(b.time.host_mono_ns > 0);
    CHECK(b.time.host_utc_ns > 0);
    CHECK_FALSE(b.has_device_time());
  }
}
