#include "damprig/analysis/butterworth.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::analysis {
namespace {

using cd = std::complex<double>;
// scipy's _cplxreal tolerance: 100 * float64 eps.
constexpr double kRealTol = 100 * std::numeric_limits<double>::epsilon();

bool is_real(cd z) { return z.imag() == 0.0; }

void check_corners(int order, FilterBand band, std::span<const double> corners_hz, double fs) {
  if (!(fs > 0) || !std::isfinite(fs)) {
    throw ConfigError(fmt::format("Butterworth design: sample rate {} Hz must be > 0", fs));
  }
  if (order < 1 || order > 40) {
    throw ConfigError(fmt::format("Butterworth design: order {} must be in [1, 40]", order));
  }
  const std::size_t want = (band == FilterBand::kLowPass || band == FilterBand::kHighPass) ? 1 : 2;
  if (corners_hz.size() != want) {
    throw ConfigError(fmt::format("Butterworth {}: needs {} corner frequency(ies), got {}",
                                  to_string(band), want, corners_hz.size()));
  }
  for (double c : corners_hz) {
    if (!(c > 0 && c < fs / 2)) {
      throw ConfigError(
          fmt::format("Butterworth {}: corner {} Hz must be in (0, {}) (the Nyquist frequency)",
                      to_string(band), c, fs / 2));
    }
  }
  if (want == 2 && !(corners_hz[0] < corners_hz[1])) {
    throw ConfigError(fmt::format("Butterworth {}: corners [{}, {}] Hz must be increasing",
                                  to_string(band), corners_hz[0], corners_hz[1]));
  }
}

cd prod_neg(const std::vector<cd>& v) {
  cd r = 1.0;
  for (const cd& x : v) r *= -x;
  return r;
}

// scipy _cplxreal: conjugate pairs reduced to their positive-imaginary member (averaged),
// sorted by real part then |imag|; then the reals sorted by value. Concatenated as in zpk2sos.
std::vector<cd> cplxreal(std::vector<cd> z) {
  if (z.empty()) return z;
  std::stable_sort(z.begin(), z.end(), [](cd a, cd b) {
    if (a.real() != b.real()) return a.real() < b.real();
    return std::abs(a.imag()) < std::abs(b.imag());
  });
  std::vector<double> zr;
  std::vector<cd> zp, zn;
  for (const cd& x : z) {
    if (std::abs(x.imag()) <= kRealTol * std::abs(x)) {
      zr.push_back(x.real());
    } else if (x.imag() > 0) {
      zp.push_back(x);
    } else {
      zn.push_back(x);
    }
  }
  if (zp.size() != zn.size()) {
    throw ConfigError("zpk2sos: a complex root has no matching conjugate");
  }
  // Runs of (nearly) equal real part are re-sorted by |imag|, as scipy does.
  auto sort_runs = [](std::vector<cd>& v, const std::vector<cd>& key) {
    std::size_t i = 0;
    while (i < v.size()) {
      std::size_t j = i;
      while (j + 1 < v.size() && key[j + 1].real() - key[j].real() <= kRealTol * std::abs(key[j])) {
        ++j;
      }
      std::stable_sort(v.begin() + static_cast<std::ptrdiff_t>(i),
                       v.begin() + static_cast<std::ptrdiff_t>(j + 1),
                       [](cd a, cd b) { return std::abs(a.imag()) < std::abs(b.imag()); });
      i = j + 1;
    }
  };
  const std::vector<cd> key = zp;
  sort_runs(zp, key);
  sort_runs(zn, key);
  std::vector<cd> out;
  out.reserve(zp.size() + zr.size());
  for (std::size_t i = 0; i < zp.size(); ++i) {
    if (std::abs(zp[i] - std::conj(zn[i])) > kRealTol * std::abs(zn[i])) {
      throw ConfigError("zpk2sos: a complex root has no matching conjugate");
    }
    out.push_back((zp[i] + std::conj(zn[i])) / 2.0);
  }
  for (double r : zr) out.emplace_back(r, 0.0);
  return out;
}

std::size_t idx_worst(const std::vector<cd>& p) {
  std::size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double d = std::abs(1.0 - std::abs(p[i]));
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

enum class Which { kReal, kComplex, kAny };

std::size_t nearest_idx(const std::vector<cd>& from, cd to, Which which) {
  std::vector<std::size_t> order(from.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::abs(from[a] - to) < std::abs(from[b] - to);
  });
  for (std::size_t i : order) {
    if (which == Which::kAny) return i;
    if ((which == Which::kReal) == is_real(from[i])) return i;
  }
  DAMPRIG_CHECK(false, "zpk2sos: no root of the requested kind left");
  return 0;
}

template <class T>
T take(std::vector<T>& v, std::size_t i) {
  T x = v[i];
  v.erase(v.begin() + static_cast<std::ptrdiff_t>(i));
  return x;
}

// np.poly of up to two roots, real part (the roots are real or a conjugate pair).
std::array<double, 3> poly2(const std::vector<cd>& r) {
  cd c0 = 1.0, c1 = 0.0, c2 = 0.0;
  if (r.size() >= 1) c1 = -r[0];
  if (r.size() == 2) {
    c2 = c1 * -r[1];
    c1 = c1 + (-r[1]);
  }
  return {c0.real(), c1.real(), c2.real()};
}

// scipy _single_zpksos: numerator and denominator right-aligned in their three slots.
std::array<double, 6> single_section(const std::vector<cd>& z, const std::vector<cd>& p) {
  std::array<double, 6> s{};
  const auto b = poly2(z);
  const auto a = poly2(p);
  const std::size_t nb = z.size() + 1, na = p.size() + 1;
  for (std::size_t i = 0; i < nb; ++i) s[3 - nb + i] = b[i];
  for (std::size_t i = 0; i < na; ++i) s[6 - na + i] = a[i];
  return s;
}

}  // namespace

