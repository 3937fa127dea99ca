#include "damprig/gear/gear_geometry.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::gear {
namespace {

// Solves inv(a) = v for a by Newton's method; inv is monotone on (0, pi/2).
double inverse_involute(double v) {
  double a = std::cbrt(3.0 * v);
  for (int i = 0; i < 50; ++i) {
    const double t = std::tan(a);
    const double f = t - a - v;
    a -= f / (t * t);
    if (std::abs(f) < 1e-15) break;
  }
  return a;
}

// One gear's tooth seen as a cantilever along its centre line.
struct Tooth {
  int z;
  double rb, rf, ra, r_bore;
  double beta_b;  // half tooth angle at the base circle: (pi/2 + 2 x tan a)/z + inv a
};

// Half angle of the tooth at radius r >= rb on the involute.
double half_angle(const Tooth& t, double r) {
  const double ar = std::acos(std::min(1.0, t.rb / r));
  return t.beta_b - involute(ar);
}

// Bending + shear + axial compliance of one tooth for a contact at radius rc (m/N), and
// the fillet-foundation compliance. The tooth runs from the root circle to the contact
// point; below the base circle (root inside it) the flank is straight at the base-circle
// half thickness.
std::pair<double, double> tooth_compliance(const Tooth& t, double rc, double E, double nu,
                                           double b) {
  const double G = E / (2.0 * (1.0 + nu));
  const double ac = std::acos(t.rb / rc);
  const double beta_c = half_angle(t, rc);
  const double alpha1 = std::tan(ac) - t.beta_b;  // force angle to the centre-line normal
  const double xc = rc * std::cos(beta_c);
  const double hc = rc * std::sin(beta_c);
  const double ca = std::cos(alpha1), sa = std::sin(alpha1);

  // Integrand per unit force squared at a section of half thickness h, centre-line x.
  auto integrand = [&](double x, double h) {
    const double arm = ca * (xc - x) - sa * hc;
    const double inertia = (2.0 / 3.0) * h * h * h * b;
    const double area = 2.0 * h * b;
    return arm * arm / (E * inertia) + 1.2 * ca * ca / (G * area) + sa * sa / (E * area);
  };

  double compliance = 0.0;
  double x_root = 0.0, h_root = 0.0;
  const double r_lo = std::max(t.rf, t.rb);
  if (t.rf < t.rb) {
    // Straight flank between root and base circle, constant half thickness.
    const double hb = t.rb * std::sin(t.beta_b);
    x_root = std::sqrt(std::max(t.rf * t.rf - hb * hb, 0.0));
    h_root = hb;
    const double xb = t.rb * std::cos(t.beta_b);
    // Integrand is a quadratic in x divided by a constant: Simpson is exact.
    const double xm = 0.5 * (x_root + xb);
    compliance +=
        (xb - x_root) / 6.0 * (integrand(x_root, hb) + 4.0 * integrand(xm, hb) + integrand(xb, hb));
  } else {
    const double br = half_angle(t, t.rf);
    x_root = t.rf * std::cos(br);
    h_root = t.rf * std::sin(br);
  }
  // Involute part from r_lo to rc: trapezoid in x on a grid uniform in the roll angle,
  // which clusters points near the base circle where dx/dr varies fastest.
  constexpr int kN = 400;
  const double t_lo = std::sqrt(std::max(r_lo * r_lo / (t.rb * t.rb) - 1.0, 0.0));
  const double t_hi = std::tan(ac);
  double x_prev = 0, g_prev = 0;
  for (int i = 0; i <= kN; ++i) {
    const double roll = t_lo + (t_hi - t_lo) * i / kN;
    const double r = t.rb * std::sqrt(1.0 + roll * roll);
    const double beta = half_angle(t, r);
    const double x = r * std::cos(beta), h = r * std::sin(beta);
    const double gval = integrand(x, h);
    if (i > 0) compliance += 0.5 * (gval + g_prev) * (x - x_prev);
    x_prev = x;
    g_prev = gval;
  }

  // Sainsot et al. (2004) fillet foundation, coefficients of their Table 1 for
  // L*, M*, P*, Q* as functions of h_f = r_f / r_int and theta_f.
  static constexpr std::array<std::array<double, 6>, 4> kCoef{{
      {-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045},
      {60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086},
      {-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236},
      {-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904},
  }};
  const double theta_f = std::asin(std::min(1.0, h_root / t.rf));
  const double hf = t.rf / t.r_bore;
  std::array<double, 4> X{};
  for (int i = 0; i < 4; ++i) {
    const auto& c = kCoef[static_cast<std::size_t>(i)];
    X[static_cast<std::size_t>(i)] = c[0] / (theta_f * theta_f) + c[1] * hf * hf +
                                     c[2] * hf / theta_f + c[3] / theta_f + c[4] * hf + c[5];
  }
  const double uf = xc - hc * std::tan(alpha1) - x_root;
  const double sf = 2.0 * h_root;
  const double ta = std::tan(alpha1);
  const double foundation =
      ca * ca / (E * b) *
      (X[0] * (uf / sf) * (uf / sf) + X[1] * (uf / sf) + X[2] * (1.0 + X[3] * ta * ta));
  return {compliance, foundation};
}

Tooth make_tooth(const GearPairGeometry& g, int which) {
  const auto& in = g.in;
  const double x = which == 1 ? in.x1 : in.x2;
  const int z = which == 1 ? in.z1 : in.z2;
  Tooth t;
  t.z = z;
  t.rb = which == 1 ? g.rb1 : g.rb2;
  t.rf = which == 1 ? g.rf1 : g.rf2;
  t.ra = which == 1 ? g.ra1 : g.ra2;
  t.r_bore = which == 1 ? in.bore_radius1_m : in.bore_radius2_m;
  t.beta_b =
      (kPi / 2.0 + 2.0 * x * std::tan(in.pressure_angle_rad)) / z + involute(in.pressure_angle_rad);
  return t;
}

}  // namespace

