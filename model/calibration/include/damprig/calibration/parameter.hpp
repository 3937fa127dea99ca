#pragma once
// The parameters a calibration fits: bead contact restitution e and Coulomb friction mu per
// material pair (particle-wall "_pw", particle-particle "_pp"), each with a closed prior range.
// The prior is uniform on the range.
#include <string>
#include <string_view>
#include <vector>

namespace damprig::calibration {

/// One fitted parameter and its uniform prior range [lo, hi].
struct ParameterSpec {
  std::string name;  ///< restitution_pw | friction_pw | restitution_pp | friction_pp
  double lo = 0.0;   ///< lower bound of the prior (dimensionless)
  double hi = 1.0;   ///< upper bound, > lo

  double width() const noexcept { return hi - lo; }
  /// Maps x in [lo, hi] to [0, 1].
  double to_unit(double x) const noexcept { return (x - lo) / (hi - lo); }
  double from_unit(double u) const noexcept { return lo + u * (hi - lo); }
};

/// Names the calibration knows, in canonical order.
const std::vector<std::string>& known_parameter_names();

/// Default prior range of a known parameter: restitution in [0.05, 0.95], friction in
/// [0.05, 1.0] (the physically sensible ranges of steel, glass, lead and rubber beads).
/// Throws ConfigError for an unknown name, listing the known ones.
ParameterSpec default_parameter(std::string_view name);

/// Parses "--fit a,b[,c,d]" and "--bounds name=lo:hi" into specs. 1 to 4 distinct names;
/// restitution bounds must lie in [0.01, 1], friction bounds in [0, 10], lo < hi.
/// Throws ConfigError naming the offending item and the allowed range.
std::vector<ParameterSpec> parse_parameters(std::string_view fit_list,
                                            const std::vector<std::string>& bounds);

}  // namespace damprig::calibration
