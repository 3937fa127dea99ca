// Recorder throughput and cost: siggen -> reader thread -> SPSC ring -> RecordingWriter.
// 1. as fast as possible, into an uncompressed and a shuffle+deflate HDF5 file;
// 2. at the real rate (paced 3 x 5120 Hz), the CPU time the whole process uses.
// Usage: recorder_bench [seconds of signal for the fast runs] [seconds paced]
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "damprig/acquisition/drivers.hpp"
#include "damprig/acquisition/recorder.hpp"

using namespace damprig;
using namespace damprig::acquisition;

namespace {
double cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
}  // namespace

int main(int argc, char** argv) {
  const double fast_s = argc > 1 ? std::atof(argv[1]) : 600.0;
  const double paced_s = argc > 2 ? std::atof(argv[2]) : 10.0;
  const auto dir = std::filesystem::temp_directory_path() / "damprig-recorder-bench";
  std::filesystem::create_directories(dir);
  DriverRegistry reg;
  register_acquisition_drivers(reg);

  struct Variant {
    int deflate;
    int fdatasync_every;
    const char* label;
  };
  for (const Variant v : {Variant{0, 1, "fdatasync every commit (default)"},
                          Variant{0, 0, "no fdatasync"}, Variant{1, 0, "deflate 1, no fdatasync"}}) {
    std::vector<double> rates;
    for (int rep = 0; rep < 3; ++rep) {
      auto d = reg.open("siggen://?block=512&duration_s=" + std::to_string(fast_s));
      RecorderOptions opt;
      opt.duration_s = fast_s;
      opt.writer.deflate_level = v.deflate;
      opt.writer.fdatasync_every = v.fdatasync_every;
      const auto t0 = std::chrono::steady_clock::now();
      auto r = record(*d, dir / "fast.h5", {}, opt);
      const double wall =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      rates.push_back(static_cast<double>(r.frames) / wall);
      if (r.frames_lost != 0)
        std::printf("unexpected loss: %lld\n", static_cast<long long>(r.frames_lost));
    }
    std::sort(rates.begin(), rates.end());
    const auto size = std::filesystem::file_size(dir / "fast.h5");
    std::printf(
        "fast, %s: median %.3g frames/s = %.0fx real time (runs %.3g..%.3g), file %.1f MB "
        "for %.0f s\n",
        v.label, rates[1], rates[1] / 5120.0, rates[0], rates[2], size / 1e6, fast_s);
  }

  auto d = reg.open("siggen://?block=512&paced=1&duration_s=" + std::to_string(paced_s));
  RecorderOptions opt;
  opt.duration_s = paced_s;
  const double c0 = cpu_s();
  const auto t0 = std::chrono::steady_clock::now();
  auto r = record(*d, dir / "paced.h5", {}, opt);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double cpu = cpu_s() - c0;
  std::printf(
      "paced at 3 x 5120 Hz: %lld frames in %.2f s wall, CPU %.3f s = %.2f%% of one core "
      "(signal generation included)\n",
      static_cast<long long>(r.frames), wall, cpu, 100.0 * cpu / wall);
  std::filesystem::remove_all(dir);
  return 0;
}
