// Recorder throughput and cost: driver -> reader thread -> SPSC ring -> RecordingWriter (SWMR
// HDF5, block table included).
//
// The source is a pool driver: 16 pre-generated 512-frame blocks of gear vibration (3 axes,
// 5120 Hz) copied out in turn, so a read costs a 12 KiB copy and the figures are those of
// ring + writer, not of a signal generator. In the same run:
//   1. sustained: the pool paced at 1000x, 2000x and 4000x real time into the recorder with
//      its default 1024-block ring, fdatasync every commit (default) and never; frames lost
//      say whether the recorder keeps up, process CPU time (getrusage, both threads) per
//      frame gives its rate per CPU-second;
//   2. peers on the same blocks as the 1000x run, one thread, no ring, unpaced:
//      RecordingWriter alone (block table included), and a bare HDF5 append (extend + write +
//      H5Dflush per 1 s chunk, nothing else);
//   3. real time: paced at 3 x 5120 Hz with default options, the process CPU time over the
//      recording (median of the repeats); then once with the signal generator as source,
//      for comparison with the earlier figure that included it.
// Usage: recorder_bench [wall s per sustained run = 2] [s paced = 20, 0 = skip] [repeats = 3]
//                       [dir]
// The dir must be on the disk under test (not tmpfs: fdatasync would cost nothing).
#include <hdf5.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "damprig/acquisition/drivers.hpp"
#include "damprig/acquisition/recorder.hpp"
#include "damprig/acquisition/recording_writer.hpp"
#include "damprig/acquisition/signal_generator.hpp"

using namespace damprig;
using namespace damprig::acquisition;

namespace {

constexpr double kRate = 5120.0;
constexpr std::size_t kBlock = 512;
constexpr std::size_t kPool = 16;

double cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<SignalBlock> make_pool() {
  SignalSpec spec;  // default: mesh lines, sidebands and white noise on 3 axes at 5120 Hz
  SignalGenerator gen(spec);
  std::vector<SignalBlock> pool;
  for (std::size_t i = 0; i < kPool; ++i) pool.push_back(gen.next(kBlock));
  return pool;
}

void copy_block(const SignalBlock& from, SignalBlock& to, std::int64_t first) {
  if (to.n_samples() != from.n_samples() || to.n_channels() != from.n_channels()) {
    to = SignalBlock(from.channels(), from.n_samples(), from.sample_rate_hz(), first);
  }
  for (std::size_t c = 0; c < from.n_channels(); ++c) {
    const auto src = from.channel(c);
    std::copy(src.begin(), src.end(), to.channel(c).begin());
  }
  to.set_first_sample_index(first);
}

// Hands out the pool's blocks in turn; paced at `speed` x real time, or unpaced (speed 0).
class PoolDriver final : public Driver {
 public:
  PoolDriver(const std::vector<SignalBlock>& pool, std::int64_t total_frames, double speed)
      : pool_(pool), total_(total_frames), speed_(speed) {
    desc_.channels = pool.front().channels();
    desc_.sample_rate_hz = kRate;
    desc_.uri = "pool://";
    desc_.driver = "pool";
    desc_.block_frames = kBlock;
    desc_.paced = speed > 0;
    desc_.finite = true;
  }
  StreamDescriptor describe() const override { return desc_; }
  void start() override {
    started_ = true;
    t0_ = std::chrono::steady_clock::now();
  }
  void stop() noexcept override { started_ = false; }
  ReadResult read(SignalBlock& block, std::chrono::milliseconds) override {
    ReadResult r;
    if (!started_ || pos_ >= total_) {
      block.resize(0);
      r.status = started_ ? ReadStatus::kEndOfStream : ReadStatus::kTimeout;
      return r;
    }
    if (speed_ > 0) {
      const double due =
          static_cast<double>(pos_ + static_cast<std::int64_t>(kBlock)) / (kRate * speed_);
      std::this_thread::sleep_until(t0_ + std::chrono::duration<double>(due));
    }
    copy_block(pool_[static_cast<std::size_t>(pos_ / kBlock) % kPool], block, pos_);
    r.host_mono_ns = monotonic_ns();
    r.host_utc_ns = realtime_ns();
    r.status = ReadStatus::kOk;
    pos_ += static_cast<std::int64_t>(kBlock);
    return r;
  }

