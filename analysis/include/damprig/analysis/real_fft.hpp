#pragma once
// Forward real-to-complex DFT of a fixed length, X[k] = sum_n x[n] exp(-2 pi j k n / N),
// k = 0..N/2, unnormalised (FFTW's r2c convention, identical to numpy.fft.rfft). The plan
// is made once with FFTW_ESTIMATE (bit-reproducible from run to run; MEASURE plans are not)
// under a process-wide mutex, because FFTW's planner is not thread-safe; executing distinct
// RealFft objects from different threads is safe. FFTW types stay inside the source file.
#include <complex>
#include <cstddef>
#include <memory>
#include <span>

namespace damprig::analysis {

/// An FFTW r2c plan with its own in-place buffer: write the input through input(), call
/// execute(), read N/2 + 1 bins from spectrum() (same memory). Move-only.
class RealFft {
 public:
  /// Plans a length-n transform, n >= 1. Costs one buffer of 2 (n/2 + 1) doubles.
  explicit RealFft(std::size_t n);
  ~RealFft();
  RealFft(RealFft&&) noexcept;
  RealFft& operator=(RealFft&&) noexcept;
  RealFft(const RealFft&) = delete;
  RealFft& operator=(const RealFft&) = delete;

  std::size_t size() const noexcept;
  /// The n input samples (overwritten by execute()).
  std::span<double> input() noexcept;
  /// Transforms the buffer in place. Never throws, never allocates.
  void execute() noexcept;
  /// The n/2 + 1 output bins after execute().
  std::span<std::complex<double>> spectrum() noexcept;

  /// Convenience: copies `in` (size n) into the buffer, executes, returns spectrum().
  std::span<std::complex<double>> forward(std::span<const double> in) noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// An FFTW in-place complex backward plan, x[n] = sum_k X[k] exp(+2 pi j k n / N),
/// unnormalised (numpy.fft.ifft times N). Same planning rules as RealFft. Move-only.
class ComplexInverseFft {
 public:
  explicit ComplexInverseFft(std::size_t n);
  ~ComplexInverseFft();
  ComplexInverseFft(ComplexInverseFft&&) noexcept;
  ComplexInverseFft& operator=(ComplexInverseFft&&) noexcept;
  ComplexInverseFft(const ComplexInverseFft&) = delete;
  ComplexInverseFft& operator=(const ComplexInverseFft&) = delete;
  /// The n bins in, the n samples out (same memory).
  std::span<std::complex<double>> data() noexcept;
  void execute() noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Smallest n' >= n whose prime factors are all in {2, 3, 5, 7} (fast FFTW sizes).
std::size_t next_fast_fft_size(std::size_t n) noexcept;
/// Largest n' <= n whose prime factors are all in {2, 3, 5, 7}; n itself if n < 1.
std::size_t prev_fast_fft_size(std::size_t n) noexcept;

}  // namespace damprig::analysis
