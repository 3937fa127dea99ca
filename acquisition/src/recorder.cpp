#include "damprig/acquisition/recorder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>
#include <tuple>

#include <sys/resource.h>
#include <sys/statvfs.h>

#include "damprig/acquisition/block_ring.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::acquisition {
namespace {

void take_string(std::string& base, const std::string& over) {
  if (!over.empty()) base = over;
}
void take_number(double& base, double over) {
  if (std::isfinite(over)) base = over;
}

// Stops and joins the reader thread on every exit path, exceptions included.
struct ReaderGuard {
  std::atomic<bool>& stop;
  std::thread& thread;
  ~ReaderGuard() {
    stop = true;
    if (thread.joinable()) thread.join();
  }
};

// Bytes that may still be written to `path` before the disk or RLIMIT_FSIZE stops it.
std::int64_t storage_left(const std::filesystem::path& path) {
  std::int64_t left = std::numeric_limits<std::int64_t>::max();
  struct statvfs vfs {};
  if (::statvfs(path.parent_path().empty() ? "." : path.parent_path().c_str(), &vfs) == 0) {
    left = static_cast<std::int64_t>(vfs.f_bavail) * static_cast<std::int64_t>(vfs.f_frsize);
  }
  rlimit lim{};
  if (::getrlimit(RLIMIT_FSIZE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY) {
    std::error_code ec;
    const auto size = static_cast<std::int64_t>(std::filesystem::file_size(path, ec));
    left = std::min(left, static_cast<std::int64_t>(lim.rlim_cur) - (ec ? 0 : size));
  }
  return left;
}

}  // namespace

const char* to_string(RecorderStop s) noexcept {
  switch (s) {
    case RecorderStop::kDuration:
      return "duration";
    case RecorderStop::kInterrupted:
      return "interrupted";
    case RecorderStop::kEndOfStream:
      return "end_of_stream";
    case RecorderStop::kDisconnected:
      return "disconnected";
    case RecorderStop::kTimeout:
      return "timeout";
    case RecorderStop::kStorageFull:
      return "storage_full";
  }
  return "unknown";
}

RecordingMeta merge_meta(RecordingMeta b, const RecordingMeta& o) {
  take_string(b.start_time_utc, o.start_time_utc);
  if (o.start_time_unix_ns != 0) b.start_time_unix_ns = o.start_time_unix_ns;
  take_string(b.rig_id, o.rig_id);
  take_string(b.campaign, o.campaign);
  take_string(b.condition_id, o.condition_id);
  if (o.trial != 0) b.trial = o.trial;
  take_string(b.operator_name, o.operator_name);
  take_string(b.notes, o.notes);
  take_string(b.source, o.source);
  take_number(b.operating_point.rpm, o.operating_point.rpm);
  take_number(b.operating_point.load_n_m, o.operating_point.load_n_m);
  take_number(b.operating_point.power_w, o.operating_point.power_w);
  if (o.damper.kind != "none" || b.damper.kind.empty()) b.damper.kind = o.damper.kind;
  take_string(b.damper.material, o.damper.material);
  take_number(b.damper.bead_diameter_m, o.damper.bead_diameter_m);
  take_number(b.damper.fill_ratio, o.damper.fill_ratio);
  if (o.damper.holes != 0) b.damper.holes = o.damper.holes;
  if (o.gears.pinion_teeth != 0) b.gears.pinion_teeth = o.gears.pinion_teeth;
  if (o.gears.gear_teeth != 0) b.gears.gear_teeth = o.gears.gear_teeth;
  if (o.gears.rpm_shaft != "input") b.gears.rpm_shaft = o.gears.rpm_shaft;
  take_string(b.software_version, o.software_version);
  take_string(b.git_hash, o.git_hash);
  take_string(b.config_toml, o.config_toml);
  for (const auto& [k, v] : o.extra) b.extra[k] = v;
  return b;
}

RecorderResult record(Driver& driver, const std::filesystem::path& path, RecordingMeta meta,
                      const RecorderOptions& opt) {
  const StreamDescriptor desc = driver.describe();
  if (auto own = driver.source_metadata()) meta = merge_meta(*own, meta);
  if (meta.source.empty()) meta.source = desc.uri;
  if (meta.start_time_utc.empty())
    std::tie(meta.start_time_utc, meta.start_time_unix_ns) = utc_now();
  const double fs = desc.sample_rate_hz;
  const std::size_t nch = desc.channels.size();
  const std::int64_t target =
      opt.duration_s > 0 ? static_cast<std::int64_t>(std::llround(opt.duration_s * fs)) : -1;

  RecordingWriterOptions wopt = opt.writer;
  wopt.source_paced = desc.paced;
  RecordingWriter writer(path, meta, desc.channels, fs, 0, wopt);
  BlockRing ring(opt.ring_blocks);

  std::atomic<bool> stop_reader{false};
  std::atomic<bool> reader_done{false};
  std::atomic<int> end_status{static_cast<int>(ReadStatus::kOk)};
  std::atomic<std::int64_t> ring_overruns{0};
  const auto wall0 = std::chrono::steady_clock::now();

  driver.start();
  std::thread reader([&] {
    SignalBlock scratch;
    std::vector<Gap> pending;  // blocks dropped for a full ring, handed on in order
    auto silent_since = std::chrono::steady_clock::now();
    while (!stop_reader) {
      RingItem* slot = ring.begin_push();
      SignalBlock& dst = slot ? slot->block : scratch;
      ReadResult r = driver.read(dst, std::chrono::milliseconds(100));
      const bool has = dst.n_samples() > 0;
      // The block table needs read times; stamp them here for a driver that does not.
      if (has && r.host_mono_ns == 0) {
        r.host_mono_ns = monotonic_ns();
        r.host_utc_ns = realtime_ns();
      }
      if (r.status == ReadStatus::kTimeout && !has && r.gaps.empty()) {
        if (std::chrono::steady_clock::now() - silent_since >
            std::chrono::duration<double>(opt.no_data_timeout_s)) {
          end_status = static_cast<int>(ReadStatus::kTimeout);
          break;
        }
        continue;
      }
      silent_since = std::chrono::steady_clock::now();
      if (!slot) {
        // The writer fell behind: the block is dropped, but as an exact gap.
        for (const auto& g : r.gaps) pending.push_back(g);
        if (has) {
          pending.push_back({dst.first_sample_index(), static_cast<std::int64_t>(dst.n_samples()),
                             GapCause::kHostOverrun});
          ++ring_overruns;
        }
      } else {
        if (!pending.empty()) {
          r.gaps.insert(r.gaps.begin(), pending.begin(), pending.end());
          pending.clear();
        }
        slot->result = std::move(r);
        const ReadStatus st = slot->result.status;
        ring.end_push();
        if (st == ReadStatus::kEndOfStream || st == ReadStatus::kDisconnected) {
          end_status = static_cast<int>(st);
          break;
        }
        continue;
      }
      if (r.status == ReadStatus::kEndOfStream || r.status == ReadStatus::kDisconnected) {
        end_status = static_cast<int>(r.status);
        break;
      }
    }
    driver.stop();
    reader_done = true;
    ring.notify();
  });
  ReaderGuard guard{stop_reader, reader};

  RecorderResult res;
  res.path = path;
  std::vector<double> sum_sq(nch, 0.0), level(nch, 0.0);
  std::vector<std::int64_t> count(nch, 0);
  std::int64_t base = -1;  // driver index of recording row 0
  auto last_progress = wall0;
  RecorderProgress prog;
  prog.target_s = opt.duration_s;

  auto report = [&](bool force) {
    const auto now = std::chrono::steady_clock::now();
    if (!opt.on_progress) return;
    if (!force && now - last_progress < std::chrono::duration<double>(opt.progress_period_s))
      return;
    last_progress = now;
    prog.frames = writer.frames_appended();
    prog.elapsed_s = static_cast<double>(prog.frames) / fs;
    prog.wall_s = std::chrono::duration<double>(now - wall0).count();
    prog.level = level;
    prog.running_rms.resize(nch);
    for (std::size_t c = 0; c < nch; ++c) {
      prog.running_rms[c] = count[c] ? std::sqrt(sum_sq[c] / static_cast<double>(count[c])) : 0.0;
    }
    prog.frames_lost = res.frames_lost;
    prog.duplicates = res.duplicates;
    prog.ring_overruns = ring_overruns;
    opt.on_progress(prog);
    std::fill(level.begin(), level.end(), 0.0);
  };

  bool done = false;
  bool interrupted = false;
  const std::int64_t chunk_frames = opt.writer.chunk_frames > 0
                                        ? opt.writer.chunk_frames
                                        : static_cast<std::int64_t>(std::llround(fs));
  // Recorders writing beside this one on the same storage each need their own margin.
  const std::int64_t reserve =
      (opt.storage_reserve_bytes > 0
           ? opt.storage_reserve_bytes
           : 2 * chunk_frames * static_cast<std::int64_t>(nch) * 4 + (64 << 10)) *
      std::max(1, opt.concurrent_recorders);
  std::int64_t next_storage_check = 0;
  while (!done) {
    RingItem* item = ring.front();
    if (!item) {
      if (reader_done && !ring.front()) break;
      if (opt.stop && opt.stop->load() && !interrupted) {
        // Stop reading, but write what was already read: it has been recorded by the device.
        interrupted = true;
        stop_reader = true;
      }
      report(false);
      // Woken by the next block; the timeout bounds how late the stop flag is seen.
      ring.wait_for_data(std::chrono::milliseconds(20));
      continue;
    }
    // Stop while there is room to close the file properly, rather than at the first failed write.
    if (writer.frames_appended() >= next_storage_check) {
      next_storage_check = writer.frames_appended() + chunk_frames / 4;
      if (storage_left(path) < reserve) {
        res.stop = RecorderStop::kStorageFull;
        done = true;
        break;
      }
    }
    ReadResult& r = item->result;
    SignalBlock& b = item->block;
    if (base < 0) {
      base = !r.gaps.empty() ? r.gaps.front().start_index : b.first_sample_index();
    }
    for (Gap g : r.gaps) {
      g.start_index -= base;
      if (target >= 0) g.length = std::min(g.length, target - g.start_index);
      if (g.length <= 0) continue;
      writer.add_gap(g);
      res.gaps.push_back(g);
      res.frames_lost += g.length;
    }
    res.duplicates += r.duplicates;
    if (b.n_samples() > 0) {
      b.set_first_sample_index(b.first_sample_index() - base);
      std::size_t n = b.n_samples();
      if (target >= 0) {
        n = static_cast<std::size_t>(std::clamp<std::int64_t>(target - b.first_sample_index(), 0,
                                                              static_cast<std::int64_t>(n)));
      }
      if (n > 0) {
        if (n < b.n_samples()) b = b.slice(0, n);
        writer.append(b, BlockTime{r.host_utc_ns, r.host_mono_ns, r.device_time_ns, r.flags});
        // The live view's figures; nobody watching, no pass over the samples (the final
        // RMS comes from the writer's own statistics).
        for (std::size_t c = 0; opt.on_progress && c < nch; ++c) {
          for (double x : b.channel(c)) {
            if (!std::isfinite(x)) continue;
            sum_sq[c] += x * x;
            ++count[c];
            level[c] = std::max(level[c], std::abs(x));
          }
        }
        ++res.blocks;
      }
    }
    ring.pop();
    report(false);
    if (target >= 0 && writer.next_sample_index() >= target) {
      res.stop = RecorderStop::kDuration;
      done = true;
    }
    if (opt.stop && opt.stop->load() && !interrupted) {
      interrupted = true;
      stop_reader = true;
    }
  }
  if (interrupted && !done) {
    res.stop = RecorderStop::kInterrupted;
  } else if (!done) {
    switch (static_cast<ReadStatus>(end_status.load())) {
      case ReadStatus::kDisconnected:
        res.stop = RecorderStop::kDisconnected;
        break;
      case ReadStatus::kTimeout:
        res.stop = RecorderStop::kTimeout;
        break;
      default:
        res.stop = RecorderStop::kEndOfStream;
        break;
    }
  }
  stop_reader = true;
  if (reader.joinable()) reader.join();
  res.ring_overruns = ring_overruns;
  report(true);
  writer.close();
  res.frames = writer.frames_appended();
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  res.rms.resize(nch);
  for (std::size_t c = 0; c < nch; ++c) {
    // Over the finite samples, as the running RMS (same sum, same order); 0 if none.
    const double rms = writer.channel_summary(c).rms;
    res.rms[c] = std::isfinite(rms) ? rms : 0.0;
  }
  return res;
}

}  // namespace damprig::acquisition
