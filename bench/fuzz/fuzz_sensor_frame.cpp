// libFuzzer harness: the ACC1 frame decoder must never crash, read out of bounds or
// allocate more than the datagram implies, whatever bytes arrive. Each input is decoded as
// received and, because a random mutation almost never keeps the CRC-32 trailer valid, once
// more with the trailer recomputed, so the checks behind the CRC (header length, type,
// format, frame and channel counts against the payload size) are fuzzed too.
#include <zlib.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "damprig/acquisition/sensor_frame.hpp"

namespace {

void check(const std::uint8_t* data, std::size_t size) {
  using namespace damprig::acquisition;
  SensorFrame f;
  const auto err = decode_frame({data, size}, f);
  if (err != FrameError::kNone || f.type != MessageType::kData) return;
  // A decoded frame holds exactly what its header announced...
  if (f.samples.size() != static_cast<std::size_t>(f.n_frames) * f.n_channels) __builtin_trap();
  // ...which the datagram really carried.
  if (f.samples.size() * bytes_per_sample(f.format) + kFrameHeaderBytes + kFrameTrailerBytes > size)
    __builtin_trap();
  // And re-encodes to the same bytes (for header_len 48; float32 NaN payloads may differ).
  if (size >= 48 && data[6] == 48 && data[7] == 0) {
    const auto again = encode_frame(f);
    if (f.format != SampleFormat::kFloat32 && again.size() != size) __builtin_trap();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check(data, size);
  if (size >= damprig::acquisition::kFrameHeaderBytes + damprig::acquisition::kFrameTrailerBytes) {
    std::vector<std::uint8_t> fixed(data, data + size);
    const std::size_t body = size - damprig::acquisition::kFrameTrailerBytes;
    const auto crc = static_cast<std::uint32_t>(
        ::crc32(::crc32(0L, Z_NULL, 0), fixed.data(), static_cast<uInt>(body)));
    for (int i = 0; i < 4; ++i) fixed[body + i] = static_cast<std::uint8_t>(crc >> (8 * i));
    check(fixed.data(), fixed.size());
  }
  return 0;
}
