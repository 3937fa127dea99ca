#include "damprig/damper/dem_damper_model.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/random.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::damper {
namespace {
// Initial lattice spacing is 2 R_b (1 + kGap): no initial overlap, and a jitter of half the gap
// breaks the lattice's symmetry without creating one.
constexpr double kGap = 2e-3;

[[noreturn]] void fail(const DamperSpec& spec, const std::string& key, const std::string& msg) {
  throw ConfigError(fmt::format("{}: damper.{} {}", spec.source, key, msg));
}

const DemMaterialSpec& find_material(const DamperSpec& spec, const std::string& name,
                                     const std::string& key) {
  for (const auto& m : spec.materials) {
    if (m.name == name) return m;
  }
  std::string known;
  for (const auto& m : spec.materials) known += (known.empty() ? "" : ", ") + m.name;
  fail(spec, key, fmt::format("= \"{}\": unknown material (known: {})", name, known));
}

const DemInteractionSpec& find_interaction(const DamperSpec& spec, const std::string& a,
                                           const std::string& b) {
  for (const auto& i : spec.interactions) {
    if ((i.material_a == a && i.material_b == b) || (i.material_a == b && i.material_b == a)) {
      return i;
    }
  }
  fail(spec, "interactions",
       fmt::format("has no entry with pair = [\"{}\", \"{}\"]: every bead-bead and bead-wall "
                   "pair needs restitution and friction",
                   a, b));
}

// Lattice sites inside one hole (relative to its centre, in the hole's frame whose +x points
// away from the gear axis), outermost first: FCC in 3D, hexagonal in 2D, nearest-neighbour spacing
// 2 R_b (1 + kGap), the lattice shifted by `offset` (fractions of its cell).
std::vector<std::array<double, 3>> lattice_sites(int dim, double r_h, double len, double r_b,
                                                 const std::array<double, 3>& offset = {}) {
  const double a = 2.0 * r_b * (1.0 + kGap);
  const double rho_max = r_h - r_b * (1.0 + kGap);
  const double z_max = 0.5 * len - r_b * (1.0 + kGap);
  std::vector<std::array<double, 3>> sites;
  if (rho_max < 0.0 || (dim == 3 && z_max < 0.0)) return sites;
  if (dim == 2) {
    const double dy = a * std::sqrt(3.0) / 2.0;
    const int ny = static_cast<int>(std::ceil(r_h / dy)) + 1;
    const int nx = static_cast<int>(std::ceil(r_h / a)) + 1;
    for (int j = -ny; j <= ny; ++j) {
      for (int i = -nx; i <= nx; ++i) {
        const double x = (i + 0.5 * (j & 1) + offset[0]) * a, y = (j + offset[1]) * dy;
        if (std::hypot(x, y) <= rho_max) sites.push_back({x, y, 0.0});
      }
    }
  } else {
    const double c = a * std::sqrt(2.0);  // FCC cube edge
    static constexpr double kBasis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    const int nxy = static_cast<int>(std::ceil(r_h / c)) + 1;
    const int nz = static_cast<int>(std::ceil(0.5 * len / c)) + 1;
    for (int k = -nz; k <= nz; ++k) {
      for (int j = -nxy; j <= nxy; ++j) {
        for (int i = -nxy; i <= nxy; ++i) {
          for (const auto& b : kBasis) {
            const double x = (i + b[0] + offset[0]) * c, y = (j + b[1] + offset[1]) * c,
                         z = (k + b[2] + offset[2]) * c;
            if (std::hypot(x, y) <= rho_max && std::abs(z) <= z_max) sites.push_back({x, y, z});
          }
        }
      }
    }
  }
  // Outermost (+x in the hole's own frame) first: the bed settles there under centrifugal load.
  std::sort(sites.begin(), sites.end(), [](const auto& p, const auto& q) {
    if (std::abs(p[0] - q[0]) > 1e-12) return p[0] > q[0];
    return p < q;
  });
  return sites;
}

// The centred lattice, or when it holds fewer than n beads the shift (eighths of the cell) that
// holds the most: in a hole a few beads wide the wall cuts the lattice coarsely, and the best
// shift holds up to half as many again (5 mm beads in a 25 x 30 mm hole: 75 -> 112, fill 0.33 ->
// 0.50). Layouts that fit centred stay as they were.
std::vector<std::array<double, 3>> lattice_for(int dim, double r_h, double len, double r_b, int n) {
  auto best = lattice_sites(dim, r_h, len, r_b);
  if (static_cast<int>(best.size()) >= n) return best;
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 8; ++j) {
      for (int k = 0; k < (dim == 3 ? 8 : 1); ++k) {
        auto s = lattice_sites(dim, r_h, len, r_b, {i / 8.0, j / 8.0, k / 8.0});
        if (s.size() > best.size()) best = std::move(s);
      }
    }
  }
  return best;
}

