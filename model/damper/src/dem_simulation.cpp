#include "damprig/damper/dem_simulation.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/thread_pool.hpp"

namespace damprig::damper {
namespace {

// Gear frame at one instant: rotation, rate, acceleration, and the uniform field g - a_O in
// gear-frame components.
struct Frame {
  double theta = 0.0, omega = 0.0, alpha = 0.0;
  double field[3] = {0.0, 0.0, 0.0};
};

Frame make_frame(const GearBodyMotion& m) {
  Frame f;
  f.theta = m.angle_rad;
  f.omega = m.rate_rad_per_s;
  f.alpha = m.accel_rad_per_s2;
  const std::array<double, 3> gi = {m.gravity_m_per_s2[0] - m.centre_accel_m_per_s2[0],
                                    m.gravity_m_per_s2[1] - m.centre_accel_m_per_s2[1],
                                    m.gravity_m_per_s2[2] - m.centre_accel_m_per_s2[2]};
  const auto g = inertial_to_gear(gi, m.angle_rad);
  for (int k = 0; k < 3; ++k) f.field[k] = g[static_cast<std::size_t>(k)];
  return f;
}

template <int D>
void note(DemState<D>& s, DemAnomaly a) noexcept {
  if (s.anomalies.first == DemAnomaly::kNone) {
    s.anomalies.first = a;
    s.anomalies.first_time_s = s.time_s;
  }
}

// Position from the gear axis of a bead at p in hole c (gear frame).
template <int D>
inline DemVec<D> from_axis(const DemCavity& c, const DemVec<D>& p) noexcept {
  DemVec<D> r = p;
  r[0] += c.centre_x;
  r[1] += c.centre_y;
  return r;
}

// Frame acceleration without Coriolis: Omega^2 r_perp - alpha z x r + (g - a_O).
template <int D>
inline DemVec<D> frame_accel(const Frame& f, const DemVec<D>& r) noexcept {
  DemVec<D> a;
  a[0] = f.omega * f.omega * r[0] + f.alpha * r[1] + f.field[0];
  a[1] = f.omega * f.omega * r[1] - f.alpha * r[0] + f.field[1];
  if constexpr (D == 3) a[2] = f.field[2];
  return a;
}

template <int D>
inline double spin_z(const DemSpin<D>& w) noexcept {
  if constexpr (D == 2) {
    return w[0];
  } else {
    return w[2];
  }
}

// Rotates the in-plane part of v by angle a about z.
template <int K>
inline void rotate_z(DemVec<K>& v, double c, double s) noexcept {
  if constexpr (K >= 2) {
    const double x = v[0], y = v[1];
    v[0] = c * x - s * y;
    v[1] = s * x + c * y;
  }
}

// Anomalies met by one hole in one step, merged into the state in hole order afterwards: the
// holes run on the shared thread pool, and the merge keeps the counts and the first anomaly
// what one thread stepping the holes in order finds (kernel anomalies of every hole first,
// then non-finite states, then the energy audit, as the sequential step meets them).
struct HoleAnomalies {
  DemAnomalyCounters counts;
  DemAnomaly kernel_first = DemAnomaly::kNone;
  bool non_finite = false;
  bool energy_growth = false;
  void kernel(DemAnomaly a) noexcept {
    if (kernel_first == DemAnomaly::kNone) kernel_first = a;
  }
};

template <int D>
void merge_anomalies(DemState<D>& s, const HoleAnomalies* an, std::size_t holes) noexcept {
  auto& t = s.anomalies;
  for (std::size_t hi = 0; hi < holes; ++hi) {
    const auto& c = an[hi].counts;
    t.non_finite += c.non_finite;
    t.overlap += c.overlap;
    t.energy_growth += c.energy_growth;
    t.escaped += c.escaped;
    t.contact_overflow += c.contact_overflow;
    t.worst_overlap_ratio = std::max(t.worst_overlap_ratio, c.worst_overlap_ratio);
  }
  for (std::size_t hi = 0; hi < holes; ++hi) {
    if (an[hi].kernel_first != DemAnomaly::kNone) note(s, an[hi].kernel_first);
  }
  for (std::size_t hi = 0; hi < holes; ++hi) {
    if (an[hi].non_finite) note(s, DemAnomaly::kNonFinite);
  }
  for (std::size_t hi = 0; hi < holes; ++hi) {
    if (an[hi].energy_growth) note(s, DemAnomaly::kEnergyGrowth);
  }
}

// Runs task(hole) for every hole, on the shared pool when the bed is large enough.
template <class Task>
void for_each_hole(const DamperModel& model, std::size_t max_threads, Task&& task) noexcept {
  const std::size_t holes = model.cavities().size();
  const std::size_t threads = model.bead_count() >= kDemMinBeadsForThreads ? max_threads : 1;
  ThreadPool::shared().run(holes, threads == 0 ? 0 : threads,
                           [&](std::size_t, std::size_t hi) { task(hi); });
}

// Per-hole accumulators filled during one force evaluation.
struct HoleSums {
  double elastic_normal = 0.0;
  double elastic_tangential = 0.0;
  double elastic_rolling = 0.0;
};

template <int D>
class ForceKernel {
 public:
  ForceKernel(const DamperModel& model, DemState<D>& s, const Frame& f, double h,
              HoleAnomalies& anomalies)
      : model_(model),
        s_(s),
        f_(f),
        h_(h),
        rolling_(model.rolling() == RollingModel::kEpsd2),
        an_(anomalies) {}

