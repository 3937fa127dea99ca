#include "damprig/analysis/order_tracking.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "damprig/analysis/mesh_speed.hpp"
#include "damprig/analysis/real_fft.hpp"
#include "damprig/analysis/window.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::analysis {
namespace {

// Kaiser-windowed sinc of half-width kHalf taps, tabulated at kSteps points per sample (read
// with linear interpolation: the table error is below 1e-7 of the kernel).
constexpr int kHalf = 16;
constexpr int kSteps = 2048;
constexpr double kBeta = 10.0;

double bessel_i0(double x) {
  // Power series; converges fast for the arguments used here (x <= 10).
  double sum = 1.0, term = 1.0;
  for (int k = 1; k < 60; ++k) {
    term *= (x / (2.0 * k)) * (x / (2.0 * k));
    sum += term;
    if (term < 1e-17 * sum) break;
  }
  return sum;
}

const std::vector<double>& kernel_table() {
  static const std::vector<double> table = [] {
    std::vector<double> t(static_cast<std::size_t>(kHalf * kSteps + 2));
    const double norm = bessel_i0(kBeta);
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double v = static_cast<double>(i) / kSteps;
      if (v >= kHalf) {
        t[i] = 0.0;
        continue;
      }
      const double sinc = v == 0.0 ? 1.0 : std::sin(kPi * v) / (kPi * v);
      const double r = v / kHalf;
      t[i] = sinc * bessel_i0(kBeta * std::sqrt(1.0 - r * r)) / norm;
    }
    return t;
  }();
  return table;
}

double kernel(double v) noexcept {
  const auto& t = kernel_table();
  const double a = std::fabs(v) * kSteps;
  const auto i = static_cast<std::size_t>(a);
  if (i + 1 >= t.size()) return 0.0;
  const double f = a - static_cast<double>(i);
  return t[i] + f * (t[i + 1] - t[i]);
}

// x at fractional sample u by the windowed sinc; samples beyond the ends count as the edge
// value (only the first and last 16 samples are affected; the callers stay away from them).
double interpolate(std::span<const double> x, double u) noexcept {
  const auto n = static_cast<std::ptrdiff_t>(x.size());
  const auto i0 = static_cast<std::ptrdiff_t>(std::floor(u));
  double s = 0.0;
  for (std::ptrdiff_t i = i0 - kHalf + 1; i <= i0 + kHalf; ++i) {
    const std::ptrdiff_t j = std::clamp<std::ptrdiff_t>(i, 0, n - 1);
    s += x[static_cast<std::size_t>(j)] * kernel(u - static_cast<double>(i));
  }
  return s;
}

// Quadratic through three (t, rev) points, evaluated at t.
struct Quadratic {
  double t0, a, b, c;  // rev = a (t - t0)^2 + b (t - t0) + c
  double at(double t) const noexcept {
    const double d = t - t0;
    return (a * d + b) * d + c;
  }
};

Quadratic through(double t0, double r0, double t1, double r1, double t2, double r2) {
  // Newton form about t0.
  const double d1 = (r1 - r0) / (t1 - t0);
  const double d2 = (r2 - r1) / (t2 - t1);
  const double a = (d2 - d1) / (t2 - t0);
  const double b = d1 - a * (t1 - t0);
  return {t0, a, b, r0};
}

}  // namespace

std::vector<double> tacho_pulse_times(std::span<const double> x, double fs) {
  std::vector<double> out;
  if (x.size() < 3 || !(fs > 0)) return out;
  std::vector<double> sorted(x.begin(), x.end());
  const auto pct = [&](double q) {
    const auto k = static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1));
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
    return sorted[k];
  };
  const double lo = pct(0.01), hi = pct(0.99);
  if (!(hi > lo)) return out;
  const double mid = 0.5 * (lo + hi), low = lo + 0.3 * (hi - lo), high = lo + 0.7 * (hi - lo);
  bool armed = x[0] < low;
  std::size_t below = 0;  // last sample at or below the mid level while armed
  for (std::size_t i = 1; i < x.size(); ++i) {
    if (x[i] < low) armed = true;
    if (armed && x[i - 1] <= mid && x[i] > mid) below = i - 1;
    if (armed && x[i] > high) {
      // The mid-level crossing before this rise, interpolated between its two samples.
      const std::size_t k = below;
      const double f = (mid - x[k]) / (x[k + 1] - x[k]);
      out.push_back((static_cast<double>(k) + f) / fs);
      armed = false;
    }
  }
  if (out.size() < 2) out.clear();
  return out;
}

