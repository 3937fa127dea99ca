#include "damprig/acquisition/sequence_tracker.hpp"

#include <cmath>

namespace damprig::acquisition {

void SequenceTracker::emit(SensorFrame&& frame, std::int64_t index, std::int64_t host_ns,
                           std::vector<TrackedEvent>& out) {
  // A message that overlaps what is already out contributes only its new tail.
  if (index < expected_) {
    const std::int64_t skip = expected_ - index;
    const std::size_t nch = frame.n_channels;
    frame.samples.erase(frame.samples.begin(),
                        frame.samples.begin() + static_cast<std::ptrdiff_t>(skip * nch));
    frame.n_frames = static_cast<std::uint16_t>(frame.n_frames - skip);
    frame.first_sample_index += static_cast<std::uint64_t>(skip);
    index = expected_;
  }
  TrackedEvent e;
  e.index = index;
  e.length = frame.n_frames;
  e.frame = std::move(frame);
  e.host_mono_ns = host_ns;
  expected_ = index + e.length;
  out.push_back(std::move(e));
}

void SequenceTracker::gap(std::int64_t index, std::int64_t length, GapCause cause,
                          std::vector<TrackedEvent>& out) {
  // A restart is recorded even when no sample is known to be missing: continuity broke.
  if (length <= 0 && cause != GapCause::kRestart) return;
  TrackedEvent e;
  e.is_gap = true;
  e.index = index;
  e.length = length;
  e.cause = cause;
  out.push_back(std::move(e));
  expected_ = index + length;
  ++counters_.gaps;
  counters_.frames_lost += length;
}

void SequenceTracker::drain(std::vector<TrackedEvent>& out, bool force) {
  while (!held_.empty()) {
    auto it = held_.begin();
    if (it->first + it->second.frame.n_frames <= expected_) {  // fully covered meanwhile
      ++counters_.duplicates;
      held_.erase(it);
      continue;
    }
    if (it->first > expected_) {
      if (!force && held_.size() <= window_) return;
      // The window is full and the hole is still open: what is missing is lost.
      const bool device = (it->second.frame.flags & kFrameFlagDeviceOverflow) != 0;
      gap(expected_, it->first - expected_,
          device ? GapCause::kDeviceOverrun : GapCause::kSequenceGap, out);
    }
    SensorFrame f = std::move(it->second.frame);
    const std::int64_t idx = it->first;
    const std::int64_t host_ns = it->second.host_ns;
    held_.erase(it);
    emit(std::move(f), idx, host_ns, out);
  }
}

void SequenceTracker::push(SensorFrame frame, std::int64_t host_mono_ns,
                           std::vector<TrackedEvent>& out) {
  ++counters_.frames_in;
  if (frame.n_frames == 0) return;
  const std::int64_t dev = static_cast<std::int64_t>(frame.first_sample_index);
  if (!started_) {
    started_ = true;
    offset_ = -dev;
    expected_ = 0;
    rate_hz_ = frame.sample_rate_mhz / 1000.0;
  }
  std::int64_t index = dev + offset_;
  // Going back in index is a duplicate if this exact message was seen, else a restart.
  const bool went_back = index < expected_;
  bool seen = false;
  for (const auto& r : recent_) {
    seen |= r.seq == frame.seq && r.index == dev && r.device_time_ns == frame.device_time_ns;
  }
  if (went_back && !seen) {
    // Restart: flush what was held, then re-base; the gap length comes from host time.
    flush(out);
    ++counters_.restarts;
    // The device index starts again at 0: frames [0, dev) of the new epoch are lost
    // like any others; the time between the epochs is estimated from arrival times.
    const double elapsed_s = static_cast<double>(host_mono_ns - last_host_ns_) * 1e-9;
    const std::int64_t est =
        std::max<std::int64_t>(0, std::llround(elapsed_s * rate_hz_) - (dev + frame.n_frames));
    gap(expected_, est, GapCause::kRestart, out);
    offset_ = expected_;
    index = dev + offset_;
  }
  last_host_ns_ = host_mono_ns;
  recent_.push_back({frame.seq, dev, frame.device_time_ns});
  if (recent_.size() > 4 * (window_ + 1)) recent_.pop_front();

  if (index + frame.n_frames <= expected_ || held_.count(index)) {
    ++counters_.duplicates;
    return;
  }
  if (index > expected_ || !held_.empty()) {
    if (!held_.empty() && index < held_.rbegin()->first) ++counters_.reordered;
    held_.emplace(index, Held{std::move(frame), host_mono_ns});
    drain(out);
    return;
  }
  emit(std::move(frame), index, host_mono_ns, out);
}

void SequenceTracker::flush(std::vector<TrackedEvent>& out) { drain(out, /*force=*/true); }

}  // namespace damprig::acquisition