FilterBand filter_band_from_string(const std::string& name) {
  if (name == "lowpass") return FilterBand::kLowPass;
  if (name == "highpass") return FilterBand::kHighPass;
  if (name == "bandpass") return FilterBand::kBandPass;
  if (name == "bandstop") return FilterBand::kBandStop;
  throw ConfigError(
      fmt::format("filter type '{}': must be one of lowpass, highpass, bandpass, bandstop", name));
}

const char* to_string(FilterBand band) noexcept {
  switch (band) {
    case FilterBand::kLowPass:
      return "lowpass";
    case FilterBand::kHighPass:
      return "highpass";
    case FilterBand::kBandPass:
      return "bandpass";
    case FilterBand::kBandStop:
      return "bandstop";
  }
  return "?";
}

Zpk butterworth_zpk(int order, FilterBand band, std::span<const double> corners_hz,
                    double sample_rate_hz) {
  check_corners(order, band, corners_hz, sample_rate_hz);
  const int n = order;
  // buttap: the middle m = 0 gives an exactly real pole for odd N.
  std::vector<cd> p;
  for (int m = -n + 1; m < n; m += 2) {
    p.push_back(-std::exp(cd(0.0, 1.0) * (kPi * m / (2.0 * n))));
  }
  std::vector<cd> z;
  double k = 1.0;

  // Pre-warp on scipy's normalised scale (fs = 2): Wn = 2 f / f_s, warped = 4 tan(pi Wn / 2).
  const double fs = 2.0;
  std::vector<double> warped;
  for (double c : corners_hz)
    warped.push_back(2 * fs * std::tan(kPi * (2.0 * c / sample_rate_hz) / fs));

  const auto degree = static_cast<int>(p.size() - z.size());
  switch (band) {
    case FilterBand::kLowPass: {
      const double wo = warped[0];
      for (auto& x : z) x *= wo;
      for (auto& x : p) x *= wo;
      k *= std::pow(wo, degree);
      break;
    }
    case FilterBand::kHighPass: {
      const double wo = warped[0];
      const cd gain = prod_neg(z) / prod_neg(p);
      for (auto& x : z) x = wo / x;
      for (auto& x : p) x = wo / x;
      for (int i = 0; i < degree; ++i) z.emplace_back(0.0, 0.0);
      k *= gain.real();
      break;
    }
    case FilterBand::kBandPass:
    case FilterBand::kBandStop: {
      const double bw = warped[1] - warped[0];
      const double wo = std::sqrt(warped[0] * warped[1]);
      const cd gain = prod_neg(z) / prod_neg(p);
      const bool pass = band == FilterBand::kBandPass;
      auto shift = [&](std::vector<cd>& v) {
        std::vector<cd> lo, hi;
        for (cd x : v) {
          const cd s = pass ? x * bw / 2.0 : (bw / 2.0) / x;
          const cd r = std::sqrt(s * s - wo * wo);
          lo.push_back(s + r);
          hi.push_back(s - r);
        }
        lo.insert(lo.end(), hi.begin(), hi.end());
        v = std::move(lo);
      };
      shift(z);
      shift(p);
      if (pass) {
        for (int i = 0; i < degree; ++i) z.emplace_back(0.0, 0.0);
        k *= std::pow(bw, degree);
      } else {
        for (int i = 0; i < degree; ++i) z.emplace_back(0.0, wo);
        for (int i = 0; i < degree; ++i) z.emplace_back(0.0, -wo);
        k *= gain.real();
      }
      break;
    }
  }

  // Bilinear transform at fs = 2.
  const double fs2 = 2.0 * fs;
  const auto bdeg = static_cast<int>(p.size() - z.size());
  cd num = 1.0, den = 1.0;
  for (auto& x : z) {
    num *= fs2 - x;
    x = (fs2 + x) / (fs2 - x);
  }
  for (auto& x : p) {
    den *= fs2 - x;
    x = (fs2 + x) / (fs2 - x);
  }
  for (int i = 0; i < bdeg; ++i) z.emplace_back(-1.0, 0.0);
  k *= (num / den).real();
  return {std::move(z), std::move(p), k};
}

