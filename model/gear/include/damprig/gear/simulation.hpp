#pragma once
// Running a compiled Model: one integrator step at a time (step) or a whole recording
// (simulate). Fixed-step RK4 and velocity Verlet follow the state's mode at every
// evaluation; Dormand-Prince 5(4) freezes the mode across a step and locates contact loss,
// re-contact and the stiffness jumps as events, restarting the step at each one.
// Output: housing acceleration on the internal grid (rate = output rate x grid_decimation)
// -> Butterworth anti-alias model -> every grid_decimation-th sample, indexed by an integer.
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "damprig/common/signal_block.hpp"
#include "damprig/common/status.hpp"
#include "damprig/gear/external_load.hpp"
#include "damprig/gear/model.hpp"
#include "damprig/gear/state.hpp"

namespace damprig::gear {

/// Energy audit of a run from t = 0, J. residual = W_in - W_out + W_exc + W_ext - D - dE,
/// zero for an exact solution; W_exc collects the parametric work of k(p) (smooth part
/// 0.5 k' p' f^2 and 0.5 dk f^2 at each jump) and the work of the transmission error.
struct EnergyBalance {
  double input_work = 0;       ///< by the motor (speed drive) or input torque
  double output_work = 0;      ///< taken by the load
  double excitation_work = 0;  ///< parametric + transmission-error work on the bodies
  double external_work = 0;    ///< by external loads (damper) on the bodies
  double dissipated = 0;       ///< viscous: mesh, bearings, mounts, coupling
  double stored_change = 0;    ///< kinetic + elastic, end minus start
  double residual = 0;
  /// |in| + |out| + |exc| + |ext| + D: the scale the divergence policy compares against.
  double throughput() const noexcept;
  /// |residual| / dissipated (the speed-vs-error protocol's figure), or / throughput when
  /// nothing is dissipated.
  double relative_residual() const noexcept;
};

/// The energy audit of a state.
EnergyBalance energy_balance(const Model& model, const State& state);

/// Advances the state by one fixed step (RK4, Verlet) or to the next output-grid point
/// (DP45). Allocation-free and never throws: anomalies (non-finite state, deflection beyond
/// the limit, step underflow) are recorded in state.anomaly and further steps are no-ops.
void step(const Model& model, State& state) noexcept;

/// CPU time of the calling thread, s, plus what the shared pool's workers spent on regions it
/// started (a DEM's holes): the figure for speed on a shared host, where wall time also
/// charges the neighbours' load.
double thread_cpu_seconds() noexcept;

/// Options of a whole run.
struct SimulationOptions {
  ExternalLoad* load = nullptr;  ///< not owned; must outlive the call
  Body load_body = Body::kGear;
  double duration_s = -1;  ///< < 0: the scene's run.duration_s
};

/// Counters and timings of a run.
struct SimulationDiagnostics {
  std::int64_t accepted_steps = 0, rejected_steps = 0, rhs_evaluations = 0;
  std::int64_t contact_events = 0, separations = 0, back_contacts = 0, stiffness_switches = 0;
  double separated_fraction = 0;  ///< of recorded grid samples with the drive flank open
  double dt_s = 0;                ///< fixed step, or mean accepted step for DP45
  double wall_time_s = 0;
  double cpu_time_s = 0;   ///< CPU time of the calling thread (robust on a shared host)
  double simulated_s = 0;  ///< settle + recorded
  double wall_per_simulated_s() const noexcept {
    return simulated_s > 0 ? wall_time_s / simulated_s : 0.0;
  }
  double cpu_per_simulated_s() const noexcept {
    return simulated_s > 0 ? cpu_time_s / simulated_s : 0.0;
  }
};

/// What a run produces. All series share the output index base: sample i of every series
/// is at (first_sample_index + i) / output_rate, first_sample_index = settle samples.
struct SimulationResult {
  SignalBlock acceleration;          ///< tri-axial housing acceleration, m/s^2
  std::vector<double> mesh_force_n;  ///< W through the same anti-alias model
  std::vector<double> dte_m;         ///< dynamic transmission error delta, same filter
  EnergyBalance energy;
  SimulationDiagnostics diagnostics;
  /// Ok, or why the divergence policy stopped the run (cause, simulated time, numbers); the
  /// samples after that time are zero and must not be used.
  Status status;
};

/// Everything that changes while a compiled Model produces its recording: the integrator
/// State and the output grid's bookkeeping. A value: a copy resumes bit for bit (snapshots,
/// a run continued from a settled state). The external load is not part of it; each
/// advance() is given the load to use.
struct RunState {
  State state;
  std::array<double, 4> prev{}, now{};  ///< outputs at the last two step ends (interpolation)
  std::int64_t grid = 0;                ///< output-grid points done (internal rate)
  int pending = 0;                      ///< grid points of the last step not yet emitted
  std::int64_t recorded = 0;            ///< recorded samples produced so far
  std::int64_t separated = 0;           ///< recorded grid points with the drive flank open
  double wall_s = 0, cpu_s = 0;         ///< wall and thread CPU time spent advancing, s
  /// Ok, or the anomaly (cause, simulated time, numbers) that finished the run.
  Status status;
};

/// The state at t = 0, before the settle: the model's static equilibrium, filters settled on
/// the first output. `load` (may be null) is the load the run will be advanced with: its
/// wrench enters the first derivative and its stored energy the audit's start.
RunState start_run(const Model& model, ExternalLoad* load = nullptr, Body load_body = Body::kGear);
/// The same with a load on each body (beads in both gears).
RunState start_run(const Model& model, const BodyLoads& loads);

/// Simulates the next `n` recorded output samples into `accel` (replaced; its first sample
/// index continues the previous chunk) and, if given, the mesh force (N) and the dynamic
/// transmission error (m) through the same anti-alias model. advance(a) then advance(b)
/// gives exactly the samples of advance(a + b). `load` (may be null; not kept past the call)
/// acts on `load_body`. Returns ok, or the anomaly when the divergence policy stops the run;
/// the run is then finished and every later call returns the same status. Never throws
/// (n < 0 is a programmer error).
Status advance(const Model& model, RunState& run, std::int64_t n, SignalBlock& accel,
               std::vector<double>* mesh_force_n = nullptr, std::vector<double>* dte_m = nullptr,
               ExternalLoad* load = nullptr, Body load_body = Body::kGear) noexcept;
/// The same with a load on each body.
Status advance(const Model& model, RunState& run, std::int64_t n, SignalBlock& accel,
               std::vector<double>* mesh_force_n, std::vector<double>* dte_m,
               const BodyLoads& loads) noexcept;

/// Counters and timings of a run so far.
SimulationDiagnostics diagnostics(const Model& model, const RunState& run) noexcept;

/// A run that owns its state and load pointer, for callers with one load for the whole run.
/// Holds the model by reference: it must outlive the Simulation.
class Simulation {
 public:
  explicit Simulation(const Model& model, const SimulationOptions& options = {})
      : m_(model),
        load_(options.load),
        body_(options.load_body),
        run_(start_run(model, options.load, options.load_body)) {}

  /// gear::advance() with this run's load.
  Status advance(std::int64_t n, SignalBlock& accel, std::vector<double>* mesh_force_n = nullptr,
                 std::vector<double>* dte_m = nullptr) noexcept {
    return gear::advance(m_, run_, n, accel, mesh_force_n, dte_m, load_, body_);
  }
  const Status& status() const noexcept { return run_.status; }
  std::int64_t recorded_samples() const noexcept { return run_.recorded; }
  EnergyBalance energy() const { return energy_balance(m_, run_.state); }
  SimulationDiagnostics diagnostics() const { return gear::diagnostics(m_, run_); }
  const State& state() const noexcept { return run_.state; }
  const RunState& run_state() const noexcept { return run_; }

 private:
  const Model& m_;
  ExternalLoad* load_;
  Body body_;
  RunState run_;
};

/// Runs settle + duration and returns the recording; `status` says whether the divergence
/// policy stopped it (cause and simulated time).
SimulationResult simulate(const Model& model, const SimulationOptions& options = {});

}  // namespace damprig::gear
