#include "damprig/analysis/data_quality.hpp"

#include <algorithm>
#include <cmath>

namespace damprig::analysis {

const char* to_string(BadCause c) noexcept {
  switch (c) {
    case BadCause::kNaN:
      return "nan";
    case BadCause::kInf:
      return "inf";
    case BadCause::kClipped:
      return "clipped";
    case BadCause::kGap:
      return "gap";
  }
  return "?";
}

ChannelQuality scan_channel(const Recording& rec, std::size_t c, const QualitySpec& spec) {
  ChannelQuality q;
  const auto x = rec.data.channel(c);
  const std::size_t n = x.size();
  q.channel = rec.data.info(c).name;
  const double fs_limit = rec.data.info(c).full_scale * spec.clip_fraction;
  const bool check_clip = rec.data.info(c).full_scale > 0;

  auto push = [&q](std::size_t b, std::size_t e, BadCause cause) {
    if (!q.bad.empty() && q.bad.back().cause == cause && q.bad.back().end == b) {
      q.bad.back().end = e;
    } else {
      q.bad.push_back({b, e, cause});
    }
  };
  std::size_t clip_start = 0, clip_len = 0;
  auto close_clip = [&](std::size_t i) {
    if (clip_len >= spec.clip_min_run) {
      push(clip_start, i, BadCause::kClipped);
      q.n_clipped += clip_len;
      ++q.n_clipped_runs;
    }
    clip_len = 0;
  };
  for (std::size_t i = 0; i < n; ++i) {
    const double v = x[i];
    if (std::isnan(v)) {
      close_clip(i);
      ++q.n_nan;
      push(i, i + 1, BadCause::kNaN);
    } else if (std::isinf(v)) {
      close_clip(i);
      ++q.n_inf;
      push(i, i + 1, BadCause::kInf);
    } else if (check_clip && std::fabs(v) >= fs_limit) {
      if (clip_len == 0) clip_start = i;
      ++clip_len;
    } else if (clip_len) {
      close_clip(i);
    }
  }
  close_clip(n);

  const std::int64_t first = rec.data.first_sample_index();
  for (const Gap& g : rec.gaps) {
    const std::int64_t b =
        std::clamp<std::int64_t>(g.start_index - first, 0, static_cast<std::int64_t>(n));
    const std::int64_t e =
        std::clamp<std::int64_t>(g.start_index + g.length - first, 0, static_cast<std::int64_t>(n));
    if (e > b) {
      q.bad.push_back({static_cast<std::size_t>(b), static_cast<std::size_t>(e), BadCause::kGap});
      q.n_gap += static_cast<std::size_t>(e - b);
    }
  }
  std::stable_sort(q.bad.begin(), q.bad.end(),
                   [](const BadInterval& a, const BadInterval& b) { return a.begin < b.begin; });
  return q;
}

std::vector<BadInterval> widen_and_merge(const std::vector<BadInterval>& bad, std::size_t margin,
                                         std::size_t n) {
  std::vector<BadInterval> w;
  for (const auto& b : bad) {
    BadInterval x{b.begin > margin ? b.begin - margin : 0, std::min(n, b.end + margin), b.cause};
    if (!w.empty() && x.begin <= w.back().end) {
      w.back().end = std::max(w.back().end, x.end);
    } else {
      w.push_back(x);
    }
  }
  return w;
}

void bridge_bad_samples(std::span<double> x, const std::vector<BadInterval>& bad) noexcept {
  const std::size_t n = x.size();
  std::vector<BadInterval> all = widen_and_merge(bad, 0, n);
  // Non-finite samples outside the listed intervals are bridged too.
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i])) all.push_back({i, i + 1, BadCause::kNaN});
  }
  std::sort(all.begin(), all.end(),
            [](const BadInterval& a, const BadInterval& b) { return a.begin < b.begin; });
  all = widen_and_merge(all, 0, n);
  for (const auto& b : all) {
    const bool has_left = b.begin > 0, has_right = b.end < n;
    if (!has_left && !has_right) {
      std::fill(x.begin(), x.end(), 0.0);
      return;
    }
    const double l = has_left ? x[b.begin - 1] : x[b.end];
    const double r = has_right ? x[b.end] : l;
    const double len = static_cast<double>(b.end - b.begin + 1);
    for (std::size_t i = b.begin; i < b.end; ++i) {
      const double t = static_cast<double>(i - b.begin + 1) / len;
      x[i] = l + (r - l) * t;
    }
  }
}

}  // namespace damprig::analysis
