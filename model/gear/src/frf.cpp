#include "damprig/gear/frf.hpp"

#include <cmath>
#include <numbers>

#include <Eigen/Dense>

namespace damprig::gear {

std::vector<std::complex<double>> linearised_frf(const Model& m, double x, double y, double dx,
                                                 double dy, std::span<const double> f_hz) {
  std::vector<int> act;
  for (int i = 0; i < kNumDof; ++i)
    if (m.active[static_cast<std::size_t>(i)]) act.push_back(i);
  const int n = static_cast<int>(act.size());
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  for (int a = 0; a < n; ++a) {
    const int d = act[static_cast<std::size_t>(a)];
    if (m.structure == Structure::kGearbox) {
      if (d == kXb) b(a) = dx;
      if (d == kYb) b(a) = dy;
      if (d == kPhib) b(a) = (x - m.box_cx) * dy - (y - m.box_cy) * dx;
    } else {
      const int h = m.output_housing_is_gear ? kXh2 : kXh1;
      if (d == h) b(a) = dx;
      if (d == h + 1) b(a) = dy;
    }
  }
  Eigen::MatrixXd K(n, n), C(n, n);
  Eigen::VectorXd M(n);
  for (int i = 0; i < n; ++i) {
    const auto ai = static_cast<std::size_t>(act[static_cast<std::size_t>(i)]);
    M(i) = m.mass[ai];
    for (int j = 0; j < n; ++j) {
      const auto aj = static_cast<std::size_t>(act[static_cast<std::size_t>(j)]);
      K(i, j) = m.linear_stiffness[ai * kNumDof + aj];
      C(i, j) = m.linear_damping[ai * kNumDof + aj];
    }
  }
  std::vector<std::complex<double>> out;
  out.reserve(f_hz.size());
  const Eigen::VectorXcd bc = b.cast<std::complex<double>>();
  for (double f : f_hz) {
    const double w = 2.0 * std::numbers::pi * f;
    if (!(w > 0.0) || b.isZero()) {
      out.emplace_back(NAN, NAN);
      continue;
    }
    Eigen::MatrixXcd D = K.cast<std::complex<double>>() + std::complex<double>(0.0, w) * C.cast<std::complex<double>>();
    for (int i = 0; i < n; ++i) D(i, i) -= w * w * M(i);
    const Eigen::VectorXcd q = D.partialPivLu().solve(bc);
    out.push_back(-w * w * bc.dot(q));  // dot conjugates its first argument: b is real
  }
  return out;
}

std::vector<std::complex<double>> sensor_frf(const Model& m, int vertical,
                                             std::span<const double> f_hz) {
  return linearised_frf(m, m.sensor_x, m.sensor_y, vertical ? 0.0 : 1.0, vertical ? 1.0 : 0.0,
                        f_hz);
}

}  // namespace damprig::gear
