#pragma once
// Time integration of the particle-damper DEM in the rotating gear frame.
//
// Each bead obeys, in gear-frame components relative to the gear,
// clang-format off
//   m dv/dt = F_contact + m [Omega^2 r_perp - dOmega/dt z x r - 2 Omega z x v + Rz(-theta)(g - a_O)]
//   I dw/dt = M_contact - I dOmega/dt z - I Omega z x w        (w = spin relative to the gear)
// clang-format on
// with r the position from the gear axis. The walls are at rest in this frame, and contact
// kinematics use relative spins, which makes every contact law (and rolling resistance)
// objective. Integration is velocity Verlet (LIGGGHTS nve/sphere: kick, drift, forces with the
// half-step velocity, kick); the Coriolis term is applied as an exact rotation of v by
// -2 Omega dt, split around the drift, so it does no work.
#include "damprig/common/status.hpp"
#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_gear_body_motion.hpp"
#include "damprig/damper/dem_state.hpp"

namespace damprig::damper {

/// Beds of fewer beads step their holes in order on the calling thread: below it the pool's
/// hand-off and the two cores' shared memory traffic cost more than a second thread saves
/// (bench/RESULTS.md, "The DEM's holes on the shared thread pool": 0.70x at 486 beads, 0.85x
/// at 948, 1.06x at 1416, 1.2x at 2250 on 2 threads). The results are the same either way.
inline constexpr int kDemMinBeadsForThreads = 2000;

/// Computes the forces, load and energies at the current positions for the gear motion
/// `motion` and starts the energy audit. Call once before the first dem_step(). Never throws.
/// `max_threads` as for dem_step().
template <int D>
void dem_initialize(const DamperModel& model, DemState<D>& state, const GearBodyMotion& motion,
                    std::size_t max_threads = 0) noexcept;

/// Advances the beads by h seconds; `end_motion` is the gear motion at the end of the step
/// (the start is the motion of the previous call). Counts anomalies in the state and never
/// throws; h should not exceed model.dt(). Allocates nothing.
///
/// The holes are independent between two gear steps and run as one task each on the shared
/// ThreadPool (at most `max_threads` threads; 0 = the pool's size; beds under 256 beads run
/// on the calling thread). The state after a step is bit for bit the same whatever the
/// thread count: each hole's arithmetic is the same, and the load and anomalies are combined
/// in hole order.
template <int D>
void dem_step(const DamperModel& model, DemState<D>& state, const GearBodyMotion& end_motion,
              double h, std::size_t max_threads = 0) noexcept;

/// Load on the gear at the last force evaluation, summed over the holes (not averaged).
template <int D>
DamperLoad dem_instant_load(const DemState<D>& state) noexcept;

/// The damper's anomaly policy as a status: with policy "stop" and any anomaly counted, the
/// first anomaly's cause, simulated time and counts (and for overlaps the bound and the
/// step); ok otherwise.
template <int D>
Status dem_policy_status(const DamperModel& model, const DemState<D>& state) noexcept;

/// Runs the stand-alone drive from the state's time to t_end (s) with the model's step,
/// initialising first if needed. The time of step k is t0 + k h (never accumulated). Stops at
/// the first step the policy stops for and returns that status; ok otherwise.
template <int D>
Status dem_run(const DamperModel& model, DemState<D>& state, const DemDriveSpec& drive,
               double t_end);

}  // namespace damprig::damper
