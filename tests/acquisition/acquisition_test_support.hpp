#pragma once
// Fixtures shared by the acquisition tests: a fully populated recording and field-by-field
// comparisons in which NaN equals NaN (unknown values must survive a round trip).
#include "damprig/common/recording.hpp"

namespace damprig::test {

/// A recording with every metadata field set, a gap filled with NaN, 3 channels of
/// float32-representable values at 5120 Hz (no gap when n_frames < 150).
Recording sample_recording(std::size_t n_frames = 6000);

/// Checks (Catch2 CHECKs) every RecordingMeta field; NaN == NaN.
void check_same_meta(const RecordingMeta& a, const RecordingMeta& b);
/// Checks samples bit-identical (NaN == NaN), channels, rate, first index.
void check_same_data(const SignalBlock& a, const SignalBlock& b);

}  // namespace damprig::test
