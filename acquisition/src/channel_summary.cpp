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
  if (x.empty()) return;
  // Fast path for the usual all-finite block: the per-sample path's operations in the same
  // order (so bit-identical figures) without its branches. A NaN or Inf anywhere makes the
  // running sum non-finite; such a block (or one that overflows) is redone sample by sample.
  double mn = finite_ > 0 ? min_ : x[0];
  double mx = finite_ > 0 ? max_ : x[0];
  double s = sum_;
  double ss = sum_sq_;
  for (double v : x) {
    mn = std::min(mn, v);
    mx = std::max(mx, v);
    s += v;
    ss += v * v;
  }
  if (std::isfinite(s) && std::isfinite(ss)) {
    const auto n = static_cast<std::int64_t>(x.size());
    n_ += n;
    finite_ += n;
    min_ = mn;
    max_ = mx;
    sum_ = s;
    sum_sq_ = ss;
    return;
  }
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
