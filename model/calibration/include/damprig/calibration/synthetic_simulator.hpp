#pragma once
// An analytic stand-in for the rig with known structure, used to prove the calibration on
// known truth (tests, benchmarks, the MPI check): smooth nonlinear features of the contact
// parameters at several speeds plus seeded multiplicative run-to-run noise. Its scene file
// is a TOML with a [synthetic] table (configs/calibrated/README in docs/calibration.md).
//
// Per condition c with speed factor s_c (s = rpm / 600), e = restitution_pw,
// mu = friction_pw, mu_pp = friction_pp, e_pp = restitution_pp, k_e = restitution_effect:
// clang-format off
//   radial_rms = 1 + 1.5 exp(-2.5 mu s) + k_e 0.6 e (1.2 - mu) + 0.3 mu_pp s
//   axial_rms  = 0.5 + 0.8 mu^2 s + k_e 0.5 sin(2.5 e) s + 0.2 e_pp
//   gmf_h1     = 2 / (1 + 3 mu s) + k_e 0.7 (e - 0.3)^2 + 0.4 mu_pp^2
// clang-format on
// each times exp(noise_rel N(0, 1)), N drawn from the seed. With k_e = 0 no feature depends
// on e, the case where restitution must be reported as not identified. A condition marked
// locked has features that depend on nothing (the locked bed: P0).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "damprig/calibration/simulator.hpp"
#include "damprig/common/config.hpp"

namespace damprig::calibration {

/// One operating point of the synthetic rig.
struct SyntheticCondition {
  std::string id = "rpm600";  ///< condition id
  double rpm = 600.0;         ///< speed, > 0
  bool locked = false;        ///< bed locked: features independent of the parameters
};

/// Settings of the synthetic rig.
struct SyntheticSpec {
  std::vector<SyntheticCondition> conditions = {
      {"rpm400", 400, false}, {"rpm600", 600, false}, {"rpm800", 800, false}};
  double restitution_effect = 1.0;  ///< k_e, >= 0
  double noise_rel = 0.02;          ///< run-to-run sd of ln(feature), >= 0
  double cost_s = 0.0;              ///< artificial wall time per run (sleep), for parallel tests
  std::string level = "synthetic";  ///< level() reported (the cheap one of a two-level test)
  /// Parameter values used when a parameter is not fitted.
  double restitution_pw = 0.5, friction_pw = 0.3, restitution_pp = 0.5, friction_pp = 0.3;
};

/// Reads [synthetic] from a scene document. Throws ConfigError (strict reader).
SyntheticSpec read_synthetic_spec(ConfigReader reader);

/// The synthetic rig.
class SyntheticSimulator final : public Simulator {
 public:
  explicit SyntheticSimulator(SyntheticSpec spec);
  std::vector<FeatureKey> features() const override;
  Evaluation evaluate(const ParameterValues& values, std::uint64_t seed) const override;
  std::string level() const override { return spec_.level; }
  std::string description() const override;
  const SyntheticSpec& spec() const noexcept { return spec_; }

 private:
  SyntheticSpec spec_;
};

}  // namespace damprig::calibration
