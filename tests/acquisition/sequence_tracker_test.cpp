#include "damprig/acquisition/sequence_tracker.hpp"

#include <catch2/catch.hpp>

using namespace damprig;
using namespace damprig::acquisition;

namespace {
SensorFrame msg(std::uint32_t seq, std::uint64_t first, std::uint16_t n = 10, std::int64_t t = 0) {
  SensorFrame f;
  f.seq = seq;
  f.first_sample_index = first;
  f.n_frames = n;
  f.n_channels = 1;
  f.sample_rate_mhz = 1000000;  // 1 kHz keeps host-time arithmetic readable
  f.device_time_ns = t ? t : static_cast<std::int64_t>(seq) + 1;
  f.samples.assign(n, static_cast<double>(first));
  return f;
}
struct Run {
  std::vector<Gap> gaps;
  std::vector<std::pair<std::int64_t, std::int64_t>> data;  // (index, length)
  void take(std::vector<TrackedEvent>& ev) {
    for (auto& e : ev) {
      if (e.is_gap) {
        gaps.push_back({e.index, e.length, e.cause});
      } else {
        data.emplace_back(e.index, e.length);
      }
    }
    ev.clear();
  }
};
}  // namespace

TEST_CASE("tracker: in-order stream passes through", "[tracker]") {
  SequenceTracker t(4);
  std::vector<TrackedEvent> ev;
  Run run;
  for (std::uint32_t s = 0; s < 5; ++s) t.push(msg(s, 1000 + 10 * s), 0, ev);
  run.take(ev);
  CHECK(run.gaps.empty());
  REQUIRE(run.data.size() == 5);
  CHECK(run.data.front().first == 0);  // the recording starts at its first message
  CHECK(t.expected() == 50);
}

TEST_CASE("tracker: loss becomes an exact gap once the window is full", "[tracker]") {
  SequenceTracker t(2);
  std::vector<TrackedEvent> ev;
  Run run;
  t.push(msg(0, 0), 0, ev);
  t.push(msg(2, 20), 0, ev);  // seq 1 (frames 10..19) lost
  t.push(msg(3, 30), 0, ev);
  run.take(ev);
  CHECK(run.gaps.empty());    // still waiting: it may only be late
  t.push(msg(4, 40), 0, ev);  // window of 2 exceeded
  run.take(ev);
  REQUIRE(run.gaps.size() == 1);
  CHECK(run.gaps[0] == Gap{10, 10, GapCause::kSequenceGap});
  CHECK(t.counters().frames_lost == 10);
}

TEST_CASE("tracker: reordering within the window loses nothing, duplicates are dropped",
          "[tracker]") {
  SequenceTracker t(4);
  std::vector<TrackedEvent> ev;
  Run run;
  t.push(msg(0, 0), 0, ev);
  t.push(msg(2, 20), 0, ev);
  t.push(msg(1, 10), 0, ev);
  t.push(msg(1, 10), 0, ev);  // duplicate of an emitted message
  t.push(msg(3, 30), 0, ev);
  t.push(msg(3, 30), 0, ev);
  t.flush(ev);
  run.take(ev);
  CHECK(run.gaps.empty());
  REQUIRE(run.data.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) CHECK(run.data[i].first == static_cast<std::int64_t>(10 * i));
  CHECK(t.counters().duplicates == 2);
  CHECK(t.counters().reordered == 1);
}

TEST_CASE("tracker: a message held for reordering keeps its own arrival time", "[tracker]") {
  SequenceTracker t(4);
  std::vector<TrackedEvent> ev;
  t.push(msg(0, 0), 100, ev);
  t.push(msg(2, 20), 300, ev);  // held until seq 1 arrives
  t.push(msg(3, 30), 400, ev);
  t.push(msg(1, 10), 500, ev);
  REQUIRE(ev.size() == 4);
  // Released by the arrival at 500, but stamped with the arrival that carried each one:
  // the block table's host times then follow the device clock.
  CHECK(ev[0].host_mono_ns == 100);
  CHECK(ev[1].host_mono_ns == 500);
  CHECK(ev[2].host_mono_ns == 300);
  CHECK(ev[3].host_mono_ns == 400);
}

TEST_CASE("tracker: a restart re-bases the index and records the estimated gap", "[tracker]") {
  SequenceTracker t(4);
  std::vector<TrackedEvent> ev;
  Run run;
  const std::int64_t ms = 1000000;
  t.push(msg(0, 0, 10, 100), 0, ev);
  t.push(msg(1, 10, 10, 101), 10 * ms, ev);
  // The sensor reboots: index and sequence start at 0 again, 500 ms after the last message.
  t.push(msg(0, 0, 10, 900), 510 * ms, ev);
  t.push(msg(1, 10, 10, 901), 520 * ms, ev);
  run.take(ev);
  REQUIRE(run.gaps.size() == 1);
  CHECK(run.gaps[0].cause == GapCause::kRestart);
  CHECK(run.gaps[0].start_index == 20);
  // 500 ms at 1 kHz is 500 frames, 10 of which are in the first message after the restart.
  CHECK(run.gaps[0].length == 490);
  REQUIRE(run.data.size() == 4);
  CHECK(run.data[2].first == 510);
  CHECK(run.data[3].first == 520);
  CHECK(t.counters().restarts == 1);
}

TEST_CASE("tracker: device overflow flag names the cause of the hole", "[tracker]") {
  SequenceTracker t(0);
  std::vector<TrackedEvent> ev;
  Run run;
  t.push(msg(0, 0), 0, ev);
  auto f = msg(1, 50);
  f.flags = kFrameFlagDeviceOverflow;
  t.push(f, 0, ev);
  run.take(ev);
  REQUIRE(run.gaps.size() == 1);
  CHECK(run.gaps[0] == Gap{10, 40, GapCause::kDeviceOverrun});
}