 private:
  const std::vector<SignalBlock>& pool_;
  std::int64_t total_;
  double speed_;
  StreamDescriptor desc_;
  bool started_ = false;
  std::int64_t pos_ = 0;
  std::chrono::steady_clock::time_point t0_;
};

struct Run {
  double wall = 0, cpu = 0;
  std::int64_t frames = 0, lost = 0, overruns = 0;
};

Run run_recorder(Driver& d, const std::filesystem::path& path, double duration_s,
                 int fdatasync_every, std::size_t ring_blocks) {
  RecorderOptions opt;
  opt.duration_s = duration_s;
  opt.writer.fdatasync_every = fdatasync_every;
  opt.ring_blocks = ring_blocks;
  const double c0 = cpu_s(), t0 = now_s();
  const auto r = record(d, path, {}, opt);
  Run out;
  out.wall = now_s() - t0;
  out.cpu = cpu_s() - c0;
  out.frames = r.frames;
  out.lost = r.frames_lost;
  out.overruns = r.ring_overruns;
  return out;
}

// Peer 1: the same blocks straight into RecordingWriter on this thread (no ring, no reader).
Run run_writer_only(const std::vector<SignalBlock>& pool, const std::filesystem::path& path,
                    std::int64_t total, int fdatasync_every) {
  RecordingWriterOptions opt;
  opt.fdatasync_every = fdatasync_every;
  const double c0 = cpu_s(), t0 = now_s();
  {
    RecordingWriter w(path, {}, pool.front().channels(), kRate, 0, opt);
    SignalBlock b;
    for (std::int64_t pos = 0; pos < total; pos += static_cast<std::int64_t>(kBlock)) {
      copy_block(pool[static_cast<std::size_t>(pos / kBlock) % kPool], b, pos);
      w.append(b, BlockTime{realtime_ns(), monotonic_ns(), 0, 0});
    }
    w.close();
  }
  return {now_s() - t0, cpu_s() - c0, total, 0, 0};
}

// Peer 2: bare HDF5 — float32 (N, 3) chunked 5120 x 3, SWMR, per chunk: transpose into
// rows, extend, write, H5Dflush (and fdatasync at the same cadence). No counters, gap or
// block table, statistics or summary: the floor under any SWMR recorder with this layout.
Run run_raw_hdf5(const std::vector<SignalBlock>& pool, const std::filesystem::path& path,
                 std::int64_t total, int fdatasync_every) {
  const double c0 = cpu_s(), t0 = now_s();
  const hsize_t nch = pool.front().n_channels();
  const hsize_t chunk = static_cast<hsize_t>(kRate);
  hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
  hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  const hsize_t dims[2] = {0, nch}, maxdims[2] = {H5S_UNLIMITED, nch}, cdims[2] = {chunk, nch};
  hid_t space = H5Screate_simple(2, dims, maxdims);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 2, cdims);
  hid_t d = H5Dcreate2(f, "accel", H5T_IEEE_F32LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Fflush(f, H5F_SCOPE_GLOBAL);
  H5Fstart_swmr_write(f);
  std::vector<float> rows(static_cast<std::size_t>(chunk * nch));
  hsize_t staged = 0, written = 0, commits = 0;
  auto commit = [&] {
    const hsize_t ext[2] = {written + staged, nch};
    H5Dset_extent(d, ext);
    hid_t fs = H5Dget_space(d);
    const hsize_t start[2] = {written, 0}, count[2] = {staged, nch};
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, count, nullptr);
    hid_t ms = H5Screate_simple(2, count, nullptr);
    H5Dwrite(d, H5T_NATIVE_FLOAT, ms, fs, H5P_DEFAULT, rows.data());
    H5Sclose(ms);
    H5Sclose(fs);
    H5Dflush(d);
    written += staged;
    staged = 0;
    if (fdatasync_every > 0 && ++commits % static_cast<hsize_t>(fdatasync_every) == 0) {
      int* fd = nullptr;
      H5Fget_vfd_handle(f, H5P_DEFAULT, reinterpret_cast<void**>(&fd));
      if (fd) ::fdatasync(*fd);
    }
  };
  for (std::int64_t pos = 0; pos < total; pos += static_cast<std::int64_t>(kBlock)) {
    const SignalBlock& b = pool[static_cast<std::size_t>(pos / kBlock) % kPool];
    for (std::size_t i = 0; i < kBlock;) {
      const std::size_t take = std::min<std::size_t>(kBlock - i, chunk - staged);
      for (std::size_t c = 0; c < nch; ++c) {
        const double* src = b.channel(c).data() + i;
        float* dst = rows.data() + staged * nch + c;
        for (std::size_t k = 0; k < take; ++k) dst[k * nch] = static_cast<float>(src[k]);
      }
      staged += take;
      i += take;
      if (staged == chunk) commit();
    }
  }
  if (staged > 0) commit();
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Fclose(f);
  H5Pclose(fapl);
  return {now_s() - t0, cpu_s() - c0, total, 0, 0};
}