ShaftAngle::ShaftAngle(std::vector<double> t, double ppr) : t_(std::move(t)), ppr_(ppr) {
  if (t_.size() < 3) {
    throw DataError(fmt::format("tacho: {} pulses; order tracking needs at least 3", t_.size()));
  }
  if (!(ppr_ > 0)) throw DataError("tacho: pulses_per_rev must be > 0");
  for (std::size_t i = 1; i < t_.size(); ++i) {
    if (!(t_[i] > t_[i - 1])) {
      throw DataError(fmt::format("tacho: pulse times not increasing at pulse {}", i));
    }
  }
}

std::size_t ShaftAngle::interval(double t) const noexcept {
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  std::size_t k = it == t_.begin() ? 0 : static_cast<std::size_t>(it - t_.begin()) - 1;
  return std::min(k, t_.size() - 2);
}

double ShaftAngle::revolutions(double t) const noexcept {
  const std::size_t k = interval(t);
  const std::size_t b = std::min(k, t_.size() - 3);  // triplet b, b + 1, b + 2
  const auto rev = [&](std::size_t i) { return static_cast<double>(i) / ppr_; };
  const Quadratic q = through(t_[b], rev(b), t_[b + 1], rev(b + 1), t_[b + 2], rev(b + 2));
  return q.at(t);
}

