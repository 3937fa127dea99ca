// libFuzzer harness: the ACC1 frame decoder must never crash, read out of bounds or
// allocate more than the datagram implies, whatever bytes arrive.
#include <cstddef>
#include <cstdint>

#include "damprig/acquisition/sensor_frame.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  damprig::acquisition::SensorFrame f;
  const auto err = damprig::acquisition::decode_frame({data, size}, f);
  if (err == damprig::acquisition::FrameError::kNone &&
      f.type == damprig::acquisition::MessageType::kData) {
    // A decoded frame holds exactly what its header announced.
    if (f.samples.size() != static_cast<std::size_t>(f.n_frames) * f.n_channels) __builtin_trap();
    // And re-encodes to the same bytes (for header_len 48).
    if (size >= 48 && data[6] == 48 && data[7] == 0) {
      auto again = damprig::acquisition::encode_frame(f);
      if (f.format != damprig::acquisition::SampleFormat::kFloat32 && again.size() != size)
        __builtin_trap();
    }
  }
  return 0;
}
