// Particle-damper DEM speed on one scene file: particle-steps per second, wall time per
// simulated second, and the robust observables compared with LIGGGHTS (bench/liggghts/):
// mean wall force in the rotating frame and the energy dissipated.
//
//   dem_bench <scene.toml> [--duration S] [--spin-up S] [--hold S] [--repeats N] [--dim 2|3]
//             [--stiffness-scale X] [--dt S] [--wall-curvature 0|1] [--max-overlap-ratio X]
//             [--layout-out FILE]
//
// --layout-out writes the initial bead centres (hole frame, m) for the LIGGGHTS peer.
//
// --spin-up/--hold replace the scene's drive by a 0 -> speed_rpm ramp over S seconds then a
// hold (the vibration is kept). Prints one JSON object per line.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/status.hpp"
#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_simulation.hpp"
#include "damprig/gear/simulation.hpp"

using namespace damprig;
using namespace damprig::gear;
using namespace damprig::damper;

namespace {

struct Result {
  double cpu_s = 0.0;
  double wall_s = 0.0;
  double sim_s = 0.0;
  std::int64_t steps = 0;
  double mean_fx = 0.0, mean_fy = 0.0, mean_torque = 0.0;
  DemEnergy energy;
};

template <int D>
Result run(const DamperModel& m, const DemDriveSpec& drive, double duration) {
  DemState<D> s(m);
  dem_initialize(m, s, drive_motion(drive, 0.0));
  Result r;
  const auto steps = static_cast<std::int64_t>(std::ceil(duration / m.dt()));
  const double h = duration / static_cast<double>(steps);
  double fx = 0.0, fy = 0.0, tq = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = thread_cpu_seconds();
  for (std::int64_t k = 1; k <= steps; ++k) {
    dem_step(m, s, drive_motion(drive, static_cast<double>(k) * h), h);
    const DamperLoad l = dem_instant_load(s);
    fx += l.force_gear_frame_n[0];
    fy += l.force_gear_frame_n[1];
    tq += l.torque_n_m;
    if ((k & 1023) == 0 || k == steps) throw_if_error(dem_policy_status(m, s));
  }
  r.cpu_s = thread_cpu_seconds() - c0;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.sim_s = duration;
  r.steps = steps;
  r.mean_fx = fx / static_cast<double>(steps);
  r.mean_fy = fy / static_cast<double>(steps);
  r.mean_torque = tq / static_cast<double>(steps);
  r.energy = total_energy(s);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc < 2) {
      std::fprintf(stderr,
                   "usage: dem_bench <scene.toml> [--duration S] [--spin-up S] [--hold S] "
                   "[--repeats N] [--dim 2|3]\n");
      return 2;
    }
    DamperScene scene = load_damper_scene(argv[1]);
    double duration = scene.drive.duration_s;
    int repeats = 3;
    std::string layout_out;
    for (int i = 2; i + 1 < argc; i += 2) {
      const std::string a = argv[i];
      if (a == "--layout-out") {
        layout_out = argv[i + 1];
        continue;
      }
      const double v = std::stod(argv[i + 1]);
      if (a == "--max-overlap-ratio") {
        scene.damper.anomalies.max_overlap_ratio = v;
      } else if (a == "--wall-curvature") {
        scene.damper.wall_curvature = v != 0.0;
      } else if (a == "--stiffness-scale") {
        scene.damper.time_step.stiffness_scale = v;
      } else if (a == "--dt") {
        scene.damper.time_step.dt_s = v;
      } else if (a == "--duration") {
        duration = v;
      } else if (a == "--spin-up") {
        scene.drive.spin_up_s = v;
      } else if (a == "--hold") {
        duration = scene.drive.spin_up_s + v;
      } else if (a == "--repeats") {
        repeats = static_cast<int>(v);
      } else if (a == "--dim") {
        scene.damper.dimension = static_cast<int>(v);
      } else {
        std::fprintf(stderr, "dem_bench: unknown option %s\n", a.c_str());
        return 2;
      }
    }
    const DamperModel m = compile(scene.damper);
    if (!layout_out.empty()) {
      std::FILE* f = std::fopen(layout_out.c_str(), "w");
      if (!f) throw IoError("dem_bench: cannot write " + layout_out);
      const auto& p = m.initial_positions();
      const auto d = static_cast<std::size_t>(m.dimension());
      for (std::size_t i = 0; i < static_cast<std::size_t>(m.bead_count()); ++i) {
        std::fprintf(f, "%.9e %.9e %.9e\n", p[i * d], p[i * d + 1], d == 3 ? p[i * d + 2] : 0.0);
      }
      std::fclose(f);
    }
    std::vector<double> rates;
    Result last;
    for (int k = 0; k < repeats; ++k) {
      last =
          m.dimension() == 3 ? run<3>(m, scene.drive, duration) : run<2>(m, scene.drive, duration);
      rates.push_back(static_cast<double>(last.steps) * m.bead_count() / last.cpu_s);
      fmt::print(
          "{{\"run\": {}, \"particle_steps_per_cpu_s\": {:.4g}, \"cpu_s\": {:.4g}, "
          "\"wall_s\": {:.4g}}}\n",
          k, rates.back(), last.cpu_s, last.wall_s);
    }
    std::sort(rates.begin(), rates.end());
    const double median = rates[rates.size() / 2];
    const auto& e = last.energy;
    fmt::print(
        "{{\"code\": \"damprig\", \"scene\": \"{}\", \"dim\": {}, \"beads\": {}, \"dt_s\": {:.4g}, "
        "\"steps_per_contact\": {:.3g}, \"simulated_s\": {}, \"steps\": {}, "
        "\"median_particle_steps_per_cpu_s\": {:.4g}, \"cpu_s_per_simulated_s\": {:.4g}, "
        "\"mean_wall_force_gear_frame_n\": [{:.6g}, {:.6g}], \"mean_torque_n_m\": {:.6g}, "
        "\"dissipated_j\": {:.6g}, \"dissipated_normal_j\": {:.6g}, "
        "\"dissipated_tangential_j\": {:.6g}, \"work_walls_j\": {:.6g}, \"work_field_j\": {:.6g}, "
        "\"audit_residual_j\": {:.4g}, \"audit_residual_over_dissipated\": {:.3g}}}\n",
        argv[1], m.dimension(), m.bead_count(), m.dt(), m.steps_per_contact(), duration, last.steps,
        median, static_cast<double>(last.steps) * m.bead_count() / median / duration, last.mean_fx,
        last.mean_fy, last.mean_torque, e.dissipated(), e.dissipated_normal,
        e.dissipated_tangential, e.work_walls, e.work_field, e.residual(),
        e.dissipated() > 0.0 ? e.residual() / e.dissipated() : 0.0);
    return 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "dem_bench: %s\n", e.what());
    return static_cast<int>(e.code());
  }
}