double ShaftAngle::time_at(double rev) const noexcept {
  // The interval holding rev, then the root of its quadratic in the stable form
  // d = 2 (rev - c) / (b + sqrt(b^2 + 4 a (rev - c))); bisection if the piece is not monotone.
  const double k_real = std::clamp(rev * ppr_, 0.0, static_cast<double>(t_.size() - 1));
  const std::size_t k = std::min(static_cast<std::size_t>(k_real), t_.size() - 2);
  const std::size_t b = std::min(k, t_.size() - 3);
  const auto r = [&](std::size_t i) { return static_cast<double>(i) / ppr_; };
  const Quadratic q = through(t_[b], r(b), t_[b + 1], r(b + 1), t_[b + 2], r(b + 2));
  const double dr = rev - q.c;
  const double disc = q.b * q.b + 4.0 * q.a * dr;
  if (disc >= 0.0 && q.b + std::sqrt(disc) > 0.0) {
    const double t = q.t0 + 2.0 * dr / (q.b + std::sqrt(disc));
    if (t >= t_[k] - 1e-9 * (t_[k + 1] - t_[k]) && t <= t_[k + 1] + 1e-9 * (t_[k + 1] - t_[k]))
      return t;
  }
  double lo = t_[k], hi = t_[k + 1];
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (revolutions(mid) < rev ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double ShaftAngle::mean_rpm(double t0, double t1) const noexcept {
  return 60.0 * (revolutions(t1) - revolutions(t0)) / (t1 - t0);
}

std::vector<std::pair<double, double>> ShaftAngle::speed_track() const {
  std::vector<std::pair<double, double>> out;
  for (std::size_t i = 1; i < t_.size(); ++i) {
    out.emplace_back(0.5 * (t_[i] + t_[i - 1]), 60.0 / (ppr_ * (t_[i] - t_[i - 1])));
  }
  return out;
}

std::vector<std::pair<double, double>> mesh_line_speed_track(std::span<const double> x, double fs,
                                                             double f0, double rpm0,
                                                             double window_s, double first_search) {
  std::vector<std::pair<double, double>> track;
  const auto len = static_cast<std::size_t>(std::llround(window_s * fs));
  if (len < 16 || x.size() < len || !(f0 > 0)) return track;
  const std::size_t hop = len / 2;
  const WindowGenerator w(WindowKind::kHann, len, true);
  std::vector<double> wv(len);
  w.fill(0, wv);
  RealFft fft(len);
  const double df = fs / static_cast<double>(len);
  double f = f0;
  for (std::size_t b = 0; b + len <= x.size(); b += hop) {
    auto in = fft.input();
    for (std::size_t i = 0; i < len; ++i) in[i] = x[b + i] * wv[i];
    fft.execute();
    const auto X = fft.spectrum();
    const double span = track.empty() ? first_search * f0 : std::max(3.0 * df, 0.05 * f);
    const auto k_lo = static_cast<std::size_t>(std::max(1.0, std::floor((f - span) / df)));
    const auto k_hi = std::min(X.size() - 2, static_cast<std::size_t>(std::ceil((f + span) / df)));
    if (k_hi <= k_lo) return {};
    std::size_t k = k_lo;
    for (std::size_t j = k_lo; j <= k_hi; ++j) {
      if (std::abs(X[j]) > std::abs(X[k])) k = j;
    }
    if (k == k_lo || k == k_hi) return {};  // no interior maximum: the line left the window
    const double d =
        peak_offset_bins(WindowKind::kHann, std::abs(X[k - 1]), std::abs(X[k]), std::abs(X[k + 1]));
    f = (static_cast<double>(k) + d) * df;
    track.emplace_back((static_cast<double>(b) + 0.5 * static_cast<double>(len)) / fs,
                       rpm0 * f / f0);
  }
  return track;
}

std::vector<double> mesh_phase_pulses(std::span<const double> x, double fs, double t_offset,
                                      const std::vector<std::pair<double, double>>& track,
                                      double mesh_order, double smooth_s) {
  std::vector<double> out;
  const std::size_t n = x.size();
  if (track.size() < 2 || n < 4 || !(mesh_order > 0)) return out;
  // Speed (rev/s) at time t, linear between track points and beyond them.
  const auto rps = [&](double t) {
    auto it = std::upper_bound(track.begin(), track.end(), t,
                               [](double v, const auto& p) { return v < p.first; });
    if (it == track.begin()) ++it;
    if (it == track.end()) --it;
    const auto& a = *(it - 1);
    const auto& b = *it;
    return (a.second + (t - a.first) / (b.first - a.first) * (b.second - a.second)) / 60.0;
  };
  std::vector<double> rc(n), re(n), im(n);
  double prev = rps(t_offset);
  for (std::size_t i = 0; i < n; ++i) {
    const double now = rps(t_offset + static_cast<double>(i) / fs);
    rc[i] = i == 0 ? 0.0 : rc[i - 1] + 0.5 * (prev + now) / fs;
    prev = now;
    const double ph = 2.0 * kPi * mesh_order * rc[i];
    re[i] = x[i] * std::cos(ph);
    im[i] = -x[i] * std::sin(ph);
  }
  // Centred moving average by prefix sums; the window shrinks at the ends.
  const auto half = static_cast<std::size_t>(std::max(1.0, std::round(0.5 * smooth_s * fs)));
  std::vector<double> cre(n + 1, 0.0), cim(n + 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    cre[i + 1] = cre[i] + re[i];
    cim[i + 1] = cim[i] + im[i];
  }
  std::vector<double> rev(n);
  double last = 0.0, unwrap = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i >= half ? i - half : 0, b = std::min(n, i + half + 1);
    double psi = std::atan2(cim[b] - cim[a], cre[b] - cre[a]);
    if (i > 0) {
      while (psi + unwrap - last > kPi) unwrap -= 2.0 * kPi;
      while (psi + unwrap - last < -kPi) unwrap += 2.0 * kPi;
    }
    last = psi + unwrap;
    rev[i] = rc[i] + last / (2.0 * kPi * mesh_order);
  }
  // The angle's origin is arbitrary: pulses where it crosses whole revolutions.
  for (std::size_t i = 1; i < n; ++i) {
    const double k = std::floor(rev[i]);
    if (k > std::floor(rev[i - 1]) && rev[i] > rev[i - 1]) {
      const double f = (k - rev[i - 1]) / (rev[i] - rev[i - 1]);
      out.push_back(t_offset + (static_cast<double>(i - 1) + f) / fs);
    }
  }
  return out;
}

AngleSignal resample_to_angle(std::span<const double> x, double fs, const ShaftAngle& angle,
                              double t0, double t1, int samples_per_rev) {
  AngleSignal s;
  s.samples_per_rev = samples_per_rev;
  t0 = std::max(t0, angle.first_time());
  t1 = std::min(t1, angle.last_time());
  if (!(t1 > t0) || samples_per_rev < 2) return s;
  const double r0 = std::ceil(angle.revolutions(t0) - 1e-12);
  const double r1 = std::floor(angle.revolutions(t1) + 1e-12);
  if (r1 - r0 < 1.0) return s;
  s.revolutions = static_cast<int>(r1 - r0);
  s.start_time_s = angle.time_at(r0);
  s.end_time_s = angle.time_at(r1);
  const std::size_t n =
      static_cast<std::size_t>(s.revolutions) * static_cast<std::size_t>(samples_per_rev);
  s.values.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    const double rev = r0 + static_cast<double>(j) / samples_per_rev;
    s.values[j] = interpolate(x, angle.time_at(rev) * fs);
  }
  return s;
}

