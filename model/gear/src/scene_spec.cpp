#include "damprig/gear/scene_spec.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"

namespace damprig::gear {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMm = 1e-3;

// Range checks here are the ones a single key can carry; relations between keys are
// checked by compile(), which knows the whole scene.
GearSpec read_gear(ConfigReader t, GearSpec g) {
  g.teeth = static_cast<int>(t.integer("teeth", Range::closed(6, 500)));
  g.face_width_m = t.number("face_width_mm", Range::positive()) * kMm;
  g.profile_shift = t.number_or("profile_shift", g.profile_shift, Range::closed(-1.0, 1.0));
  g.bore_radius_m = t.number_or("bore_radius_mm", g.bore_radius_m / kMm, Range::positive()) * kMm;
  g.mass_kg = t.number_or("mass_kg", g.mass_kg, Range::non_negative());
  g.inertia_kg_m2 = t.number_or("inertia_kg_m2", g.inertia_kg_m2, Range::non_negative());
  g.bearing_stiffness_n_per_m =
      t.number_or("bearing_stiffness_n_per_m", g.bearing_stiffness_n_per_m, Range::positive());
  g.bearing_damping_n_s_per_m =
      t.number_or("bearing_damping_n_s_per_m", g.bearing_damping_n_s_per_m, Range::non_negative());
  BearingLawSpec& b = g.bearing;
  b.law = t.choice_or("bearing_law", {"linear", "ball"}, b.law);
  if (b.law == "ball") {
    b.balls = static_cast<int>(t.integer("bearing_balls", Range::closed(3, 64)));
    b.ball_diameter_m = t.number("bearing_ball_diameter_mm", Range::positive()) * kMm;
    b.pitch_diameter_m = t.number("bearing_pitch_diameter_mm", Range::positive()) * kMm;
    if (b.ball_diameter_m >= b.pitch_diameter_m) {
      t.fail("bearing_ball_diameter_mm",
             fmt::format("= {:.3f}: must be smaller than bearing_pitch_diameter_mm = {:.3f}",
                         b.ball_diameter_m / kMm, b.pitch_diameter_m / kMm));
    }
    b.contact_stiffness_n_per_m1p5 =
        t.number("bearing_contact_stiffness_n_per_m1p5", Range::positive());
    b.radial_clearance_m =
        t.number_or("bearing_radial_clearance_um", 0.0, Range::closed(0.0, 1000.0)) * 1e-6;
  }
  g.shaft_diameter_m = t.number_or("shaft_diameter_mm", 0.0, Range::non_negative()) * kMm;
  if (g.shaft_diameter_m > 0.0) {
    g.bearing_span_m = t.number("bearing_span_mm", Range::positive()) * kMm;
    if (g.bearing_span_m <= g.face_width_m) {
      t.fail("bearing_span_mm",
             fmt::format("= {:.2f}: the bearings must lie outside the gear, so the span must be "
                         "longer than face_width_mm = {:.2f}",
                         g.bearing_span_m / kMm, g.face_width_m / kMm));
    }
    const double half = 0.5 * g.face_width_m / kMm;
    g.gear_offset_m = t.number_or("gear_offset_mm", 0.5 * g.bearing_span_m / kMm,
                                  Range::closed(half, g.bearing_span_m / kMm - half)) *
                      kMm;
  }
  t.finish();
  return g;
}

char axis_char(ConfigReader& t, std::string_view key, char fallback) {
  const std::string s = t.choice_or(key, {"x", "y", "z"}, std::string(1, fallback));
  return s[0];
}

}  // namespace

