#pragma once
// The contract every Driver keeps, checked block by block: descriptor and blocks agree,
// the sample index is contiguous or the gap is reported, gaps come with kOverrun. Shared by
// the acquisition drivers' conformance test and the simulated rig's.
#include <chrono>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "damprig/common/driver.hpp"

namespace damprig::test {

struct DrainedStream {
  std::int64_t frames = 0;
  std::int64_t lost = 0;
  std::vector<Gap> gaps;
  bool contiguous = true;
  bool consistent = true;
  ReadStatus last = ReadStatus::kOk;
  std::int64_t first_index = -1;
};

/// Reads until the stream ends (or `max_frames`), checking the contract on every block.
/// `sink` (optional) sees every non-empty block.
template <typename Sink = std::nullptr_t>
DrainedStream drain(Driver& d, std::int64_t max_frames = 1 << 20, Sink sink = nullptr) {
  const StreamDescriptor desc = d.describe();
  DrainedStream s;
  std::int64_t next = -1;
  SignalBlock b;
  int idle = 0;
  while (s.frames + s.lost < max_frames) {
    ReadResult r = d.read(b, std::chrono::milliseconds(200));
    for (const auto& g : r.gaps) {
      if (next >= 0 && g.start_index != next) s.contiguous = false;
      next = g.start_index + g.length;
      s.lost += g.length;
      s.gaps.push_back(g);
    }
    if (!r.gaps.empty() && r.status != ReadStatus::kOverrun) s.consistent = false;
    s.last = r.status;
    if (r.status == ReadStatus::kEndOfStream || r.status == ReadStatus::kDisconnected) break;
    if (b.n_samples() == 0) {
      if (++idle > 20) break;
      continue;
    }
    idle = 0;
    if (b.n_channels() != desc.channels.size() || b.sample_rate_hz() != desc.sample_rate_hz) {
      s.consistent = false;
    }
    for (std::size_t c = 0; c < b.n_channels() && c < desc.channels.size(); ++c) {
      if (b.info(c).name != desc.channels[c].name || b.info(c).unit != desc.channels[c].unit) {
        s.consistent = false;
      }
    }
    if (next >= 0 && b.first_sample_index() != next) s.contiguous = false;
    if (s.first_index < 0) s.first_index = b.first_sample_index();
    next = b.first_sample_index() + static_cast<std::int64_t>(b.n_samples());
    s.frames += static_cast<std::int64_t>(b.n_samples());
    if constexpr (!std::is_same_v<Sink, std::nullptr_t>) sink(b);
  }
  return s;
}

}  // namespace damprig::test
