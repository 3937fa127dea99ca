#pragma once
// A fixed-size vector for the DEM kernels, header-only so that the pure contact-law
// functions can be called (and tested) without Eigen in any public header. D is 2 (discs in
// the gear plane) or 3 (spheres). Spin has one component (about the gear axis) in 2D and
// three in 3D; cross() and moment() below keep that distinction out of the kernels.
#include <array>
#include <cmath>

namespace damprig::damper {

/// A D-component vector of doubles (SI units of whatever it holds).
template <int D>
struct DemVec {
  std::array<double, D> v{};

  constexpr double& operator[](int i) noexcept { return v[static_cast<std::size_t>(i)]; }
  constexpr double operator[](int i) const noexcept { return v[static_cast<std::size_t>(i)]; }
  constexpr DemVec& operator+=(const DemVec& o) noexcept {
    for (int i = 0; i < D; ++i) (*this)[i] += o[i];
    return *this;
  }
  constexpr DemVec& operator-=(const DemVec& o) noexcept {
    for (int i = 0; i < D; ++i) (*this)[i] -= o[i];
    return *this;
  }
  constexpr DemVec& operator*=(double s) noexcept {
    for (int i = 0; i < D; ++i) (*this)[i] *= s;
    return *this;
  }
  friend constexpr DemVec operator+(DemVec a, const DemVec& b) noexcept { return a += b; }
  friend constexpr DemVec operator-(DemVec a, const DemVec& b) noexcept { return a -= b; }
  friend constexpr DemVec operator*(DemVec a, double s) noexcept { return a *= s; }
  friend constexpr DemVec operator*(double s, DemVec a) noexcept { return a *= s; }
  friend constexpr DemVec operator-(DemVec a) noexcept { return a *= -1.0; }
};

template <int D>
constexpr double dot(const DemVec<D>& a, const DemVec<D>& b) noexcept {
  double s = 0.0;
  for (int i = 0; i < D; ++i) s += a[i] * b[i];
  return s;
}
template <int D>
inline double norm(const DemVec<D>& a) noexcept {
  return std::sqrt(dot(a, a));
}

/// Number of spin components for dimension D: 1 (about the gear axis z) in 2D, 3 in 3D.
template <int D>
inline constexpr int kSpinDim = D == 2 ? 1 : 3;

/// Spin (angular velocity or moment) vector for dimension D.
template <int D>
using DemSpin = DemVec<kSpinDim<D>>;

/// omega x a: velocity of a point at lever arm `a` on a body spinning at `omega`.
/// In 2D omega is the z component and the result lies in the plane.
inline DemVec<2> cross(const DemVec<1>& w, const DemVec<2>& a) noexcept {
  return {{-w[0] * a[1], w[0] * a[0]}};
}
inline DemVec<3> cross(const DemVec<3>& w, const DemVec<3>& a) noexcept {
  return {{w[1] * a[2] - w[2] * a[1], w[2] * a[0] - w[0] * a[2], w[0] * a[1] - w[1] * a[0]}};
}
/// a x F: moment of force F applied at lever arm a. In 2D only the z component exists.
inline DemVec<1> moment(const DemVec<2>& a, const DemVec<2>& f) noexcept {
  return {{a[0] * f[1] - a[1] * f[0]}};
}
inline DemVec<3> moment(const DemVec<3>& a, const DemVec<3>& f) noexcept { return cross(a, f); }

}  // namespace damprig::damper
