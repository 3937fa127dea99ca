// Recording-file costs: chunk size, compression and fdatasync cadence of RecordingWriter,
// and whole-file read/write per format. Prints medians of repeated runs in the same
// process, so the configurations are compared on the same machine state.
//
//   recording_bench [seconds_of_signal=120] [repeats=5] [dir=.]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/acquisition/recording_writer.hpp"
#include "damprig/acquisition/signal_generator.hpp"

using namespace damprig;
using namespace damprig::acquisition;
using Clock = std::chrono::steady_clock;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

SignalSpec gear_spec() {
  SignalSpec s;
  s.mesh.rpm = 1500;
  s.mesh.teeth = 23;
  for (auto& a : s.axes) a.white_noise_rms_m_per_s2 = 0.05;
  return s;
}

struct Result {
  double seconds;  // wall time of the whole write, median
  double per_commit_ms;
  double bytes;
};

Result stream(const std::filesystem::path& path, const std::vector<SignalBlock>& blocks,
              RecordingWriterOptions opt, int repeats) {
  std::vector<double> t;
  double bytes = 0;
  std::int64_t commits = 0;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    RecordingWriter w(path, RecordingMeta{}, blocks[0].channels(), blocks[0].sample_rate_hz(), 0,
                      opt);
    for (const auto& b : blocks) w.append(b);
    w.close();
    t.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    bytes = static_cast<double>(std::filesystem::file_size(path));
    const std::int64_t rows = w.frames_appended();
    const std::int64_t chunk = opt.chunk_frames;
    commits = (rows + chunk - 1) / chunk;
  }
  const double s = median(t);
  return {s, 1e3 * s / static_cast<double>(commits), bytes};
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 120.0;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 5;
  const std::filesystem::path dir = argc > 3 ? argv[3] : ".";
  const double fs = 5120.0;
  const auto n = static_cast<std::size_t>(seconds * fs);
  SignalGenerator gen(gear_spec());
  std::vector<SignalBlock> blocks;
  for (std::size_t done = 0; done < n; done += 512)
    blocks.push_back(gen.next(std::min<std::size_t>(512, n - done)));
  const double raw = static_cast<double>(n) * 3 * 4;
  fmt::print(
      "signal: {} s of 3 x float32 at 5120 Hz ({} rows, {:.2f} MB raw), 512-row appends, "
      "{} repeats, medians\n\n",
      seconds, n, raw / 1e6, repeats);
  const auto path = dir / "recording_bench.h5";

  fmt::print("## chunk size (SWMR, no compression, no fdatasync)\n");
  fmt::print(
      "| chunk rows | write s | M rows/s | ms per commit | file MB | overhead "
      "|\n|---|---|---|---|---|---|\n");
  for (std::int64_t chunk : {512, 1024, 5120, 20480, 51200}) {
    RecordingWriterOptions o;
    o.chunk_frames = chunk;
    const auto r = stream(path, blocks, o, repeats);
    fmt::print("| {} | {:.3f} | {:.2f} | {:.3f} | {:.3f} | {:+.2f} % |\n", chunk, r.seconds,
               static_cast<double>(n) / r.seconds / 1e6, r.per_commit_ms, r.bytes / 1e6,
               100.0 * (r.bytes / raw - 1.0));
  }

  fmt::print("\n## compression (SWMR, chunk 5120 rows = 1 s, commit per chunk)\n");
  fmt::print(
      "| shuffle+deflate | write s | M rows/s | file MB | ratio vs raw |\n|---|---|---|---|---|\n");
  for (int level : {0, 1, 4, 9}) {
    RecordingWriterOptions o;
    o.chunk_frames = 5120;
    o.deflate_level = level;
    const auto r = stream(path, blocks, o, repeats);
    fmt::print("| {} | {:.3f} | {:.2f} | {:.3f} | {:.3f} |\n", level, r.seconds,
               static_cast<double>(n) / r.seconds / 1e6, r.bytes / 1e6, raw / r.bytes);
  }

  fmt::print("\n## fdatasync cadence (SWMR, chunk 5120 rows)\n");
  fmt::print(
      "| fdatasync every | write s | ms per commit | extra ms per commit vs never "
      "|\n|---|---|---|---|\n");
  double base = 0;
  for (int every : {0, 10, 1}) {
    RecordingWriterOptions o;
    o.chunk_frames = 5120;
    o.fdatasync_every = every;
    const auto r = stream(path, blocks, o, repeats);
    if (every == 0) base = r.per_commit_ms;
    fmt::print("| {} | {:.3f} | {:.3f} | {:+.3f} |\n",
               every == 0 ? std::string("never") : fmt::format("{} commits", every), r.seconds,
               r.per_commit_ms, r.per_commit_ms - base);
  }

  fmt::print("\n## whole-file write + read by format\n");
  fmt::print("| format | write s | read s | file MB |\n|---|---|---|---|\n");
  Recording rec;
  rec.data = blocks[0];
  for (std::size_t i = 1; i < blocks.size(); ++i) rec.data.append(blocks[i]);
  for (const auto& [name, pcm] :
       std::vector<std::pair<std::string, std::string>>{{"h5", "float"},
                                                        {"wav", "float"},
                                                        {"wav", "pcm24"},
                                                        {"flac", "pcm24"},
                                                        {"csv", "float"}}) {
    const auto p = dir / fmt::format("recording_bench_{}.{}", pcm, name);
    WriteOptions wo;
    wo.pcm = pcm;
    std::vector<double> tw, tr;
    for (int r = 0; r < repeats; ++r) {
      auto t0 = Clock::now();
      write_recording(p, rec, wo);
      tw.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      t0 = Clock::now();
      const Recording back = read_recording(p);
      tr.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
    fmt::print("| {} {} | {:.3f} | {:.3f} | {:.3f} |\n", name, pcm, median(tw), median(tr),
               static_cast<double>(std::filesystem::file_size(p)) / 1e6);
    std::filesystem::remove(p);
    std::error_code ec;
    std::filesystem::remove(p.string() + ".json", ec);
  }
  std::filesystem::remove(path);
  return 0;
}
