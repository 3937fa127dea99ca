#pragma once
// The binary frame of damprig's network tri-axial sensor protocol ("ACC1"), documented in
// docs/sensor-protocol.md. Little-endian, one frame per UDP datagram.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace damprig::acquisition {

inline constexpr std::uint32_t kFrameMagic = 0x31434341;  ///< "ACC1" read as little-endian u32
inline constexpr std::uint8_t kFrameVersion = 1;
inline constexpr std::size_t kFrameHeaderBytes = 48;
inline constexpr std::size_t kFrameTrailerBytes = 4;    ///< CRC-32 (IEEE 802.3, zlib's crc32)
inline constexpr std::size_t kMaxDatagramBytes = 1472;  ///< no IP fragmentation at MTU 1500

enum class MessageType : std::uint8_t { kData = 1, kDescriptor = 2, kStatus = 3, kEnd = 4 };
enum class SampleFormat : std::uint8_t { kInt16 = 1, kInt24 = 2, kInt32 = 3, kFloat32 = 4 };
std::size_t bytes_per_sample(SampleFormat f) noexcept;

/// Flag bits of SensorFrame::flags.
inline constexpr std::uint32_t kFrameFlagUtcSynced = 1u << 0;
inline constexpr std::uint32_t kFrameFlagClipped = 1u << 1;
inline constexpr std::uint32_t kFrameFlagDeviceOverflow = 1u << 2;

/// One decoded message. For data messages `samples` holds n_frames x n_channels values,
/// interleaved by frame, in raw units (counts for integer formats, physical for float32).
struct SensorFrame {
  MessageType type = MessageType::kData;
  std::uint32_t stream_id = 0;
  std::uint32_t seq = 0;                 ///< +1 per message of the stream, wraps at 2^32
  std::uint64_t first_sample_index = 0;  ///< device index of the first frame (authoritative)
  std::int64_t device_time_ns = 0;       ///< 0 = unknown
  std::uint32_t sample_rate_mhz = 0;     ///< nominal rate x 1000
  std::uint16_t n_frames = 0;
  std::uint8_t n_channels = 0;
  SampleFormat format = SampleFormat::kFloat32;
  std::uint32_t flags = 0;
  std::uint16_t descriptor_crc = 0;
  std::vector<double> samples;  ///< data messages
  std::string text;             ///< descriptor / status messages: UTF-8 JSON
};

/// Why a datagram was rejected; the receiver counts these, it never guesses.
enum class FrameError { kNone, kTooShort, kBadMagic, kBadVersion, kBadHeader, kBadLength, kBadCrc };
const char* to_string(FrameError e) noexcept;

/// Encodes a frame (samples converted to the frame's format, integers rounded and
/// saturated). Returns the datagram bytes.
std::vector<std::uint8_t> encode_frame(const SensorFrame& frame);

/// Decodes one datagram. Any inconsistency is an error value, never an exception, and no
/// allocation is larger than the datagram implies (fuzzed: bench/fuzz/fuzz_sensor_frame.cpp,
/// run by bench/fuzz.sh).
FrameError decode_frame(std::span<const std::uint8_t> bytes, SensorFrame& out);

}  // namespace damprig::acquisition
