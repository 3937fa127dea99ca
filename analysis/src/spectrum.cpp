#include "damprig/analysis/spectrum.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "damprig/analysis/statistics.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::analysis {

Detrend detrend_from_string(const std::string& name) {
  if (name == "none") return Detrend::kNone;
  if (name == "constant" || name == "mean") return Detrend::kConstant;
  if (name == "linear") return Detrend::kLinear;
  throw ConfigError(fmt::format("detrend '{}': must be one of none, constant, mean, linear", name));
}

const char* to_string(Detrend d) noexcept {
  switch (d) {
    case Detrend::kNone:
      return "none";
    case Detrend::kConstant:
      return "constant";
    case Detrend::kLinear:
      return "linear";
  }
  return "?";
}

void detrend_inplace(std::span<double> x, Detrend d) noexcept {
  const std::size_t n = x.size();
  if (n == 0 || d == Detrend::kNone) return;
  if (d == Detrend::kConstant) {
    const double m = mean(x);
    for (double& v : x) v -= m;
    return;
  }
  // Least-squares line on centred time t_i = i - (n-1)/2, where the normal equations decouple.
  const double tc = 0.5 * static_cast<double>(n - 1);
  const double m = mean(x);
  double sxt = 0.0, stt = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) - tc;
    sxt += t * x[i];
    stt += t * t;
  }
  const double slope = stt > 0 ? sxt / stt : 0.0;
  for (std::size_t i = 0; i < n; ++i) x[i] -= m + slope * (static_cast<double>(i) - tc);
}

PsdScaling psd_scaling_from_string(const std::string& name) {
  if (name == "density") return PsdScaling::kDensity;
  if (name == "spectrum") return PsdScaling::kSpectrum;
  throw ConfigError(fmt::format("scaling '{}': must be density or spectrum", name));
}

Averaging averaging_from_string(const std::string& name) {
  if (name == "mean") return Averaging::kMean;
  if (name == "median") return Averaging::kMedian;
  if (name == "peak_hold") return Averaging::kPeakHold;
  throw ConfigError(fmt::format("average '{}': must be mean, median or peak_hold", name));
}

const char* to_string(PsdScaling s) noexcept {
  return s == PsdScaling::kDensity ? "density" : "spectrum";
}

const char* to_string(Averaging a) noexcept {
  switch (a) {
    case Averaging::kMean:
      return "mean";
    case Averaging::kMedian:
      return "median";
    case Averaging::kPeakHold:
      return "peak_hold";
  }
  return "?";
}

double median_bias(std::size_t n) noexcept {
  double b = 1.0;
  for (std::size_t i = 1; i <= (n == 0 ? 0 : (n - 1) / 2); ++i) {
    const double ii2 = 2.0 * static_cast<double>(i);
    b += 1.0 / (ii2 + 1.0) - 1.0 / ii2;
  }
  return b;
}

WelchEstimator::WelchEstimator(const WelchSpec& spec, double sample_rate_hz)
    : spec_(spec), fs_(sample_rate_hz), fft_(std::max<std::size_t>(spec.nperseg, 1)) {
  if (spec.nperseg < 1) throw ConfigError("Welch: nperseg must be >= 1");
  if (spec.noverlap >= spec.nperseg) {
    throw ConfigError(
        fmt::format("Welch: noverlap {} must be < nperseg {}", spec.noverlap, spec.nperseg));
  }
  if (!(sample_rate_hz > 0)) throw ConfigError("Welch: sample rate must be > 0");
  window_ = make_window(spec.window, spec.nperseg, spec.periodic);
  const auto f = window_factors(window_);
  scale_ =
      spec.scaling == PsdScaling::kDensity ? 1.0 / (fs_ * f.sum_squares) : 1.0 / (f.sum * f.sum);
}

WelchEstimator::~WelchEstimator() = default;
WelchEstimator::WelchEstimator(WelchEstimator&&) noexcept = default;
WelchEstimator& WelchEstimator::operator=(WelchEstimator&&) noexcept = default;

std::size_t WelchEstimator::n_segments(std::size_t n) const noexcept {
  if (n < spec_.nperseg) return 0;
  return (n - spec_.noverlap) / (spec_.nperseg - spec_.noverlap);
}

void WelchEstimator::segment_power(const double* seg, double* out) {
  const std::size_t m = spec_.nperseg;
  auto in = fft_.input();
  std::copy_n(seg, m, in.begin());
  detrend_inplace(in, spec_.detrend);
  for (std::size_t i = 0; i < m; ++i) in[i] *= window_[i];
  fft_.execute();
  const auto X = fft_.spectrum();
  const std::size_t nb = m / 2 + 1;
  // One-sided: double every bin except DC and (even m) Nyquist, as scipy does.
  const std::size_t last_doubled = (m % 2 == 0) ? nb - 1 : nb;
  for (std::size_t k = 0; k < nb; ++k) {
    double p = std::norm(X[k]) * scale_;
    if (k >= 1 && k < last_doubled) p *= 2.0;
    out[k] = p;
  }
}

