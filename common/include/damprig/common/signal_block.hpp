#pragma once
// SignalBlock is the one currency between acquisition, analysis and the model: a real
// driver, a file reader and the simulated accelerometer all emit it, so measured and
// simulated data pass through identical analysis code.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace damprig {

/// Description of one channel. Physical value = scale * raw + offset, in `unit`.
struct ChannelInfo {
  std::string name;                    ///< e.g. "acc_x"
  char axis = '-';                     ///< 'x', 'y', 'z' in the sensor frame, '-' if none
  std::string unit = "m/s^2";          ///< unit of the physical value
  double sensitivity_mv_per_g = 0.0;   ///< transducer sensitivity; 0 = not known
  double scale = 1.0;                  ///< physical units per raw count (1 for float data)
  double offset = 0.0;                 ///< physical units added after scaling
  std::string sensor_id;               ///< sensor serial or node id
  double full_scale = 0.0;             ///< |physical| at which the chain clips; 0 = not known
  /// Tacho / key-phasor channels (axis 't'): pulses per revolution of the shaft named by
  /// GearTrain::rpm_shaft. 0 for every other channel.
  double pulses_per_rev = 0.0;

  bool operator==(const ChannelInfo&) const = default;
};

/// Channels x samples of float64 physical values with an integer time base.
/// Time is never accumulated: sample i of the block is at (first_sample_index + i) / rate.
/// Storage is channel-major, so each channel is one contiguous span.
class SignalBlock {
 public:
  SignalBlock() = default;
  /// Zero-filled block. Throws DataError if sample_rate_hz is not finite and > 0.
  SignalBlock(std::vector<ChannelInfo> channels, std::size_t n_samples, double sample_rate_hz,
              std::int64_t first_sample_index = 0);

  std::size_t n_channels() const noexcept { return channels_.size(); }
  std::size_t n_samples() const noexcept { return n_samples_; }
  double sample_rate_hz() const noexcept { return sample_rate_hz_; }
  std::int64_t first_sample_index() const noexcept { return first_sample_index_; }
  void set_first_sample_index(std::int64_t i) noexcept { first_sample_index_ = i; }
  /// Duration in s of the samples held: n_samples / rate.
  double duration_s() const noexcept {
    return sample_rate_hz_ > 0 ? static_cast<double>(n_samples_) / sample_rate_hz_ : 0.0;
  }
  /// Time in s of sample i of this block, from the integer index (no drift over hours).
  double time_s(std::size_t i) const noexcept {
    return static_cast<double>(first_sample_index_ + static_cast<std::int64_t>(i)) /
           sample_rate_hz_;
  }

  std::span<double> channel(std::size_t c);
  std::span<const double> channel(std::size_t c) const;
  const ChannelInfo& info(std::size_t c) const { return channels_.at(c); }
  ChannelInfo& info(std::size_t c) { return channels_.at(c); }
  const std::vector<ChannelInfo>& channels() const noexcept { return channels_; }

  /// Index of the first channel whose axis is `axis`, or -1.
  int find_axis(char axis) const noexcept;

  /// Changes the number of samples per channel, keeping the first min(old, new) samples.
  void resize(std::size_t n_samples);
  /// Appends other's samples; channel count and rate must match (DataError otherwise).
  void append(const SignalBlock& other);
  /// Copy of samples [begin, begin + count) with the first-sample index advanced.
  SignalBlock slice(std::size_t begin, std::size_t count) const;

 private:
  std::vector<ChannelInfo> channels_;
  std::size_t n_samples_ = 0;
  double sample_rate_hz_ = 0.0;
  std::int64_t first_sample_index_ = 0;
  std::vector<double> data_;  // channel-major: data_[c * n_samples_ + i]
};

/// Tri-axial sensor channels x, y, z in m/s^2, named acc_x, acc_y, acc_z.
std::vector<ChannelInfo> triaxial_channels(const std::string& sensor_id = "",
                                           double sensitivity_mv_per_g = 0.0);

}  // namespace damprig