SosCoefficients zpk_to_sos(const Zpk& zpk) {
  std::vector<cd> z = zpk.zeros, p = zpk.poles;
  SosCoefficients out;
  if (z.empty() && p.empty()) {
    out.sections.push_back({zpk.gain, 0, 0, 1, 0, 0});
    return out;
  }
  while (p.size() < z.size()) p.emplace_back(0.0, 0.0);
  while (z.size() < p.size()) z.emplace_back(0.0, 0.0);
  const std::size_t n_sections = (p.size() + 1) / 2;
  if (p.size() % 2 == 1) {
    p.emplace_back(0.0, 0.0);
    z.emplace_back(0.0, 0.0);
  }
  z = cplxreal(z);
  p = cplxreal(p);
  auto count_real = [](const std::vector<cd>& v) {
    return static_cast<std::size_t>(std::count_if(v.begin(), v.end(), is_real));
  };

  out.sections.assign(n_sections, {});
  for (std::size_t si = n_sections; si-- > 0;) {
    const cd p1 = take(p, idx_worst(p));
    if (is_real(p1) && count_real(p) == 0) {
      // Last remaining real pole: a first-order section padded with the origin.
      const cd z1 = take(z, nearest_idx(z, p1, Which::kReal));
      out.sections[si] = single_section({z1, 0.0}, {p1, 0.0});
    } else if (p.size() + 1 == z.size() && !is_real(p1) && count_real(p) == 1 &&
               count_real(z) == 1) {
      // Keep the lone real zero for the lone real pole: pair with a complex zero.
      const cd z1 = take(z, nearest_idx(z, p1, Which::kComplex));
      out.sections[si] = single_section({z1, std::conj(z1)}, {p1, std::conj(p1)});
    } else {
      cd p2;
      if (is_real(p1)) {
        std::vector<std::size_t> real_idx;
        std::vector<cd> reals;
        for (std::size_t i = 0; i < p.size(); ++i) {
          if (is_real(p[i])) {
            real_idx.push_back(i);
            reals.push_back(p[i]);
          }
        }
        p2 = take(p, real_idx[idx_worst(reals)]);
      } else {
        p2 = std::conj(p1);
      }
      if (!z.empty()) {
        const cd z1 = take(z, nearest_idx(z, p1, Which::kAny));
        if (!is_real(z1)) {
          out.sections[si] = single_section({z1, std::conj(z1)}, {p1, p2});
        } else if (!z.empty()) {
          const cd z2 = take(z, nearest_idx(z, p1, Which::kReal));
          out.sections[si] = single_section({z1, z2}, {p1, p2});
        } else {
          out.sections[si] = single_section({z1}, {p1, p2});
        }
      } else {
        out.sections[si] = single_section({}, {p1, p2});
      }
    }
  }
  for (int i = 0; i < 3; ++i) out.sections[0][static_cast<std::size_t>(i)] *= zpk.gain;
  return out;
}