void print_fast(const char* label, const std::vector<Run>& runs) {
  std::vector<double> rate, per_cpu;
  std::int64_t lost = 0;
  for (const auto& r : runs) {
    rate.push_back(static_cast<double>(r.frames) / r.wall);
    per_cpu.push_back(static_cast<double>(r.frames) / r.cpu);
    lost += r.lost;
  }
  const auto [lo, hi] = std::minmax_element(rate.begin(), rate.end());
  std::printf(
      "%-44s median %9.3g frames/s = %6.0fx real time (runs %.3g..%.3g); per CPU-s %9.3g = "
      "%6.0fx%s\n",
      label, median(rate), median(rate) / kRate, *lo, *hi, median(per_cpu), median(per_cpu) / kRate,
      lost ? "  FRAMES LOST" : "");
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const double wall_s = argc > 1 ? std::atof(argv[1]) : 2.0;
  const double paced_s = argc > 2 ? std::atof(argv[2]) : 20.0;
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 3;
  const auto dir =
      (argc > 4 ? std::filesystem::path(argv[4]) : std::filesystem::temp_directory_path()) /
      ("damprig-recorder-bench-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto pool = make_pool();
  auto frames_for = [&](double speed) {
    return static_cast<std::int64_t>(speed * kRate * wall_s) / static_cast<std::int64_t>(kBlock) *
           static_cast<std::int64_t>(kBlock);
  };
  std::printf("%d repeats, ~%.1f s wall per sustained run, files in %s\n", repeats, wall_s,
              dir.c_str());

  // 1: sustained, default ring.
  for (const int sync : {1, 0}) {
    for (const double speed : {1000.0, 2000.0, 4000.0}) {
      std::vector<Run> runs;
      for (int i = 0; i < repeats; ++i) {
        PoolDriver d(pool, frames_for(speed), speed);
        runs.push_back(
            run_recorder(d, dir / "sustained.h5", 0, sync, RecorderOptions{}.ring_blocks));
      }
      std::vector<double> lost, rate, per_cpu, cpu_pct;
      for (const auto& r : runs) {
        lost.push_back(static_cast<double>(r.lost));
        rate.push_back(static_cast<double>(r.frames - r.lost) / r.wall);
        per_cpu.push_back(static_cast<double>(r.frames - r.lost) / r.cpu);
        cpu_pct.push_back(100.0 * r.cpu / r.wall);
      }
      const auto lossless = std::count(lost.begin(), lost.end(), 0.0);
      std::printf(
          "recorder paced %4.0fx, %-22s lost median %8.0f (worst %8.0f) of %9lld frames, "
          "%td/%zu runs lossless; written %6.0fx real time; CPU %3.0f%% of one core = %6.0fx "
          "real time per CPU-s\n",
          speed, sync ? "fdatasync every commit" : "no fdatasync", median(lost),
          *std::max_element(lost.begin(), lost.end()), static_cast<long long>(frames_for(speed)),
          lossless, lost.size(), median(rate) / kRate, median(cpu_pct), median(per_cpu) / kRate);
      std::fflush(stdout);
    }
  }

  // 2: peers, one thread, unpaced, the 1000x run's frames.
  const std::int64_t peer_frames = frames_for(1000.0);
  for (const int sync : {1, 0}) {
    std::vector<Run> wonly, raw;
    for (int i = 0; i < repeats; ++i) {
      wonly.push_back(run_writer_only(pool, dir / "writer.h5", peer_frames, sync));
      raw.push_back(run_raw_hdf5(pool, dir / "raw.h5", peer_frames, sync));
    }
    const char* s = sync ? "fdatasync every commit" : "no fdatasync";
    print_fast((std::string("peer: RecordingWriter alone, ") + s).c_str(), wonly);
    print_fast((std::string("peer: bare HDF5 append, ") + s).c_str(), raw);
  }
  std::printf("file sizes for %lld frames: RecordingWriter %.1f MB, bare HDF5 %.1f MB\n",
              static_cast<long long>(peer_frames),
              static_cast<double>(std::filesystem::file_size(dir / "writer.h5")) / 1e6,
              static_cast<double>(std::filesystem::file_size(dir / "raw.h5")) / 1e6);

  // 3: real time, default options (skipped with 0 s paced).
  if (paced_s <= 0) {
    std::filesystem::remove_all(dir);
    return 0;
  }
  const std::int64_t paced_frames = static_cast<std::int64_t>(paced_s * kRate);
  std::vector<double> pct;
  for (int i = 0; i < repeats; ++i) {
    PoolDriver d(pool, paced_frames, 1.0);
    const Run r = run_recorder(d, dir / "paced.h5", 0, 1, RecorderOptions{}.ring_blocks);
    pct.push_back(100.0 * r.cpu / r.wall);
    std::printf(
        "paced 1x, pool source, fdatasync every commit: %lld frames in %.2f s wall, CPU "
        "%.4f s = %.3f%% of one core, lost %lld\n",
        static_cast<long long>(r.frames), r.wall, r.cpu, pct.back(),
        static_cast<long long>(r.lost));
    std::fflush(stdout);
  }
  std::printf("paced 1x, pool source: median CPU %.3f%% of one core over %zu runs\n", median(pct),
              pct.size());
  {
    DriverRegistry reg;
    register_acquisition_drivers(reg);
    auto d = reg.open("siggen://?block=512&paced=1");
    const Run r = run_recorder(*d, dir / "siggen.h5", paced_s, 1, RecorderOptions{}.ring_blocks);
    std::printf(
        "paced 1x, siggen source (generation included): CPU %.4f s in %.2f s = %.3f%% of one "
        "core\n",
        r.cpu, r.wall, 100.0 * r.cpu / r.wall);
  }
  std::filesystem::remove_all(dir);
  return 0;
}