std::vector<double> order_amplitude_spectrum(const AngleSignal& s) {
  const std::size_t n = s.values.size();
  if (n < 2) return {};
  const WindowGenerator w(WindowKind::kHann, n, true);
  std::vector<double> wv(n);
  w.fill(0, wv);
  const WindowFactors f = w.factors();
  RealFft fft(n);
  auto in = fft.input();
  for (std::size_t i = 0; i < n; ++i) in[i] = s.values[i] * wv[i];
  fft.execute();
  const auto X = fft.spectrum();
  std::vector<double> a(n / 2 + 1);
  for (std::size_t k = 0; k < a.size(); ++k) {
    const bool edge = k == 0 || (n % 2 == 0 && k == n / 2);
    a[k] = (edge ? 1.0 : 2.0) * std::abs(X[k]) / f.sum;
  }
  return a;
}

std::vector<double> synchronous_average(const AngleSignal& s) {
  std::vector<double> avg(static_cast<std::size_t>(std::max(s.samples_per_rev, 0)), 0.0);
  if (s.revolutions < 1) return avg;
  for (int r = 0; r < s.revolutions; ++r) {
    for (std::size_t j = 0; j < avg.size(); ++j) {
      avg[j] += s.values[static_cast<std::size_t>(r) * avg.size() + j];
    }
  }
  for (auto& v : avg) v /= s.revolutions;
  return avg;
}

std::vector<double> envelope(std::span<const double> x) {
  const std::size_t n = x.size();
  if (n == 0) return {};
  RealFft fwd(n);
  const auto X = fwd.forward(x);
  ComplexInverseFft inv(n);
  auto z = inv.data();
  std::fill(z.begin(), z.end(), std::complex<double>{});
  // scipy.signal.hilbert: h = 1 at 0 (and N/2 for even N), 2 for 0 < k < N/2, 0 above.
  z[0] = X[0];
  for (std::size_t k = 1; k < (n + 1) / 2; ++k) z[k] = 2.0 * X[k];
  if (n % 2 == 0) z[n / 2] = X[n / 2];
  inv.execute();
  std::vector<double> e(n);
  for (std::size_t i = 0; i < n; ++i) e[i] = std::abs(z[i]) / static_cast<double>(n);
  return e;
}

std::vector<double> envelope_spectrum(std::span<const double> x, double fs) {
  (void)fs;
  auto e = envelope(x);
  const std::size_t n = e.size();
  if (n < 2) return {};
  double mean = 0.0;
  for (const double v : e) mean += v;
  mean /= static_cast<double>(n);
  for (auto& v : e) v -= mean;
  AngleSignal as;
  as.values = std::move(e);
  return order_amplitude_spectrum(as);
}

struct EnvelopeEstimator::Impl {
  Impl(std::size_t n, double /*fs*/)
      : fwd(n), inv(n), spec(n), window(make_window(WindowKind::kHann, n, true)) {
    double sum = 0.0;
    for (const double w : window) sum += w;
    scale = 2.0 / sum;
  }
  RealFft fwd;            // block -> spectrum
  ComplexInverseFft inv;  // band's analytic spectrum -> analytic signal
  RealFft spec;           // windowed envelope -> its spectrum
  std::vector<double> window;
  double scale = 0.0;  // 2 / sum w: one-sided peak amplitude
};