  // Contact forces and torques on every bead, the load on the gear, elastic energy and
  // dissipation increments per hole. Writes accel/ang_accel as forces first, then converts.
  // One hole: it touches only its own beads, their contact slots and its own cells and load
  // entries, so holes may run at once. The contact histories are read from `contacts` and
  // written to `contacts_next`; the caller swaps the two once every hole is done.
  void hole(int hi, const DemCavity& c, HoleSums& sum) noexcept {
    const int first = c.first_bead, last = c.first_bead + c.bead_count;
    for (int i = first; i < last; ++i) {
      const auto iu = static_cast<std::size_t>(i);
      s_.accel[iu] = DemVec<D>{};
      s_.ang_accel[iu] = DemSpin<D>{};
      s_.contact_count_next[iu] = 0;
    }
    // The hole's load is summed here and stored once at the end: the holes' load entries share
    // cache lines, and a write per contact from every thread made them bounce between cores.
    hole_force_[0] = hole_force_[1] = hole_force_[2] = 0.0;
    hole_torque_ = 0.0;
    const auto& pbb = model_.pairs()[static_cast<std::size_t>(c.pair_bead_bead)];
    const auto& pbw = model_.pairs()[static_cast<std::size_t>(c.pair_bead_wall)];
    const auto& pbe = model_.pairs()[static_cast<std::size_t>(c.pair_bead_end)];
    const double rb = c.bead_radius;
    const double max_overlap = c.max_overlap;

    // Cell lists for this hole.
    const int off = s_.cell_offset[static_cast<std::size_t>(hi)];
    const int nx = s_.cell_dims[static_cast<std::size_t>(3 * hi)];
    const int ny = s_.cell_dims[static_cast<std::size_t>(3 * hi + 1)];
    const int nz = s_.cell_dims[static_cast<std::size_t>(3 * hi + 2)];
    const double csxy = s_.cell_size[static_cast<std::size_t>(2 * hi)];
    const double csz = s_.cell_size[static_cast<std::size_t>(2 * hi + 1)];
    const int ncell = nx * ny * nz;
    // This hole's cells run [off, off + ncell); the entry at off + ncell is its own end
    // sentinel (DemState gives every hole one, so that holes binned at once never share it).
    int* start = s_.cell_start.data() + off;
    int* fill = s_.cell_fill.data() + off;
    std::fill(start, start + ncell + 1, 0);
    const double rh = c.hole_radius, half_len = 0.5 * c.length;
    // Products, not quotients: two divisions per bead were a tenth of a 2D step. A bead within
    // rounding of a cell boundary may land on either side; the cells are a bead diameter wide,
    // so a pair missed that way would overlap by rounding only.
    const double inv_xy = 1.0 / csxy, inv_z = 1.0 / csz;
    for (int i = first; i < last; ++i) {
      const auto& p = s_.position[static_cast<std::size_t>(i)];
      const int ix = std::clamp(static_cast<int>((p[0] + rh) * inv_xy), 0, nx - 1);
      const int iy = std::clamp(static_cast<int>((p[1] + rh) * inv_xy), 0, ny - 1);
      int iz = 0;
      if constexpr (D == 3) iz = std::clamp(static_cast<int>((p[2] + half_len) * inv_z), 0, nz - 1);
      const int cell = (iz * ny + iy) * nx + ix;
      s_.bead_cell[static_cast<std::size_t>(i)] = cell;
      ++start[cell + 1];
      // NaN fails both comparisons, so a non-finite bead also counts here.
      double rho2 = p[0] * p[0] + p[1] * p[1];
      bool inside = rho2 <= rh * rh;
      if constexpr (D == 3) inside = inside && std::abs(p[2]) <= half_len;
      if (!inside) {
        ++an_.counts.escaped;
        an_.kernel(DemAnomaly::kEscaped);
      }
    }
    // The running sum stays in a register: start and fill may alias for the compiler, which
    // otherwise stored and reloaded it once per cell.
    start[0] = first;
    for (int k = 0, run = first; k < ncell; ++k) {
      run += start[k + 1];
      start[k + 1] = run;
      fill[k] = run;
    }
    // Filled from each cell's end, so a cell lists its beads in descending index: the order
    // in which contacts have always been met, which keeps the force sums' rounding unchanged.
    for (int i = first; i < last; ++i) {
      const int k = --fill[s_.bead_cell[static_cast<std::size_t>(i)]];
      s_.cell_bead[static_cast<std::size_t>(k)] = i;
      s_.cell_pos[static_cast<std::size_t>(k)] = s_.position[static_cast<std::size_t>(i)];
    }

    // Wall contacts. Most beads are clear of the curved wall by far more than rounding, which
    // rho^2 alone shows; the margin keeps the exact test below the only one that decides.
    worst_delta_ = 0.0;
    const double clear = rh - rb, clear2 = clear > 0.0 ? clear * clear * (1.0 - 1e-9) : 0.0;
    for (int i = first; i < last; ++i) {
      const auto& p = s_.position[static_cast<std::size_t>(i)];
      const double rho2 = p[0] * p[0] + p[1] * p[1];
      if (rho2 >= clear2) {
        const double rho = std::sqrt(rho2);
        const double delta = rho + rb - rh;
        if (delta > 0.0 && rho > 0.0) {
          DemVec<D> nrm{};
          nrm[0] = p[0] / rho;
          nrm[1] = p[1] / rho;
          wall(hi, c, i, -1, nrm, delta, pbw, max_overlap, sum);
        }
      }
      if constexpr (D == 3) {
        const double d_lo = -half_len - (p[2] - rb);
        if (d_lo > 0.0)
          wall(hi, c, i, -2, DemVec<D>{{0.0, 0.0, -1.0}}, d_lo, pbe, max_overlap, sum);
        const double d_hi = p[2] + rb - half_len;
        if (d_hi > 0.0) wall(hi, c, i, -3, DemVec<D>{{0.0, 0.0, 1.0}}, d_hi, pbe, max_overlap, sum);
      }
    }

    // Bead-bead contacts: the rest of the own cell and a half stencil of neighbour cells,
    // visited as (+x), (y+1: x-1..x+1), then in 3D (z+1, y-1..y+1: x-1..x+1). Cells adjacent
    // in x are adjacent in cell_bead, so each stencil row is one contiguous run, and the own
    // cell's tail joins the +x cell's run.
    const double reach2 = 4.0 * rb * rb;
    const int* cb = s_.cell_bead.data();
    const DemVec<D>* cp = s_.cell_pos.data();
    for (int cz = 0; cz < nz; ++cz) {
      for (int cy = 0; cy < ny; ++cy) {
        const int row = (cz * ny + cy) * nx;
        for (int cx = 0; cx < nx; ++cx) {
          const int cell = row + cx;
          const int xlo = std::max(cx - 1, 0) - cx, xhi = std::min(cx + 1, nx - 1) - cx;
          for (int k = start[cell]; k < start[cell + 1]; ++k) {
            const int i = cb[k];
            const DemVec<D> pi = cp[k];
            auto scan = [&](int from, int to) {
              for (int m = from; m < to; ++m) {
                const DemVec<D> d = cp[m] - pi;
                const double dist2 = dot(d, d);
                if (dist2 < reach2 && dist2 > 0.0)
                  pair(i, cb[m], d, dist2, c, pbb, max_overlap, sum);
              }
            };
            scan(k + 1, start[cell + xhi + 1]);
            if (cy + 1 < ny) scan(start[cell + nx + xlo], start[cell + nx + xhi + 1]);
            if constexpr (D == 3) {
              if (cz + 1 < nz) {
                for (int dy = -1; dy <= 1; ++dy) {
                  if (cy + dy < 0 || cy + dy >= ny) continue;
                  const int other = cell + nx * ny + dy * nx;
                  scan(start[other + xlo], start[other + xhi + 1]);
                }
              }
            }
          }
        }
      }
    }

    // max(delta) / rb equals the max of the ratios: division by rb > 0 rounds monotonically.
    an_.counts.worst_overlap_ratio = std::max(an_.counts.worst_overlap_ratio, worst_delta_ / rb);

    // Convert forces to accelerations, or hold pinned beads with the gear.
    const double m = c.bead_mass, inv_m = 1.0 / c.bead_mass, inv_i = 1.0 / c.bead_inertia;
    double* hf = hole_force_;
    for (int i = first; i < last; ++i) {
      auto& a = s_.accel[static_cast<std::size_t>(i)];
      auto& w = s_.ang_accel[static_cast<std::size_t>(i)];
      const DemVec<D> r = from_axis(c, s_.position[static_cast<std::size_t>(i)]);
      const DemVec<D> af = frame_accel(f_, r);
      if (model_.pin_beads()) {
        // The pin supplies whatever keeps the bead at rest relative to the gear.
        const DemVec<D> f_pin = -(a + m * af);
        DemSpin<D> t_pin = -w;
        if constexpr (D == 2) {
          t_pin[0] += c.bead_inertia * f_.alpha;
        } else {
          t_pin[2] += c.bead_inertia * f_.alpha;
        }
        for (int k = 0; k < D; ++k) hf[k] -= f_pin[k];
        hole_torque_ -= spin_z<D>(moment(r, f_pin)) + spin_z<D>(t_pin);
        a = DemVec<D>{};
        w = DemSpin<D>{};
      } else {
        a = a * inv_m + af;
        w *= inv_i;
        if constexpr (D == 2) {
          w[0] -= f_.alpha;
        } else {
          w[2] -= f_.alpha;
        }
      }
    }
    for (int k = 0; k < 3; ++k) s_.hole_force[static_cast<std::size_t>(3 * hi + k)] = hole_force_[k];
    s_.hole_torque[static_cast<std::size_t>(hi)] = hole_torque_;
  }