ContactPairCoefficients make_pair(const DamperSpec& spec, const DemMaterialSpec& a,
                                  const DemMaterialSpec& b, const DemInteractionSpec& inter,
                                  double r_eff, double m_eff) {
  ContactPairCoefficients c;
  c.end = spec.contact_end;
  c.restitution = inter.restitution;
  c.friction = inter.friction;
  c.rolling_friction = inter.rolling_friction;
  c.r_eff = r_eff;
  c.m_eff = m_eff;
  c.beta = restitution_beta(inter.restitution);
  c.thornton_gamma = thornton_gamma(inter.restitution);
  const double s = spec.time_step.stiffness_scale;
  const double ea = a.youngs_modulus_pa * s, eb = b.youngs_modulus_pa * s;
  c.e_star = 1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / ea +
                    (1.0 - b.poisson_ratio * b.poisson_ratio) / eb);
  c.g_star = 1.0 / (2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / ea +
                    2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / eb);
  if (const auto* lin = std::get_if<LinearSpringDashpotParams>(&spec.law)) {
    c.hertz = false;
    const double tc = lin->contact_time_s;
    const double l = inter.restitution >= 1.0 ? 0.0 : std::log(inter.restitution);
    c.k_n = m_eff * (kPi * kPi + l * l) / (tc * tc);
    c.c_n = -2.0 * m_eff * l / tc;
    c.k_t = lin->tangential_stiffness_ratio * c.k_n;
    c.c_t = lin->tangential_stiffness_ratio * c.c_n;
    c.contact_time_s = tc;
  } else {
    c.hertz = true;
    c.contact_time_s =
        hertz_contact_time(m_eff, r_eff, c.e_star, spec.time_step.design_impact_speed_m_per_s);
  }
  return c;
}

}  // namespace

