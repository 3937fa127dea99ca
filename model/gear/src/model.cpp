#include "damprig/gear/model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <Eigen/Dense>

#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::gear {
namespace {
constexpr double kRpmToRadS = 2.0 * kPi / 60.0;
// Linear stability limits on the imaginary axis: RK4 |omega dt| < 2 sqrt(2) = 2.828 with no
// damping; the small margin covers the mesh and bearing damping. Verlet (central difference)
// is stable for omega dt < 2.
constexpr double kRk4Limit = 2.785;
constexpr double kVerletLimit = 2.0;

[[noreturn]] void fail(const std::string& key, const std::string& msg) {
  throw ConfigError(fmt::format("scene.{}: {}", key, msg));
}

// Solid disc to the pitch circle minus the bore and the cavities of this body.
void body_properties(const SceneSpec& s, const GearSpec& g, double pitch_radius,
                     const std::string& body, double& mass, double& inertia) {
  const double rho = s.material.density_kg_per_m3;
  const double r = pitch_radius, rb = g.bore_radius_m, b = g.face_width_m;
  mass = rho * kPi * (r * r - rb * rb) * b;
  inertia = 0.5 * rho * kPi * (r * r * r * r - rb * rb * rb * rb) * b;
  for (const auto& c : s.damper.cavities) {
    if (c.body != body) continue;
    const double mh = rho * kPi * c.hole_radius_m * c.hole_radius_m * c.hole_depth_m;
    mass -= c.count * mh;
    inertia -= c.count * mh *
               (c.pitch_radius_m * c.pitch_radius_m + 0.5 * c.hole_radius_m * c.hole_radius_m);
  }
}

// One shaft's support compiled from its gear's keys: the bearings in series with the shaft's
// bending, and where the seat is.
void compile_supports(const SceneSpec& s, const GearPairGeometry& g, Model& m) {
  for (int i = 0; i < 2; ++i) {
    const GearSpec& gs = i == 0 ? s.pinion : s.gear;
    ShaftSupport& b = m.support[static_cast<std::size_t>(i)];
    b.damping = gs.bearing_damping_n_s_per_m;
    b.seat_x = i == 0 ? 0.0 : g.center_distance_m;
    b.seat_y = 0.0;
    // Lever rule: a load at a from bearing A and b from bearing B puts b/L of it on A.
    double wa = 0.5, wb = 0.5;
    if (gs.shaft_diameter_m > 0.0) {
      const double L = gs.bearing_span_m, a = gs.gear_offset_m, bb = L - a;
      const double I = kPi * std::pow(gs.shaft_diameter_m, 4) / 64.0;
      b.shaft_compliance = a * a * bb * bb / (3.0 * s.material.youngs_modulus_pa * I * L);
      wa = bb / L;
      wb = a / L;
    }
    if (gs.bearing.law == "ball") {
      const auto& bl = gs.bearing;
      b.ball = true;
      b.balls = bl.balls;
      b.ball_step_cos = std::cos(2.0 * kPi / bl.balls);
      b.ball_step_sin = std::sin(2.0 * kPi / bl.balls);
      b.clearance = bl.radial_clearance_m;
      b.cage_ratio = 0.5 * (1.0 - bl.ball_diameter_m / bl.pitch_diameter_m);
      // Two equal bearings at the lever weights wa, wb, seen at the gear plane: with
      // F = K d^1.5 each, d_gear = wa d_A + wb d_B gives K_eq = K / (wa^5/3 + wb^5/3)^1.5
      // (exact without clearance; the clearance carries over unchanged).
      b.hertz_k = bl.contact_stiffness_n_per_m1p5 /
                  std::pow(std::pow(wa, 5.0 / 3.0) + std::pow(wb, 5.0 / 3.0), 1.5);
      if (b.shaft_compliance > 0.0) {
        b.journal = true;
        b.k_shaft = 1.0 / b.shaft_compliance;
        // Half the shaft between the bearings moves with them; the gear's mass key carries
        // the rest.
        b.journal_mass_kg = 0.5 * s.material.density_kg_per_m3 * kPi * 0.25 *
                            gs.shaft_diameter_m * gs.shaft_diameter_m * gs.bearing_span_m;
      }
    } else {
      b.bearing_compliance = 1.0 / gs.bearing_stiffness_n_per_m;
      b.k_linear = 1.0 / (b.bearing_compliance + b.shaft_compliance);
    }
  }
}

// Relative displacement across shaft i's bearing (inner minus seat) and across its shaft
// (centre minus journal) as linear maps of q.
struct SupportMap {
  Eigen::Matrix<double, 2, kNumDof> bearing = Eigen::Matrix<double, 2, kNumDof>::Zero();
  Eigen::Matrix<double, 2, kNumDof> shaft = Eigen::Matrix<double, 2, kNumDof>::Zero();
};

SupportMap support_map(const Model& m, int i) {
  SupportMap s;
  const auto& b = m.support[static_cast<std::size_t>(i)];
  const int cx = i == 0 ? kX1 : kX2;
  const int jx = b.journal ? (i == 0 ? kXj1 : kXj2) : cx;
  s.bearing(0, jx) = 1.0;
  s.bearing(1, jx + 1) = 1.0;
  if (m.structure == Structure::kHousings) {
    const int h = i == 0 ? kXh1 : kXh2;
    s.bearing(0, h) = -1.0;
    s.bearing(1, h + 1) = -1.0;
  } else {
    const double rx = b.seat_x - m.box_cx, ry = b.seat_y - m.box_cy;
    s.bearing(0, kXb) = -1.0;
    s.bearing(0, kPhib) = ry;
    s.bearing(1, kYb) = -1.0;
    s.bearing(1, kPhib) = -rx;
  }
  if (b.journal) {
    s.shaft(0, cx) = 1.0;
    s.shaft(0, jx) = -1.0;
    s.shaft(1, cx + 1) = 1.0;
    s.shaft(1, jx + 1) = -1.0;
  }
  return s;
}

}  // namespace

