#include "damprig/damper/dem_state.hpp"

#include <algorithm>
#include <cmath>

#include "damprig/common/errors.hpp"

namespace damprig::damper {

DemEnergy& DemEnergy::operator+=(const DemEnergy& o) noexcept {
  initial += o.initial;
  kinetic += o.kinetic;
  elastic += o.elastic;
  work_walls += o.work_walls;
  work_field += o.work_field;
  dissipated_normal += o.dissipated_normal;
  dissipated_tangential += o.dissipated_tangential;
  dissipated_rolling += o.dissipated_rolling;
  return *this;
}

const char* dem_anomaly_name(DemAnomaly a) noexcept {
  switch (a) {
    case DemAnomaly::kNone:
      return "none";
    case DemAnomaly::kNonFinite:
      return "non-finite bead state (NaN/Inf)";
    case DemAnomaly::kOverlap:
      return "overlap beyond the bound";
    case DemAnomaly::kEnergyGrowth:
      return "energy-audit residual beyond the bound (energy growth)";
    case DemAnomaly::kEscaped:
      return "bead left its cavity";
    case DemAnomaly::kContactOverflow:
      return "more contacts per bead than the history holds";
  }
  return "unknown";
}

template <int D>
DemState<D>::DemState(const DamperModel& model) {
  DAMPRIG_CHECK(model.dimension() == D, "DemState dimension must match the compiled damper");
  const auto n = static_cast<std::size_t>(model.bead_count());
  const auto holes = model.cavities().size();
  position.resize(n);
  velocity.assign(n, DemVec<D>{});
  spin.assign(n, DemSpin<D>{});
  accel.assign(n, DemVec<D>{});
  ang_accel.assign(n, DemSpin<D>{});
  cavity_of.resize(n);
  const auto& init = model.initial_positions();
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < D; ++d) position[i][d] = init[i * D + static_cast<std::size_t>(d)];
  }
  contacts.assign(n * kMaxContactsPerBead, DemContact<D>{});
  contacts_next.assign(n * kMaxContactsPerBead, DemContact<D>{});
  contact_partner.assign(n * kMaxContactsPerBead, 0);
  contact_partner_next.assign(n * kMaxContactsPerBead, 0);
  contact_count.assign(n, 0);
  contact_count_next.assign(n, 0);
  int cells = 0;
  for (std::size_t h = 0; h < holes; ++h) {
    const auto& c = model.cavities()[h];
    for (int b = 0; b < c.bead_count; ++b)
      cavity_of[static_cast<std::size_t>(c.first_bead + b)] = static_cast<int>(h);
    // Cells at least one bead diameter wide, so contacts are only with adjacent cells.
    const double want = 2.0 * c.bead_radius;
    const int nxy = std::max(1, static_cast<int>(std::floor(2.0 * c.hole_radius / want)));
    const int nz = D == 3 ? std::max(1, static_cast<int>(std::floor(c.length / want))) : 1;
    cell_offset.push_back(cells);
    cell_dims.insert(cell_dims.end(), {nxy, nxy, nz});
    cell_size.push_back(2.0 * c.hole_radius / nxy);
    cell_size.push_back(D == 3 ? c.length / nz : 1.0);
    // One more entry: the hole's own end sentinel (holes are binned at once on the pool).
    cells += nxy * nxy * nz + 1;
  }
  cell_start.assign(static_cast<std::size_t>(cells), 0);
  cell_fill.assign(static_cast<std::size_t>(cells), 0);
  cell_bead.assign(n, 0);
  cell_pos.assign(n, DemVec<D>{});
  bead_cell.assign(n, 0);
  hole_force.assign(holes * 3, 0.0);
  hole_torque.assign(holes, 0.0);
  energy.assign(holes, DemEnergy{});
  power_walls_prev.assign(holes, 0.0);
  power_field_prev.assign(holes, 0.0);
  power_damping_prev.assign(holes, 0.0);
  power_tangential_prev.assign(holes, 0.0);
  power_rolling_prev.assign(holes, 0.0);
  tangential_energy_prev.assign(holes, 0.0);
  elastic_tangential_now.assign(holes, 0.0);
  elastic_rolling_now.assign(holes, 0.0);
  rolling_energy_prev.assign(holes, 0.0);
}

template <int D>
DemEnergy total_energy(const DemState<D>& state) noexcept {
  DemEnergy e;
  for (const auto& h : state.energy) e += h;
  return e;
}

template struct DemState<2>;
template struct DemState<3>;
template DemEnergy total_energy(const DemState<2>&) noexcept;
template DemEnergy total_energy(const DemState<3>&) noexcept;

}  // namespace damprig::damper
