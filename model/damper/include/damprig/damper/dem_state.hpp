#pragma once
// Everything that changes during a DEM run of the particle damper: bead positions,
// velocities and spins (gear frame, relative to the gear), per-contact history, the energy
// audit and the anomaly counters. Sized once from the compiled model; a step allocates
// nothing.
#include <cstdint>
#include <string>
#include <vector>

#include "damprig/damper/dem_damper_model.hpp"
#include "damprig/damper/dem_vec.hpp"

namespace damprig::damper {

/// Energy audit of one hole (or of the whole damper), J, cumulative since initialisation.
/// Energies are measured in the frame that translates with the gear centre without rotating,
/// where the balance is
///   (T + U) - (T + U)_0 = W_walls + W_field - D_n - D_t - D_r  (+ residual),
/// T = sum 1/2 m |v + Omega z x r|^2 + 1/2 I |w + Omega z|^2 (bead kinetic energy),
/// U = elastic energy stored in normal, tangential and rolling springs,
/// W_walls = integral of Omega * (torque of the wall actions on the beads about z) dt,
/// W_field = integral of sum m (g - a_O) . v dt.
struct DemEnergy {
  double initial = 0.0;                ///< (T + U) at initialisation
  double kinetic = 0.0;                ///< T now
  double elastic = 0.0;                ///< U now
  double work_walls = 0.0;             ///< W_walls
  double work_field = 0.0;             ///< W_field (gravity and the gear-centre acceleration)
  double dissipated_normal = 0.0;      ///< D_n: normal damping (collisions)
  double dissipated_tangential = 0.0;  ///< D_t: Coulomb sliding + tangential damping
  double dissipated_rolling = 0.0;     ///< D_r: rolling resistance

  double dissipated() const noexcept {
    return dissipated_normal + dissipated_tangential + dissipated_rolling;
  }
  /// The audit since `then` (an earlier snapshot of the same run): works and losses after
  /// it, its T + U as the initial energy.
  DemEnergy since(const DemEnergy& then) const noexcept {
    DemEnergy e = *this;
    e.initial = then.kinetic + then.elastic;
    e.work_walls -= then.work_walls;
    e.work_field -= then.work_field;
    e.dissipated_normal -= then.dissipated_normal;
    e.dissipated_tangential -= then.dissipated_tangential;
    e.dissipated_rolling -= then.dissipated_rolling;
    return e;
  }
  /// (T + U) - (T + U)_0 - W_walls - W_field + D; zero for exact integration.
  double residual() const noexcept {
    return kinetic + elastic - initial - work_walls - work_field + dissipated();
  }
  DemEnergy& operator+=(const DemEnergy& o) noexcept;
};

/// Kinds of anomaly the DEM polices.
enum class DemAnomaly { kNone, kNonFinite, kOverlap, kEnergyGrowth, kEscaped, kContactOverflow };
/// Name of an anomaly for messages ("non-finite state", "overlap beyond bound", ...).
const char* dem_anomaly_name(DemAnomaly a) noexcept;

/// Anomaly counters; a step counts, the damper's policy decides (dem_policy_status()).
struct DemAnomalyCounters {
  std::int64_t non_finite = 0;           ///< steps with a NaN/Inf in the bead state
  std::int64_t overlap = 0;              ///< contact-steps with delta/R_b above the bound
  std::int64_t energy_growth = 0;        ///< audits whose residual exceeded the bound
  std::int64_t escaped = 0;              ///< bead-steps with a centre outside its hole
  std::int64_t contact_overflow = 0;     ///< contacts beyond the per-bead history capacity
  DemAnomaly first = DemAnomaly::kNone;  ///< first anomaly met
  double first_time_s = -1.0;            ///< simulated time of the first anomaly
  double worst_overlap_ratio = 0.0;      ///< max delta/R_b seen
  std::int64_t total() const noexcept {
    return non_finite + overlap + energy_growth + escaped + contact_overflow;
  }
};

/// One active contact's history, stored with the lower-indexed bead.
template <int D>
struct DemContact {
  int partner = 0;      ///< other bead (>= 0), or wall: -1 hole wall, -2 end z-, -3 end z+
  DemVec<D> xi{};       ///< tangential spring of the owner relative to the partner, m
  DemSpin<D> m_roll{};  ///< rolling-spring moment, N m
  // Forces of the last evaluation, kept for the energy audit's full-step powers.
  DemVec<D> normal{};      ///< unit normal from the owner towards the partner
  double damping = 0.0;    ///< non-elastic part of the normal force, N (> 0 repulsive)
  DemVec<D> tangential{};  ///< tangential force on the owner, N
  DemSpin<D> rolling{};    ///< rolling moment on the owner, N m
};

/// Maximum contacts with history per bead (12 kissing neighbours + 3 walls, plus slack).
inline constexpr int kMaxContactsPerBead = 18;

/// Mutable state of a D-dimensional DEM run. Public fields, like a simulation "data" block;
/// only the dem_* functions write them.
template <int D>
struct DemState {
  /// Sizes every array from the model and places the beads at the model's initial layout,
  /// at rest relative to the gear. Precondition: model.dimension() == D.
  explicit DemState(const DamperModel& model);

