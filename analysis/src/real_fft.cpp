#include "damprig/analysis/real_fft.hpp"

#include <algorithm>
#include <cstring>
#include <mutex>
#include <new>

#include <fftw3.h>

#include "damprig/common/errors.hpp"

namespace damprig::analysis {
namespace {
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}
bool is_fast(std::size_t n) noexcept {
  for (std::size_t p : {2u, 3u, 5u, 7u}) {
    while (n % p == 0) n /= p;
  }
  return n == 1;
}
}  // namespace

struct RealFft::Impl {
  std::size_t n = 0;
  double* buf = nullptr;
  fftw_plan plan = nullptr;
  ~Impl() {
    std::lock_guard lock(planner_mutex());
    if (plan) fftw_destroy_plan(plan);
    if (buf) fftw_free(buf);
  }
};

RealFft::RealFft(std::size_t n) : impl_(std::make_unique<Impl>()) {
  DAMPRIG_CHECK(n >= 1, "RealFft: length must be >= 1");
  impl_->n = n;
  const std::size_t nbuf = 2 * (n / 2 + 1);
  std::lock_guard lock(planner_mutex());
  impl_->buf = static_cast<double*>(fftw_malloc(nbuf * sizeof(double)));
  if (!impl_->buf) throw std::bad_alloc();
  impl_->plan = fftw_plan_dft_r2c_1d(static_cast<int>(n), impl_->buf,
                                     reinterpret_cast<fftw_complex*>(impl_->buf), FFTW_ESTIMATE);
  DAMPRIG_CHECK(impl_->plan != nullptr, "FFTW could not plan a real transform");
}

struct ComplexInverseFft::Impl {
  std::size_t n = 0;
  fftw_complex* buf = nullptr;
  fftw_plan plan = nullptr;
  ~Impl() {
    std::lock_guard lock(planner_mutex());
    if (plan) fftw_destroy_plan(plan);
    if (buf) fftw_free(buf);
  }
};

ComplexInverseFft::ComplexInverseFft(std::size_t n) : impl_(std::make_unique<Impl>()) {
  DAMPRIG_CHECK(n >= 1, "ComplexInverseFft: length must be >= 1");
  impl_->n = n;
  std::lock_guard lock(planner_mutex());
  impl_->buf = fftw_alloc_complex(n);
  if (!impl_->buf) throw std::bad_alloc();
  impl_->plan =
      fftw_plan_dft_1d(static_cast<int>(n), impl_->buf, impl_->buf, FFTW_BACKWARD, FFTW_ESTIMATE);
  DAMPRIG_CHECK(impl_->plan != nullptr, "FFTW could not plan a complex transform");
}

ComplexInverseFft::~ComplexInverseFft() = default;
ComplexInverseFft::ComplexInverseFft(ComplexInverseFft&&) noexcept = default;
ComplexInverseFft& ComplexInverseFft::operator=(ComplexInverseFft&&) noexcept = default;

std::span<std::complex<double>> ComplexInverseFft::data() noexcept {
  return {reinterpret_cast<std::complex<double>*>(impl_->buf), impl_->n};
}

void ComplexInverseFft::execute() noexcept { fftw_execute(impl_->plan); }

RealFft::~RealFft() = default;
RealFft::RealFft(RealFft&&) noexcept = default;
RealFft& RealFft::operator=(RealFft&&) noexcept = default;

std::size_t RealFft::size() const noexcept { return impl_->n; }

std::span<double> RealFft::input() noexcept { return {impl_->buf, impl_->n}; }

void RealFft::execute() noexcept { fftw_execute(impl_->plan); }

std::span<std::complex<double>> RealFft::spectrum() noexcept {
  // fftw_complex is double[2], layout-compatible with std::complex<double>.
  return {reinterpret_cast<std::complex<double>*>(impl_->buf), impl_->n / 2 + 1};
}

std::span<std::complex<double>> RealFft::forward(std::span<const double> in) noexcept {
  std::copy_n(in.begin(), std::min(in.size(), impl_->n), impl_->buf);
  execute();
  return spectrum();
}

std::size_t next_fast_fft_size(std::size_t n) noexcept {
  if (n <= 1) return 1;
  while (!is_fast(n)) ++n;
  return n;
}

std::size_t prev_fast_fft_size(std::size_t n) noexcept {
  if (n <= 1) return n;
  while (!is_fast(n)) --n;
  return n;
}

}  // namespace damprig::analysis
