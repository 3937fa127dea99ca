// Gear-model speed: CPU and wall time per simulated second for each integrator setting on a
// scene, medians of repeated runs, with the housing-RMS error of each against a DP45
// reference computed in the same process. Usage:
//   model_bench SCENE.toml [duration_s=1] [repeats=5] [key.path=value ...]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "damprig/common/config.hpp"
#include "damprig/gear/harmonics.hpp"
#include "damprig/gear/model.hpp"
#include "damprig/gear/scene_spec.hpp"
#include "damprig/gear/simulation.hpp"

using namespace damprig;
using namespace damprig::gear;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double radial_rms(const Model& m, const SimulationResult& r) {
  double ss = 0;
  for (std::size_t c = 0; c < 3; ++c) {
    if (m.channel_source[c] == 2) continue;
    const double x = rms(r.acceleration.channel(c));
    ss += x * x;
  }
  return std::sqrt(ss);
}

struct Case {
  const char* label;
  const char* integrator;
  double per_mesh, per_min, rtol;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: model_bench SCENE.toml [duration_s] [repeats] [key=value ...]\n");
    return 2;
  }
  const double duration = argc > 2 ? std::atof(argv[2]) : 1.0;
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 5;
  ConfigDocument doc = load_config_file(argv[1]);
  SceneOverrides ov;
  for (int i = 4; i < argc; ++i) ov.set.emplace_back(argv[i]);
  ov.duration_s = duration;
  apply_scene_overrides(doc, ov);
  SceneSpec base = load_scene(doc);
  base.sensor.noise_rms_m_per_s2 = 0.0;
  base.numerics.allow_unstable_step = true;

  auto run = [&](const Case& c, int n, double& cpu, double& wall, double& rms_out, double& dt) {
    SceneSpec s = base;
    s.numerics.integrator = c.integrator;
    s.numerics.steps_per_mesh_period = c.per_mesh;
    s.numerics.steps_per_shortest_period = c.per_min;
    s.numerics.relative_tolerance = c.rtol;
    s.numerics.absolute_tolerance = c.rtol * 1e-6;
    const Model m = compile(s);
    std::vector<double> cpus, walls;
    for (int k = 0; k < n; ++k) {
      const SimulationResult r = simulate(m);
      cpus.push_back(r.diagnostics.cpu_per_simulated_s());
      walls.push_back(r.diagnostics.wall_per_simulated_s());
      rms_out = radial_rms(m, r);
      dt = r.diagnostics.dt_s;
    }
    cpu = median(cpus);
    wall = median(walls);
  };

  const Case ref{"dp45 rtol 1e-11 (reference)", "dp45", 1, 1, 1e-11};
  double cpu, wall, rms_ref, dt;
  run(ref, 1, cpu, wall, rms_ref, dt);
  const Model probe = compile(base);
  std::printf("scene %s, %.3g s recorded + %.3g s settle, mesh %.2f Hz, highest mode %.0f Hz\n",
              base.name.c_str(), duration, base.run.settle_s, probe.mesh_frequency_hz(0.0),
              probe.modes.max_frequency_hz);
  std::printf("reference %s: radial RMS %.6g m/s^2, cpu %.4f s/s\n\n", ref.label, rms_ref, cpu);
  std::printf(
      "| case | dt (us) | steps/T_mesh | cpu s/s (median of %d) | wall s/s | x real time (cpu) "
      "| RMS err %% |\n|---|---|---|---|---|---|---|\n",
      repeats);
  const std::vector<Case> cases = {
      {"rk4 T_mesh/25", "rk4", 25, 1, 0},      {"rk4 T_mesh/50", "rk4", 50, 1, 0},
      {"rk4 T_mesh/100", "rk4", 100, 1, 0},    {"rk4 T_min/20", "rk4", 1, 20, 0},
      {"verlet T_min/40", "verlet", 1, 40, 0}, {"dp45 rtol 1e-5", "dp45", 1, 1, 1e-5},
      {"dp45 rtol 1e-7", "dp45", 1, 1, 1e-7},
  };
  const char* best = nullptr;
  double best_cpu = 1e300, best_err = 0;
  for (const Case& c : cases) {
    double r;
    try {
      run(c, repeats, cpu, wall, r, dt);
    } catch (const std::exception& e) {
      std::printf("| %s | - | - | diverged: %s |\n", c.label, e.what());
      continue;
    }
    const double err = std::abs(r - rms_ref) / rms_ref;
    std::printf("| %s | %.3g | %.1f | %.4f | %.4f | %.1f | %.3f |\n", c.label, dt * 1e6,
                1.0 / (probe.mesh_frequency_hz(0.0) * dt), cpu, wall, 1.0 / cpu, 100 * err);
    if (err < 0.005 && cpu < best_cpu) {
      best = c.label;
      best_cpu = cpu;
      best_err = err;
    }
  }
  if (best != nullptr) {
    std::printf("\ncheapest case within 0.5 %% RMS: %s, %.1f x real time (cpu), RMS err %.3f %%\n",
                best, 1.0 / best_cpu, 100 * best_err);
  }
  return 0;
}