SceneSpec load_scene(const ConfigDocument& doc) {
  SceneSpec s;
  ConfigReader root = ConfigReader::root(doc, "scene");

  if (auto t = root.optional_table("scene")) {
    s.name = t->string_or("name", s.name);
    s.description = t->string_or("description", "");
    s.lateral = t->boolean_or("lateral", s.lateral);
    s.gravity = t->boolean_or("gravity", s.gravity);
    t->finish();
  }
  s.pinion = read_gear(root.table("pinion"), s.pinion);
  s.gear = read_gear(root.table("gear"), s.gear);

  {
    ConfigReader t = root.table("mesh");
    MeshSpec& m = s.mesh;
    m.module_m = t.number("module_mm", Range::positive()) * kMm;
    m.pressure_angle_rad =
        t.number_or("pressure_angle_deg", 20.0, Range::closed(10.0, 35.0)) * kDeg;
    m.addendum_coefficient =
        t.number_or("addendum_coefficient", m.addendum_coefficient, Range::closed(0.5, 1.5));
    m.dedendum_coefficient =
        t.number_or("dedendum_coefficient", m.dedendum_coefficient, Range::closed(0.8, 1.6));
    m.stiffness_model = t.choice_or(
        "stiffness_model",
        {"potential_energy", "iso_rectangular", "rectangular", "sinusoidal", "constant"},
        m.stiffness_model);
    if (m.stiffness_model == "rectangular") {
      m.single_pair_stiffness_n_per_m =
          t.number("single_pair_stiffness_n_per_m", Range::positive());
      m.double_pair_stiffness_n_per_m =
          t.number("double_pair_stiffness_n_per_m", Range::positive());
      m.double_pair_fraction = t.number_or("double_pair_fraction", 0.0, Range::closed(0.0, 1.0));
    }
    if (m.stiffness_model == "sinusoidal" || m.stiffness_model == "constant") {
      m.mean_stiffness_n_per_m = t.number("mean_stiffness_n_per_m", Range::positive());
    }
    if (m.stiffness_model == "sinusoidal") {
      m.stiffness_variation = t.number("stiffness_variation", Range::closed(0.0, 0.99));
    }
    m.damping_ratio = t.number_or("damping_ratio", m.damping_ratio, Range::closed(0.0, 1.0));
    m.backlash_m = t.number_or("backlash_mm", 0.0, Range::non_negative()) * kMm;
    m.phase = t.choice_or("phase", {"pinion_angle", "nominal"}, m.phase);
    m.table_points =
        static_cast<int>(t.integer_or("table_points", m.table_points, Range::closed(8, 4096)));
    m.tooth_friction = t.number_or("tooth_friction", 0.0, Range::closed(0.0, 0.5));
    m.tooth_friction_slip_m_per_s = t.number_or(
        "tooth_friction_slip_m_per_s", m.tooth_friction_slip_m_per_s, Range::closed(1e-6, 1.0));
    t.finish();
  }
  if (auto t = root.optional_table("material")) {
    MaterialSpec& m = s.material;
    m.youngs_modulus_pa =
        t->number_or("youngs_modulus_gpa", m.youngs_modulus_pa / 1e9, Range::positive()) * 1e9;
    m.poisson_ratio = t->number_or("poisson_ratio", m.poisson_ratio, Range::closed(0.0, 0.49));
    m.density_kg_per_m3 = t->number_or("density_kg_per_m3", m.density_kg_per_m3, Range::positive());
    t->finish();
  }
  if (auto t = root.optional_table("housing")) {
    HousingSpec& h = s.housing;
    h.mass_kg = t->number_or("mass_kg", h.mass_kg, Range::positive());
    h.mount_stiffness_n_per_m =
        t->number_or("mount_stiffness_n_per_m", h.mount_stiffness_n_per_m, Range::positive());
    h.mount_damping_n_s_per_m =
        t->number_or("mount_damping_n_s_per_m", h.mount_damping_n_s_per_m, Range::non_negative());
    t->finish();
  }
  if (auto t = root.optional_table("gearbox")) {
    if (root.has("housing")) {
      root.fail("gearbox", "a scene has either [housing] (a housing per bearing) or [gearbox] "
                           "(one body carrying both seats), not both");
    }
    GearboxSpec& b = s.gearbox;
    b.enabled = true;
    b.rocking = t->boolean_or("rocking", b.rocking);
    b.mass_kg = t->number("mass_kg", Range::positive());
    b.inertia_kg_m2 = t->number("inertia_kg_m2", Range::positive());
    const auto c = t->numbers_or("centre_mm", {0.0, 0.0});
    if (c.size() != 2) t->fail("centre_mm", "must be [x, y] in mm");
    b.centre_x_m = c[0] * kMm;
    b.centre_y_m = c[1] * kMm;
    b.isolator_stiffness_x_n_per_m =
        t->number("isolator_stiffness_x_n_per_m", Range::positive());
    b.isolator_stiffness_y_n_per_m =
        t->number("isolator_stiffness_y_n_per_m", Range::positive());
    b.isolator_stiffness_rocking_n_m_per_rad =
        t->number("isolator_stiffness_rocking_n_m_per_rad", Range::positive());
    b.isolator_damping_x_n_s_per_m =
        t->number_or("isolator_damping_x_n_s_per_m", 0.0, Range::non_negative());
    b.isolator_damping_y_n_s_per_m =
        t->number_or("isolator_damping_y_n_s_per_m", 0.0, Range::non_negative());
    b.isolator_damping_rocking_n_m_s_per_rad =
        t->number_or("isolator_damping_rocking_n_m_s_per_rad", 0.0, Range::non_negative());
    for (ConfigReader p : t->tables("points")) {
      const std::string name = p.string("name");
      if (name == "input_seat" || name == "output_seat") {
        p.fail("name", fmt::format("= \"{}\": the seats are named already", name));
      }
      b.points.push_back(
          {name, {p.number("x_mm") * kMm, p.number("y_mm") * kMm}});
      p.finish();
    }
    t->finish();
  }
  if (auto t = root.optional_table("drive")) {
    DriveSpec& d = s.drive;
    d.kind = t->choice_or("kind", {"speed", "torque"}, d.kind);
    d.pinion_rotation =
        t->choice_or("pinion_rotation", {"counterclockwise", "clockwise"}, d.pinion_rotation);
    d.coupling_stiffness_n_m_per_rad = t->number_or(
        "coupling_stiffness_n_m_per_rad", d.coupling_stiffness_n_m_per_rad, Range::positive());
    d.coupling_damping_n_m_s_per_rad = t->number_or(
        "coupling_damping_n_m_s_per_rad", d.coupling_damping_n_m_s_per_rad, Range::non_negative());
    t->finish();
  }
  {
    ConfigReader t = root.table("operating");
    OperatingSpec& o = s.operating;
    if (t.has("profile_rpm")) {
      o.profile_rpm = t.numbers("profile_rpm", Range::non_negative());
      o.profile_time_s = t.numbers("profile_time_s", Range::non_negative());
    } else {
      o.profile_rpm = {t.number("rpm", Range::non_negative())};
      o.profile_time_s = {0.0};
    }
    o.load_torque_n_m = t.number_or("load_torque_n_m", 0.0, Range::non_negative());
    o.power_w = t.number_or("power_w", 0.0, Range::non_negative());
    if (o.load_torque_n_m > 0 && o.power_w > 0) {
      t.fail("power_w", "give either load_torque_n_m or power_w, not both");
    }
    t.finish();
  }
  if (auto t = root.optional_table("errors")) {
    ErrorSpec& e = s.errors;
    for (double a : t->numbers_or("te_amplitudes_um", {}, Range::non_negative())) {
      e.te_amplitudes_m.push_back(a * 1e-6);
    }
    for (double p : t->numbers_or("te_phases_deg", {})) e.te_phases_rad.push_back(p * kDeg);
    e.pinion_eccentricity_m =
        t->number_or("pinion_eccentricity_um", 0.0, Range::non_negative()) * 1e-6;
    e.gear_eccentricity_m = t->number_or("gear_eccentricity_um", 0.0, Range::non_negative()) * 1e-6;
    e.eccentricity_phase_rad = t->number_or("eccentricity_phase_deg", 0.0) * kDeg;
    t->finish();
  }
  if (auto t = root.optional_table("damper")) {
    SceneDamperSpec& d = s.damper;
    d.kind = t->choice_or("kind", {"none", "equivalent_mass", "bolted_mass", "particles"}, d.kind);
    d.ring_inner_radius_m = t->number_or("ring_inner_radius_mm", 0.0, Range::non_negative()) * kMm;
    d.ring_outer_radius_m = t->number_or("ring_outer_radius_mm", 0.0, Range::non_negative()) * kMm;
    // Read whatever the kind, so a scene can switch kind with one --set and keep the rest.
    if (t->has("dem")) {
      const std::filesystem::path p(t->string("dem"));
      d.dem = p.is_absolute() ? p : std::filesystem::path(doc.source).parent_path() / p;
    }
    d.level = t->string_or("level", d.level);
    d.tolerance = t->number_or("tolerance", d.tolerance, Range::open_closed(0.0, 1.0));
    d.bed_settle_s = t->number_or("bed_settle_s", 0.0, Range::closed(0.0, 60.0));
    d.run_up_s = t->number_or("run_up_s", 0.0, Range::closed(0.0, 60.0));
    if (d.run_up_s > 0.0 && d.bed_settle_s <= 0.0) {
      // The run-up spins a settled bed; spun up from the lattice, the beads are still falling.
      t->fail("run_up_s", "> 0 needs damper.bed_settle_s > 0: the run-up spins a settled bed");
    }
    d.body = t->choice_or("body", {"pinion", "gear", "both"}, d.body);
    for (const char* name : {"restitution_pw", "friction_pw", "restitution_pp", "friction_pp"}) {
      if (!t->has(name)) continue;
      const bool e = std::string_view(name).starts_with("restitution");
      d.contact_overrides.emplace_back(
          name, t->number(name, e ? Range::closed(0.01, 1.0) : Range::closed(0.0, 10.0)));
    }
    if (d.kind == "particles" && d.dem.empty()) {
      t->fail("dem",
              "kind = \"particles\" needs the DEM damper file, e.g. dem = "
              "\"../dampers/chung_rig.toml\" (relative to the scene file)");
    }
    d.material = t->string_or("material", d.material);
    d.bead_density_kg_per_m3 =
        t->number_or("bead_density_kg_per_m3", d.bead_density_kg_per_m3, Range::positive());
    d.bead_diameter_m =
        t->number_or("bead_diameter_mm", d.bead_diameter_m / kMm, Range::positive()) * kMm;
    d.fill_ratio = t->number_or("fill_ratio", 0.0, Range::closed(0.0, 0.74));
    for (ConfigReader c : t->tables("cavities")) {
      CavitySetSpec cs;
      cs.body = c.choice("body", {"pinion", "gear"});
      cs.count = static_cast<int>(c.integer("count", Range::closed(1, 64)));
      cs.pitch_radius_m = c.number("pitch_radius_mm", Range::positive()) * kMm;
      cs.first_angle_rad = c.number_or("first_angle_deg", 0.0) * kDeg;
      cs.hole_radius_m = c.number("hole_radius_mm", Range::positive()) * kMm;
      cs.hole_depth_m = c.number("hole_depth_mm", Range::positive()) * kMm;
      c.finish();
      d.cavities.push_back(cs);
    }
    t->finish();
  }
  if (auto t = root.optional_table("sensor")) {
    SensorSpec& x = s.sensor;
    x.housing = t->choice_or("housing", {"output", "input"}, x.housing);
    x.point = t->string_or("point", "");
    x.horizontal_axis = axis_char(*t, "horizontal_axis", x.horizontal_axis);
    x.vertical_axis = axis_char(*t, "vertical_axis", x.vertical_axis);
    x.axial_axis = axis_char(*t, "axial_axis", x.axial_axis);
    x.sensitivity_mv_per_g =
        t->number_or("sensitivity_mv_per_g", x.sensitivity_mv_per_g, Range::positive());
    x.noise_rms_m_per_s2 = t->number_or("noise_rms_m_per_s2", 0.0, Range::non_negative());
    x.noise_seed = static_cast<std::uint64_t>(t->integer_or(
        "noise_seed", static_cast<std::int64_t>(x.noise_seed), Range::non_negative()));
    x.sample_rate_hz = t->number_or("sample_rate_hz", x.sample_rate_hz, Range::positive());
    x.anti_alias_order = static_cast<int>(
        t->integer_or("anti_alias_order", x.anti_alias_order, Range::closed(2, 16)));
    x.anti_alias_cutoff_hz =
        t->number_or("anti_alias_cutoff_hz", x.anti_alias_cutoff_hz, Range::positive());
    x.sensor_id = t->string_or("sensor_id", x.sensor_id);
    t->finish();
  }
  if (auto t = root.optional_table("numerics")) {
    NumericsSpec& n = s.numerics;
    n.integrator = t->choice_or("integrator", {"rk4", "verlet", "dp45"}, n.integrator);
    n.steps_per_mesh_period =
        t->number_or("steps_per_mesh_period", n.steps_per_mesh_period, Range::closed(2, 1e5));
    n.steps_per_shortest_period = t->number_or("steps_per_shortest_period",
                                               n.steps_per_shortest_period, Range::closed(1, 1e5));
    n.relative_tolerance =
        t->number_or("relative_tolerance", n.relative_tolerance, Range::closed(1e-14, 1e-2));
    n.absolute_tolerance =
        t->number_or("absolute_tolerance", n.absolute_tolerance, Range::closed(1e-20, 1e-3));
    n.allow_unstable_step = t->boolean_or("allow_unstable_step", n.allow_unstable_step);
    n.max_energy_residual =
        t->number_or("max_energy_residual", n.max_energy_residual, Range::positive());
    n.max_deflection_m =
        t->number_or("max_deflection_mm", n.max_deflection_m / kMm, Range::positive()) * kMm;
    t->finish();
  }
  if (auto t = root.optional_table("run")) {
    RunSpec& r = s.run;
    r.duration_s = t->number_or("duration_s", r.duration_s, Range::positive());
    r.settle_s = t->number_or("settle_s", r.settle_s, Range::non_negative());
    r.trial = static_cast<int>(t->integer_or("trial", r.trial, Range::at_least(1)));
    t->finish();
  }
  if (auto t = root.optional_table("identify")) {
    for (ConfigReader u : t->tables("unknowns")) {
      UnknownSpec x;
      x.name = u.string("name");
      if (u.has("key")) {
        x.keys = {u.string("key")};
      } else {
        x.keys = u.strings_or("keys", {});
      }
      if (x.keys.empty()) u.fail("keys", "give the scene key (key = \"...\") or keys it sets");
      x.mode = u.choice_or("mode", {"value", "scale"}, x.mode);
      x.lo = u.number("lo");
      x.hi = u.number("hi");
      if (!(x.lo < x.hi)) u.fail("hi", fmt::format("= {}: must be > lo = {}", x.hi, x.lo));
      if (x.mode == "scale" && !(x.lo > 0.0)) u.fail("lo", "a scale must be > 0");
      x.note = u.string_or("note", "");
      u.finish();
      for (const auto& other : s.unknowns) {
        if (other.name == x.name) u.fail("name", fmt::format("\"{}\" is named twice", x.name));
      }
      s.unknowns.push_back(std::move(x));
    }
    t->finish();
  }
  root.finish();
  return s;
}

