#pragma once
// Capture from an ALSA PCM device: USB IEPE accelerometer interfaces enumerate as sound
// cards. Counts are converted to m/s^2 with the per-channel sensitivity of the rig config.
#include <memory>

#include "damprig/common/driver.hpp"

namespace damprig::acquisition {

/// Opens `alsa://DEVICE?channels=3&rate_hz=5120&format=S32_LE&period=512
///   &sensitivity_mv_per_g=100,100,100&full_scale_v=5&frames=N&config=FILE`.
/// - DEVICE: an ALSA PCM name (`hw:1,0`, `default`, or a PCM defined in `config`).
/// - The device is opened with automatic resampling disabled, so the rate reported is the
///   rate delivered; a device that cannot run at rate_hz exactly is refused (DeviceError).
/// - Physical value (m/s^2) = counts / 2^(bits-1) * full_scale_v / (sensitivity / 1000)
///   * 9.80665, per channel.
/// - `config` loads an ALSA configuration file for this PCM only (no global change): tests
///   use a `file` PCM with an `infile`, which needs no sound hardware.
/// - `frames` ends the stream after N frames (a `file` PCM repeats stale data at its end).
/// An overrun (xrun) is recovered and reported as ReadStatus::kOverrun with a gap whose
/// length is estimated from the device's elapsed time (cause kDeviceOverrun).
std::unique_ptr<Driver> open_alsa_driver(const Uri& uri);

}  // namespace damprig::acquisition
