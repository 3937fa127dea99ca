#pragma once
// The compiled, immutable particle damper: per-hole geometry in the gear frame, per-pair
// contact coefficients, the time step and the initial bead layout. Built once by compile();
// every run (DemState) refers to it and never changes it.
#include <cstddef>
#include <string>
#include <vector>

#include "damprig/damper/dem_contact_law.hpp"
#include "damprig/damper/dem_damper_spec.hpp"

namespace damprig::damper {

/// One hole after compile(): gear-frame geometry (origin on the gear axis, z along it, the
/// hole centre at (centre_x, centre_y) on the mid-plane z = 0), bead properties and the
/// indices of its beads and contact pairs.
struct DemCavity {
  int spec_index = 0;         ///< index in DamperSpec::cavities (for messages)
  double centre_x = 0.0;      ///< hole axis position in the gear frame, m
  double centre_y = 0.0;      ///< m
  double hole_radius = 0.0;   ///< R_h, m
  double length = 0.0;        ///< axial length between end walls, m
  double bead_radius = 0.0;   ///< R_b, m
  double bead_mass = 0.0;     ///< kg (a full sphere, also in 2D)
  double bead_inertia = 0.0;  ///< 2/5 m R_b^2, kg m^2
  int bead_count = 0;         ///< beads in this hole
  int first_bead = 0;         ///< index of its first bead in the state arrays
  int pair_bead_bead = 0;     ///< index into DamperModel::pairs()
  int pair_bead_wall = 0;     ///< cylinder wall (curvature per wall_curvature)
  int pair_bead_end = 0;      ///< flat end walls
  double fill_ratio = 0.0;    ///< achieved bead volume (area in 2D) / hole volume
  /// Overlap beyond which a contact in this hole is an anomaly, m: the file's
  /// max_overlap_ratio x R_b, or twice the overlap of a head-on impact at the design speed on
  /// the hole's softest pair if that is larger (a rubber bead at 1 m/s overlaps 5 % of its
  /// radius: a 2 % bound would stop every rubber run on its first real impact).
  double max_overlap = 0.0;
  double slug_clearance = 0.0;  ///< P1a free radius of the slug's centre, m
  double slug_restitution = 0.0;
  std::string material;  ///< bead material name
};

/// The compiled damper. Immutable; cheap to share by const reference.
class DamperModel {
 public:
  int dimension() const noexcept { return dimension_; }
  const std::vector<DemCavity>& cavities() const noexcept { return cavities_; }
  const std::vector<ContactPairCoefficients>& pairs() const noexcept { return pairs_; }
  /// Human-readable name of each pair ("steel-bead/steel", "steel-bead/wall") for reports.
  const std::vector<std::string>& pair_names() const noexcept { return pair_names_; }
  int bead_count() const noexcept { return bead_count_; }
  double total_bead_mass() const noexcept { return total_mass_; }
  /// DEM time step, s.
  double dt() const noexcept { return dt_; }
  /// Shortest elastic contact duration over all pairs at the design impact speed, s.
  double shortest_contact_time() const noexcept { return shortest_contact_; }
  /// Index of the pair with the shortest contact.
  int shortest_contact_pair() const noexcept { return shortest_pair_; }
  /// Longest contact duration over all pairs at the design speed, s (the softest material).
  double longest_contact_time() const noexcept { return longest_contact_; }
  /// shortest_contact_time() / dt().
  double steps_per_contact() const noexcept { return shortest_contact_ / dt_; }
  RollingModel rolling() const noexcept { return rolling_; }
  ContactEnd contact_end() const noexcept { return end_; }
  bool pin_beads() const noexcept { return pin_beads_; }
  const DemAnomalySpec& anomalies() const noexcept { return anomalies_; }
  /// Initial bead centres relative to their hole centre, gear frame, bead-major (N x D), m.
  /// Beads start at rest relative to the gear, packed against the outermost wall.
  const std::vector<double>& initial_positions() const noexcept { return initial_positions_; }
  const DamperSpec& spec() const noexcept { return spec_; }

 private:
  friend DamperModel compile(const DamperSpec& spec);
  DamperSpec spec_;
  int dimension_ = 3;
  std::vector<DemCavity> cavities_;
  std::vector<ContactPairCoefficients> pairs_;
  std::vector<std::string> pair_names_;
  int bead_count_ = 0;
  double total_mass_ = 0.0;
  double dt_ = 0.0;
  double shortest_contact_ = 0.0;
  int shortest_pair_ = 0;
  double longest_contact_ = 0.0;
  RollingModel rolling_ = RollingModel::kNone;
  ContactEnd end_ = ContactEnd::kTensionAllowed;
  bool pin_beads_ = false;
  DemAnomalySpec anomalies_;
  std::vector<double> initial_positions_;
};

/// Validates `spec` and derives everything a run needs:
///  * per pair: 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j, 1/G* = 2(2-nu_i)(1+nu_i)/E_i + ...,
///    R* = R_i R_j/(R_i+R_j) (flat end wall: R_b; hole wall: sqrt(R_b * R_b R_h/(R_h-R_b)) with
///    wall_curvature, else R_b), m* = m_i m_j/(m_i+m_j) (wall: m_b), beta from e;
///  * the contact duration of every pair at design_impact_speed_m_per_s (Hertz:
///    2.8683 (m*^2/(R* E*^2 v))^(1/5); linear: t_c), and dt = min t_c / steps_per_contact, or
///    the given dt_s;
///  * the bead count of each hole and an initial layout packed against its outermost wall.
/// Throws ConfigError naming the key path and allowed range: unknown material or missing
/// interaction, bead larger than its hole, a fill the hole cannot hold (lattice packing),
/// dt_s giving fewer than 10 steps per contact for the shortest (stiffest) contact, Thornton
/// correction with the linear law, e < 0.01.
DamperModel compile(const DamperSpec& spec);

/// Minimum steps per contact compile() accepts for an explicit dt_s.
inline constexpr double kMinStepsPerContact = 10.0;

}  // namespace damprig::damper
