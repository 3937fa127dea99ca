#pragma once
// Time-varying mesh stiffness k(p) as a periodic function of the mesh phase p (one unit of
// p = one base pitch of pinion roll = one mesh period). A new tooth pair enters contact at
// p = 0 (mod 1) and the oldest leaves at p = eps_alpha (mod 1), so k is smooth between those
// breakpoints and jumps at them. Tabulated once at compile time; evaluation is a table
// lookup with linear interpolation inside one segment, which the integrators can freeze
// ("mode") while they locate the jumps as events.
#include <cstdint>
#include <functional>
#include <vector>

namespace damprig::gear {

/// Stiffness and its phase derivative at one point.
struct StiffnessSample {
  double k = 0;      ///< N/m
  double dk_dp = 0;  ///< N/m per unit mesh phase
};

/// Periodic, piecewise-smooth mesh stiffness over one mesh cycle.
class MeshStiffness {
 public:
  MeshStiffness() = default;
  /// Sum of one pair's stiffness k_pair(s), s in [0, eps) base pitches after it enters:
  /// k(p) = sum_j k_pair(p + j) over the pairs in contact. `points` samples per segment.
  static MeshStiffness from_pair(double contact_ratio, const std::function<double(double)>& k_pair,
                                 int points);
  /// Rectangular wave: k_d on [0, d), k_s on [d, 1).
  static MeshStiffness rectangular(double k_single, double k_double, double d);
  /// k_m (1 + eps cos(2 pi p)), evaluated in closed form.
  static MeshStiffness sinusoidal(double k_mean, double eps);
  /// Constant k.
  static MeshStiffness constant(double k);

  /// Segment index of phase fraction u in [0, 1).
  int segment_of(double u) const noexcept;
  /// Stiffness in segment `seg` at fraction u; outside the segment the segment's end
  /// value is held (used while a jump is being located). Never throws.
  StiffnessSample eval(int seg, double u) const noexcept;
  /// Breakpoints b_0 = 0 < b_1 < ... < 1 (segment j is [b_j, b_{j+1})).
  const std::vector<double>& breakpoints() const noexcept { return breaks_; }
  int n_segments() const noexcept { return static_cast<int>(breaks_.size()); }
  /// Upper bound of segment j (1 for the last).
  double segment_end(int seg) const noexcept;

  double mean() const noexcept { return mean_; }
  double max() const noexcept { return max_; }
  double min() const noexcept { return min_; }
  /// |c_n| of the n-th Fourier harmonic of k(p), N/m (n >= 1), by numerical quadrature.
  double harmonic(int n) const;

 private:
  void finalize();
  enum class Kind { kTable, kSinusoid } kind_ = Kind::kTable;
  std::vector<double> breaks_{0.0};
  std::vector<std::vector<double>> tables_;  // per segment, uniform samples incl. both ends
  double k_mean_ = 0, eps_ = 0;              // sinusoid
  double mean_ = 0, max_ = 0, min_ = 0;
};

}  // namespace damprig::gear
