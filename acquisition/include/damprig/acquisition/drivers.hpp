#pragma once
// The drivers of the acquisition library and their registration. Registration is
// explicit: a program's drivers are the ones its main() registers.
#include <memory>

#include "damprig/common/driver.hpp"

namespace damprig::acquisition {

/// `siggen://?rpm=600&teeth=31&noise_m_per_s2=0.05&seed=1&block=512&paced=0&duration_s=0
///   &drop_every=0&drop_frames=0` — the SignalGenerator as a device. paced=1 follows the
/// wall clock; duration_s > 0 ends the stream; drop_every=N drops drop_frames frames after
/// every N blocks, reported as device overruns (to exercise the gap path end to end).
std::unique_ptr<Driver> open_siggen_driver(const Uri& uri);

/// `file://PATH?paced=0&block=512` — replays an HDF5, WAV/FLAC or CSV recording with its
/// metadata; the recording's own gaps are replayed as gaps.
std::unique_ptr<Driver> open_file_driver(const Uri& uri);

/// Adds siggen://, file://, udp:// and alsa:// to `registry`.
void register_acquisition_drivers(DriverRegistry& registry);

}  // namespace damprig::acquisition
