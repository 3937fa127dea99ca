#include "damprig/gear/convergence.hpp"

#include <algorithm>
#include <cmath>

#include "damprig/common/errors.hpp"
#include "damprig/gear/harmonics.hpp"
#include "damprig/gear/model.hpp"
#include "damprig/gear/simulation.hpp"

namespace damprig::gear {

SceneSpec configure_numerics(SceneSpec s, const ConvergenceCase& c) {
  s.numerics.integrator = c.integrator;
  s.numerics.steps_per_mesh_period = c.steps_per_mesh_period;
  s.numerics.steps_per_shortest_period = c.steps_per_shortest_period;
  s.numerics.relative_tolerance = c.relative_tolerance;
  // Deflections are of order 1 um: the absolute tolerance is rtol of that.
  s.numerics.absolute_tolerance = c.relative_tolerance * 1e-6;
  s.numerics.allow_unstable_step = true;
  return s;
}

HousingMeasures housing_measures(const Model& m, const SignalBlock& a) {
  int ih = -1, iv = -1;
  for (int c = 0; c < 3; ++c) {
    if (m.channel_source[static_cast<std::size_t>(c)] == 0) ih = c;
    if (m.channel_source[static_cast<std::size_t>(c)] == 1) iv = c;
  }
  const auto h = a.channel(static_cast<std::size_t>(ih)),
             v = a.channel(static_cast<std::size_t>(iv));
  HousingMeasures out;
  out.radial_rms = std::hypot(rms(h), rms(v));
  const double f1 = m.mesh_frequency_hz(0.0);
  const auto ah = harmonic_amplitudes(h, a.sample_rate_hz(), f1, m.anti_alias.cutoff_hz);
  const auto av = harmonic_amplitudes(v, a.sample_rate_hz(), f1, m.anti_alias.cutoff_hz);
  for (std::size_t k = 0; k < ah.size(); ++k) out.harmonics.push_back(std::hypot(ah[k], av[k]));
  return out;
}

std::vector<ConvergenceCase> default_convergence_cases() {
  return {
      {"rk4 T_mesh/25", "rk4", 25, 1, 0},      {"rk4 T_mesh/50", "rk4", 50, 1, 0},
      {"rk4 T_mesh/100", "rk4", 100, 1, 0},    {"rk4 T_min/10", "rk4", 1, 10, 0},
      {"rk4 T_min/20", "rk4", 1, 20, 0},       {"rk4 T_min/40", "rk4", 1, 40, 0},
      {"verlet T_min/20", "verlet", 1, 20, 0}, {"verlet T_min/40", "verlet", 1, 40, 0},
      {"verlet T_min/80", "verlet", 1, 80, 0}, {"dp45 rtol 1e-5", "dp45", 1, 1, 1e-5},
      {"dp45 rtol 1e-7", "dp45", 1, 1, 1e-7},  {"dp45 rtol 1e-9", "dp45", 1, 1, 1e-9},
  };
}

SceneSpec steady_operating_point(SceneSpec spec) {
  spec.sensor.noise_rms_m_per_s2 = 0.0;
  const double rpm = spec.operating.profile_rpm.front();
  spec.operating.profile_rpm = {rpm};
  spec.operating.profile_time_s = {0.0};
  return spec;
}

}  // namespace damprig::gear
