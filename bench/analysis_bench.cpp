// Throughput of the whole chung2023 procedure (2 Hz HP + 2000 Hz LP zero-phase over the whole
// record, trim, RMS and moments, Hann amplitude spectrum of the segment, Welch PSD, GMF table,
// velocity, 1/3-octave bands) on synthetic 3-axis 5120 Hz data held in memory.
//
// Usage: analysis_bench DURATION_S SEGMENT_S SPECTRUM_LENGTH REPEATS [cold]
//   e.g. analysis_bench 20 10 segment 21     (one rig trial)
//        analysis_bench 3600 3590 fast 3     (one hour, the middle 3590 s analysed)
// Prints the median wall time of analyze_recording (data generation and the copy handed to
// each run are excluded), frames/s, and the process peak RSS (getrusage ru_maxrss) against the
// input size. Run one configuration per process so the RSS belongs to it; with `cold` only
// fresh runs are made, so no cached runner inflates the peak RSS.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "damprig/analysis/procedure.hpp"
#include "damprig/analysis/profile.hpp"
#include "damprig/common/config.hpp"

using namespace damprig;

namespace {

Recording make(double duration_s) {
  const double fs = 5120;
  const auto n = static_cast<std::size_t>(duration_s * fs);
  Recording r;
  r.data = SignalBlock(triaxial_channels(), n, fs);
  r.meta.operating_point.rpm = 600;
  r.meta.gears.pinion_teeth = 31;
  r.meta.gears.gear_teeth = 41;
  r.meta.damper.kind = "particles";
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 0.3);
  for (std::size_t c = 0; c < 3; ++c) {
    auto x = r.data.channel(c);
    const double a = 2.0 / static_cast<double>(c + 1);
    for (std::size_t i = 0; i < n; ++i) {
      // Phases from the integer index: 310 Hz has a period of 512/31 samples.
      const double ph = 2 * std::numbers::pi * static_cast<double>((31 * i) % 512) / 512.0;
      x[i] = 0.5 + a * std::sin(ph) + 0.3 * a * std::sin(2 * ph) + g(rng);
    }
  }
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5 && argc != 6) {
    std::fprintf(stderr, "usage: %s DURATION_S SEGMENT_S segment|fast REPEATS [cold]\n", argv[0]);
    return 2;
  }
  const double duration = std::atof(argv[1]);
  const double segment = std::atof(argv[2]);
  const std::string length = argv[3];
  const int repeats = std::atoi(argv[4]);
  const bool cold_only = argc == 6 && std::string(argv[5]) == "cold";

  ConfigDocument doc = parse_config(analysis::builtin_chung2023_text(), "builtin:chung2023");
  apply_override(doc, "segment.duration_s=" + std::to_string(segment));
  apply_override(doc, "spectrum.length=\"" + length + "\"");
  // The published procedure's kernels only; the envelope spectrum is timed by analysis_bench.sh.
  apply_override(doc, "envelope.enabled=false");
  const auto profile = analysis::load_profile(doc);

  const Recording base = make(duration);
  const std::size_t frames = base.data.n_samples();
  const double input_mb = static_cast<double>(frames * 3 * sizeof(double)) / 1e6;
  // cold: a fresh analyze_recording per run (new window, plans, buffers); warm: one
  // ProfileRunner reused, as `damprig analyze` does over the trials of a campaign.
  std::vector<double> cold, warm;
  double check = 0;
  analysis::ProfileRunner runner(profile);
  for (int k = 0; k < repeats; ++k) {
    for (int mode = 0; mode < (cold_only ? 1 : 2); ++mode) {
      // The copy stands for reading the file; the run then filters it in place.
      Recording rec = base;
      const auto t0 = std::chrono::steady_clock::now();
      const auto r = mode == 0 ? analysis::analyze_recording(profile, std::move(rec), "bench")
                               : runner.run(std::move(rec), "bench");
      const auto t1 = std::chrono::steady_clock::now();
      (mode == 0 ? cold : warm).push_back(std::chrono::duration<double>(t1 - t0).count());
      check += r.radial_rms;
    }
  }
  std::sort(cold.begin(), cold.end());
  std::sort(warm.begin(), warm.end());
  const double med = cold[cold.size() / 2];
  const double med_warm = warm.empty() ? 0.0 : warm[warm.size() / 2];
  const auto& times = cold;
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double rss_mb = static_cast<double>(ru.ru_maxrss) / 1e3;  // ru_maxrss is in KiB
  // The resident base copy plus the run's copy are both counted in the peak: subtract one.
  std::printf(
      "damprig  duration %.0f s  segment %.0f s  spectrum %s  frames %zu  cold median %.4f s "
      "(min %.4f, max %.4f, n=%d) %.3g frames/s  warm median %.4f s %.3g frames/s  "
      "peak RSS %.0f MB  input %.0f MB  (peak - resident base copy) / input = %.2f  "
      "[radial %.6f]\n",
      duration, segment, length.c_str(), frames, med, times.front(), times.back(), repeats,
      static_cast<double>(frames) / med, med_warm, static_cast<double>(frames) / med_warm, rss_mb,
      input_mb, (rss_mb - input_mb) / input_mb,
      check / static_cast<double>(cold.size() + warm.size()));
  return 0;
}