  double time_s = 0.0;       ///< simulated time, s
  std::int64_t steps = 0;    ///< DEM steps taken
  bool initialised = false;  ///< dem_initialize() has run

  // Bead state, gear frame, relative to the hole centre and to the gear's rotation.
  std::vector<DemVec<D>> position;    ///< N, m
  std::vector<DemVec<D>> velocity;    ///< N, m/s (relative to the gear)
  std::vector<DemSpin<D>> spin;       ///< N, rad/s (relative to the gear)
  std::vector<DemVec<D>> accel;       ///< N, m/s^2 (contacts + non-Coriolis frame terms)
  std::vector<DemSpin<D>> ang_accel;  ///< N, rad/s^2
  std::vector<int> cavity_of;         ///< N, hole index of each bead

  // Contact history, double-buffered (N x kMaxContactsPerBead). The partners are also kept
  // in a dense array of their own, so that the history look-up scans a few ints rather than
  // striding through whole contact records.
  std::vector<DemContact<D>> contacts;
  std::vector<int> contact_partner;
  std::vector<int> contact_count;
  std::vector<DemContact<D>> contacts_next;
  std::vector<int> contact_partner_next;
  std::vector<int> contact_count_next;

  // Neighbour cells, one grid per hole, rebuilt by a counting sort at every evaluation: the
  // beads of cell k are cell_bead[cell_start[k] .. cell_start[k+1]), with a copy of their
  // positions in the same order (cell_pos) for the candidate scan.
  std::vector<int> cell_offset;     ///< per hole, first cell index
  std::vector<int> cell_dims;       ///< per hole, 3 ints (nx, ny, nz)
  std::vector<double> cell_size;    ///< per hole, m
  std::vector<int> cell_start;      ///< cells + one end sentinel per hole
  std::vector<int> cell_fill;       ///< cells, scratch of the sort
  std::vector<int> cell_bead;       ///< N, bead indices grouped by cell
  std::vector<DemVec<D>> cell_pos;  ///< N, positions in cell_bead order
  std::vector<int> bead_cell;       ///< N, cell of each bead within its hole's grid

  // Frame at the last force evaluation.
  double frame_angle = 0.0, frame_rate = 0.0, frame_accel = 0.0;
  double field_gear[3] = {0.0, 0.0, 0.0};  ///< (g - a_O) in gear-frame components, m/s^2

  // Load on the gear from the last force evaluation, per hole (3 comps + torque).
  std::vector<double> hole_force;   ///< holes x 3, gear frame, N
  std::vector<double> hole_torque;  ///< holes, N m about z

  // Energy audit, per hole, plus the powers at the last step end for the trapezoid rule.
  std::vector<DemEnergy> energy;
  std::vector<double> power_walls_prev;
  std::vector<double> power_field_prev;
  std::vector<double> power_damping_prev;      ///< per hole, W (normal damping)
  std::vector<double> power_tangential_prev;   ///< per hole, W (tangential forces)
  std::vector<double> power_rolling_prev;      ///< per hole, W (rolling moments)
  std::vector<double> tangential_energy_prev;  ///< per hole, J (for the D_t closure)
  std::vector<double> elastic_tangential_now;  ///< per hole, J, at the last evaluation
  std::vector<double> elastic_rolling_now;     ///< per hole, J, at the last evaluation
  std::vector<double> rolling_energy_prev;     ///< per hole, J (for the D_r closure)

  DemAnomalyCounters anomalies;
};

/// Sum of the per-hole energy audits.
template <int D>
DemEnergy total_energy(const DemState<D>& state) noexcept;

}  // namespace damprig::damper
