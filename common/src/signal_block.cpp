#include "damprig/common/signal_block.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"

namespace damprig {

SignalBlock::SignalBlock(std::vector<ChannelInfo> channels, std::size_t n_samples,
                         double sample_rate_hz, std::int64_t first_sample_index)
    : channels_(std::move(channels)),
      n_samples_(n_samples),
      sample_rate_hz_(sample_rate_hz),
      first_sample_index_(first_sample_index),
      data_(channels_.size() * n_samples, 0.0) {
  if (!(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0)) {
    throw DataError(fmt::format("sample rate {} Hz: must be finite and > 0", sample_rate_hz));
  }
}

std::span<double> SignalBlock::channel(std::size_t c) {
  DAMPRIG_CHECK(c < channels_.size(), "channel index out of range");
  return {data_.data() + c * n_samples_, n_samples_};
}

std::span<const double> SignalBlock::channel(std::size_t c) const {
  DAMPRIG_CHECK(c < channels_.size(), "channel index out of range");
  return {data_.data() + c * n_samples_, n_samples_};
}

int SignalBlock::find_axis(char axis) const noexcept {
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    if (channels_[c].axis == axis) return static_cast<int>(c);
  }
  return -1;
}

void SignalBlock::resize(std::size_t n_samples) {
  std::vector<double> next(channels_.size() * n_samples, 0.0);
  const std::size_t keep = std::min(n_samples, n_samples_);
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    std::copy_n(data_.begin() + static_cast<std::ptrdiff_t>(c * n_samples_), keep,
                next.begin() + static_cast<std::ptrdiff_t>(c * n_samples));
  }
  data_ = std::move(next);
  n_samples_ = n_samples;
}

void SignalBlock::append(const SignalBlock& other) {
  if (n_channels() == 0 && n_samples_ == 0) {
    *this = other;
    return;
  }
  if (other.n_channels() != n_channels()) {
    throw DataError(fmt::format("cannot append a block of {} channels to one of {}",
                                other.n_channels(), n_channels()));
  }
  if (other.sample_rate_hz() != sample_rate_hz_) {
    throw DataError(fmt::format("cannot append a block at {} Hz to one at {} Hz",
                                other.sample_rate_hz(), sample_rate_hz_));
  }
  const std::size_t old = n_samples_;
  resize(old + other.n_samples());
  for (std::size_t c = 0; c < n_channels(); ++c) {
    auto src = other.channel(c);
    std::copy(src.begin(), src.end(), channel(c).begin() + static_cast<std::ptrdiff_t>(old));
  }
}

SignalBlock SignalBlock::slice(std::size_t begin, std::size_t count) const {
  DAMPRIG_CHECK(begin + count <= n_samples_, "slice out of range");
  SignalBlock out(channels_, count, sample_rate_hz_,
                  first_sample_index_ + static_cast<std::int64_t>(begin));
  for (std::size_t c = 0; c < n_channels(); ++c) {
    auto src = channel(c).subspan(begin, count);
    std::copy(src.begin(), src.end(), out.channel(c).begin());
  }
  return out;
}

std::vector<ChannelInfo> triaxial_channels(const std::string& sensor_id,
                                           double sensitivity_mv_per_g) {
  std::vector<ChannelInfo> ch;
  for (char a : {'x', 'y', 'z'}) {
    ChannelInfo info;
    info.name = std::string("acc_") + a;
    info.axis = a;
    info.sensor_id = sensor_id;
    info.sensitivity_mv_per_g = sensitivity_mv_per_g;
    ch.push_back(info);
  }
  return ch;
}

}  // namespace damprig
