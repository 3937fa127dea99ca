#include "damprig/analysis/sos_filter.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"

namespace damprig::analysis {
namespace {

// One sample through the cascade; the recurrence is scipy's _sosfilt kernel.
inline double step(const std::vector<std::array<double, 6>>& s, std::vector<SectionState>& z,
                   double x) noexcept {
  const std::size_t n = s.size();
  for (std::size_t k = 0; k < n; ++k) {
    const auto& c = s[k];
    auto& zk = z[k];
    const double y = c[0] * x + zk[0];
    zk[0] = c[1] * x - c[4] * y + zk[1];
    zk[1] = c[2] * x - c[5] * y;
    x = y;
  }
  return x;
}

// Specialised loop for the common 4-section cascade keeps the state in registers.
template <std::size_t N, bool kReverse>
void run_fixed(const std::vector<std::array<double, 6>>& s, std::vector<SectionState>& zv,
               const double* in, double* out, std::size_t n) noexcept {
  double b0[N], b1[N], b2[N], a1[N], a2[N], z0[N], z1[N];
  for (std::size_t k = 0; k < N; ++k) {
    b0[k] = s[k][0];
    b1[k] = s[k][1];
    b2[k] = s[k][2];
    a1[k] = s[k][4];
    a2[k] = s[k][5];
    z0[k] = zv[k][0];
    z1[k] = zv[k][1];
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = kReverse ? n - 1 - i : i;
    double x = in[j];
    for (std::size_t k = 0; k < N; ++k) {
      const double y = b0[k] * x + z0[k];
      z0[k] = b1[k] * x - a1[k] * y + z1[k];
      z1[k] = b2[k] * x - a2[k] * y;
      x = y;
    }
    out[j] = x;
  }
  for (std::size_t k = 0; k < N; ++k) zv[k] = {z0[k], z1[k]};
}

template <bool kReverse>
void run(const SosCoefficients& sos, std::vector<SectionState>& z, const double* in, double* out,
         std::size_t n) noexcept {
  switch (sos.n_sections()) {
    case 1:
      return run_fixed<1, kReverse>(sos.sections, z, in, out, n);
    case 2:
      return run_fixed<2, kReverse>(sos.sections, z, in, out, n);
    case 3:
      return run_fixed<3, kReverse>(sos.sections, z, in, out, n);
    case 4:
      return run_fixed<4, kReverse>(sos.sections, z, in, out, n);
    case 5:
      return run_fixed<5, kReverse>(sos.sections, z, in, out, n);
    case 6:
      return run_fixed<6, kReverse>(sos.sections, z, in, out, n);
    case 8:
      return run_fixed<8, kReverse>(sos.sections, z, in, out, n);
    default:
      break;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = kReverse ? n - 1 - i : i;
    out[j] = step(sos.sections, z, in[j]);
  }
}

// K channels in lockstep through an N-section cascade (states in and out through zv[c]). The
// recurrences run in L = 4 lanes (channels beyond K are zeros that are never stored) with the
// lane index innermost, so the compiler keeps them in SIMD registers: the same operations per
// lane and no contraction, so each channel is bit-identical to filtering it alone.
template <std::size_t N, std::size_t K, bool kReverse>
inline __attribute__((always_inline)) void lockstep_body(
    const std::vector<std::array<double, 6>>& s, std::vector<SectionState>* const* zv,
    double* const* x, std::size_t n) noexcept {
  // GCC vector extension: one 4-lane value per state; elementwise IEEE operations.
  typedef double v4 __attribute__((vector_size(32)));
  v4 b0[N], b1[N], b2[N], a1[N], a2[N], z0[N], z1[N];
  for (std::size_t k = 0; k < N; ++k) {
    b0[k] = v4{} + s[k][0];
    b1[k] = v4{} + s[k][1];
    b2[k] = v4{} + s[k][2];
    a1[k] = v4{} + s[k][4];
    a2[k] = v4{} + s[k][5];
    z0[k] = v4{};
    z1[k] = v4{};
    for (std::size_t c = 0; c < K; ++c) {
      z0[k][c] = (*zv[c])[k][0];
      z1[k][c] = (*zv[c])[k][1];
    }
  }
  double* xc[K];
  for (std::size_t c = 0; c < K; ++c) xc[c] = x[c];
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = kReverse ? n - 1 - i : i;
    v4 v{};
    for (std::size_t c = 0; c < K; ++c) v[c] = xc[c][j];
    for (std::size_t k = 0; k < N; ++k) {
      const v4 y = b0[k] * v + z0[k];
      z0[k] = b1[k] * v - a1[k] * y + z1[k];
      z1[k] = b2[k] * v - a2[k] * y;
      v = y;
    }
    for (std::size_t c = 0; c < K; ++c) xc[c][j] = v[c];
  }
  for (std::size_t c = 0; c < K; ++c)
    for (std::size_t k = 0; k < N; ++k) (*zv[c])[k] = {z0[k][c], z1[k][c]};
}

// The same body compiled twice: for AVX (4 lanes in one register; AVX2 without FMA, so the
// arithmetic is unchanged) and for the baseline x86-64 (two SSE2 registers), chosen at run time.
#if defined(__x86_64__) || defined(__i386__)
template <std::size_t N, std::size_t K, bool kReverse>
__attribute__((target("avx2"))) void run_lockstep_avx2(const std::vector<std::array<double, 6>>& s,
                                                       std::vector<SectionState>* const* zv,
                                                       double* const* x, std::size_t n) noexcept {
  lockstep_body<N, K, kReverse>(s, zv, x, n);
}
#endif

template <std::size_t N, std::size_t K, bool kReverse>
void run_lockstep(const std::vector<std::array<double, 6>>& s, std::vector<SectionState>* const* zv,
                  double* const* x, std::size_t n) noexcept {
#if defined(__x86_64__) || defined(__i386__)
  static const bool avx2 = __builtin_cpu_supports("avx2");
  if (avx2) {
    run_lockstep_avx2<N, K, kReverse>(s, zv, x, n);
    return;
  }
#endif
  lockstep_body<N, K, kReverse>(s, zv, x, n);
}

template <std::size_t K, bool kReverse>
bool lockstep(const SosCoefficients& sos, std::vector<SectionState>* const* zv, double* const* x,
              std::size_t n) noexcept {
  switch (sos.n_sections()) {
    case 1:
      run_lockstep<1, K, kReverse>(sos.sections, zv, x, n);
      return true;
    case 2:
      run_lockstep<2, K, kReverse>(sos.sections, zv, x, n);
      return true;
    case 3:
      run_lockstep<3, K, kReverse>(sos.sections, zv, x, n);
      return true;
    case 4:
      run_lockstep<4, K, kReverse>(sos.sections, zv, x, n);
      return true;
    case 6:
      run_lockstep<6, K, kReverse>(sos.sections, zv, x, n);
      return true;
    case 8:
      run_lockstep<8, K, kReverse>(sos.sections, zv, x, n);
      return true;
    default:
      return false;
  }
}

template <bool kReverse>
bool lockstep_any(const SosCoefficients& sos, std::vector<SectionState>* const* zv,
                  double* const* x, std::size_t k, std::size_t n) noexcept {
  switch (k) {
    case 2:
      return lockstep<2, kReverse>(sos, zv, x, n);
    case 3:
      return lockstep<3, kReverse>(sos, zv, x, n);
    case 4:
      return lockstep<4, kReverse>(sos, zv, x, n);
    default:
      return false;
  }
}

}  // namespace

