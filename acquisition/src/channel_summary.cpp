#include "damprig/acquisition/channel_summary.hpp"

#include <algorithm>
#include <cmath>

namespace damprig::acquisition {

void ChannelAccumulator::add(double x) noexcept {
  ++n_;
  if (std::isnan(x)) {
    ++nan_;
    return;
  }
  if (std::isinf(x)) {
    ++inf_;
    return;
  }
  if (finite_ == 0) {
    min_ = max_ = x;
  } else {
    min_ = std::min(min_, x);
    max_ = std::max(max_, x);
  }
  ++finite_;
  sum_ += x;
  sum_sq_ += x * x;
}

void ChannelAccumulator::add(std::span<const double> x) noexcept {
  for (double v : x) add(v);
}

ChannelSummary ChannelAccumulator::summary() const noexcept {
  ChannelSummary s;
  s.n_samples = n_;
  s.nan_count = nan_;
  s.inf_count = inf_;
  if (finite_ > 0) {
    const double n = static_cast<double>(finite_);
    s.min = min_;
    s.max = max_;
    s.mean = sum_ / n;
    s.rms = std::sqrt(sum_sq_ / n);
    s.peak = std::max(std::abs(min_), std::abs(max_));
  }
  return s;
}

std::vector<ChannelSummary> summarize(const SignalBlock& block) {
  std::vector<ChannelSummary> out;
  out.reserve(block.n_channels());
  for (std::size_t c = 0; c < block.n_channels(); ++c) {
    ChannelAccumulator acc;
    acc.add(block.channel(c));
    out.push_back(acc.summary());
  }
  return out;
}

}  // namespace damprig::acquisition
