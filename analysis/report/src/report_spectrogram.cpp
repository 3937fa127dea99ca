#include "damprig/report/report_spectrogram.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "damprig/analysis/spectrum.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::report {

using namespace damprig::analysis;
namespace {

double to_db(double s) { return s > 0 ? 10.0 * std::log10(s) : kNaN; }

}  // namespace

Spectrogram compute_spectrogram(std::span<const double> a, std::span<const double> b,
                                double sample_rate_hz, std::int64_t first_sample_index,
                                const SpectrogramSpec& spec) {
  if (spec.nperseg < 8) {
    throw ConfigError(fmt::format("spectrogram nperseg = {}: must be >= 8", spec.nperseg));
  }
  if (spec.max_columns == 0) throw ConfigError("spectrogram max_columns = 0: must be >= 1");
  DAMPRIG_CHECK(b.empty() || b.size() == a.size(), "spectrogram: channels of unequal length");
  const std::size_t n = a.size();
  if (n < spec.nperseg) {
    throw DataError(
        fmt::format("spectrogram: record of {} samples is shorter than one {}-sample "
                    "segment",
                    n, spec.nperseg));
  }
  WelchSpec ws;
  ws.nperseg = spec.nperseg;
  ws.noverlap = spec.nperseg / 2;
  ws.window = WindowKind::kHann;
  ws.periodic = true;
  ws.detrend = Detrend::kConstant;
  ws.scaling = PsdScaling::kDensity;
  WelchEstimator welch(ws, sample_rate_hz);

  Spectrogram sg;
  const double df = sample_rate_hz / static_cast<double>(spec.nperseg);
  std::size_t n_bins = welch.n_bins();
  if (spec.f_max_hz > 0) {
    n_bins = std::min(n_bins, static_cast<std::size_t>(std::floor(spec.f_max_hz / df + 1e-9)) + 1);
  }
  for (std::size_t k = 0; k < n_bins; ++k) sg.freq_hz.push_back(static_cast<double>(k) * df);
  const double t0 = static_cast<double>(first_sample_index) / sample_rate_hz;
  const std::size_t step = spec.nperseg - ws.noverlap;

  if (welch.n_segments(n) <= spec.max_columns) {
    // Short record: scipy's spectrogram, one segment per column.
    std::vector<double> times;
    auto pa = welch.spectrogram(a, &times);
    std::vector<std::vector<double>> pb;
    if (!b.empty()) pb = welch.spectrogram(b);
    for (std::size_t c = 0; c < pa.size(); ++c) {
      sg.times_s.push_back(t0 + times[c]);
      sg.column_s.push_back(static_cast<double>(step) / sample_rate_hz);
      for (std::size_t k = 0; k < n_bins; ++k) {
        sg.level_db.push_back(to_db(pa[c][k] + (pb.empty() ? 0.0 : pb[c][k])));
      }
    }
    return sg;
  }

  // Long record: equal slices, each the Welch average of its segments. A slice is a whole
  // number of steps, so its segments tile it and every sample contributes (only the last
  // n mod slice samples, fewer than one slice, are left out). A slice holding a non-finite
  // sample becomes a NaN column rather than spreading NaN or being hidden.
  sg.welch_columns = true;
  const std::size_t per_column = (n + spec.max_columns - 1) / spec.max_columns;
  const std::size_t slice = std::max(spec.nperseg, (per_column + step - 1) / step * step);
  const std::size_t n_columns = n / slice;
  sg.segments_per_column = welch.n_segments(slice);
  for (std::size_t c = 0; c < n_columns; ++c) {
    const std::size_t begin = c * slice;
    auto sa = a.subspan(begin, slice);
    const bool finite =
        std::all_of(sa.begin(), sa.end(), [](double v) { return std::isfinite(v); }) &&
        (b.empty() || std::all_of(b.begin() + static_cast<std::ptrdiff_t>(begin),
                                  b.begin() + static_cast<std::ptrdiff_t>(begin + slice),
                                  [](double v) { return std::isfinite(v); }));
    sg.times_s.push_back(t0 + (static_cast<double>(begin) + 0.5 * static_cast<double>(slice)) /
                                  sample_rate_hz);
    sg.column_s.push_back(static_cast<double>(slice) / sample_rate_hz);
    if (!finite) {
      sg.level_db.insert(sg.level_db.end(), n_bins, kNaN);
      continue;
    }
    const auto pa = welch.compute(sa);
    PowerSpectrum pb;
    if (!b.empty()) pb = welch.compute(b.subspan(begin, slice));
    for (std::size_t k = 0; k < n_bins; ++k) {
      sg.level_db.push_back(to_db(pa.values[k] + (b.empty() ? 0.0 : pb.values[k])));
    }
  }
  return sg;
}

}  // namespace damprig::report
