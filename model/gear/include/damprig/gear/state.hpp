#pragma once
// Everything that changes during a run of a compiled Model: positions, velocities, energy
// integrals, the contact / stiffness mode, filter memory, counters and integrator scratch.
// make_state() allocates; step() (simulation.hpp) never does.
#include <array>
#include <cstdint>

#include "damprig/common/random.hpp"

#include "damprig/gear/anti_alias_filter.hpp"
#include "damprig/gear/external_load.hpp"
#include "damprig/gear/model.hpp"

namespace damprig::gear {

/// The discrete part of the state: which flank is in contact and which stiffness segment
/// the mesh phase is in. Integrators hold it fixed across a step and switch it at events.
struct Mode {
  int contact = 1;         ///< +1 drive flank, 0 separated, -1 back flank
  std::int64_t cycle = 0;  ///< floor of the mesh phase
  int segment = 0;         ///< stiffness segment of the phase fraction
  bool operator==(const Mode&) const = default;
};

/// Why a run was stopped by the divergence policy.
enum class Anomaly { kNone, kNonFinite, kEnergyResidual, kDeflection, kStepUnderflow };
const char* to_string(Anomaly a) noexcept;

/// Mesh quantities at one evaluation.
struct MeshSample {
  double phase = 0;       ///< mesh phase p, mesh periods
  double deflection = 0;  ///< delta, m (dynamic transmission error along the LOA)
  double force = 0;       ///< W, N
  double stiffness = 0;   ///< k(p), N/m
};

/// Mutable state of one run.
struct State {
  std::array<double, kStateSize> y{};   ///< [q(17), v(17), energy integrals(5)]
  std::array<double, kStateSize> dy{};  ///< derivative at (t, y), kept current
  double t = 0;                         ///< s; = step_index * dt for fixed steps
  std::int64_t step_index = 0;          ///< fixed-step integrators
  std::int64_t grid_index = 0;          ///< output-grid samples reached
  Mode mode;
  MeshSample mesh;         ///< mesh quantities at (t, y), kept current by step()
  double dt_adaptive = 0;  ///< dp45: next trial step
  double stored_energy0 = 0;

  // Counters (the divergence policy and the run summary read them).
  Anomaly anomaly = Anomaly::kNone;
  double anomaly_time = 0;
  double anomaly_value = 0;
  std::int64_t rhs_evaluations = 0;
  std::int64_t accepted_steps = 0;
  std::int64_t rejected_steps = 0;
  std::int64_t contact_events = 0;  ///< contact-mode changes
  std::int64_t separations = 0;     ///< drive-flank contact lost
  std::int64_t back_contacts = 0;   ///< back-flank impacts
  std::int64_t stiffness_switches = 0;
  double last_contact_event_t = 0;  ///< time of the latest contact-mode change, s
  std::int64_t separated_grid_samples = 0;

  // External loads on the bodies (not owned; set for one advance() call only).
  BodyLoads loads;

  // Output chain.
  std::array<AntiAliasState, 4> filters{};  ///< horizontal, vertical, mesh force, DTE
  Rng rng;

  // Integrator scratch.
  std::array<std::array<double, kStateSize>, 7> k{};
  std::array<double, kStateSize> y_trial{}, y_save{};
};

/// Initial state at the model's static equilibrium, nominal speed, t = 0.
State make_state(const Model& model);

/// Total stored energy (kinetic + elastic, including the coupling and the load's own) in J.
double stored_energy(const Model& model, const State& state);

/// Mode implied by a state vector at time t (no freezing).
Mode live_mode(const Model& model, double t, const double* y) noexcept;

/// Derivative of the state vector at (t, y). With `frozen` the contact branch and stiffness
/// segment are those of the mode (smooth extension across its boundaries), otherwise they
/// follow y. Fills `mesh` if given. Allocation-free, never throws.
void derivatives(const Model& model, const State& state, double t, const double* y,
                 const Mode* frozen, double* dy, MeshSample* mesh = nullptr) noexcept;

}  // namespace damprig::gear