DamperModel compile(const DamperSpec& spec) {
  DamperModel m;
  m.spec_ = spec;
  m.dimension_ = spec.dimension;
  if (spec.dimension != 2 && spec.dimension != 3) {
    fail(spec, "dimension", fmt::format("= {}: must be 2 or 3", spec.dimension));
  }
  if (std::holds_alternative<LinearSpringDashpotParams>(spec.law) &&
      spec.contact_end == ContactEnd::kClampedThornton) {
    fail(spec, "contact_end",
         "= \"clamp_thornton\": the Thornton correction is defined for the Hertz law only; use "
         "\"tension\" or \"clamp\" with contact_law = \"linear\"");
  }
  m.rolling_ = spec.rolling;
  m.end_ = spec.contact_end;
  m.pin_beads_ = spec.pin_beads;
  m.anomalies_ = spec.anomalies;
  const auto& gear = find_material(spec, spec.gear_material, "gear_material");
  Rng rng(spec.seed);

  int bead_index = 0;
  for (std::size_t ci = 0; ci < spec.cavities.size(); ++ci) {
    const auto& cs = spec.cavities[ci];
    const std::string key = fmt::format("cavities[{}]", ci);
    const auto& mat = find_material(spec, cs.material, key + ".material");
    const double r_b = 0.5 * cs.bead_diameter_m;
    if (r_b >= cs.hole_radius_m) {
      fail(spec, key + ".bead_diameter_m",
           fmt::format("= {}: must be < the hole diameter {} m", cs.bead_diameter_m,
                       2.0 * cs.hole_radius_m));
    }
    if (spec.dimension == 3 && cs.bead_diameter_m > cs.length_m) {
      fail(spec, key + ".bead_diameter_m",
           fmt::format("= {}: must be <= length_m = {} m", cs.bead_diameter_m, cs.length_m));
    }
    const double mass = mat.density_kg_per_m3 * 4.0 / 3.0 * kPi * r_b * r_b * r_b;
    // Pairs of this cavity entry: bead-bead, bead-hole wall, bead-end wall.
    const int pair0 = static_cast<int>(m.pairs_.size());
    const auto& ibb = find_interaction(spec, cs.material, cs.material);
    const auto& ibw = find_interaction(spec, cs.material, spec.gear_material);
    const double r_conc = r_b * cs.hole_radius_m / (cs.hole_radius_m - r_b);
    const double r_wall = spec.wall_curvature ? std::sqrt(r_b * r_conc) : r_b;
    m.pairs_.push_back(make_pair(spec, mat, mat, ibb, 0.5 * r_b, 0.5 * mass));
    m.pairs_.push_back(make_pair(spec, mat, gear, ibw, r_wall, mass));
    m.pairs_.push_back(make_pair(spec, mat, gear, ibw, r_b, mass));
    m.pair_names_.push_back(fmt::format("{}/{} (bead-bead, {})", cs.material, cs.material, key));
    m.pair_names_.push_back(
        fmt::format("{}/{} (bead-hole wall, {})", cs.material, spec.gear_material, key));
    m.pair_names_.push_back(
        fmt::format("{}/{} (bead-end wall, {})", cs.material, spec.gear_material, key));

    // Bead count per hole from the fill ratio (volume in 3D, area in 2D).
    int n = 0;
    if (cs.bead_count) {
      n = *cs.bead_count;
    } else {
      const double ratio = spec.dimension == 3 ? cs.hole_radius_m * cs.hole_radius_m * cs.length_m /
                                                     (4.0 / 3.0 * r_b * r_b * r_b)
                                               : cs.hole_radius_m * cs.hole_radius_m / (r_b * r_b);
      n = static_cast<int>(std::lround(*cs.fill_ratio * ratio));
      if (n < 1) {
        fail(spec, key + ".fill_ratio",
             fmt::format("= {}: gives no bead of diameter {} m in this hole", *cs.fill_ratio,
                         cs.bead_diameter_m));
      }
    }
    const double fill_per_bead =
        spec.dimension == 3
            ? (4.0 / 3.0 * r_b * r_b * r_b) / (cs.hole_radius_m * cs.hole_radius_m * cs.length_m)
            : r_b * r_b / (cs.hole_radius_m * cs.hole_radius_m);

    for (int h = 0; h < cs.count; ++h) {
      DemCavity c;
      c.spec_index = static_cast<int>(ci);
      const double ang = (cs.angle_deg + 360.0 * h / cs.count) * kPi / 180.0;
      c.centre_x = cs.radius_position_m * std::cos(ang);
      c.centre_y = cs.radius_position_m * std::sin(ang);
      c.hole_radius = cs.hole_radius_m;
      c.length = cs.length_m;
      c.bead_radius = r_b;
      c.bead_mass = mass;
      c.bead_inertia = 0.4 * mass * r_b * r_b;
      c.bead_count = n;
      c.first_bead = bead_index;
      c.pair_bead_bead = pair0;
      c.pair_bead_wall = pair0 + 1;
      c.pair_bead_end = pair0 + 2;
      c.fill_ratio = n * fill_per_bead;
      c.slug_clearance = cs.slug_clearance_m.value_or(
          cs.hole_radius_m * (1.0 - std::sqrt(std::min(1.0, c.fill_ratio))));
      c.slug_restitution = cs.slug_restitution;
      c.material = cs.material;
      const double ox = cs.radius_position_m > 0.0 ? std::cos(ang) : 1.0;
      const double oy = cs.radius_position_m > 0.0 ? std::sin(ang) : 0.0;
      auto sites = lattice_for(spec.dimension, cs.hole_radius_m, cs.length_m, r_b, n);
      if (static_cast<int>(sites.size()) < n) {
        fail(spec, key + (cs.bead_count ? ".bead_count" : ".fill_ratio"),
             fmt::format("asks for {} beads of diameter {} m, but the hole holds at most {} in "
                         "the initial lattice (fill <= {:.3f})",
                         n, cs.bead_diameter_m, sites.size(), sites.size() * fill_per_bead));
      }
      // Slide the chosen beads outward until the first one meets the wall (a single bead
      // then sits exactly on the outermost point), then turn the hole's frame into the gear's,
      // so that holes on one circle are exact rotated copies.
      const double rho_max = cs.hole_radius_m - r_b * (1.0 + kGap);
      double shift = 1e300;
      for (int b = 0; b < n; ++b) {
        const auto& p = sites[static_cast<std::size_t>(b)];
        shift = std::min(shift, std::sqrt(std::max(0.0, rho_max * rho_max - p[1] * p[1])) - p[0]);
      }
      shift = std::max(shift, 0.0);
      const auto jitter = [&](Rng& g) { return (g.uniform() - 0.5) * kGap * r_b; };
      for (int b = 0; b < n; ++b) {
        const auto& p = sites[static_cast<std::size_t>(b)];
        const double lx = p[0] + shift, ly = p[1];
        const double j0 = n > 1 ? jitter(rng) : 0.0, j1 = n > 1 ? jitter(rng) : 0.0;
        m.initial_positions_.push_back(ox * lx - oy * ly + j0);
        m.initial_positions_.push_back(oy * lx + ox * ly + j1);
        if (spec.dimension == 3) m.initial_positions_.push_back(p[2] + (n > 1 ? jitter(rng) : 0.0));
      }
      bead_index += n;
      m.total_mass_ += n * mass;
      m.cavities_.push_back(c);
    }
  }
  m.bead_count_ = bead_index;
  if (m.cavities_.size() > 64) {
    fail(spec, "cavities",
         fmt::format("describe {} holes: at most 64 per damper", m.cavities_.size()));
  }

  // Time step from the shortest contact; a longer given step is refused.
  m.shortest_contact_ = 1e300;
  m.longest_contact_ = 0.0;
  for (std::size_t p = 0; p < m.pairs_.size(); ++p) {
    const double tc = m.pairs_[p].contact_time_s;
    if (tc < m.shortest_contact_) {
      m.shortest_contact_ = tc;
      m.shortest_pair_ = static_cast<int>(p);
    }
    m.longest_contact_ = std::max(m.longest_contact_, tc);
  }
  // The overlap bound of each hole, now that its pairs are known.
  const double v = spec.time_step.design_impact_speed_m_per_s;
  for (auto& c : m.cavities_) {
    double design = 0.0;
    for (int p : {c.pair_bead_bead, c.pair_bead_wall, c.pair_bead_end}) {
      const auto& q = m.pairs_[static_cast<std::size_t>(p)];
      // Undamped head-on peak overlap: Hertz (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), linear
      // v sqrt(m*/k_n).
      design = std::max(
          design,
          q.hertz ? std::pow(15.0 * q.m_eff * v * v / (16.0 * q.e_star * std::sqrt(q.r_eff)), 0.4)
                  : v * std::sqrt(q.m_eff / q.k_n));
    }
    c.max_overlap = std::max(spec.anomalies.max_overlap_ratio * c.bead_radius, 2.0 * design);
  }
  if (spec.time_step.dt_s) {
    const double dt_max = m.shortest_contact_ / kMinStepsPerContact;
    if (*spec.time_step.dt_s > dt_max) {
      fail(spec, "time_step.dt_s",
           fmt::format("= {:.4g}: must be <= {:.4g} s, i.e. >= {} steps over the shortest contact "
                       "({:.4g} s, {} at {} m/s with its real modulus)",
                       *spec.time_step.dt_s, dt_max, kMinStepsPerContact, m.shortest_contact_,
                       m.pair_names_[static_cast<std::size_t>(m.shortest_pair_)],
                       spec.time_step.design_impact_speed_m_per_s));
    }
    m.dt_ = *spec.time_step.dt_s;
  } else {
    m.dt_ = m.shortest_contact_ / spec.time_step.steps_per_contact;
  }
  return m;
}

}  // namespace damprig::damper
