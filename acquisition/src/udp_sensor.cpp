#include "damprig/acquisition/udp_sensor.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "damprig/acquisition/sequence_tracker.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/random.hpp"

namespace damprig::acquisition {
namespace {

sockaddr_in make_address(const std::string& host, int port, const std::string& uri) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) {
    throw ConfigError(fmt::format("{}: '{}' is not an IPv4 address", uri, host));
  }
  return addr;
}

std::pair<std::string, int> split_host_port(const Uri& uri) {
  const auto colon = uri.target.rfind(':');
  if (colon == std::string::npos) {
    throw ConfigError(fmt::format("{}: expected udp://HOST:PORT", uri.text));
  }
  std::string host = uri.target.substr(0, colon);
  if (host.empty()) host = "127.0.0.1";
  int port = -1;
  try {
    port = std::stoi(uri.target.substr(colon + 1));
  } catch (const std::exception&) {
  }
  if (port < 0 || port > 65535) {
    throw ConfigError(fmt::format("{}: port must be in [0, 65535]", uri.text));
  }
  return {host, port};
}

// One unit handed from the receiver thread to read(): gaps that precede it, then samples.
struct Chunk {
  std::vector<Gap> gaps;
  SignalBlock data;
  bool has_data = false;
  std::int64_t host_mono_ns = 0;
  std::int64_t host_utc_ns = 0;
  std::int64_t device_time_ns = 0;
  std::uint32_t flags = 0;
};

