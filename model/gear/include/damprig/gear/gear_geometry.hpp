#pragma once
// Involute spur-pair geometry (ISO 21771 notation) and the two tooth-stiffness estimates
// used by the gear model: ISO 6336-1 method B (c', c_gamma_alpha) as a check, and the
// potential-energy method (Yang & Lin 1987; Tian 2004) with the fillet-foundation term of
// Sainsot, Velex & Duverger (2004), extended to a root circle inside the base circle by a
// straight tooth flank of constant thickness between the two (Liang, Zuo & Pandey 2014).
#include <string>

namespace damprig::gear {

/// Inputs of the pair geometry, SI.
struct GearPairInput {
  int z1 = 31;  ///< pinion teeth
  int z2 = 37;  ///< gear teeth
  double module_m = 0.005;
  double pressure_angle_rad = 0.3490658503988659;
  double x1 = 0.0;  ///< profile shift coefficients
  double x2 = 0.0;
  double addendum_coefficient = 1.0;
  double dedendum_coefficient = 1.25;
  double face_width_m = 0.030;  ///< common (contact) face width
  double bore_radius1_m = 0.0125;
  double bore_radius2_m = 0.0125;
  double youngs_modulus_pa = 206e9;
  double poisson_ratio = 0.3;
};

/// Derived geometry of a pair on its working centre distance (no geometric backlash).
struct GearPairGeometry {
  GearPairInput in;
  double r1 = 0, r2 = 0;    ///< pitch radii, m
  double rb1 = 0, rb2 = 0;  ///< base radii, m
  double ra1 = 0, ra2 = 0;  ///< tip radii, m
  double rf1 = 0, rf2 = 0;  ///< root radii, m
  double working_pressure_angle_rad = 0;
  double center_distance_m = 0;  ///< working centre distance a_w
  double base_pitch_m = 0;       ///< p_b = pi m cos(alpha)
  double path_start_m = 0;       ///< roll distance on the pinion where contact starts
  double path_end_m = 0;         ///< ... and ends (pinion tip)
  double contact_ratio = 0;      ///< eps_alpha = (path_end - path_start) / p_b
};

/// Computes the pair geometry. Throws ConfigError (key paths under `scene.`) when the pair
/// interferes (contact would start below the pinion base circle), when a tooth comes to a
/// point, or when eps_alpha is outside (1, 3).
GearPairGeometry make_pair_geometry(const GearPairInput& in);

/// ISO 6336-1 method B single-pair stiffness c' * b in N/m (solid discs, C_M = 0.8,
/// C_R = 1, C_B from the dedendum, scaled by E / 206 GPa):
///   q' = 0.04723 + 0.15551/z1 + 0.25791/z2 - 0.00635 x1 - 0.11654 x1/z1 - 0.00193 x2
///        - 0.24188 x2/z2 + 0.00529 x1^2 + 0.00182 x2^2  [mm um / N],  c'_th = 1/q'.
double iso6336_single_stiffness(const GearPairGeometry& g);
/// ISO 6336-1 mean mesh stiffness c_gamma_alpha * b = c' b (0.75 eps_alpha + 0.25), N/m
/// (x 0.9 when eps_alpha < 1.2).
double iso6336_mean_stiffness(const GearPairGeometry& g);

/// Compliances of one tooth pair in contact, m/N, for the contact point at roll distance
/// `rho1` (m) on the pinion: 1/k = 1/k_h + sum_i (1/k_b + 1/k_s + 1/k_a + 1/k_f)_i.
struct PairCompliance {
  double hertz = 0;         ///< 1/k_h = 4 (1 - nu^2) / (pi E b)
  double pinion_tooth = 0;  ///< bending + shear + axial of the pinion tooth
  double gear_tooth = 0;
  double pinion_foundation = 0;  ///< Sainsot fillet-foundation term
  double gear_foundation = 0;
  double total() const {
    return hertz + pinion_tooth + gear_tooth + pinion_foundation + gear_foundation;
  }
};
/// Potential-energy compliance of one pair. Precondition: path_start <= rho1 <= path_end.
PairCompliance pair_compliance(const GearPairGeometry& g, double rho1);

/// inv(a) = tan(a) - a.
double involute(double a);

}  // namespace damprig::gear