PowerSpectrum WelchEstimator::compute(std::span<const double> x,
                                      std::span<const std::uint8_t> bad) {
  const std::size_t nseg = n_segments(x.size());
  if (nseg == 0) {
    throw DataError(fmt::format("Welch: {} samples is shorter than one segment of {}", x.size(),
                                spec_.nperseg));
  }
  DAMPRIG_CHECK(bad.empty() || bad.size() == x.size(), "Welch: bad mask length mismatch");
  const std::size_t step = spec_.nperseg - spec_.noverlap;
  const std::size_t nb = n_bins();
  PowerSpectrum out;
  out.df_hz = fs_ / static_cast<double>(spec_.nperseg);
  out.values.assign(nb, 0.0);
  std::vector<double> seg_power(nb);
  std::vector<double> all;  // median: every segment kept, segment-major
  for (std::size_t s = 0; s < nseg; ++s) {
    const std::size_t start = s * step;
    if (!bad.empty() &&
        std::any_of(bad.begin() + static_cast<std::ptrdiff_t>(start),
                    bad.begin() + static_cast<std::ptrdiff_t>(start + spec_.nperseg),
                    [](std::uint8_t b) { return b != 0; })) {
      ++out.n_segments_skipped;
      continue;
    }
    segment_power(x.data() + start, seg_power.data());
    ++out.n_segments;
    switch (spec_.average) {
      case Averaging::kMean:
        for (std::size_t k = 0; k < nb; ++k) out.values[k] += seg_power[k];
        break;
      case Averaging::kPeakHold:
        for (std::size_t k = 0; k < nb; ++k) {
          out.values[k] =
              out.n_segments == 1 ? seg_power[k] : std::max(out.values[k], seg_power[k]);
        }
        break;
      case Averaging::kMedian:
        all.insert(all.end(), seg_power.begin(), seg_power.end());
        break;
    }
  }
  if (out.n_segments == 0) {
    throw DataError(fmt::format("Welch: all {} segments hold bad samples", nseg));
  }
  const std::size_t n = out.n_segments;
  if (spec_.average == Averaging::kMean) {
    for (double& v : out.values) v /= static_cast<double>(n);
  } else if (spec_.average == Averaging::kMedian) {
    const double bias = median_bias(n);
    std::vector<double> col(n);
    for (std::size_t k = 0; k < nb; ++k) {
      for (std::size_t s = 0; s < n; ++s) col[s] = all[s * nb + k];
      const auto mid = col.begin() + static_cast<std::ptrdiff_t>(n / 2);
      std::nth_element(col.begin(), mid, col.end());
      double med = *mid;
      if (n % 2 == 0) med = 0.5 * (med + *std::max_element(col.begin(), mid));
      out.values[k] = med / bias;
    }
  }
  return out;
}

std::vector<std::vector<double>> WelchEstimator::spectrogram(std::span<const double> x,
                                                             std::vector<double>* times_s) {
  const std::size_t nseg = n_segments(x.size());
  if (nseg == 0) {
    throw DataError(fmt::format("spectrogram: {} samples is shorter than one segment of {}",
                                x.size(), spec_.nperseg));
  }
  const std::size_t step = spec_.nperseg - spec_.noverlap;
  std::vector<std::vector<double>> rows(nseg, std::vector<double>(n_bins()));
  if (times_s) times_s->resize(nseg);
  for (std::size_t s = 0; s < nseg; ++s) {
    segment_power(x.data() + s * step, rows[s].data());
    if (times_s) {
      (*times_s)[s] =
          (static_cast<double>(s * step) + 0.5 * static_cast<double>(spec_.nperseg)) / fs_;
    }
  }
  return rows;
}

PowerSpectrum periodogram(std::span<const double> x, double sample_rate_hz, WindowKind window,
                          Detrend detrend, PsdScaling scaling) {
  if (x.empty()) throw DataError("periodogram: empty signal");
  WelchSpec spec;
  spec.nperseg = x.size();
  spec.noverlap = 0;
  spec.window = window;
  spec.detrend = detrend;
  spec.scaling = scaling;
  WelchEstimator est(spec, sample_rate_hz);
  return est.compute(x);
}

SegmentSpectrum::SegmentSpectrum(std::size_t n, WindowKind window, bool periodic,
                                 double sample_rate_hz)
    : n_(n),
      fs_(sample_rate_hz),
      window_(window, std::max<std::size_t>(n, 1), periodic),
      fft_(std::max<std::size_t>(n, 2)) {
  if (n < 2) throw ConfigError(fmt::format("spectrum: segment of {} samples is too short", n));
  if (!(sample_rate_hz > 0)) throw ConfigError("spectrum: sample rate must be > 0");
  factors_ = window_.factors();
}

SegmentSpectrum::~SegmentSpectrum() = default;

void SegmentSpectrum::transform(std::span<const double> x) noexcept {
  auto in = fft_.input();
  const std::size_t n = std::min(n_, x.size());
  // The window in pieces of 4096 (32 kB, cache-resident) applied while copying.
  double w[4096];
  for (std::size_t i0 = 0; i0 < n; i0 += 4096) {
    const std::size_t k = std::min<std::size_t>(4096, n - i0);
    window_.fill(i0, std::span<double>(w, k));
    for (std::size_t i = 0; i < k; ++i) in[i0 + i] = x[i0 + i] * w[i];
  }
  fft_.execute();
}

double SegmentSpectrum::one_sided(std::size_t k) const noexcept {
  const bool edge = k == 0 || (n_ % 2 == 0 && k == n_ / 2);
  return edge ? 1.0 : 2.0;
}

double SegmentSpectrum::amplitude(std::size_t k) const noexcept {
  auto X = const_cast<RealFft&>(fft_).spectrum();
  return one_sided(k) * std::abs(X[k]) / factors_.sum;
}

double SegmentSpectrum::density(std::size_t k) const noexcept {
  auto X = const_cast<RealFft&>(fft_).spectrum();
  return one_sided(k) * std::norm(X[k]) / (fs_ * factors_.sum_squares);
}

void SegmentSpectrum::amplitudes(std::span<double> out) const noexcept {
  for (std::size_t k = 0; k < std::min(out.size(), n_bins()); ++k) out[k] = amplitude(k);
}

void SegmentSpectrum::densities(std::span<double> out) const noexcept {
  for (std::size_t k = 0; k < std::min(out.size(), n_bins()); ++k) out[k] = density(k);
}

}  // namespace damprig::analysis
