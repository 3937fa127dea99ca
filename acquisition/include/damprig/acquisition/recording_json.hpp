#pragma once
// The JSON form of a recording's metadata, channels and gaps. It is the schema of the
// sidecar `<file>.json` written beside WAV/FLAC/CSV exports (docs/file-format.md) and the
// body of `damprig info --json`.
#include <string>

#include "damprig/common/recording.hpp"

namespace damprig::acquisition {

/// JSON text (object) with keys format, schema_version, sample_rate_hz, first_sample_index,
/// n_frames, meta, channels, gaps. Unknown numbers (NaN) are written as null. No samples.
std::string metadata_json(const Recording& recording, int indent = 2);

}  // namespace damprig::acquisition
