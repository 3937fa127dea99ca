#pragma once
// Description of a particle damper as a person writes it (configs/dampers/*.toml): plain
// aggregates with defaults, no invariants. compile() (dem_damper_model.hpp) validates it.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "damprig/common/config.hpp"
#include "damprig/damper/dem_contact_law.hpp"

namespace damprig::damper {

/// An elastic solid (bead or gear body). Config: [[damper.materials]].
struct DemMaterialSpec {
  std::string name;                   ///< referenced by cavities and interactions
  double density_kg_per_m3 = 7850.0;  ///< > 0
  double youngs_modulus_pa = 210e9;   ///< E, > 0 (config key youngs_modulus_gpa)
  double poisson_ratio = 0.3;         ///< nu, in [0, 0.5)
};

/// Contact parameters of one material pair (order irrelevant). Config: [[damper.interactions]].
struct DemInteractionSpec {
  std::string material_a;  ///< pair = ["a", "b"]
  std::string material_b;
  double restitution = 0.5;       ///< e, in [0.01, 1]
  double friction = 0.3;          ///< Coulomb mu, in [0, 10]
  double rolling_friction = 0.0;  ///< mu_r, in [0, 1]
};

/// A set of identical cylindrical through-holes bored parallel to the gear axis, with flat end
/// walls, equally spaced in angle on one circle. Config: [[damper.cavities]].
struct DemCavitySpec {
  double radius_position_m = 0.06;   ///< distance of the hole axis from the gear axis, >= 0
  double angle_deg = 0.0;            ///< angular position of the first hole in the gear frame
  int count = 1;                     ///< holes on this circle, spaced 360/count deg, >= 1
  double hole_radius_m = 0.0125;     ///< R_h, > bead radius
  double length_m = 0.035;           ///< axial length between the end walls, >= bead diameter
  double bead_diameter_m = 0.003;    ///< > 0
  std::string material;              ///< bead material name
  std::optional<double> fill_ratio;  ///< bead volume / hole volume (area ratio in 2D), (0, 0.74]
  std::optional<int> bead_count;     ///< or an explicit count per hole (exactly one of the two)
  std::optional<double> slug_clearance_m;  ///< P1a free radius; default R_h (1 - sqrt(fill))
  double slug_restitution = 0.0;           ///< P1a restitution of the slug, in [0, 1]
};

/// What to do when the DEM meets an anomaly (NaN, overlap beyond bound, energy growth,
/// escape). Config: [damper.anomalies].
struct DemAnomalySpec {
  bool stop = true;                         ///< policy = "stop" (true) or "count"
  double max_overlap_ratio = 0.02;          ///< delta/R_bead bound, in (0, 0.5]
  double max_energy_residual_ratio = 0.05;  ///< |audit residual| / energy scale, in (0, 10]
};

/// Time-step rule. Config: [damper.time_step].
struct DemTimeStepSpec {
  double steps_per_contact = 30.0;           ///< design steps per shortest contact, >= 10
  double design_impact_speed_m_per_s = 1.0;  ///< impact speed the shortest contact is taken at, > 0
  std::optional<double> dt_s;                ///< explicit step, must give >= 10 steps per contact
  double stiffness_scale = 1.0;              ///< E_soft/E applied to every material, in (0, 1]
};

/// Parameters of the reduced-order levels (P1b pendulum, P1c effective mass). Config:
/// [damper.reduced].
struct DemReducedSpec {
  bool pendulum_rolling = false;  ///< P1b: bed rolls without slip (true) or slides (false)
  double effective_mass_ratio =
      1.0;                      ///< P1c: fraction of the bed mass that moves with the gear, [0, 1]
  double loss_factor = 0.0;     ///< P1c: eta of the torsional equivalent damper, [0, 10]
  double reference_hz = 310.0;  ///< P1c: frequency eta is quoted at, > 0
  double mean_rate_time_constant_s = 0.02;  ///< P1c: mean-speed filter for the vibration rate, > 0
};

/// The whole damper. Config: [damper].
struct DamperSpec {
  std::string source = "<damper spec>";  ///< file the spec came from, for error messages
  int dimension = 3;                     ///< 3 (spheres) or 2 (spheres confined to the gear plane)
  std::string gear_material;             ///< material of the hole walls
  ContactLawParams law = HertzMindlinParams{};
  ContactEnd contact_end = ContactEnd::kTensionAllowed;
  RollingModel rolling = RollingModel::kNone;
  bool wall_curvature = true;  ///< use R_e = sqrt(R_b R_b R_h/(R_h - R_b)) for the hole wall
  bool pin_beads = false;      ///< diagnostic: beads move rigidly with the gear
  std::uint64_t seed = 1;      ///< initial-placement jitter
  DemTimeStepSpec time_step;
  DemAnomalySpec anomalies;
  DemReducedSpec reduced;
  std::vector<DemMaterialSpec> materials;
  std::vector<DemInteractionSpec> interactions;
  std::vector<DemCavitySpec> cavities;
};

/// A stand-alone drive for damper-only runs (bench, CLI, tests): speed ramp, angular and
/// translational vibration of the gear body, gravity. Config: [drive].
struct DemDriveSpec {
  /// The bed first settles at rest under gravity for this long (s, >= 0); the spin-up, the
  /// vibration and the reported loads and energy start after it. Not the gear scene's
  /// run.settle_s, which settles the gear model at speed.
  double rest_settle_s = 0.0;
  double speed_rpm = 600.0;   ///< final speed, >= 0
  double spin_up_s = 0.0;     ///< linear ramp from 0 to speed_rpm, >= 0 (0: start at speed)
  double vibration_hz = 0.0;  ///< angular/translational vibration frequency, >= 0
  double vibration_accel_rad_per_s2 = 0.0;    ///< peak angular acceleration of the vibration, >= 0
  double translational_accel_m_per_s2 = 0.0;  ///< peak gear-centre acceleration along inertial x
  std::array<double, 3> gravity_m_per_s2 = {0.0, -9.81, 0.0};  ///< inertial frame (z = gear axis)
  double duration_s = 0.1;  ///< run length after the rest settle, > 0
};

/// A damper-only scene: the damper and its drive.
struct DamperScene {
  DamperSpec damper;
  DemDriveSpec drive;
};

/// Reads [damper] from `reader` (the table itself). Throws ConfigError (key, line, range).
DamperSpec read_damper_spec(ConfigReader reader);
/// Reads [drive]. Throws ConfigError.
DemDriveSpec read_drive_spec(ConfigReader reader);
/// Loads a damper scene file with tables [damper] and optional [drive]. Throws IoError or
/// ConfigError.
DamperScene load_damper_scene(const std::filesystem::path& path);
/// Same from a parsed document (after --set overrides).
DamperScene read_damper_scene(const ConfigDocument& doc);

}  // namespace damprig::damper