class UdpDriver final : public Driver {
 public:
  explicit UdpDriver(const Uri& uri) {
    uri.check_keys({"channels", "rate_hz", "scale", "window", "queue_s"});
    const auto [host, port] = split_host_port(uri);
    const int channels = static_cast<int>(uri.number("channels", 3));
    if (channels < 1 || channels > 64) {
      throw ConfigError(fmt::format("{}: channels must be in [1, 64]", uri.text));
    }
    desc_.sample_rate_hz = uri.number("rate_hz", 5120.0);
    if (!(desc_.sample_rate_hz > 0)) {
      throw ConfigError(fmt::format("{}: rate_hz must be > 0", uri.text));
    }
    desc_.channels = channels == 3 ? triaxial_channels() : std::vector<ChannelInfo>(channels);
    for (int c = 0; c < channels; ++c) {
      if (desc_.channels[c].name.empty()) desc_.channels[c].name = fmt::format("ch{}", c);
    }
    default_scale_ = uri.number("scale", 1.0);
    scales_.assign(channels, default_scale_);
    offsets_.assign(channels, 0.0);
    window_ = static_cast<std::size_t>(uri.number("window", 8));
    max_queue_frames_ =
        static_cast<std::int64_t>(uri.number("queue_s", 30.0) * desc_.sample_rate_hz);
    tracker_ = SequenceTracker(window_);

    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw DeviceError(fmt::format("{}: socket: {}", uri.text, std::strerror(errno)));
    // The default 208 KiB buffer holds about 2 s of frames; a stalled reader would drop.
    int rcvbuf = 4 << 20;
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in addr = make_address(host, port, uri.text);
    if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
      const int err = errno;
      ::close(fd_);
      throw DeviceError(
          fmt::format("{}: cannot bind {}:{}: {}", uri.text, host, port, std::strerror(err)));
    }
    socklen_t len = sizeof addr;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    bound_port_ = ntohs(addr.sin_port);
    desc_.driver = "udp";
    desc_.uri = fmt::format("udp://{}:{}", host, bound_port_);
    desc_.block_frames = 100;
    desc_.paced = true;
  }

  ~UdpDriver() override {
    stop();
    if (fd_ >= 0) ::close(fd_);
  }

  StreamDescriptor describe() const override { return desc_; }

  void start() override {
    if (running_.exchange(true)) return;
    thread_ = std::thread([this] { receive_loop(); });
  }

  void stop() noexcept override {
    if (!running_.exchange(false)) return;
    if (thread_.joinable()) thread_.join();
  }

  ReadResult read(SignalBlock& block, std::chrono::milliseconds timeout) override {
    ReadResult r;
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return !queue_.empty() || ended_; });
    // Gaps before the first data chunk, and the data chunk itself, form one read.
    while (!queue_.empty()) {
      Chunk c = std::move(queue_.front());
      queue_.pop_front();
      r.gaps.insert(r.gaps.end(), c.gaps.begin(), c.gaps.end());
      if (c.has_data) {
        queued_frames_ -= static_cast<std::int64_t>(c.data.n_samples());
        block = std::move(c.data);
        r.host_mono_ns = c.host_mono_ns;
        r.host_utc_ns = c.host_utc_ns;
        r.device_time_ns = c.device_time_ns;
        r.flags = c.flags;
        r.status = r.gaps.empty() ? ReadStatus::kOk : ReadStatus::kOverrun;
        r.duplicates = tracker_.counters().duplicates - duplicates_reported_;
        duplicates_reported_ = tracker_.counters().duplicates;
        return r;
      }
    }
    block.resize(0);
    if (!r.gaps.empty()) {
      r.status = ReadStatus::kOverrun;
    } else if (ended_) {
      r.status = ReadStatus::kEndOfStream;
    } else {
      r.status = ReadStatus::kTimeout;
    }
    return r;
  }

 private:
  void receive_loop() {
    std::vector<std::uint8_t> buf(65536);
    std::vector<TrackedEvent> events;
    SensorFrame frame;
    while (running_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
      if (n <= 0) continue;
      const std::int64_t mono = monotonic_ns();
      const std::int64_t utc = realtime_ns();
      const FrameError err = decode_frame({buf.data(), static_cast<std::size_t>(n)}, frame);
      if (err != FrameError::kNone) {
        ++bad_frames_;
        continue;
      }
      events.clear();
      std::lock_guard lock(mutex_);
      if (frame.type == MessageType::kDescriptor) {
        apply_descriptor(frame.text);
        continue;
      }
      if (frame.type == MessageType::kEnd) {
        tracker_.flush(events);
        // The end message carries the device index one past the last frame sent, so that
        // loss at the very end of a stream is a gap too.
        const std::int64_t end_device = static_cast<std::int64_t>(frame.first_sample_index);
        queue_events(events, mono, utc);
        const std::int64_t missing = end_device - last_device_end_;
        if (last_device_end_ >= 0 && missing > 0) {
          Chunk c;
          c.gaps.push_back({tracker_.expected(), missing, GapCause::kSequenceGap});
          queue_.push_back(std::move(c));
        }
        ended_ = true;
        cv_.notify_all();
        continue;
      }
      if (frame.type != MessageType::kData) continue;
      if (frame.n_channels != desc_.channels.size() ||
          std::abs(frame.sample_rate_mhz / 1000.0 - desc_.sample_rate_hz) > 1e-3) {
        ++mismatched_frames_;
        continue;
      }
      tracker_.push(std::move(frame), mono, events);
      queue_events(events, mono, utc);
      cv_.notify_all();
    }
  }

  // Converts tracker output to chunks; called with mutex_ held.
  void queue_events(std::vector<TrackedEvent>& events, std::int64_t mono, std::int64_t utc) {
    std::vector<Gap> pending;
    for (auto& e : events) {
      if (e.is_gap) {
        pending.push_back({e.index, e.length, e.cause});
        continue;
      }
      Chunk c;
      c.gaps = std::move(pending);
      pending.clear();
      if (queued_frames_ + e.length > max_queue_frames_) {
        // The reader is not keeping up: drop, but as an exact, visible gap.
        c.gaps.push_back({e.index, e.length, GapCause::kHostOverrun});
        queue_.push_back(std::move(c));
        continue;
      }
      const std::size_t nch = desc_.channels.size();
      SignalBlock b(desc_.channels, e.length, desc_.sample_rate_hz, e.index);
      for (std::size_t ch = 0; ch < nch; ++ch) {
        auto dst = b.channel(ch);
        const double s = e.frame.format == SampleFormat::kFloat32 ? 1.0 : scales_[ch];
        for (std::int64_t i = 0; i < e.length; ++i) {
          dst[i] = s * e.frame.samples[static_cast<std::size_t>(i) * nch + ch] + offsets_[ch];
        }
      }
      last_device_end_ = static_cast<std::int64_t>(e.frame.first_sample_index) + e.length;
      c.data = std::move(b);
      c.has_data = true;
      // The arrival of the datagram that carried these samples, even when it was held back
      // for reordering; UTC shifted by the same amount.
      c.host_mono_ns = e.host_mono_ns != 0 ? e.host_mono_ns : mono;
      c.host_utc_ns = utc - (mono - c.host_mono_ns);
      c.device_time_ns = e.frame.device_time_ns;
      c.flags = (e.frame.flags & kFrameFlagClipped) ? kFlagClipped : 0u;
      queued_frames_ += e.length;
      queue_.push_back(std::move(c));
    }
    if (!pending.empty()) {
      Chunk c;
      c.gaps = std::move(pending);
      queue_.push_back(std::move(c));
    }
  }

  void apply_descriptor(const std::string& text) {
    auto j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.contains("channels") || !j["channels"].is_array() ||
        j["channels"].size() != desc_.channels.size()) {
      ++bad_frames_;
      return;
    }
    for (std::size_t c = 0; c < desc_.channels.size(); ++c) {
      const auto& ch = j["channels"][c];
      scales_[c] = ch.value("scale", default_scale_);
      offsets_[c] = ch.value("offset", 0.0);
    }
  }

  StreamDescriptor desc_;
  int fd_ = -1;
  int bound_port_ = 0;
  double default_scale_ = 1.0;
  std::vector<double> scales_, offsets_;
  std::size_t window_ = 8;
  std::int64_t max_queue_frames_ = 0;
  std::atomic<bool> running_{false};
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Chunk> queue_;
  std::int64_t queued_frames_ = 0;
  std::int64_t last_device_end_ = -1;
  bool ended_ = false;
  SequenceTracker tracker_;
  std::int64_t duplicates_reported_ = 0;
  std::int64_t bad_frames_ = 0;
  std::int64_t mismatched_frames_ = 0;
};

}  // namespace

