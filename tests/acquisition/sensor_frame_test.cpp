#include "damprig/acquisition/sensor_frame.hpp"

#include <zlib.h>

#include <catch2/catch.hpp>

using namespace damprig::acquisition;

namespace {
SensorFrame data_frame(SampleFormat fmt, std::vector<double> samples, std::uint16_t frames) {
  SensorFrame f;
  f.stream_id = 42;
  f.seq = 7;
  f.first_sample_index = 123456789012ULL;
  f.device_time_ns = -5;
  f.sample_rate_mhz = 5120000;
  f.n_frames = frames;
  f.n_channels = 3;
  f.format = fmt;
  f.flags = kFrameFlagClipped;
  f.samples = std::move(samples);
  return f;
}
}  // namespace

TEST_CASE("ACC1 frames round-trip every field and sample format", "[protocol]") {
  for (auto fmt :
       {SampleFormat::kInt16, SampleFormat::kInt24, SampleFormat::kInt32, SampleFormat::kFloat32}) {
    // Values exactly representable in every format, including each format's extremes.
    std::vector<double> s = {
        0, 1, -1, 32767, -32768, 1000, -2000, 12, 0.5 * (fmt == SampleFormat::kFloat32)};
    auto bytes = encode_frame(data_frame(fmt, s, 3));
    CHECK(bytes.size() == kFrameHeaderBytes + 9 * bytes_per_sample(fmt) + kFrameTrailerBytes);
    SensorFrame out;
    REQUIRE(decode_frame(bytes, out) == FrameError::kNone);
    CHECK(out.stream_id == 42);
    CHECK(out.seq == 7);
    CHECK(out.first_sample_index == 123456789012ULL);
    CHECK(out.device_time_ns == -5);
    CHECK(out.sample_rate_mhz == 5120000);
    CHECK(out.n_frames == 3);
    CHECK(out.flags == kFrameFlagClipped);
    CHECK(out.samples == s);
  }
}

TEST_CASE("integer formats saturate instead of wrapping", "[protocol]") {
  auto bytes = encode_frame(data_frame(SampleFormat::kInt16, {1e9, -1e9, 40000}, 1));
  SensorFrame out;
  REQUIRE(decode_frame(bytes, out) == FrameError::kNone);
  CHECK(out.samples == std::vector<double>{32767, -32768, 32767});
  auto b24 = encode_frame(data_frame(SampleFormat::kInt24, {8388607, -8388608, 9e6}, 1));
  REQUIRE(decode_frame(b24, out) == FrameError::kNone);
  CHECK(out.samples == std::vector<double>{8388607, -8388608, 8388607});
}

TEST_CASE("malformed datagrams are rejected with a reason", "[protocol]") {
  auto good = encode_frame(data_frame(SampleFormat::kFloat32, {1, 2, 3}, 1));
  SensorFrame out;
  CHECK(decode_frame(std::span(good).first(20), out) == FrameError::kTooShort);
  auto bad_magic = good;
  bad_magic[0] ^= 1;
  CHECK(decode_frame(bad_magic, out) == FrameError::kBadMagic);
  auto bad_crc = good;
  bad_crc[kFrameHeaderBytes] ^= 0x40;  // one flipped payload bit
  CHECK(decode_frame(bad_crc, out) == FrameError::kBadCrc);
  auto bad_version = good;
  bad_version[4] = 9;
  CHECK(decode_frame(bad_version, out) == FrameError::kBadVersion);
  // A header that claims more frames than the payload holds, with a valid CRC, is refused
  // before anything is allocated for it.
  auto lying = good;
  lying[36] = 200;  // n_frames = 200, payload still 1 frame
  const std::size_t body = lying.size() - kFrameTrailerBytes;
  const auto crc = static_cast<std::uint32_t>(::crc32(::crc32(0L, Z_NULL, 0), lying.data(), body));
  for (int i = 0; i < 4; ++i) lying[body + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  CHECK(decode_frame(lying, out) == FrameError::kBadLength);
  SensorFrame text;
  text.type = MessageType::kDescriptor;
  text.text = R"({"channels":[]})";
  auto d = encode_frame(text);
  REQUIRE(decode_frame(d, out) == FrameError::kNone);
  CHECK(out.type == MessageType::kDescriptor);
  CHECK(out.text == text.text);
}
