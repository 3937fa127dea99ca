#include "damprig/report/report_decimation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "damprig/common/errors.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::report {

namespace {
}  // namespace

MinMaxEnvelope min_max_envelope(std::span<const double> x, double sample_rate_hz,
                                std::int64_t first_sample_index, std::size_t max_buckets) {
  DAMPRIG_CHECK(max_buckets >= 1, "min_max_envelope needs at least one bucket");
  DAMPRIG_CHECK(sample_rate_hz > 0, "min_max_envelope needs a positive sample rate");
  MinMaxEnvelope e;
  e.sample_rate_hz = sample_rate_hz;
  e.first_sample_index = first_sample_index;
  e.n_samples = x.size();
  if (x.empty()) return e;
  e.bucket_samples = (x.size() + max_buckets - 1) / max_buckets;
  const std::size_t nb = (x.size() + e.bucket_samples - 1) / e.bucket_samples;
  e.min.resize(nb);
  e.max.resize(nb);
  e.first.resize(nb);
  e.second.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const std::size_t begin = b * e.bucket_samples;
    const std::size_t end = std::min(x.size(), begin + e.bucket_samples);
    double lo = kNaN, hi = kNaN;
    std::size_t i_lo = 0, i_hi = 0;
    for (std::size_t i = begin; i < end; ++i) {
      const double v = x[i];
      if (!std::isfinite(v)) continue;
      // NaN compares false, so the first finite sample seeds both extremes.
      if (!(v >= lo)) {
        lo = v;
        i_lo = i;
      }
      if (!(v <= hi)) {
        hi = v;
        i_hi = i;
      }
    }
    e.min[b] = lo;
    e.max[b] = hi;
    // Time order of the two extremes, so the drawn line follows the signal's direction.
    e.first[b] = i_lo <= i_hi ? lo : hi;
    e.second[b] = i_lo <= i_hi ? hi : lo;
  }
  return e;
}

void envelope_points(const MinMaxEnvelope& env, std::vector<double>& times_s,
                     std::vector<double>& values) {
  times_s.clear();
  values.clear();
  const std::size_t nb = env.n_buckets();
  if (env.bucket_samples == 1) {
    times_s.reserve(nb);
    values.reserve(nb);
    for (std::size_t i = 0; i < nb; ++i) {
      times_s.push_back(env.bucket_start_s(i));
      values.push_back(env.first[i]);
    }
    return;
  }
  const double half = static_cast<double>(env.bucket_samples) / (2.0 * env.sample_rate_hz);
  times_s.reserve(2 * nb);
  values.reserve(2 * nb);
  for (std::size_t i = 0; i < nb; ++i) {
    const double t = env.bucket_start_s(i);
    times_s.push_back(t);
    values.push_back(env.first[i]);
    times_s.push_back(t + half);
    values.push_back(env.second[i]);
  }
}

PeakDecimated peak_decimate(const std::vector<std::span<const double>>& series, double df_hz,
                            double f_max_hz, std::size_t max_points) {
  DAMPRIG_CHECK(max_points >= 1, "peak_decimate needs at least one point");
  PeakDecimated out;
  out.values.resize(series.size());
  if (series.empty()) return out;
  std::size_t n = series.front().size();
  for (const auto& s : series) DAMPRIG_CHECK(s.size() == n, "peak_decimate: unequal spectra");
  if (f_max_hz > 0 && df_hz > 0) {
    // 1e-9 bin of slack so a limit that falls on a bin keeps it.
    const auto last = static_cast<std::size_t>(std::floor(f_max_hz / df_hz + 1e-9));
    n = std::min(n, last + 1);
  }
  if (n == 0) return out;
  out.bucket_bins = (n + max_points - 1) / max_points;
  const std::size_t nb = (n + out.bucket_bins - 1) / out.bucket_bins;
  out.freq_hz.reserve(nb);
  for (auto& v : out.values) v.reserve(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const std::size_t begin = b * out.bucket_bins;
    const std::size_t end = std::min(n, begin + out.bucket_bins);
    double best = kNaN;
    std::size_t best_k = begin;
    for (std::size_t s = 0; s < series.size(); ++s) {
      double hi = kNaN;
      for (std::size_t k = begin; k < end; ++k) {
        const double v = series[s][k];
        if (!std::isfinite(v)) continue;
        if (!(v <= hi)) hi = v;
        if (!(v <= best)) {
          best = v;
          best_k = k;
        }
      }
      out.values[s].push_back(hi);
    }
    out.freq_hz.push_back(static_cast<double>(best_k) * df_hz);
  }
  return out;
}

std::vector<std::size_t> trimmed_indices(std::span<const double> values) {
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (std::isfinite(values[i])) idx.push_back(i);
  }
  if (idx.size() < 3) return {};
  std::stable_sort(idx.begin(), idx.end(),
                   [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  return {idx.front(), idx.back()};
}

}  // namespace damprig::report