 private:
  // History slot of (owner, partner) from the previous step, or nullptr.
  const DemContact<D>* find_history(int owner, int partner) const noexcept {
    const int cnt = s_.contact_count[static_cast<std::size_t>(owner)];
    const auto base = static_cast<std::size_t>(owner) * kMaxContactsPerBead;
    const int* partners = &s_.contact_partner[base];
    for (int k = 0; k < cnt; ++k) {
      if (partners[k] == partner) return &s_.contacts[base + static_cast<std::size_t>(k)];
    }
    return nullptr;
  }

  DemContact<D>* new_slot(int owner, int partner) noexcept {
    int& cnt = s_.contact_count_next[static_cast<std::size_t>(owner)];
    if (cnt >= kMaxContactsPerBead) {
      ++an_.counts.contact_overflow;
      an_.kernel(DemAnomaly::kContactOverflow);
      return nullptr;
    }
    const auto at =
        static_cast<std::size_t>(owner) * kMaxContactsPerBead + static_cast<std::size_t>(cnt);
    DemContact<D>* slot = &s_.contacts_next[at];
    s_.contact_partner_next[at] = partner;
    ++cnt;
    // Only the springs carry over; contact() rewrites the force fields of every slot.
    slot->partner = partner;
    if (const DemContact<D>* old = find_history(owner, partner)) {
      slot->xi = old->xi;
      slot->m_roll = old->m_roll;
    } else {
      slot->xi = DemVec<D>{};
      slot->m_roll = DemSpin<D>{};
    }
    return slot;
  }