std::vector<SectionState> sosfilt_zi(const SosCoefficients& sos) {
  std::vector<SectionState> zi(sos.n_sections());
  double scale = 1.0;
  for (std::size_t k = 0; k < sos.n_sections(); ++k) {
    const auto& s = sos.sections[k];
    // lfilter_zi with a normalised to a0 = 1: solve (I - companion(a)^T) zi = b[1:] - a[1:] b0.
    const double b0 = s[0] / s[3], b1 = s[1] / s[3], b2 = s[2] / s[3];
    const double a1 = s[4] / s[3], a2 = s[5] / s[3];
    const double r0 = b1 - a1 * b0, r1 = b2 - a2 * b0;
    // Matrix [[1 + a1, -1], [a2, 1]]; Cramer's rule.
    const double det = (1.0 + a1) + a2;
    const double z0 = (r0 + r1) / det;
    const double z1 = ((1.0 + a1) * r1 - a2 * r0) / det;
    zi[k] = {scale * z0, scale * z1};
    scale *= (s[0] + s[1] + s[2]) / (s[3] + s[4] + s[5]);
  }
  return zi;
}

SosState::SosState(const SosCoefficients& sos)
    : sos_(&sos), zi_(sosfilt_zi(sos)), z_(sos.n_sections(), SectionState{0.0, 0.0}) {}

void SosState::reset() noexcept { std::fill(z_.begin(), z_.end(), SectionState{0.0, 0.0}); }

void SosState::set_steady_state(double x0) noexcept {
  for (std::size_t k = 0; k < z_.size(); ++k) z_[k] = {zi_[k][0] * x0, zi_[k][1] * x0};
}

void SosState::process(std::span<const double> in, std::span<double> out) noexcept {
  run<false>(*sos_, z_, in.data(), out.data(), std::min(in.size(), out.size()));
}