std::unique_ptr<Driver> open_udp_driver(const Uri& uri) { return std::make_unique<UdpDriver>(uri); }

EmulatorReport run_sensor_emulator(const EmulatorConfig& cfg, const BlockSource& source,
                                   const std::vector<ChannelInfo>& channels, double rate_hz) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw DeviceError(fmt::format("sensor emulator: socket: {}", std::strerror(errno)));
  const std::string label = fmt::format("sensor emulator -> {}:{}", cfg.host, cfg.port);
  const sockaddr_in addr = make_address(cfg.host, cfg.port, label);
  auto send = [&](const std::vector<std::uint8_t>& bytes) {
    if (::sendto(fd, bytes.data(), bytes.size(), 0, reinterpret_cast<const sockaddr*>(&addr),
                 sizeof addr) < 0 &&
        errno != ECONNREFUSED) {
      const int err = errno;
      ::close(fd);
      throw DeviceError(fmt::format("{}: send: {}", label, std::strerror(err)));
    }
  };

  Rng rng(cfg.faults.seed);
  const auto u = [](Rng& g) { return g.uniform(); };
  EmulatorReport rep;
  const std::size_t nch = channels.size();
  const auto rate_mhz = static_cast<std::uint32_t>(std::llround(rate_hz * 1000.0));

  auto descriptor = [&](std::uint32_t seq) {
    nlohmann::json j;
    j["stream_id"] = cfg.stream_id;
    j["sample_rate_hz"] = rate_hz;
    j["frames_per_message"] = cfg.frames_per_message;
    for (const auto& c : channels) {
      j["channels"].push_back(
          {{"name", c.name},
           {"axis", std::string(1, c.axis)},
           {"unit", c.unit},
           {"scale", cfg.format == SampleFormat::kFloat32 ? 1.0 : 1.0 / cfg.counts_per_unit},
           {"offset", 0.0}});
    }
    SensorFrame f;
    f.type = MessageType::kDescriptor;
    f.stream_id = cfg.stream_id;
    f.seq = seq;
    f.sample_rate_mhz = rate_mhz;
    f.text = j.dump();
    send(encode_frame(f));
  };

  std::uint32_t seq = 0;
  std::uint64_t device_index = 0;
  std::optional<std::vector<std::uint8_t>> held;  // a message delayed by one for reordering
  const auto t0 = std::chrono::steady_clock::now();
  std::int64_t frames_total = 0;
  double next_descriptor_s = 0.0;
  auto add_lost = [&](std::uint64_t first, std::int64_t n) {
    if (!rep.lost.empty() &&
        rep.lost.back().start_index + rep.lost.back().length == static_cast<std::int64_t>(first)) {
      rep.lost.back().length += n;
    } else {
      rep.lost.push_back({static_cast<std::int64_t>(first), n, GapCause::kSequenceGap});
    }
  };

  SignalBlock block;
  std::vector<double> pending;  // interleaved frames not yet sent
  bool more = true;
  while (more || pending.size() >= nch) {
    if (more && pending.size() < static_cast<std::size_t>(cfg.frames_per_message) * nch) {
      more = source(block);
      if (more) {
        for (std::size_t i = 0; i < block.n_samples(); ++i) {
          for (std::size_t c = 0; c < nch; ++c) {
            const double v = block.channel(c)[i];
            pending.push_back(cfg.format == SampleFormat::kFloat32 ? v : v * cfg.counts_per_unit);
          }
        }
      }
      continue;
    }
    const std::size_t frames = std::min<std::size_t>(cfg.frames_per_message, pending.size() / nch);
    SensorFrame f;
    f.stream_id = cfg.stream_id;
    f.seq = seq++;
    f.first_sample_index = device_index;
    f.device_time_ns = realtime_ns();
    f.flags = kFrameFlagUtcSynced;
    f.sample_rate_mhz = rate_mhz;
    f.n_frames = static_cast<std::uint16_t>(frames);
    f.n_channels = static_cast<std::uint8_t>(nch);
    f.format = cfg.format;
    f.samples.assign(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(frames * nch));
    pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(frames * nch));

    const double t_s = static_cast<double>(frames_total) / rate_hz;
    if (t_s >= next_descriptor_s) {
      descriptor(f.seq);
      next_descriptor_s += cfg.descriptor_period_s;
    }
    if (cfg.paced) {
      const double due = t_s + static_cast<double>(frames) / rate_hz + u(rng) * cfg.faults.jitter_s;
      std::this_thread::sleep_until(t0 + std::chrono::duration<double>(due));
    }
    ++rep.messages;
    rep.frames += static_cast<std::int64_t>(frames);
    const auto bytes = encode_frame(f);
    // Fault draws happen in a fixed order per message so a seed reproduces the pattern.
    const bool lose = u(rng) < cfg.faults.loss;
    const bool dup = u(rng) < cfg.faults.duplicate;
    const bool swap = u(rng) < cfg.faults.reorder;
    if (lose) {
      add_lost(static_cast<std::uint64_t>(frames_total), static_cast<std::int64_t>(frames));
    } else if (swap && !held) {
      held = bytes;
      ++rep.reordered;
    } else {
      send(bytes);
      ++rep.sent;
      if (held) {
        send(*held);
        ++rep.sent;
        held.reset();
      }
      if (dup) {
        send(bytes);
        ++rep.sent;
        ++rep.duplicated;
      }
    }
    device_index += frames;
    frames_total += static_cast<std::int64_t>(frames);
    if (cfg.faults.restart_after_messages >= 0 &&
        rep.messages == cfg.faults.restart_after_messages) {
      // A sensor reboot: its index and sequence start again from zero.
      if (held) {
        send(*held);
        ++rep.sent;
        held.reset();
      }
      rep.restart_at_frame = frames_total;
      device_index = 0;
      seq = 0;
      if (cfg.paced) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  if (held) {
    send(*held);
    ++rep.sent;
  }
  SensorFrame end;
  end.type = MessageType::kEnd;
  end.stream_id = cfg.stream_id;
  end.seq = seq;
  end.first_sample_index = device_index;
  end.sample_rate_mhz = rate_mhz;
  send(encode_frame(end));
  ::close(fd);
  return rep;
}

}  // namespace damprig::acquisition