  void check_overlap(double delta, double max_overlap) noexcept {
    if (delta > max_overlap) {
      ++an_.counts.overlap;
      an_.kernel(DemAnomaly::kOverlap);
    }
    worst_delta_ = std::max(worst_delta_, delta);
  }

  // One contact with a relative contact-point velocity v_rel of bead i (minus partner),
  // normal n from i towards the partner. Returns the force on i; sets its moment on i.
  // Inlined into its two callers: as a call it was a sixth of the step, passing and
  // returning small vectors through memory.
  [[gnu::always_inline]] DemVec<D> contact(const ContactPairCoefficients& pc, DemContact<D>* slot,
                                           const DemVec<D>& n, double delta, const DemVec<D>& v_rel,
                                           const DemSpin<D>& w_rel, DemSpin<D>& moment_on_i,
                                           HoleSums& sum) noexcept {
    const double delta_dot = dot(v_rel, n);
    const DemVec<D> v_t = v_rel - delta_dot * n;
    const NormalForce nf = normal_force(pc, delta, delta_dot);
    sum.elastic_normal += nf.energy;
    DemVec<D> f = -nf.force * n;
    moment_on_i = DemSpin<D>{};
    const double fn_abs = std::abs(nf.force);
    DemVec<D> xi_tmp{};
    DemVec<D>& xi = slot ? slot->xi : xi_tmp;
    bool sliding = false;
    const DemVec<D> ft = tangential_force<D>(pc, n, v_t, nf.k_t, nf.c_t, fn_abs, h_, xi, sliding);
    f += ft;
    sum.elastic_tangential += 0.5 * nf.k_t * dot(xi, xi);
    if (rolling_) {
      DemSpin<D> mr_tmp{};
      DemSpin<D>& mr = slot ? slot->m_roll : mr_tmp;
      moment_on_i = rolling_moment<D>(pc, n, w_rel, nf.k_t, fn_abs, h_, mr);
      const double k_r = nf.k_t * pc.r_eff * pc.r_eff;
      if (k_r > 0.0) sum.elastic_rolling += 0.5 * dot(mr, mr) / k_r;
    }
    if (slot) {
      slot->normal = n;
      slot->damping = nf.force - nf.elastic;
      slot->tangential = ft;
      slot->rolling = moment_on_i;
    }
    return f;
  }