void SosState::process_reversed(std::span<const double> in, std::span<double> out) noexcept {
  run<true>(*sos_, z_, in.data(), out.data(), std::min(in.size(), out.size()));
}

void sosfilt(const SosCoefficients& sos, std::span<const double> in, std::span<double> out) {
  DAMPRIG_CHECK(in.size() == out.size(), "sosfilt: input and output lengths differ");
  SosState st(sos);
  st.process(in, out);
}

std::size_t sosfiltfilt_default_padlen(const SosCoefficients& sos) noexcept {
  std::size_t zb = 0, za = 0;
  for (const auto& s : sos.sections) {
    zb += s[2] == 0.0;
    za += s[5] == 0.0;
  }
  return 3 * (2 * sos.n_sections() + 1 - std::min(zb, za));
}

void sosfiltfilt_inplace(const SosCoefficients& sos, std::span<double> x, std::size_t padlen) {
  const std::size_t n = x.size();
  if (n <= padlen) {
    throw DataError(fmt::format(
        "zero-phase filter: the signal has {} samples, it must be longer than the pad length {}", n,
        padlen));
  }
  if (n == 0) return;
  SosState st(sos);
  std::vector<double> left(padlen), right(padlen);
  // Odd extensions, in time order: left[i] = 2 x0 - x[padlen - i], right[i] = 2 x_{n-1} - x[n-2-i].
  for (std::size_t i = 0; i < padlen; ++i) {
    left[i] = 2.0 * x[0] - x[padlen - i];
    right[i] = 2.0 * x[n - 1] - x[n - 2 - i];
  }
  // Forward pass: its output over the left extension is never used again.
  st.set_steady_state(padlen > 0 ? left[0] : x[0]);
  st.process(left, left);
  st.process(x, x);
  st.process(right, right);
  // Backward pass from the steady state of the last forward output; the output over the
  // right extension is discarded, so it only advances the state.
  st.set_steady_state(padlen > 0 ? right[padlen - 1] : x[n - 1]);
  st.process_reversed(right, right);
  st.process_reversed(x, x);
}

void sosfiltfilt_inplace(const SosCoefficients& sos, std::span<double> x) {
  sosfiltfilt_inplace(sos, x, sosfiltfilt_default_padlen(sos));
}

void sosfiltfilt_inplace(const SosCoefficients& sos, std::span<const std::span<double>> channels) {
  const std::size_t padlen = sosfiltfilt_default_padlen(sos);
  for (std::size_t g = 0; g < channels.size(); g += 4) {
    const std::size_t k = std::min<std::size_t>(4, channels.size() - g);
    const std::size_t n = channels[g].size();
    bool same = k >= 2;
    for (std::size_t c = g; c < g + k; ++c) same = same && channels[c].size() == n;
    if (!same || n <= padlen) {
      for (std::size_t c = g; c < g + k; ++c) sosfiltfilt_inplace(sos, channels[c], padlen);
      continue;
    }
    // The per-channel steps of the single-channel routine, with the two long passes over the
    // body in lockstep.
    std::vector<SosState> st;
    std::vector<std::vector<double>> left(k, std::vector<double>(padlen)),
        right(k, std::vector<double>(padlen));
    std::vector<std::vector<SectionState>*> zv(k);
    std::vector<double*> x(k);
    for (std::size_t c = 0; c < k; ++c) {
      auto xs = channels[g + c];
      for (std::size_t i = 0; i < padlen; ++i) {
        left[c][i] = 2.0 * xs[0] - xs[padlen - i];
        right[c][i] = 2.0 * xs[n - 1] - xs[n - 2 - i];
      }
      st.emplace_back(sos);
    }
    for (std::size_t c = 0; c < k; ++c) {
      st[c].set_steady_state(padlen > 0 ? left[c][0] : channels[g + c][0]);
      st[c].process(left[c], left[c]);
      zv[c] = st[c].mutable_state();
      x[c] = channels[g + c].data();
    }
    if (!lockstep_any<false>(sos, zv.data(), x.data(), k, n)) {
      for (std::size_t c = 0; c < k; ++c) st[c].process(channels[g + c], channels[g + c]);
    }
    for (std::size_t c = 0; c < k; ++c) {
      st[c].process(right[c], right[c]);
      st[c].set_steady_state(padlen > 0 ? right[c][padlen - 1] : channels[g + c][n - 1]);
      st[c].process_reversed(right[c], right[c]);
    }
    if (!lockstep_any<true>(sos, zv.data(), x.data(), k, n)) {
      for (std::size_t c = 0; c < k; ++c) st[c].process_reversed(channels[g + c], channels[g + c]);
    }
  }
}

}  // namespace damprig::analysis
