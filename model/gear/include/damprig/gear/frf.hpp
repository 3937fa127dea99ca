#pragma once
// The compiled model's linearised frequency response, what an impact-hammer test at a point
// of the stopped rig measures: about the static equilibrium, mesh closed at its mean
// stiffness, ball bearings at their tangent (Model::linear_stiffness, linear_damping),
//   H(omega) = -omega^2 b^T (K - omega^2 M + i omega C)^-1 b
// with b the generalized force of a unit force at the point along d. For a gearbox,
// b(Xb) = d_x, b(Yb) = d_y, b(phi_b) = (x - x_c) d_y - (y - y_c) d_x; for per-bearing housings
// the point is the sensor's housing. Accelerance, (m/s^2) / N.
#include <complex>
#include <span>
#include <vector>

#include "damprig/gear/model.hpp"

namespace damprig::gear {

/// Accelerance at (x_m, y_m) of the gearbox (lab frame, m) along the unit direction
/// (dx, dy), driving point, at each frequency (Hz). NaN at 0 Hz. Never throws.
std::vector<std::complex<double>> linearised_frf(const Model& model, double x_m, double y_m,
                                                 double dx, double dy,
                                                 std::span<const double> frequency_hz);

/// The same at the scene's sensor point, along its horizontal (0) or vertical (1) axis.
std::vector<std::complex<double>> sensor_frf(const Model& model, int vertical,
                                             std::span<const double> frequency_hz);

}  // namespace damprig::gear