  void wall(int /*hi*/, const DemCavity& c, int i, int code, const DemVec<D>& n, double delta,
            const ContactPairCoefficients& pc, double max_overlap, HoleSums& sum) noexcept {
    check_overlap(delta, max_overlap);
    const auto iu = static_cast<std::size_t>(i);
    const DemVec<D> lever = c.bead_radius * n;
    const DemVec<D> v_rel = s_.velocity[iu] + cross(s_.spin[iu], lever);
    DemSpin<D> m_roll;
    DemContact<D>* slot = new_slot(i, code);
    const DemVec<D> f = contact(pc, slot, n, delta, v_rel, s_.spin[iu], m_roll, sum);
    s_.accel[iu] += f;
    s_.ang_accel[iu] += moment(lever, f) + m_roll;
    // Reaction on the gear at the contact point.
    const DemVec<D> cp = from_axis(c, s_.position[iu] + lever);
    for (int k = 0; k < D; ++k) hole_force_[k] -= f[k];
    hole_torque_ -= spin_z<D>(moment(cp, f)) + spin_z<D>(m_roll);
  }

  // d = position[j] - position[i] and its square, from the candidate scan. By reference: by
  // value, a disc's offset went through the stack as two halves read back as one vector, a
  // stalled load that was an eighth of the 2D pair's time.
  void pair(int i, int j, const DemVec<D>& d_ij, double dist2, const DemCavity& c,
            const ContactPairCoefficients& pc, double max_overlap, HoleSums& sum) noexcept {
    // Orient the pair so that the owner (history holder) is the lower index.
    DemVec<D> d = d_ij;
    int a = i, b = j;
    if (a > b) {
      std::swap(a, b);
      d = -d;
    }
    const double dist = std::sqrt(dist2);
    const double delta = 2.0 * c.bead_radius - dist;
    check_overlap(delta, max_overlap);
    const DemVec<D> n = d * (1.0 / dist);
    const auto au = static_cast<std::size_t>(a), bu = static_cast<std::size_t>(b);
    const DemVec<D> lever = c.bead_radius * n;
    const DemVec<D> v_rel =
        s_.velocity[au] - s_.velocity[bu] + cross(s_.spin[au] + s_.spin[bu], lever);
    const DemSpin<D> w_rel = s_.spin[au] - s_.spin[bu];
    DemSpin<D> m_roll;
    DemContact<D>* slot = new_slot(a, b);
    const DemVec<D> f = contact(pc, slot, n, delta, v_rel, w_rel, m_roll, sum);
    s_.accel[au] += f;
    s_.accel[bu] -= f;
    // Equal radii: the tangential force gives the same moment on both beads.
    const DemSpin<D> mt = moment(lever, f);
    s_.ang_accel[au] += mt + m_roll;
    s_.ang_accel[bu] += mt - m_roll;
  }

