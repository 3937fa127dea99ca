#include "damprig/damper/dem_damper_spec.hpp"

#include <fmt/format.h>

#include "damprig/common/errors.hpp"

namespace damprig::damper {
namespace {

DemMaterialSpec read_material(ConfigReader r) {
  DemMaterialSpec m;
  m.name = r.string("name");
  m.density_kg_per_m3 = r.number("density_kg_per_m3", Range::positive());
  m.youngs_modulus_pa = r.number("youngs_modulus_gpa", Range::positive()) * 1e9;
  m.poisson_ratio = r.number("poisson_ratio", Range{0.0, 0.5, false, true});
  r.finish();
  return m;
}

DemInteractionSpec read_interaction(ConfigReader r) {
  DemInteractionSpec s;
  const auto pair = r.strings_or("pair", {});
  if (pair.size() != 2)
    r.fail("pair", "must list exactly two material names, e.g. [\"steel\", \"scm440\"]");
  s.material_a = pair[0];
  s.material_b = pair[1];
  s.restitution = r.number("restitution", Range::closed(0.01, 1.0));
  s.friction = r.number("friction", Range::closed(0.0, 10.0));
  s.rolling_friction = r.number_or("rolling_friction", 0.0, Range::closed(0.0, 1.0));
  r.finish();
  return s;
}

DemCavitySpec read_cavity(ConfigReader r) {
  DemCavitySpec c;
  c.radius_position_m = r.number("radius_position_m", Range::non_negative());
  c.angle_deg = r.number_or("angle_deg", 0.0, Range::closed(-360.0, 360.0));
  c.count = static_cast<int>(r.integer_or("count", 1, Range::closed(1, 64)));
  c.hole_radius_m = r.number("hole_radius_m", Range::positive());
  c.length_m = r.number("length_m", Range::positive());
  c.bead_diameter_m = r.number("bead_diameter_m", Range::positive());
  c.material = r.string("material");
  if (r.has("fill_ratio")) c.fill_ratio = r.number("fill_ratio", Range::open_closed(0.0, 0.74));
  if (r.has("bead_count")) {
    c.bead_count = static_cast<int>(r.integer("bead_count", Range::closed(1, 100000)));
  }
  if (c.fill_ratio.has_value() == c.bead_count.has_value()) {
    r.fail(c.fill_ratio ? "bead_count" : "fill_ratio",
           "give exactly one of fill_ratio (in (0, 0.74]) and bead_count (>= 1)");
  }
  if (r.has("slug_clearance_m")) {
    c.slug_clearance_m = r.number("slug_clearance_m", Range::positive());
  }
  c.slug_restitution = r.number_or("slug_restitution", 0.0, Range::closed(0.0, 1.0));
  r.finish();
  return c;
}

}  // namespace

DamperSpec read_damper_spec(ConfigReader r) {
  DamperSpec s;
  s.source = r.source();
  s.dimension = static_cast<int>(r.integer_or("dimension", 3, Range::closed(2, 3)));
  s.gear_material = r.string("gear_material");
  const std::string law = r.choice_or("contact_law", {"hertz_mindlin", "linear"}, "hertz_mindlin");
  if (law == "linear") {
    auto lr = r.table("linear");
    LinearSpringDashpotParams p;
    p.contact_time_s = lr.number("contact_time_s", Range::positive());
    p.tangential_stiffness_ratio =
        lr.number_or("tangential_stiffness_ratio", 2.0 / 7.0, Range::open_closed(0.0, 1.0));
    lr.finish();
    s.law = p;
  } else {
    s.law = HertzMindlinParams{};
  }
  const std::string end =
      r.choice_or("contact_end", {"tension", "clamp", "clamp_thornton"}, "tension");
  s.contact_end = end == "tension" ? ContactEnd::kTensionAllowed
                  : end == "clamp" ? ContactEnd::kClamped
                                   : ContactEnd::kClampedThornton;
  s.rolling = r.choice_or("rolling_model", {"none", "epsd2"}, "none") == "epsd2"
                  ? RollingModel::kEpsd2
                  : RollingModel::kNone;
  s.wall_curvature = r.boolean_or("wall_curvature", true);
  s.pin_beads = r.boolean_or("pin_beads", false);
  s.seed = static_cast<std::uint64_t>(r.integer_or("seed", 1, Range::non_negative()));
  if (auto t = r.optional_table("time_step")) {
    s.time_step.steps_per_contact = t->number_or("steps_per_contact", 30.0, Range::at_least(10.0));
    s.time_step.design_impact_speed_m_per_s =
        t->number_or("design_impact_speed_m_per_s", 1.0, Range::positive());
    if (t->has("dt_s")) s.time_step.dt_s = t->number("dt_s", Range::positive());
    s.time_step.stiffness_scale =
        t->number_or("stiffness_scale", 1.0, Range::open_closed(0.0, 1.0));
    t->finish();
  }
  if (auto a = r.optional_table("anomalies")) {
    s.anomalies.stop = a->choice_or("policy", {"stop", "count"}, "stop") == "stop";
    s.anomalies.max_overlap_ratio =
        a->number_or("max_overlap_ratio", 0.02, Range::open_closed(0.0, 0.5));
    s.anomalies.max_energy_residual_ratio =
        a->number_or("max_energy_residual_ratio", 0.05, Range::open_closed(0.0, 10.0));
    a->finish();
  }
  if (auto q = r.optional_table("reduced")) {
    s.reduced.pendulum_rolling =
        q->choice_or("pendulum", {"sliding", "rolling"}, "sliding") == "rolling";
    s.reduced.effective_mass_ratio =
        q->number_or("effective_mass_ratio", 1.0, Range::closed(0.0, 1.0));
    s.reduced.loss_factor = q->number_or("loss_factor", 0.0, Range::closed(0.0, 10.0));
    s.reduced.reference_hz = q->number_or("reference_hz", 310.0, Range::positive());
    s.reduced.mean_rate_time_constant_s =
        q->number_or("mean_rate_time_constant_s", 0.02, Range::positive());
    q->finish();
  }
  for (auto& m : r.tables("materials")) s.materials.push_back(read_material(std::move(m)));
  for (auto& i : r.tables("interactions")) s.interactions.push_back(read_interaction(std::move(i)));
  for (auto& c : r.tables("cavities")) s.cavities.push_back(read_cavity(std::move(c)));
  if (s.materials.empty()) r.fail("materials", "at least one [[damper.materials]] is required");
  if (s.cavities.empty()) r.fail("cavities", "at least one [[damper.cavities]] is required");
  r.finish();
  return s;
}

DemDriveSpec read_drive_spec(ConfigReader r) {
  DemDriveSpec d;
  d.speed_rpm = r.number_or("speed_rpm", d.speed_rpm, Range::closed(0.0, 30000.0));
  d.spin_up_s = r.number_or("spin_up_s", 0.0, Range::non_negative());
  d.rest_settle_s = r.number_or("rest_settle_s", 0.0, Range::closed(0.0, 60.0));
  d.vibration_hz = r.number_or("vibration_hz", 0.0, Range::non_negative());
  d.vibration_accel_rad_per_s2 =
      r.number_or("vibration_accel_rad_per_s2", 0.0, Range::non_negative());
  d.translational_accel_m_per_s2 =
      r.number_or("translational_accel_m_per_s2", 0.0, Range::non_negative());
  if (r.has("gravity_m_per_s2")) {
    const auto g = r.numbers("gravity_m_per_s2");
    if (g.size() != 3)
      r.fail("gravity_m_per_s2", "must have 3 components [x, y, z] (inertial, m/s^2)");
    d.gravity_m_per_s2 = {g[0], g[1], g[2]};
  }
  d.duration_s = r.number_or("duration_s", d.duration_s, Range::positive());
  r.finish();
  return d;
}

DamperScene read_damper_scene(const ConfigDocument& doc) {
  auto root = ConfigReader::root(doc);
  DamperScene scene;
  scene.damper = read_damper_spec(root.table("damper"));
  if (auto d = root.optional_table("drive")) scene.drive = read_drive_spec(std::move(*d));
  root.finish();
  return scene;
}

DamperScene load_damper_scene(const std::filesystem::path& path) {
  return read_damper_scene(load_config_file(path));
}

}  // namespace damprig::damper