double involute(double a) { return std::tan(a) - a; }

GearPairGeometry make_pair_geometry(const GearPairInput& in) {
  GearPairGeometry g;
  g.in = in;
  const double m = in.module_m, a = in.pressure_angle_rad;
  g.r1 = 0.5 * m * in.z1;
  g.r2 = 0.5 * m * in.z2;
  g.rb1 = g.r1 * std::cos(a);
  g.rb2 = g.r2 * std::cos(a);
  g.ra1 = g.r1 + m * (in.addendum_coefficient + in.x1);
  g.ra2 = g.r2 + m * (in.addendum_coefficient + in.x2);
  g.rf1 = g.r1 - m * (in.dedendum_coefficient - in.x1);
  g.rf2 = g.r2 - m * (in.dedendum_coefficient - in.x2);
  // Working pressure angle of a shifted pair meshing without backlash.
  const double inv_w = involute(a) + 2.0 * std::tan(a) * (in.x1 + in.x2) / (in.z1 + in.z2);
  g.working_pressure_angle_rad = inverse_involute(inv_w);
  g.center_distance_m = (g.r1 + g.r2) * std::cos(a) / std::cos(g.working_pressure_angle_rad);
  g.base_pitch_m = kPi * m * std::cos(a);
  const double loa = g.center_distance_m * std::sin(g.working_pressure_angle_rad);
  g.path_end_m = std::sqrt(g.ra1 * g.ra1 - g.rb1 * g.rb1);
  g.path_start_m = loa - std::sqrt(g.ra2 * g.ra2 - g.rb2 * g.rb2);
  g.contact_ratio = (g.path_end_m - g.path_start_m) / g.base_pitch_m;
  if (g.path_start_m <= 0.0) {
    throw ConfigError(fmt::format(
        "scene.pinion.teeth = {} with scene.gear.teeth = {}: the gear tip reaches below the "
        "pinion base circle (interference); use more pinion teeth or a positive "
        "scene.pinion.profile_shift",
        in.z1, in.z2));
  }
  if (!(g.contact_ratio > 1.0 && g.contact_ratio < 3.0)) {
    throw ConfigError(fmt::format(
        "scene.mesh: contact ratio eps_alpha = {:.4f} from the tooth geometry: must be in (1, 3)",
        g.contact_ratio));
  }
  for (int which : {1, 2}) {
    const Tooth t = make_tooth(g, which);
    if (half_angle(t, t.ra) <= 0.0) {
      throw ConfigError(
          fmt::format("scene.{}.profile_shift: the tooth comes to a point below "
                      "its tip circle; reduce the shift or the addendum",
                      which == 1 ? "pinion" : "gear"));
    }
    if (t.r_bore >= t.rf) {
      throw ConfigError(
          fmt::format("scene.{}.bore_radius_mm = {:.3f}: must be < root radius "
                      "{:.3f} mm",
                      which == 1 ? "pinion" : "gear", t.r_bore * 1e3, t.rf * 1e3));
    }
  }
  return g;
}

double iso6336_single_stiffness(const GearPairGeometry& g) {
  const auto& in = g.in;
  const double z1 = in.z1, z2 = in.z2, x1 = in.x1, x2 = in.x2;
  const double q = 0.04723 + 0.15551 / z1 + 0.25791 / z2 - 0.00635 * x1 - 0.11654 * x1 / z1 -
                   0.00193 * x2 - 0.24188 * x2 / z2 + 0.00529 * x1 * x1 + 0.00182 * x2 * x2;
  const double c_th = 1.0 / q;  // N/(mm um)
  const double alpha_deg = in.pressure_angle_rad * 180.0 / kPi;
  const double c_b =
      (1.0 + 0.5 * (1.2 - in.dedendum_coefficient)) * (1.0 - 0.02 * (20.0 - alpha_deg));
  const double c_prime = c_th * 0.8 * 1.0 * c_b * (in.youngs_modulus_pa / 206e9);
  // N/(mm um) times b in mm is N/um.
  return c_prime * (in.face_width_m * 1e3) * 1e6;
}

double iso6336_mean_stiffness(const GearPairGeometry& g) {
  double c = iso6336_single_stiffness(g) * (0.75 * g.contact_ratio + 0.25);
  if (g.contact_ratio < 1.2) c *= 0.9;
  return c;
}

PairCompliance pair_compliance(const GearPairGeometry& g, double rho1) {
  const auto& in = g.in;
  const double E = in.youngs_modulus_pa, nu = in.poisson_ratio, b = in.face_width_m;
  PairCompliance c;
  c.hertz = 4.0 * (1.0 - nu * nu) / (kPi * E * b);
  const double loa = g.center_distance_m * std::sin(g.working_pressure_angle_rad);
  const double rho2 = loa - rho1;
  const double rc1 = std::sqrt(g.rb1 * g.rb1 + rho1 * rho1);
  const double rc2 = std::sqrt(g.rb2 * g.rb2 + rho2 * rho2);
  auto [t1, f1] = tooth_compliance(make_tooth(g, 1), rc1, E, nu, b);
  auto [t2, f2] = tooth_compliance(make_tooth(g, 2), rc2, E, nu, b);
  c.pinion_tooth = t1;
  c.gear_tooth = t2;
  c.pinion_foundation = f1;
  c.gear_foundation = f2;
  return c;
}

}  // namespace damprig::gear