SpeedProfile::SpeedProfile(std::vector<double> times_s, std::vector<double> omegas)
    : t_(std::move(times_s)), w_(std::move(omegas)) {
  DAMPRIG_CHECK(!t_.empty() && t_.size() == w_.size(), "profile arrays of equal length");
  phi_.assign(t_.size(), 0.0);
  for (std::size_t i = 1; i < t_.size(); ++i) {
    phi_[i] = phi_[i - 1] + 0.5 * (w_[i] + w_[i - 1]) * (t_[i] - t_[i - 1]);
  }
}

int SpeedProfile::segment(double t) const noexcept {
  int i = 0;
  const int n = static_cast<int>(t_.size());
  while (i + 1 < n && t >= t_[static_cast<std::size_t>(i + 1)]) ++i;
  return i;
}

double SpeedProfile::omega(double t) const noexcept {
  const int i = segment(t);
  const auto u = static_cast<std::size_t>(i);
  if (u + 1 >= t_.size() || t < t_[0]) return w_[u];
  const double s = (t - t_[u]) / (t_[u + 1] - t_[u]);
  return w_[u] + s * (w_[u + 1] - w_[u]);
}

double SpeedProfile::alpha(double t) const noexcept {
  const auto u = static_cast<std::size_t>(segment(t));
  if (u + 1 >= t_.size() || t < t_[0]) return 0.0;
  return (w_[u + 1] - w_[u]) / (t_[u + 1] - t_[u]);
}

double SpeedProfile::angle(double t) const noexcept {
  const auto u = static_cast<std::size_t>(segment(t));
  const double dt = t - t_[u];
  return phi_[u] + w_[u] * dt + 0.5 * alpha(t) * dt * dt;
}

double SpeedProfile::max_omega() const noexcept { return *std::max_element(w_.begin(), w_.end()); }

double Model::load_torque_at(double t) const noexcept {
  if (load_power <= 0.0) return load_torque;
  // Below 10 % of the top output speed the brake is held at the torque it has there, so a
  // power load starting from rest stays finite.
  const double ratio = rb1 / rb2;
  const double w_floor = 0.1 * profile.max_omega() * ratio;
  const double w_out = std::max(profile.omega(t) * ratio, w_floor);
  return w_out > 0.0 ? load_power / w_out : 0.0;
}

double Model::mesh_frequency_hz(double t) const noexcept {
  return z1 * profile.omega(t) / (2.0 * kPi);
}

