#pragma once
// A deterministic vibration signal with a spectrum known in closed form: tones, gear-mesh
// harmonics with shaft-order sidebands, white and pink noise and a DC offset per axis.
// Tests use it as ground truth; the `siggen://` driver and `damprig generate` stream it.
#include <cstdint>
#include <string>
#include <vector>

#include "damprig/common/random.hpp"
#include "damprig/common/signal_block.hpp"

namespace damprig::acquisition {

/// One sinusoid: a * sin(2 pi f t + phase).
struct Tone {
  double freq_hz = 0.0;         ///< Hz, in [0, sample_rate/2)
  double amplitude_m_per_s2 = 0.0;  ///< peak amplitude, m/s^2 (RMS = amplitude / sqrt 2)
  double phase_rad = 0.0;       ///< rad, at sample index 0
  bool operator==(const Tone&) const = default;
};

/// Gear-mesh vibration of a gear with `teeth` teeth turning at `rpm`.
/// Mesh frequency f_m = teeth * rpm / 60, shaft frequency f_s = rpm / 60. Harmonic k
/// (k = 1..H) has amplitude A_k = harmonic_amplitudes_m_per_s2[k-1] at k f_m; its sidebands
/// at k f_m +- j f_s (j = 1..sidebands) have amplitude A_k * sideband_ratio^j, all with
/// phase 0. Lines at or above the Nyquist frequency are left out.
struct GearMeshSignal {
  double rpm = 0.0;  ///< rev/min of the shaft carrying the gear; 0 = no mesh signal; >= 0
  int teeth = 0;     ///< teeth of that gear; >= 1 when rpm > 0
  std::vector<double> harmonic_amplitudes_m_per_s2 = {1.0, 0.5, 0.25};  ///< A_1..A_H, m/s^2
  int sidebands = 2;            ///< sidebands per side of each harmonic, >= 0
  double sideband_ratio = 0.2;  ///< amplitude ratio per sideband order, in [0, 1]
};

/// What one output channel carries.
struct AxisSignal {
  /// Sensor axis 'x', 'y', 'z' (or '-'); 't' makes the channel a key-phasor instead: a 5 V
  /// raised-cosine pulse, 10 % of a pulse period wide, centred where the mesh shaft's angle
  /// crosses k / SignalSpec::tacho_pulses_per_rev revolutions (tones, gains and noise unused).
  char axis = 'x';
  std::vector<Tone> tones;            ///< extra tones, m/s^2
  double mesh_gain = 1.0;             ///< multiplies every gear-mesh amplitude on this axis
  double dc_m_per_s2 = 0.0;           ///< constant offset, m/s^2
  double white_noise_rms_m_per_s2 = 0.0;  ///< Gaussian white noise, RMS m/s^2, >= 0
  /// Pink (1/f) noise, RMS m/s^2, >= 0: Voss-McCartney sum of 16 Gaussian rows, row k
  /// redrawn every 2^k samples, so the PSD falls 3 dB/octave over 16 octaves below Nyquist.
  double pink_noise_rms_m_per_s2 = 0.0;
};

/// Complete description of a generated signal. Plain data; validated by SignalGenerator.
struct SignalSpec {
  double sample_rate_hz = 5120.0;  ///< Hz, > 0
  /// One entry per channel; defaults: x, y, z with mesh gains 1, 0.6, 0.3.
  std::vector<AxisSignal> axes = {{'x', {}, 1.0}, {'y', {}, 0.6}, {'z', {}, 0.3}};
  GearMeshSignal mesh;
  std::uint64_t seed = 1;  ///< noise seed; same seed, same samples
  std::string sensor_id = "siggen";
  double tacho_pulses_per_rev = 1.0;  ///< pulses per revolution of 't' channels, >= 1
};

/// Stateful generator: fills block after block with sample n at t = n / sample_rate.
/// Tone phases are computed from the integer sample index, 2 pi frac(f n / fs) + phase,
/// never accumulated, so there is no drift over hours of signal.
class SignalGenerator {
 public:
  /// Validates the spec. Throws ConfigError naming the field and its allowed range.
  explicit SignalGenerator(SignalSpec spec, std::int64_t first_sample_index = 0);

  /// Channel descriptions: acc_<axis>, m/s^2, the spec's sensor id.
  std::vector<ChannelInfo> channels() const;
  /// The exact line spectrum of channel c (extra tones then gear-mesh lines), m/s^2.
  const std::vector<Tone>& tones(std::size_t c) const { return lines_.at(c); }
  /// Expected RMS of channel c: sqrt(dc^2 + sum A^2/2 + white^2 + pink^2), m/s^2.
  double expected_rms(std::size_t c) const;
  const SignalSpec& spec() const noexcept { return spec_; }

  /// Fills every sample of `block` (its channel count must equal the spec's axes and its
  /// rate the spec's rate: DAMPRIG_CHECK) and sets its first-sample index to
  /// next_sample_index(), which then advances. Allocates nothing.
  void fill(SignalBlock& block) noexcept;
  /// A new block of n samples.
  SignalBlock next(std::size_t n);
  std::int64_t next_sample_index() const noexcept { return next_; }

 private:
  struct Noise {
    Rng rng;
    double rows[16] = {};
    double pink_sum = 0.0;
  };

  SignalSpec spec_;
  std::vector<std::vector<Tone>> lines_;
  std::vector<std::vector<double>> cycles_per_sample_;  // f / fs per line
  std::vector<Noise> noise_;
  std::int64_t next_ = 0;
};

}  // namespace damprig::acquisition