EnvelopeEstimator::EnvelopeEstimator(const EnvelopeSpec& spec, double fs) : spec_(spec), fs_(fs) {
  if (!(fs > 0)) throw ConfigError(fmt::format("envelope: sample rate {:g} Hz must be > 0", fs));
  if (!(spec.band_lo_hz > 0) || !(spec.band_hi_hz > spec.band_lo_hz) ||
      spec.band_hi_hz > 0.5 * fs * (1.0 + 1e-12)) {
    throw ConfigError(fmt::format(
        "envelope: band [{:g}, {:g}] Hz must satisfy 0 < band_lo_hz < band_hi_hz <= fs/2 = {:g}",
        spec.band_lo_hz, spec.band_hi_hz, 0.5 * fs));
  }
  if (spec.nperseg < 16 || spec.noverlap >= spec.nperseg) {
    throw ConfigError(fmt::format(
        "envelope: block of {} samples with {} overlapping: need >= 16 and overlap < block",
        spec.nperseg, spec.noverlap));
  }
  if (!(spec.f_max_hz > 0)) {
    throw ConfigError(fmt::format("envelope: f_max_hz {:g} must be > 0", spec.f_max_hz));
  }
  impl_ = std::make_unique<Impl>(spec.nperseg, fs);
}

EnvelopeEstimator::~EnvelopeEstimator() = default;

EnvelopeSpectrum EnvelopeEstimator::compute(std::span<const double> x,
                                            std::span<const std::uint8_t> mask) noexcept {
  EnvelopeSpectrum out;
  const std::size_t n = spec_.nperseg;
  const std::size_t step = n - spec_.noverlap;
  out.df_hz = fs_ / static_cast<double>(n);
  const std::size_t bins = std::min<std::size_t>(
      n / 2, static_cast<std::size_t>(std::floor(spec_.f_max_hz / out.df_hz + 1e-9)));
  // Band edges as bins: a bin is kept when its frequency lies in [lo, hi].
  const auto k_lo = static_cast<std::size_t>(std::ceil(spec_.band_lo_hz / out.df_hz - 1e-9));
  const auto k_hi = std::min<std::size_t>(
      n / 2, static_cast<std::size_t>(std::floor(spec_.band_hi_hz / out.df_hz + 1e-9)));
  std::vector<double> power(bins + 1, 0.0);
  double mean_sum = 0.0;
  Impl& w = *impl_;
  for (std::size_t b = 0; x.size() >= n && b + n <= x.size(); b += step) {
    if (!mask.empty() &&
        std::any_of(mask.begin() + static_cast<std::ptrdiff_t>(b),
                    mask.begin() + static_cast<std::ptrdiff_t>(b + n),
                    [](std::uint8_t m) { return m != 0; })) {
      ++out.n_blocks_skipped;
      continue;
    }
    const auto X = w.fwd.forward(x.subspan(b, n));
    auto z = w.inv.data();
    std::fill(z.begin(), z.end(), std::complex<double>{});
    for (std::size_t k = std::max<std::size_t>(k_lo, 1); k <= k_hi; ++k) {
      // scipy.signal.hilbert's h: 2 for 0 < k < N/2, 1 at N/2 of an even N.
      z[k] = (2 * k == n ? 1.0 : 2.0) * X[k];
    }
    w.inv.execute();
    // |z| / n without std::abs: hypot's overflow guard costs more than the transforms here.
    auto e = w.spec.input();
    double mean = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double re = z[i].real(), im = z[i].imag();
      e[i] = std::sqrt(re * re + im * im) / static_cast<double>(n);
      mean += e[i];
    }
    mean /= static_cast<double>(n);
    for (std::size_t i = 0; i < n; ++i) e[i] = (e[i] - mean) * w.window[i];
    w.spec.execute();
    const auto E = w.spec.spectrum();
    for (std::size_t k = 0; k <= bins; ++k) {
      // One-sided: the DC and Nyquist bins are not doubled.
      const double a = (k == 0 || 2 * k == n ? 0.5 : 1.0) * w.scale * std::abs(E[k]);
      power[k] += a * a;
    }
    mean_sum += mean;
    ++out.n_blocks;
  }
  if (out.n_blocks == 0) return out;
  out.amplitude.resize(bins + 1);
  for (std::size_t k = 0; k <= bins; ++k)
    out.amplitude[k] = std::sqrt(power[k] / static_cast<double>(out.n_blocks));
  out.mean = mean_sum / static_cast<double>(out.n_blocks);
  return out;
}

}  // namespace damprig::analysis