Model compile(const SceneSpec& s) {
  Model m;
  m.spec = s;

  // Geometry: contact over the narrower face.
  GearPairInput gi;
  gi.z1 = s.pinion.teeth;
  gi.z2 = s.gear.teeth;
  gi.module_m = s.mesh.module_m;
  gi.pressure_angle_rad = s.mesh.pressure_angle_rad;
  gi.x1 = s.pinion.profile_shift;
  gi.x2 = s.gear.profile_shift;
  gi.addendum_coefficient = s.mesh.addendum_coefficient;
  gi.dedendum_coefficient = s.mesh.dedendum_coefficient;
  gi.face_width_m = std::min(s.pinion.face_width_m, s.gear.face_width_m);
  gi.bore_radius1_m = s.pinion.bore_radius_m;
  gi.bore_radius2_m = s.gear.bore_radius_m;
  gi.youngs_modulus_pa = s.material.youngs_modulus_pa;
  gi.poisson_ratio = s.material.poisson_ratio;
  m.geometry = make_pair_geometry(gi);
  const auto& g = m.geometry;
  m.rb1 = g.rb1;
  m.rb2 = g.rb2;
  m.nx = std::sin(g.working_pressure_angle_rad);
  m.ny = std::cos(g.working_pressure_angle_rad);
  if (s.drive.pinion_rotation == "clockwise") m.ny = -m.ny;
  m.z1 = s.pinion.teeth;
  m.tooth_mu = s.mesh.tooth_friction;
  m.tooth_slip_v0 = s.mesh.tooth_friction_slip_m_per_s;
  m.path_start = g.path_start_m;
  m.path_end = g.path_end_m;
  m.base_pitch = g.base_pitch_m;
  m.action_line = g.center_distance_m * std::sin(g.working_pressure_angle_rad);
  m.tx = std::abs(m.ny);
  m.ty = m.ny >= 0.0 ? -m.nx : m.nx;
  if (m.tooth_mu > 0.0) {
    const std::string& sm = s.mesh.stiffness_model;
    m.pairs_follow_segments =
        sm == "potential_energy" || sm == "iso_rectangular" ||
        (sm == "rectangular" && (s.mesh.double_pair_fraction == 0.0 ||
                                 std::abs(s.mesh.double_pair_fraction -
                                          (g.contact_ratio - 1.0)) < 1e-9));
    constexpr int kShareSamples = 65;
    m.pair_share_table.assign(kShareSamples, 1.0);
    if (s.mesh.stiffness_model == "potential_energy") {
      for (int i = 0; i < kShareSamples; ++i) {
        const double rho1 =
            g.path_start_m + (g.path_end_m - g.path_start_m) * i / (kShareSamples - 1.0);
        m.pair_share_table[static_cast<std::size_t>(i)] = 1.0 / pair_compliance(g, rho1).total();
      }
    }
  }

  // Mesh stiffness.
  const std::string& sm = s.mesh.stiffness_model;
  m.k_iso_mean = iso6336_mean_stiffness(g);
  if (sm == "potential_energy") {
    const double pb = g.base_pitch_m, start = g.path_start_m, end = g.path_end_m;
    m.stiffness = MeshStiffness::from_pair(
        g.contact_ratio,
        [&](double sp) {
          const double rho1 = std::clamp(start + sp * pb, start, end);
          return 1.0 / pair_compliance(g, rho1).total();
        },
        s.mesh.table_points);
    const double ratio = m.stiffness.mean() / m.k_iso_mean;
    log(LogLevel::kInfo, fmt::format("mesh stiffness: potential-energy mean {:.4g} N/m, ISO 6336 "
                                     "c_gamma_alpha b {:.4g} N/m (ratio {:.3f})",
                                     m.stiffness.mean(), m.k_iso_mean, ratio));
  } else if (sm == "iso_rectangular") {
    const double ks = iso6336_single_stiffness(g), km = m.k_iso_mean;
    const double d = g.contact_ratio - 1.0;
    if (d <= 0.0 || d >= 1.0) {
      fail("mesh.stiffness_model", fmt::format("iso_rectangular needs 1 < eps_alpha < 2, "
                                               "geometry gives {:.4f}",
                                               g.contact_ratio));
    }
    m.stiffness = MeshStiffness::rectangular(ks, ks + (km - ks) / d, d);
  } else if (sm == "rectangular") {
    double d = s.mesh.double_pair_fraction;
    if (d == 0.0) d = g.contact_ratio - 1.0;
    if (!(d > 0.0 && d < 1.0)) {
      fail("mesh.double_pair_fraction", fmt::format("= {:.4f}: must be in (0, 1)", d));
    }
    m.stiffness = MeshStiffness::rectangular(s.mesh.single_pair_stiffness_n_per_m,
                                             s.mesh.double_pair_stiffness_n_per_m, d);
  } else if (sm == "sinusoidal") {
    m.stiffness =
        MeshStiffness::sinusoidal(s.mesh.mean_stiffness_n_per_m, s.mesh.stiffness_variation);
  } else {
    m.stiffness = MeshStiffness::constant(s.mesh.mean_stiffness_n_per_m);
  }
  const double k_mean = m.stiffness.mean();

  // Bodies, with the equivalent-mass damper locked rigidly into its cavities.
  double mp = s.pinion.mass_kg, Jp = s.pinion.inertia_kg_m2;
  double mg = s.gear.mass_kg, Jg = s.gear.inertia_kg_m2;
  {
    double md, Jd;
    body_properties(s, s.pinion, g.r1, "pinion", md, Jd);
    if (mp == 0.0) mp = md;
    if (Jp == 0.0) Jp = Jd;
    body_properties(s, s.gear, g.r2, "gear", md, Jd);
    if (mg == 0.0) mg = md;
    if (Jg == 0.0) Jg = Jd;
  }
  for (std::size_t i = 0; i < s.damper.cavities.size(); ++i) {
    const auto& c = s.damper.cavities[i];
    const std::string key = fmt::format("damper.cavities[{}]", i);
    const GearSpec& body = c.body == "pinion" ? s.pinion : s.gear;
    const double r_body = c.body == "pinion" ? g.rf1 : g.rf2;
    if (c.pitch_radius_m - c.hole_radius_m <= body.bore_radius_m ||
        c.pitch_radius_m + c.hole_radius_m >= r_body) {
      fail(key + ".pitch_radius_mm",
           fmt::format("= {:.2f} with hole_radius_mm = {:.2f}: the hole must lie between the "
                       "bore ({:.2f} mm) and the root circle ({:.2f} mm)",
                       c.pitch_radius_m * 1e3, c.hole_radius_m * 1e3, body.bore_radius_m * 1e3,
                       r_body * 1e3));
    }
    if (c.count * 2.0 * c.hole_radius_m >= 2.0 * kPi * c.pitch_radius_m) {
      fail(key + ".count", fmt::format("= {}: the holes overlap on their pitch circle", c.count));
    }
    if (c.hole_depth_m > body.face_width_m * (1.0 + 1e-12)) {
      fail(key + ".hole_depth_mm", fmt::format("= {:.2f}: must be <= the face width {:.2f} mm",
                                               c.hole_depth_m * 1e3, body.face_width_m * 1e3));
    }
    if (!s.damper.fills(c.body)) continue;  // the control sits where the beads would
    if (s.damper.kind == "equivalent_mass") {
      if (c.count < 2) {
        fail(key + ".count",
             "= 1: a single locked cavity unbalances the gear, which the "
             "equivalent-mass option does not model; must be >= 2");
      }
      const double v_hole = kPi * c.hole_radius_m * c.hole_radius_m * c.hole_depth_m;
      const double mb = s.damper.fill_ratio * v_hole * s.damper.bead_density_kg_per_m3;
      AddedMass& add = c.body == "pinion" ? m.added_pinion : m.added_gear;
      add.mass_kg += c.count * mb;
      add.inertia_kg_m2 +=
          c.count * mb *
          (c.pitch_radius_m * c.pitch_radius_m + 0.5 * c.hole_radius_m * c.hole_radius_m);
    }
    if (s.damper.kind == "bolted_mass") {
      // The seed's control: the beads' mass as two semi-annular pieces bolted to the gear's
      // faces, holes empty. The ring's radii are not published; it spans the cavities' band
      // unless the scene gives them. A full annulus: balanced, J = m (ri^2 + ro^2) / 2.
      const double v_hole = kPi * c.hole_radius_m * c.hole_radius_m * c.hole_depth_m;
      const double mr = c.count * s.damper.fill_ratio * v_hole * s.damper.bead_density_kg_per_m3;
      const double ri = s.damper.ring_inner_radius_m > 0 ? s.damper.ring_inner_radius_m
                                                         : c.pitch_radius_m - c.hole_radius_m;
      const double ro = s.damper.ring_outer_radius_m > 0 ? s.damper.ring_outer_radius_m
                                                         : c.pitch_radius_m + c.hole_radius_m;
      if (!(ro > ri)) {
        fail("damper.ring_outer_radius_mm", fmt::format("= {:.2f}: must be > the inner radius "
                                                        "{:.2f} mm",
                                                        ro * 1e3, ri * 1e3));
      }
      AddedMass& add = c.body == "pinion" ? m.added_pinion : m.added_gear;
      add.mass_kg += mr;
      add.inertia_kg_m2 += 0.5 * mr * (ri * ri + ro * ro);
    }
  }
  if (s.damper.kind == "particles") {
    if (!s.damper.bed_compiled) {
      fail("damper.kind",
           "= \"particles\": a particle scene runs through the coupled scene (SceneModel), "
           "which compiles its beads; compiled alone its gear would run without them");
    }
    AddedMass& add = s.damper.body == "pinion" ? m.added_pinion : m.added_gear;
    add.mass_kg += s.damper.carried_mass_kg;
    add.inertia_kg_m2 += s.damper.carried_inertia_kg_m2;
    if (s.damper.body == "both") {
      m.added_pinion.mass_kg += s.damper.carried_pinion_mass_kg;
      m.added_pinion.inertia_kg_m2 += s.damper.carried_pinion_inertia_kg_m2;
    }
  }
  if (s.damper.kind == "equivalent_mass" || s.damper.kind == "bolted_mass") {
    const bool any = std::any_of(s.damper.cavities.begin(), s.damper.cavities.end(),
                                 [&](const CavitySetSpec& c) { return s.damper.fills(c.body); });
    if (!any) {
      fail("damper.cavities",
           fmt::format("kind = \"{}\" needs at least one [[damper.cavities]] set on damper.body "
                       "= \"{}\"",
                       s.damper.kind, s.damper.body));
    }
  }
  mp += m.added_pinion.mass_kg;
  mg += m.added_gear.mass_kg;
  Jp += m.added_pinion.inertia_kg_m2;
  Jg += m.added_gear.inertia_kg_m2;
  if (mp <= 0 || Jp <= 0) fail("pinion", "the holes remove more than the body: mass <= 0");
  if (mg <= 0 || Jg <= 0) fail("gear", "the holes remove more than the body: mass <= 0");
  m.structure = s.gearbox.enabled ? Structure::kGearbox : Structure::kHousings;
  m.gravity = s.gravity ? kStandardGravity : 0.0;
  compile_supports(s, g, m);
  const double mh = s.housing.mass_kg, mb = s.gearbox.mass_kg;
  m.mass = {Jp, Jg, mp, mp, mg, mg, mh, mh, mh, mh,
            m.support[0].journal_mass_kg, m.support[0].journal_mass_kg,
            m.support[1].journal_mass_kg, m.support[1].journal_mass_kg,
            mb, mb, s.gearbox.inertia_kg_m2};
  const bool box = m.structure == Structure::kGearbox;
  for (int i = 0; i < kNumDof; ++i) {
    bool on = i <= kTheta2 || (s.lateral && i <= kY2);
    if (s.lateral && i >= kXh1 && i <= kYh2) on = !box;
    if (s.lateral && (i == kXj1 || i == kYj1)) on = m.support[0].journal;
    if (s.lateral && (i == kXj2 || i == kYj2)) on = m.support[1].journal;
    if (s.lateral && i >= kXb) on = box && (i != kPhib || s.gearbox.rocking);
    m.active[static_cast<std::size_t>(i)] = on;
  }
  for (int i = 0; i < kNumDof; ++i) {
    const auto u = static_cast<std::size_t>(i);
    m.inv_mass[u] = m.active[u] ? 1.0 / m.mass[u] : 0.0;
  }
  m.effective_mass = Jp * Jg / (Jp * g.rb2 * g.rb2 + Jg * g.rb1 * g.rb1);
  m.mesh_damping = 2.0 * s.mesh.damping_ratio * std::sqrt(k_mean * m.effective_mass);
  m.half_backlash = 0.5 * s.mesh.backlash_m;
  m.k_mount = s.housing.mount_stiffness_n_per_m;
  m.c_mount = s.housing.mount_damping_n_s_per_m;
  m.box_cx = s.gearbox.centre_x_m;
  m.box_cy = s.gearbox.centre_y_m;
  m.k_iso_x = s.gearbox.isolator_stiffness_x_n_per_m;
  m.k_iso_y = s.gearbox.isolator_stiffness_y_n_per_m;
  m.k_iso_phi = s.gearbox.isolator_stiffness_rocking_n_m_per_rad;
  m.c_iso_x = s.gearbox.isolator_damping_x_n_s_per_m;
  m.c_iso_y = s.gearbox.isolator_damping_y_n_s_per_m;
  m.c_iso_phi = s.gearbox.isolator_damping_rocking_n_m_s_per_rad;
  m.drive = s.drive.kind == "speed" ? DriveKind::kSpeed : DriveKind::kTorque;
  m.k_coupling = s.drive.coupling_stiffness_n_m_per_rad;
  m.c_coupling = s.drive.coupling_damping_n_m_s_per_rad;
  m.phase_source = s.mesh.phase == "nominal" ? PhaseSource::kNominal : PhaseSource::kPinionAngle;

  // Operating point.
  const auto& op = s.operating;
  if (op.profile_rpm.size() != op.profile_time_s.size() || op.profile_rpm.empty()) {
    fail("operating.profile_time_s", fmt::format("has {} entries: must match profile_rpm ({})",
                                                 op.profile_time_s.size(), op.profile_rpm.size()));
  }
  if (op.profile_time_s.front() != 0.0) fail("operating.profile_time_s", "must start at 0");
  for (std::size_t i = 1; i < op.profile_time_s.size(); ++i) {
    if (!(op.profile_time_s[i] > op.profile_time_s[i - 1])) {
      fail(fmt::format("operating.profile_time_s[{}]", i), "must be strictly increasing");
    }
  }
  std::vector<double> w;
  for (double r : op.profile_rpm) w.push_back(r * kRpmToRadS);
  m.profile = SpeedProfile(op.profile_time_s, w);
  m.load_torque = op.load_torque_n_m;
  m.load_power = op.power_w;
  if (op.power_w > 0 && m.profile.max_omega() <= 0) {
    fail("operating.power_w", "a power load needs a non-zero speed in the profile");
  }

  // Transmission error.
  const auto& er = s.errors;
  if (er.te_amplitudes_m.size() > Model::kMaxHarmonics) {
    fail("errors.te_amplitudes_um", fmt::format("has {} harmonics: at most {}",
                                                er.te_amplitudes_m.size(), Model::kMaxHarmonics));
  }
  if (!er.te_phases_rad.empty() && er.te_phases_rad.size() != er.te_amplitudes_m.size()) {
    fail("errors.te_phases_deg", "must be empty or have one entry per amplitude");
  }
  m.te_count = static_cast<int>(er.te_amplitudes_m.size());
  for (int h = 0; h < m.te_count; ++h) {
    const auto u = static_cast<std::size_t>(h);
    m.te_amp[u] = er.te_amplitudes_m[u];
    m.te_phase[u] = er.te_phases_rad.empty() ? 0.0 : er.te_phases_rad[u];
    m.te_cos[u] = std::cos(m.te_phase[u]);
    m.te_sin[u] = std::sin(m.te_phase[u]);
  }
  m.ecc1 = er.pinion_eccentricity_m;
  m.ecc2 = er.gear_eccentricity_m;
  m.ecc_phase = er.eccentricity_phase_rad;

  // Stiffness about a configuration q at mesh stiffness k (contact closed), for the modes
  // and the statics: the linear springs, plus each ball bearing's tangent at q.
  const std::array<double, kNumDof> gvec = {g.rb1, -g.rb2, m.nx, m.ny, -m.nx, -m.ny, 0, 0, 0,
                                            0,     0,      0,    0,    0,     0,     0, 0};
  using Mat = Eigen::Matrix<double, kNumDof, kNumDof>;
  using Vec = Eigen::Matrix<double, kNumDof, 1>;
  const std::array<SupportMap, 2> maps = {support_map(m, 0), support_map(m, 1)};
  // Ball-bearing forces and tangents at q (cage at its t = 0 angle).
  auto ball_terms = [&](const Vec& q, Mat& K, Vec& f) {
    for (int i = 0; i < 2; ++i) {
      const auto& b = m.support[static_cast<std::size_t>(i)];
      if (!b.ball || !m.active[kX1]) continue;
      const auto& G = maps[static_cast<std::size_t>(i)].bearing;
      const Eigen::Vector2d d = G * q;
      double fx, fy, kt[3];
      ball_bearing_force(b, d(0), d(1), 0.0, fx, fy, kt);
      Eigen::Matrix2d Kb;
      Kb << kt[0], kt[1], kt[1], kt[2];
      K += G.transpose() * Kb * G;
      f += G.transpose() * Eigen::Vector2d(fx, fy);
    }
  };
  auto linear_matrix = [&](double k) {
    Mat K = Mat::Zero();
    for (int i = 0; i < kNumDof; ++i)
      for (int j = 0; j < kNumDof; ++j)
        K(i, j) = k * gvec[static_cast<std::size_t>(i)] * gvec[static_cast<std::size_t>(j)];
    if (m.active[kX1]) {
      for (int i = 0; i < 2; ++i) {
        const auto& b = m.support[static_cast<std::size_t>(i)];
        const auto& mp2 = maps[static_cast<std::size_t>(i)];
        if (!b.ball) K += b.k_linear * mp2.bearing.transpose() * mp2.bearing;
        if (b.journal) K += b.k_shaft * mp2.shaft.transpose() * mp2.shaft;
      }
      if (m.structure == Structure::kHousings) {
        for (int i : {kXh1, kYh1, kXh2, kYh2}) K(i, i) += m.k_mount;
      } else {
        K(kXb, kXb) += m.k_iso_x;
        K(kYb, kYb) += m.k_iso_y;
        K(kPhib, kPhib) += m.k_iso_phi;
      }
    }
    if (m.drive == DriveKind::kSpeed) K(kTheta1, kTheta1) += m.k_coupling;
    return K;
  };
  Vec q_static = Vec::Zero();
  auto stiffness_matrix = [&](double k) {
    Mat K = linear_matrix(k);
    Vec f = Vec::Zero();
    ball_terms(q_static, K, f);
    return K;
  };
  std::vector<int> act;
  for (int i = 0; i < kNumDof; ++i)
    if (m.active[static_cast<std::size_t>(i)]) act.push_back(i);
  const int na = static_cast<int>(act.size());
  auto modal = [&](double k) {
    const auto K = stiffness_matrix(k);
    Eigen::MatrixXd S(na, na);
    for (int i = 0; i < na; ++i)
      for (int j = 0; j < na; ++j)
        S(i, j) = K(act[static_cast<std::size_t>(i)], act[static_cast<std::size_t>(j)]) /
                  std::sqrt(m.mass[static_cast<std::size_t>(act[static_cast<std::size_t>(i)])] *
                            m.mass[static_cast<std::size_t>(act[static_cast<std::size_t>(j)])]);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S, Eigen::EigenvaluesOnly);
    return Eigen::VectorXd(es.eigenvalues());
  };
  // Static equilibrium at t = 0 under the initial load and gravity, mesh closed on the drive
  // side: Newton on the active DOFs (one step when every spring is linear).
  {
    const double T_load = m.load_torque_at(0.0);
    double e0 = m.ecc1 * std::sin(m.ecc_phase) + m.ecc2 * std::sin(m.ecc_phase);
    for (int h = 0; h < m.te_count; ++h)
      e0 +=
          m.te_amp[static_cast<std::size_t>(h)] * std::sin(m.te_phase[static_cast<std::size_t>(h)]);
    const double k0 = m.stiffness.eval(0, 0.5 * m.stiffness.segment_end(0)).k;
    const Mat K_lin = linear_matrix(k0);
    Vec F;
    for (int i = 0; i < kNumDof; ++i)
      F(i) = k0 * (m.half_backlash + e0) * gvec[static_cast<std::size_t>(i)];
    F(kTheta2) -= T_load;
    if (m.gravity != 0.0 && m.active[kX1]) {
      for (int d : kVerticalDofs)
        if (m.active[static_cast<std::size_t>(d)]) F(d) -= m.mass[static_cast<std::size_t>(d)] * m.gravity;
    }
    std::vector<int> solve_dofs;
    for (int i : act) {
      if (m.drive == DriveKind::kTorque && i == kTheta1) continue;  // rigid-body mode pinned
      solve_dofs.push_back(i);
    }
    const int ns = static_cast<int>(solve_dofs.size());
    const bool nonlinear = (m.support[0].ball || m.support[1].ball) && m.active[kX1];
    // Inside a clearance a ball bearing has no stiffness; a small spring (1e-4 of the lightest
    // linear support) keeps the Newton matrix regular until the balls take the load.
    double k_reg = 0.0;
    if (nonlinear) {
      k_reg = 1e-4 * std::min(m.k_iso_x > 0 ? m.k_iso_x : m.k_mount,
                              m.k_iso_y > 0 ? m.k_iso_y : m.k_mount);
    }
    double scale = 0.0;
    for (int i = 0; i < ns; ++i) scale = std::max(scale, std::abs(F(solve_dofs[static_cast<std::size_t>(i)])));
    bool converged = !nonlinear;
    for (int it = 0; it < 200; ++it) {
      Mat K = K_lin;
      Vec f = K_lin * q_static;
      ball_terms(q_static, K, f);
      Eigen::MatrixXd Ks(ns, ns);
      Eigen::VectorXd r(ns);
      for (int i = 0; i < ns; ++i) {
        const int a = solve_dofs[static_cast<std::size_t>(i)];
        r(i) = F(a) - f(a);
        for (int j = 0; j < ns; ++j) Ks(i, j) = K(a, solve_dofs[static_cast<std::size_t>(j)]);
        if (nonlinear) Ks(i, i) += k_reg;
      }
      ++m.static_iterations;
      if (nonlinear && r.cwiseAbs().maxCoeff() <= 1e-11 * std::max(scale, 1.0)) {
        converged = true;
        break;
      }
      const Eigen::VectorXd x = Ks.colPivHouseholderQr().solve(r);
      for (int i = 0; i < ns; ++i) q_static(solve_dofs[static_cast<std::size_t>(i)]) += x(i);
      if (!nonlinear) break;
    }
    if (!converged) {
      fail("pinion.bearing_law", "the static equilibrium with the ball bearings did not "
                                 "converge in 200 Newton steps");
    }
    for (int i = 0; i < kNumDof; ++i) m.q0[static_cast<std::size_t>(i)] = q_static(i);
    const double w0 = m.profile.omega(0.0);
    m.v0[kTheta1] = w0;
    m.v0[kTheta2] = w0 * g.rb1 / g.rb2;
    m.static_deflection = T_load / g.rb2 / k0;
  }
  {
    const Mat K = stiffness_matrix(k_mean);
    Mat C = Mat::Zero();
    for (int i = 0; i < kNumDof; ++i)
      for (int j = 0; j < kNumDof; ++j)
        C(i, j) = m.mesh_damping * gvec[static_cast<std::size_t>(i)] * gvec[static_cast<std::size_t>(j)];
    if (m.active[kX1]) {
      for (int i = 0; i < 2; ++i) {
        const auto& b = m.support[static_cast<std::size_t>(i)];
        C += b.damping * maps[static_cast<std::size_t>(i)].bearing.transpose() *
             maps[static_cast<std::size_t>(i)].bearing;
      }
      if (m.structure == Structure::kHousings) {
        for (int i : {kXh1, kYh1, kXh2, kYh2}) C(i, i) += m.c_mount;
      } else {
        C(kXb, kXb) += m.c_iso_x;
        C(kYb, kYb) += m.c_iso_y;
        C(kPhib, kPhib) += m.c_iso_phi;
      }
    }
    if (m.drive == DriveKind::kSpeed) C(kTheta1, kTheta1) += m.c_coupling;
    m.linear_stiffness.assign(K.data(), K.data() + kNumDof * kNumDof);  // symmetric: order moot
    m.linear_damping.assign(C.data(), C.data() + kNumDof * kNumDof);
  }
  {
    const Eigen::VectorXd ev = modal(k_mean);
    const double lmax = ev.maxCoeff();
    for (int i = 0; i < ev.size(); ++i) {
      if (ev(i) > 1e-9 * lmax) m.modes.frequencies_hz.push_back(std::sqrt(ev(i)) / (2.0 * kPi));
    }
    m.modes.max_frequency_hz = std::sqrt(modal(m.stiffness.max()).maxCoeff()) / (2.0 * kPi);
  }

  // Output grid, time step and the stability check.
  const auto& sen = s.sensor;
  const auto& num = s.numerics;
  m.output_rate_hz = sen.sample_rate_hz;
  if (sen.anti_alias_order % 2 != 0) {
    fail("sensor.anti_alias_order", fmt::format("= {}: must be even", sen.anti_alias_order));
  }
  if (sen.anti_alias_cutoff_hz >= 0.5 * sen.sample_rate_hz) {
    fail("sensor.anti_alias_cutoff_hz",
         fmt::format("= {}: must be < sample_rate_hz / 2 = {}", sen.anti_alias_cutoff_hz,
                     0.5 * sen.sample_rate_hz));
  }
  const double f_max = m.modes.max_frequency_hz;
  m.mesh_frequency_max_hz = m.z1 * m.profile.max_omega() / (2.0 * kPi);
  // The grid resolves the highest mode with 4 samples per period before the filter, so
  // nothing the model produces aliases inside the grid itself.
  m.grid_decimation = std::max(2, static_cast<int>(std::ceil(4.0 * f_max / m.output_rate_hz)));
  m.grid_rate_hz = m.output_rate_hz * m.grid_decimation;
  m.integrator = num.integrator == "rk4"      ? Integrator::kRk4
                 : num.integrator == "verlet" ? Integrator::kVerlet
                                              : Integrator::kDp45;
  const double f_step = std::max(num.steps_per_mesh_period * m.mesh_frequency_max_hz,
                                 num.steps_per_shortest_period * f_max);
  if (m.integrator == Integrator::kDp45) {
    m.substeps = 1;
    m.grid_per_step = 1;
  } else if (f_step >= m.grid_rate_hz) {
    m.substeps = static_cast<int>(std::ceil(f_step / m.grid_rate_hz - 1e-9));
    m.grid_per_step = 1;
  } else {
    m.substeps = 1;
    m.grid_per_step = std::max(1, static_cast<int>(std::floor(m.grid_rate_hz / f_step + 1e-9)));
  }
  m.dt = m.grid_per_step / (m.grid_rate_hz * m.substeps);
  m.stability_product = 2.0 * kPi * f_max * m.dt;
  m.rtol = num.relative_tolerance;
  m.atol = num.absolute_tolerance;
  m.max_energy_residual = num.max_energy_residual;
  m.max_deflection = num.max_deflection_m;
  if (m.integrator != Integrator::kDp45) {
    const double limit = m.integrator == Integrator::kRk4 ? kRk4Limit : kVerletLimit;
    if (m.stability_product > limit) {
      const std::string msg = fmt::format(
          "step {:.4g} s gives omega_max dt = {:.3f} for the highest mode at {:.0f} Hz: must be "
          "<= {:.3f} for {} (raise steps_per_shortest_period, or set allow_unstable_step)",
          m.dt, m.stability_product, f_max, limit, num.integrator);
      if (!num.allow_unstable_step) fail("numerics.steps_per_shortest_period", msg);
      log_warning("scene.numerics: " + msg);
    }
  }
  m.anti_alias =
      design_butterworth_lowpass(sen.anti_alias_order, sen.anti_alias_cutoff_hz, m.grid_rate_hz);
  m.settle_samples = static_cast<std::int64_t>(std::llround(s.run.settle_s * m.output_rate_hz));
  m.record_samples = static_cast<std::int64_t>(std::llround(s.run.duration_s * m.output_rate_hz));
  if (m.record_samples < 1) fail("run.duration_s", "must give at least one output sample");

  // Sensor channels and the housing they read.
  m.output_housing_is_gear = sen.housing == "output";
  if (sen.horizontal_axis == sen.vertical_axis || sen.horizontal_axis == sen.axial_axis ||
      sen.vertical_axis == sen.axial_axis) {
    fail("sensor.horizontal_axis", "horizontal, vertical and axial axes must be distinct");
  }
  m.channels = triaxial_channels(sen.sensor_id, sen.sensitivity_mv_per_g);
  for (std::size_t c = 0; c < 3; ++c) {
    const char a = m.channels[c].axis;
    m.channel_source[c] = a == sen.horizontal_axis ? 0 : a == sen.vertical_axis ? 1 : 2;
  }
  if (m.structure == Structure::kGearbox) {
    const std::string point = sen.point.empty() ? sen.housing + "_seat" : sen.point;
    std::string names = "input_seat, output_seat";
    bool found = false;
    if (point == "input_seat" || point == "output_seat") {
      const auto& b = m.support[point == "input_seat" ? 0 : 1];
      m.sensor_x = b.seat_x;
      m.sensor_y = b.seat_y;
      found = true;
    }
    for (const auto& [name, xy] : s.gearbox.points) {
      names += ", " + name;
      if (name == point) {
        m.sensor_x = xy[0];
        m.sensor_y = xy[1];
        found = true;
      }
    }
    if (!found) {
      fail("sensor.point", fmt::format("= \"{}\": not a point of the gearbox (one of {})", point,
                                       names));
    }
  } else if (!sen.point.empty()) {
    fail("sensor.point", "names a point of a [gearbox]; with [housing] the sensor sits on the "
                         "housing named by sensor.housing");
  }
  m.noise_rms = sen.noise_rms_m_per_s2;
  m.noise_seed = sen.noise_seed;

  return m;
}

}  // namespace damprig::gear