SosCoefficients design_butterworth(int order, FilterBand band, std::span<const double> corners_hz,
                                   double sample_rate_hz) {
  return zpk_to_sos(butterworth_zpk(order, band, corners_hz, sample_rate_hz));
}

std::vector<double> zero_phase_minus3db_corners(int order, FilterBand band,
                                                std::span<const double> corners_hz,
                                                double sample_rate_hz) {
  check_corners(order, band, corners_hz, sample_rate_hz);
  const double factor = std::pow(std::numbers::sqrt2 - 1.0, 1.0 / (2.0 * order));
  auto move = [&](double c, bool high_side) {
    const double t = std::tan(kPi * c / sample_rate_hz);
    return std::atan(high_side ? t * factor : t / factor) * sample_rate_hz / kPi;
  };
  std::vector<double> out;
  switch (band) {
    case FilterBand::kHighPass:
      out = {move(corners_hz[0], true)};
      break;
    case FilterBand::kLowPass:
      out = {move(corners_hz[0], false)};
      break;
    // The pass band must widen: lower edge acts as a high pass, upper as a low pass.
    case FilterBand::kBandPass:
      out = {move(corners_hz[0], true), move(corners_hz[1], false)};
      break;
    // The stop band must narrow: lower edge acts as a low pass, upper as a high pass.
    case FilterBand::kBandStop:
      out = {move(corners_hz[0], false), move(corners_hz[1], true)};
      break;
  }
  check_corners(order, band, out, sample_rate_hz);
  return out;
}

std::complex<double> frequency_response(const SosCoefficients& sos, double f_hz,
                                        double sample_rate_hz) noexcept {
  const cd zi = std::exp(cd(0.0, -2.0 * kPi * f_hz / sample_rate_hz));
  const cd zi2 = zi * zi;
  cd h = 1.0;
  for (const auto& s : sos.sections) {
    h *= (s[0] + s[1] * zi + s[2] * zi2) / (s[3] + s[4] * zi + s[5] * zi2);
  }
  return h;
}

double max_pole_radius(const SosCoefficients& sos) noexcept {
  double r = 0.0;
  for (const auto& s : sos.sections) {
    const double a1 = s[4] / s[3], a2 = s[5] / s[3];
    const cd disc = std::sqrt(cd(a1 * a1 - 4 * a2, 0.0));
    r = std::max({r, std::abs((-a1 + disc) / 2.0), std::abs((-a1 - disc) / 2.0)});
  }
  return r;
}

std::size_t settling_samples(const SosCoefficients& sos, double decay) noexcept {
  const double r = max_pole_radius(sos);
  if (!(r > 0)) return 1;
  if (!(r < 1)) return std::numeric_limits<std::size_t>::max() / 4;
  return static_cast<std::size_t>(std::ceil(std::log(decay) / std::log(r)));
}

}  // namespace damprig::analysis
