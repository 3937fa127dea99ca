#include "damprig/acquisition/sensor_frame.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace damprig::acquisition {
namespace {

// Explicit little-endian packing: the protocol is defined byte by byte, not by struct layout.
void put(std::vector<std::uint8_t>& b, std::size_t at, std::uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint64_t get(std::span<const std::uint8_t> b, std::size_t at, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(b[at + i]) << (8 * i);
  return v;
}

std::uint32_t crc32_of(std::span<const std::uint8_t> bytes) {
  return static_cast<std::uint32_t>(
      ::crc32(::crc32(0L, Z_NULL, 0), bytes.data(), static_cast<uInt>(bytes.size())));
}

std::int64_t saturate(double x, int bits) {
  const double hi = std::ldexp(1.0, bits - 1) - 1.0;
  const double lo = -std::ldexp(1.0, bits - 1);
  if (!(x == x)) return 0;  // NaN cannot be represented in an integer format
  return static_cast<std::int64_t>(std::clamp(std::nearbyint(x), lo, hi));
}

}  // namespace

std::size_t bytes_per_sample(SampleFormat f) noexcept {
  switch (f) {
    case SampleFormat::kInt16:
      return 2;
    case SampleFormat::kInt24:
      return 3;
    case SampleFormat::kInt32:
      return 4;
    case SampleFormat::kFloat32:
      return 4;
  }
  return 0;
}

const char* to_string(FrameError e) noexcept {
  switch (e) {
    case FrameError::kNone:
      return "ok";
    case FrameError::kTooShort:
      return "datagram shorter than the header";
    case FrameError::kBadMagic:
      return "bad magic";
    case FrameError::kBadVersion:
      return "unsupported version";
    case FrameError::kBadHeader:
      return "inconsistent header";
    case FrameError::kBadLength:
      return "length does not match the header";
    case FrameError::kBadCrc:
      return "CRC mismatch";
  }
  return "unknown";
}

std::vector<std::uint8_t> encode_frame(const SensorFrame& f) {
  const bool data = f.type == MessageType::kData;
  const std::size_t payload =
      data ? static_cast<std::size_t>(f.n_frames) * f.n_channels * bytes_per_sample(f.format)
           : f.text.size();
  std::vector<std::uint8_t> b(kFrameHeaderBytes + payload + kFrameTrailerBytes, 0);
  put(b, 0, kFrameMagic, 4);
  b[4] = kFrameVersion;
  b[5] = static_cast<std::uint8_t>(f.type);
  put(b, 6, kFrameHeaderBytes, 2);
  put(b, 8, f.stream_id, 4);
  put(b, 12, f.seq, 4);
  put(b, 16, f.first_sample_index, 8);
  put(b, 24, static_cast<std::uint64_t>(f.device_time_ns), 8);
  put(b, 32, f.sample_rate_mhz, 4);
  put(b, 36, data ? f.n_frames : 0, 2);
  b[38] = data ? f.n_channels : 0;
  b[39] = static_cast<std::uint8_t>(f.format);
  put(b, 40, f.flags, 4);
  put(b, 44, f.descriptor_crc, 2);
  std::size_t at = kFrameHeaderBytes;
  if (data) {
    const std::size_t n = static_cast<std::size_t>(f.n_frames) * f.n_channels;
    for (std::size_t i = 0; i < n; ++i) {
      const double x = i < f.samples.size() ? f.samples[i] : 0.0;
      switch (f.format) {
        case SampleFormat::kInt16:
          put(b, at, static_cast<std::uint64_t>(saturate(x, 16)), 2);
          break;
        case SampleFormat::kInt24:
          put(b, at, static_cast<std::uint64_t>(saturate(x, 24)), 3);
          break;
        case SampleFormat::kInt32:
          put(b, at, static_cast<std::uint64_t>(saturate(x, 32)), 4);
          break;
        case SampleFormat::kFloat32: {
          const float v = static_cast<float>(x);
          std::uint32_t u;
          std::memcpy(&u, &v, 4);
          put(b, at, u, 4);
          break;
        }
      }
      at += bytes_per_sample(f.format);
    }
  } else {
    std::memcpy(b.data() + at, f.text.data(), f.text.size());
    at += f.text.size();
  }
  put(b, at, crc32_of({b.data(), at}), 4);
  return b;
}

FrameError decode_frame(std::span<const std::uint8_t> b, SensorFrame& out) {
  if (b.size() < kFrameHeaderBytes + kFrameTrailerBytes) return FrameError::kTooShort;
  if (get(b, 0, 4) != kFrameMagic) return FrameError::kBadMagic;
  if (b[4] != kFrameVersion) return FrameError::kBadVersion;
  const std::size_t header_len = get(b, 6, 2);
  if (header_len < kFrameHeaderBytes || header_len + kFrameTrailerBytes > b.size()) {
    return FrameError::kBadHeader;
  }
  const std::uint8_t type = b[5];
  if (type < 1 || type > 4) return FrameError::kBadHeader;
  const std::size_t body_end = b.size() - kFrameTrailerBytes;
  // The CRC covers everything before it; check it before trusting any length field.
  if (crc32_of(b.first(body_end)) != get(b, body_end, 4)) return FrameError::kBadCrc;

  out.type = static_cast<MessageType>(type);
  out.stream_id = static_cast<std::uint32_t>(get(b, 8, 4));
  out.seq = static_cast<std::uint32_t>(get(b, 12, 4));
  out.first_sample_index = get(b, 16, 8);
  out.device_time_ns = static_cast<std::int64_t>(get(b, 24, 8));
  out.sample_rate_mhz = static_cast<std::uint32_t>(get(b, 32, 4));
  out.n_frames = static_cast<std::uint16_t>(get(b, 36, 2));
  out.n_channels = b[38];
  out.flags = static_cast<std::uint32_t>(get(b, 40, 4));
  out.descriptor_crc = static_cast<std::uint16_t>(get(b, 44, 2));
  const std::uint8_t fmt = b[39];
  out.samples.clear();
  out.text.clear();
  const std::span<const std::uint8_t> payload = b.subspan(header_len, body_end - header_len);
  if (out.type != MessageType::kData) {
    out.text.assign(payload.begin(), payload.end());
    return FrameError::kNone;
  }
  if (fmt < 1 || fmt > 4 || out.n_channels == 0 || out.sample_rate_mhz == 0) {
    return FrameError::kBadHeader;
  }
  out.format = static_cast<SampleFormat>(fmt);
  const std::size_t bps = bytes_per_sample(out.format);
  const std::size_t n = static_cast<std::size_t>(out.n_frames) * out.n_channels;
  if (payload.size() != n * bps) return FrameError::kBadLength;
  out.samples.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t at = header_len + i * bps;
    switch (out.format) {
      case SampleFormat::kInt16:
        out.samples[i] = static_cast<std::int16_t>(get(b, at, 2));
        break;
      case SampleFormat::kInt24: {
        std::int32_t v = static_cast<std::int32_t>(get(b, at, 3));
        if (v & 0x800000) v -= 0x1000000;  // sign-extend 24 bits
        out.samples[i] = v;
        break;
      }
      case SampleFormat::kInt32:
        out.samples[i] = static_cast<std::int32_t>(get(b, at, 4));
        break;
      case SampleFormat::kFloat32: {
        const std::uint32_t u = static_cast<std::uint32_t>(get(b, at, 4));
        float v;
        std::memcpy(&v, &u, 4);
        out.samples[i] = v;
        break;
      }
    }
  }
  return FrameError::kNone;
}

}  // namespace damprig::acquisition