SceneSpec load_scene_file(const std::filesystem::path& path) {
  return load_scene(load_config_file(path));
}

void apply_scene_overrides(ConfigDocument& doc, const SceneOverrides& o) {
  for (const auto& a : o.set) apply_override(doc, a);
  if (o.rpm) {
    if (!(*o.rpm >= 0.0)) {
      throw ConfigError(fmt::format("--rpm {}: must be >= 0", *o.rpm));
    }
    // A constant speed replaces the whole profile, so no stale breakpoints survive.
    if (!doc.root.contains("operating")) doc.root.insert("operating", toml::table{});
    toml::table* op = doc.root["operating"].as_table();
    if (op == nullptr) throw ConfigError(doc.source + ": [operating] must be a table");
    op->erase("profile_rpm");
    op->erase("profile_time_s");
    op->insert_or_assign("rpm", *o.rpm);
  }
  if (o.duration_s) {
    if (!(*o.duration_s > 0.0)) {
      throw ConfigError(fmt::format("--duration {}: must be > 0", *o.duration_s));
    }
    apply_override(doc, fmt::format("run.duration_s={:.17g}", *o.duration_s));
  }
  if (o.seed) apply_override(doc, fmt::format("sensor.noise_seed={}", *o.seed));
}

std::string to_toml_text(const ConfigDocument& doc) {
  std::ostringstream os;
  os << doc.root;
  return os.str();
}

}  // namespace damprig::gear