  const DamperModel& model_;
  DemState<D>& s_;
  const Frame& f_;
  double h_;
  bool rolling_;
  HoleAnomalies& an_;
  double worst_delta_ = 0.0;  // largest overlap met in the current hole, m
  double hole_force_[3] = {0.0, 0.0, 0.0};  // this hole's load on the gear, summed per contact
  double hole_torque_ = 0.0;
};

// Kinetic energy and field power of hole hi, in the frame translating with the gear centre.
template <int D>
void kinetic_and_field(const DamperModel& model, const DemState<D>& s, const Frame& f,
                       std::size_t hi, double& kinetic, double& field_power) noexcept {
  const auto& c = model.cavities()[hi];
  double t = 0.0, p = 0.0;
  for (int i = c.first_bead; i < c.first_bead + c.bead_count; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    const DemVec<D> r = from_axis(c, s.position[iu]);
    DemVec<D> v = s.velocity[iu];
    v[0] -= f.omega * r[1];
    v[1] += f.omega * r[0];
    DemSpin<D> w = s.spin[iu];
    if constexpr (D == 2) {
      w[0] += f.omega;
    } else {
      w[2] += f.omega;
    }
    t += 0.5 * c.bead_mass * dot(v, v) + 0.5 * c.bead_inertia * dot(w, w);
    double fv = 0.0;
    for (int k = 0; k < D; ++k) fv += f.field[k] * v[k];
    p += c.bead_mass * fv;
  }
  kinetic = t;
  field_power = p;
}

// Holes of one damper, so that per-hole scratch lives on the stack.
constexpr std::size_t kStackHoles = 64;

// Forces of hole hi at frame f and the energy bookkeeping that follows from them (the first
// evaluation starts the audit).
template <int D>
void evaluate_hole(const DamperModel& model, DemState<D>& s, const Frame& f, double h, bool first,
                   std::size_t hi, HoleAnomalies& an) noexcept {
  HoleSums sm;
  ForceKernel<D>(model, s, f, h, an).hole(static_cast<int>(hi), model.cavities()[hi], sm);
  auto& e = s.energy[hi];
  const double p_walls = -f.omega * s.hole_torque[hi];
  e.elastic = sm.elastic_normal + sm.elastic_tangential + sm.elastic_rolling;
  if (first) {
    double kin = 0.0, pf = 0.0;
    kinetic_and_field<D>(model, s, f, hi, kin, pf);
    e = DemEnergy{};
    e.kinetic = kin;
    e.elastic = sm.elastic_normal + sm.elastic_tangential + sm.elastic_rolling;
    e.initial = e.kinetic + e.elastic;
    s.power_field_prev[hi] = pf;
  } else {
    e.work_walls += 0.5 * h * (p_walls + s.power_walls_prev[hi]);
  }
  s.power_walls_prev[hi] = p_walls;
  s.elastic_tangential_now[hi] = sm.elastic_tangential;
  s.elastic_rolling_now[hi] = sm.elastic_rolling;
}

// After every hole is evaluated: the frame the forces were taken in, and the contact
// histories just written become the current ones.
template <int D>
void finish_evaluation(DemState<D>& s, const Frame& f) noexcept {
  s.frame_angle = f.theta;
  s.frame_rate = f.omega;
  s.frame_accel = f.alpha;
  for (int k = 0; k < 3; ++k) s.field_gear[k] = f.field[k];
  std::swap(s.contacts, s.contacts_next);
  std::swap(s.contact_partner, s.contact_partner_next);
  std::swap(s.contact_count, s.contact_count_next);
}

// Powers of the contact forces of hole hi at the full-step velocities, from the contacts of
// the evaluation just made (`contacts_next` until finish_evaluation swaps them in). Velocity
// Verlet applies each force evaluation as one impulse h F at t_k, whose work is exactly
// h F . v(t_k); summing these with trapezoid end weights books the dissipation the integrator
// actually produced.
template <int D>
void contact_powers(const DamperModel& model, const DemState<D>& s, std::size_t hi, double& p_d,
                    double& p_t, double& p_r) noexcept {
  // A hole's beads are contiguous, so its sums run in bead order in registers.
  const auto& cav = model.cavities()[hi];
  const double rb = cav.bead_radius;
  double pd = 0.0, pt = 0.0, pr = 0.0;
  const auto first = static_cast<std::size_t>(cav.first_bead);
  const auto last = first + static_cast<std::size_t>(cav.bead_count);
  for (std::size_t a = first; a < last; ++a) {
    const int cnt = s.contact_count_next[a];
    const DemContact<D>* base = &s.contacts_next[a * kMaxContactsPerBead];
    for (int k = 0; k < cnt; ++k) {
      const DemContact<D>& c = base[k];
      const DemVec<D> lever = rb * c.normal;
      DemVec<D> v_rel;
      DemSpin<D> w_rel;
      if (c.partner >= 0) {
        const auto b = static_cast<std::size_t>(c.partner);
        v_rel = s.velocity[a] - s.velocity[b] + cross(s.spin[a] + s.spin[b], lever);
        w_rel = s.spin[a] - s.spin[b];
      } else {
        v_rel = s.velocity[a] + cross(s.spin[a], lever);
        w_rel = s.spin[a];
      }
      const double delta_dot = dot(v_rel, c.normal);
      const DemVec<D> v_t = v_rel - delta_dot * c.normal;
      pd += c.damping * delta_dot;
      pt -= dot(c.tangential, v_t);
      pr -= dot(c.rolling, w_rel);
    }
  }
  p_d = pd;
  p_t = pt;
  p_r = pr;
}

template <int D>
void book_contact_powers(const DamperModel& model, DemState<D>& s, double h, bool first,
                         std::size_t hi) noexcept {
  double p_d = 0.0, p_t = 0.0, p_r = 0.0;
  contact_powers<D>(model, s, hi, p_d, p_t, p_r);
  auto& e = s.energy[hi];
  if (!first) {
    e.dissipated_normal += 0.5 * h * (p_d + s.power_damping_prev[hi]);
    e.dissipated_tangential += 0.5 * h * (p_t + s.power_tangential_prev[hi]) -
                               (s.elastic_tangential_now[hi] - s.tangential_energy_prev[hi]);
    e.dissipated_rolling += 0.5 * h * (p_r + s.power_rolling_prev[hi]) -
                            (s.elastic_rolling_now[hi] - s.rolling_energy_prev[hi]);
  }
  s.power_damping_prev[hi] = p_d;
  s.power_tangential_prev[hi] = p_t;
  s.power_rolling_prev[hi] = p_r;
  s.tangential_energy_prev[hi] = s.elastic_tangential_now[hi];
  s.rolling_energy_prev[hi] = s.elastic_rolling_now[hi];
}

// The step's bodies live here, beside the anonymous-namespace types their lambdas capture.
template <int D>
void initialize_impl(const DamperModel& model, DemState<D>& state, const GearBodyMotion& motion,
                     std::size_t max_threads) noexcept {
  const auto holes = model.cavities().size();
  DAMPRIG_CHECK(holes <= kStackHoles, "at most 64 holes per damper");
  const Frame f = make_frame(motion);
  HoleAnomalies an[kStackHoles];
  for_each_hole(model, max_threads, [&](std::size_t hi) {
    evaluate_hole<D>(model, state, f, 0.0, true, hi, an[hi]);
    book_contact_powers<D>(model, state, 0.0, true, hi);
  });
  finish_evaluation(state, f);
  merge_anomalies(state, an, holes);
  state.initialised = true;
}

template <int D>
void step_impl(const DamperModel& model, DemState<D>& s, const GearBodyMotion& end_motion, double h,
               std::size_t max_threads) noexcept {
  const auto holes = model.cavities().size();
  DAMPRIG_CHECK(holes <= kStackHoles, "at most 64 holes per damper");
  const Frame f1 = make_frame(end_motion);
  const bool moving = !model.pin_beads();
  // Kick, half Coriolis rotation, drift, half rotation (velocity Verlet with the Coriolis
  // term as an exact rotation by -2 Omega h; relative spin turns by -Omega h in 3D).
  const double omega_mid = 0.5 * (s.frame_rate + f1.omega);
  const double cv = std::cos(-omega_mid * h), sv = std::sin(-omega_mid * h);
  // A disc's spin has no in-plane part to turn (libm calls are not dropped for being unused).
  double cw = 1.0, sw = 0.0;
  if constexpr (D == 3) {
    cw = std::cos(-0.5 * omega_mid * h);
    sw = std::sin(-0.5 * omega_mid * h);
  }
  s.time_s = std::isnan(end_motion.time_s) ? s.time_s + h : end_motion.time_s;
  ++s.steps;
  // Energy audit check every 64 steps (the residual is cumulative, so none is missed).
  const bool audit = (s.steps & 63) == 0;
  HoleAnomalies an[kStackHoles];
  // Each hole's whole step at once: its beads interact only with each other and the gear.
  for_each_hole(model, max_threads, [&](std::size_t hi) {
    const auto& c = model.cavities()[hi];
    const auto first = static_cast<std::size_t>(c.first_bead);
    const auto last = first + static_cast<std::size_t>(c.bead_count);
    if (moving) {
      for (std::size_t i = first; i < last; ++i) {
        auto& v = s.velocity[i];
        auto& w = s.spin[i];
        v += (0.5 * h) * s.accel[i];
        w += (0.5 * h) * s.ang_accel[i];
        rotate_z(v, cv, sv);
        if constexpr (D == 3) rotate_z(w, cw, sw);
        s.position[i] += h * v;
        rotate_z(v, cv, sv);
        if constexpr (D == 3) rotate_z(w, cw, sw);
      }
    }
    evaluate_hole<D>(model, s, f1, h, false, hi, an[hi]);
    if (moving) {
      for (std::size_t i = first; i < last; ++i) {
        s.velocity[i] += (0.5 * h) * s.accel[i];
        s.spin[i] += (0.5 * h) * s.ang_accel[i];
      }
    }
    book_contact_powers<D>(model, s, h, false, hi);
    // Kinetic energy and field power at the step end (trapezoid rule for the field work).
    double kin = 0.0, pf = 0.0;
    kinetic_and_field<D>(model, s, f1, hi, kin, pf);
    auto& e = s.energy[hi];
    e.work_field += 0.5 * h * (pf + s.power_field_prev[hi]);
    s.power_field_prev[hi] = pf;
    e.kinetic = kin;
    if (!std::isfinite(e.kinetic)) {
      ++an[hi].counts.non_finite;
      an[hi].non_finite = true;
    }
    if (audit) {
      const double scale =
          std::max({std::abs(e.initial), e.kinetic + e.elastic,
                    std::abs(e.work_walls) + std::abs(e.work_field) + e.dissipated(), 1e-300});
      if (std::abs(e.residual()) > model.anomalies().max_energy_residual_ratio * scale) {
        ++an[hi].counts.energy_growth;
        an[hi].energy_growth = true;
      }
    }
  });
  finish_evaluation(s, f1);
  merge_anomalies(s, an, holes);
}

}  // namespace

template <int D>
void dem_initialize(const DamperModel& model, DemState<D>& state, const GearBodyMotion& motion,
                    std::size_t max_threads) noexcept {
  initialize_impl<D>(model, state, motion, max_threads);
}

template <int D>
void dem_step(const DamperModel& model, DemState<D>& s, const GearBodyMotion& end_motion, double h,
              std::size_t max_threads) noexcept {
  step_impl<D>(model, s, end_motion, h, max_threads);
}

template <int D>
DamperLoad dem_instant_load(const DemState<D>& s) noexcept {
  DamperLoad l;
  for (std::size_t hi = 0; hi < s.hole_torque.size(); ++hi) {
    for (std::size_t k = 0; k < 3; ++k) l.force_gear_frame_n[k] += s.hole_force[3 * hi + k];
    l.torque_n_m += s.hole_torque[hi];
  }
  l.force_n = gear_to_inertial(l.force_gear_frame_n, s.frame_angle);
  return l;
}

namespace {
// The short machine name of an anomaly, for Status::cause().
const char* dem_anomaly_cause(DemAnomaly a) noexcept {
  switch (a) {
    case DemAnomaly::kNone:
      return "none";
    case DemAnomaly::kNonFinite:
      return "non_finite";
    case DemAnomaly::kOverlap:
      return "overlap";
    case DemAnomaly::kEnergyGrowth:
      return "energy_growth";
    case DemAnomaly::kEscaped:
      return "escaped";
    case DemAnomaly::kContactOverflow:
      return "contact_overflow";
  }
  return "unknown";
}
}  // namespace

template <int D>
Status dem_policy_status(const DamperModel& model, const DemState<D>& s) noexcept {
  if (!model.anomalies().stop || s.anomalies.total() == 0) return {};
  const auto& a = s.anomalies;
  std::string extra;
  if (a.first == DemAnomaly::kOverlap) {
    double bound = 0.0;
    for (const auto& c : model.cavities()) bound = std::max(bound, c.max_overlap / c.bead_radius);
    extra = fmt::format(
        " (worst overlap {:.3g} of the bead radius, bound {:.3g}: max_overlap_ratio or twice "
        "the overlap of a design-speed impact; the step {:.3g} s is too coarse for the "
        "contacts met, or impacts are faster than design_impact_speed_m_per_s)",
        a.worst_overlap_ratio, bound, model.dt());
  }
  return Status::anomaly(
      dem_anomaly_cause(a.first), a.first_time_s,
      fmt::format("{}: particle-damper DEM stopped at t = {:.6g} s: {}{}; counts: non-finite {}, "
                  "overlap {}, energy growth {}, escaped {}, contact overflow {}",
                  model.spec().source, a.first_time_s, dem_anomaly_name(a.first), extra,
                  a.non_finite, a.overlap, a.energy_growth, a.escaped, a.contact_overflow));
}

template <int D>
Status dem_run(const DamperModel& model, DemState<D>& state, const DemDriveSpec& drive,
               double t_end) {
  if (!state.initialised) dem_initialize(model, state, drive_motion(drive, state.time_s));
  // Step count from the span, so the end time is hit without accumulating a remainder.
  const double span = t_end - state.time_s;
  if (span <= 0.0) return dem_policy_status(model, state);
  const auto steps = static_cast<std::int64_t>(std::ceil(span / model.dt() - 1e-9));
  const double h = span / static_cast<double>(steps);
  const double t0 = state.time_s;
  for (std::int64_t k = 1; k <= steps; ++k) {
    dem_step(model, state, drive_motion(drive, t0 + static_cast<double>(k) * h), h);
    if (Status st = dem_policy_status(model, state); !st.ok()) return st;
  }
  return {};
}

template void dem_initialize(const DamperModel&, DemState<2>&, const GearBodyMotion&,
                             std::size_t) noexcept;
template void dem_initialize(const DamperModel&, DemState<3>&, const GearBodyMotion&,
                             std::size_t) noexcept;
template void dem_step(const DamperModel&, DemState<2>&, const GearBodyMotion&, double,
                       std::size_t) noexcept;
template void dem_step(const DamperModel&, DemState<3>&, const GearBodyMotion&, double,
                       std::size_t) noexcept;
template DamperLoad dem_instant_load(const DemState<2>&) noexcept;
template DamperLoad dem_instant_load(const DemState<3>&) noexcept;
template Status dem_policy_status(const DamperModel&, const DemState<2>&) noexcept;
template Status dem_policy_status(const DamperModel&, const DemState<3>&) noexcept;
template Status dem_run(const DamperModel&, DemState<2>&, const DemDriveSpec&, double);
template Status dem_run(const DamperModel&, DemState<3>&, const DemDriveSpec&, double);

}  // namespace damprig::damper
