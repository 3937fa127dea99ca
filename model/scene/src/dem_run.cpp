#include "damprig/scene/dem_run.hpp"

#include <chrono>
#include <cmath>

#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_simulation.hpp"
#include "damprig/gear/simulation.hpp"

namespace damprig::scene {
namespace {

template <int D>
void run(const DamperModel& m, const DemDriveSpec& drive, DamperSceneResult& out) {
  DemState<D> s(m);
  dem_initialize(m, s, drive_motion(drive, 0.0));
  const auto steps = static_cast<std::int64_t>(std::ceil(drive.duration_s / m.dt() - 1e-9));
  const double h = drive.duration_s / static_cast<double>(steps);
  // The mean load is a steady-state observable: average after the spin-up.
  out.averaged_from_s = drive.spin_up_s < drive.duration_s ? drive.spin_up_s : 0.0;
  double fx = 0, fy = 0, tq = 0;
  std::int64_t n = 0;
  const auto w0 = std::chrono::steady_clock::now();
  const double c0 = thread_cpu_seconds();
  for (std::int64_t k = 1; k <= steps; ++k) {
    const double t = static_cast<double>(k) * h;
    dem_step(m, s, drive_motion(drive, t), h);
    if (t > out.averaged_from_s) {
      const DamperLoad l = dem_instant_load(s);
      fx += l.force_gear_frame_n[0];
      fy += l.force_gear_frame_n[1];
      tq += l.torque_n_m;
      ++n;
    }
    // The policy check costs a pass over the counters: every 1024 steps, and at the end.
    if ((k & 1023) == 0 || k == steps) {
      out.status = dem_policy_status(m, s);
      if (!out.status.ok()) break;
    }
  }
  out.cpu_s = thread_cpu_seconds() - c0;
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  out.steps = steps;
  out.simulated_s = drive.duration_s;
  out.particle_steps_per_cpu_s =
      out.cpu_s > 0 ? static_cast<double>(steps) * m.bead_count() / out.cpu_s : 0.0;
  if (n > 0) {
    out.mean_force_x_n = fx / static_cast<double>(n);
    out.mean_force_y_n = fy / static_cast<double>(n);
    out.mean_torque_n_m = tq / static_cast<double>(n);
  }
  out.hole_energy = s.energy;
  out.total = total_energy(s);
  out.anomalies = s.anomalies;
}

}  // namespace

DamperSceneResult run_damper_scene(const DamperScene& scene) {
  const DamperModel m = compile(scene.damper);
  DamperSceneResult out;
  out.dimension = m.dimension();
  out.beads = m.bead_count();
  out.dt_s = m.dt();
  out.steps_per_contact = m.steps_per_contact();
  out.shortest_pair = m.pair_names()[static_cast<std::size_t>(m.shortest_contact_pair())];
  out.longest_contact_s = m.longest_contact_time();
  DamperSelectorInput in;
  in.speed_rpm = scene.drive.speed_rpm;
  in.peak_angular_accel_rad_per_s2 = scene.drive.vibration_accel_rad_per_s2;
  in.peak_centre_accel_m_per_s2 = scene.drive.translational_accel_m_per_s2;
  in.gravity_m_per_s2 =
      std::hypot(scene.drive.gravity_m_per_s2[0], scene.drive.gravity_m_per_s2[1]);
  out.selection = select_damper_level(m, in);
  if (m.dimension() == 3) {
    run<3>(m, scene.drive, out);
  } else {
    run<2>(m, scene.drive, out);
  }
  return out;
}

}  // namespace damprig::scene
