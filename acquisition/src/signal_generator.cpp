#include "damprig/acquisition/signal_generator.hpp"

#include <bit>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "damprig/common/random.hpp"

namespace damprig::acquisition {

// Half-width of a tacho pulse, in pulse periods.
constexpr double kTachoHalfWidth = 0.05;
namespace {

constexpr int kPinkRows = 16;

void bad(const std::string& key, double value, const char* range) {
  throw ConfigError(fmt::format("signal.{} = {}: {}", key, value, range));
}

}  // namespace

SignalGenerator::SignalGenerator(SignalSpec spec, std::int64_t first_sample_index)
    : spec_(std::move(spec)), next_(first_sample_index) {
  const double fs = spec_.sample_rate_hz;
  if (!(std::isfinite(fs) && fs > 0)) bad("sample_rate_hz", fs, "must be > 0");
  if (spec_.axes.empty()) throw ConfigError("signal.axes: at least one axis is needed");
  const auto& m = spec_.mesh;
  if (!(m.rpm >= 0 && std::isfinite(m.rpm))) bad("mesh.rpm", m.rpm, "must be >= 0");
  if (m.rpm > 0 && m.teeth < 1) bad("mesh.teeth", m.teeth, "must be >= 1");
  if (m.sidebands < 0) bad("mesh.sidebands", m.sidebands, "must be >= 0");
  if (!(m.sideband_ratio >= 0 && m.sideband_ratio <= 1)) {
    bad("mesh.sideband_ratio", m.sideband_ratio, "must be in [0, 1]");
  }
  const double nyquist = fs / 2.0;
  const double f_shaft = m.rpm / 60.0;
  const double f_mesh = m.teeth * f_shaft;
  for (std::size_t a = 0; a < spec_.axes.size(); ++a) {
    const auto& ax = spec_.axes[a];
    const std::string k = fmt::format("axes[{}].", a);
    if (!(ax.white_noise_rms_m_per_s2 >= 0)) {
      bad(k + "white_noise_rms_m_per_s2", ax.white_noise_rms_m_per_s2, "must be >= 0");
    }
    if (!(ax.pink_noise_rms_m_per_s2 >= 0)) {
      bad(k + "pink_noise_rms_m_per_s2", ax.pink_noise_rms_m_per_s2, "must be >= 0");
    }
    if (!std::isfinite(ax.dc_m_per_s2)) bad(k + "dc_m_per_s2", ax.dc_m_per_s2, "must be finite");
    std::vector<Tone> lines;
    if (ax.axis == 't') {
      if (!(spec_.tacho_pulses_per_rev >= 1) || !(m.rpm > 0)) {
        bad("tacho_pulses_per_rev", spec_.tacho_pulses_per_rev,
            "must be >= 1, with mesh.rpm > 0 for a 't' channel");
      }
      lines_.emplace_back();
      cycles_per_sample_.emplace_back();
      noise_.push_back(Noise{});
      continue;
    }
    for (std::size_t t = 0; t < ax.tones.size(); ++t) {
      const auto& tone = ax.tones[t];
      if (!(tone.freq_hz >= 0 && tone.freq_hz < nyquist)) {
        bad(fmt::format("{}tones[{}].freq_hz", k, t), tone.freq_hz,
            fmt::format("must be in [0, {}) (below Nyquist)", nyquist).c_str());
      }
      if (!std::isfinite(tone.amplitude_m_per_s2)) {
        bad(fmt::format("{}tones[{}].amplitude_m_per_s2", k, t), tone.amplitude_m_per_s2,
            "must be finite");
      }
      lines.push_back(tone);
    }
    if (m.rpm > 0) {
      for (std::size_t h = 0; h < m.harmonic_amplitudes_m_per_s2.size(); ++h) {
        const double fk = static_cast<double>(h + 1) * f_mesh;
        const double ak = m.harmonic_amplitudes_m_per_s2[h] * ax.mesh_gain;
        for (int j = -m.sidebands; j <= m.sidebands; ++j) {
          const double f = fk + j * f_shaft;
          const double amp = ak * std::pow(m.sideband_ratio, std::abs(j));
          if (f <= 0 || f >= nyquist || amp == 0.0) continue;
          lines.push_back({f, amp, 0.0});
        }
      }
    }
    std::vector<double> cps;
    for (const auto& l : lines) cps.push_back(l.freq_hz / fs);
    lines_.push_back(std::move(lines));
    cycles_per_sample_.push_back(std::move(cps));
    Noise n{};
    n.rng = Rng(spec_.seed * 0x100000001B3ull + a);
    noise_.push_back(n);
  }
  // Pink rows start drawn, so the first samples already have the full variance.
  for (auto& n : noise_) {
    for (double& r : n.rows) {
      r = n.rng.normal() / std::sqrt(static_cast<double>(kPinkRows));
      n.pink_sum += r;
    }
  }
}

std::vector<ChannelInfo> SignalGenerator::channels() const {
  std::vector<ChannelInfo> out;
  for (const auto& ax : spec_.axes) {
    ChannelInfo c;
    c.name = ax.axis == '-'   ? fmt::format("ch{}", out.size())
             : ax.axis == 't' ? std::string("tacho")
                              : fmt::format("acc_{}", ax.axis);
    c.axis = ax.axis;
    c.sensor_id = spec_.sensor_id;
    if (ax.axis == 't') {
      c.unit.assign(1, 'V');  // assigning a literal trips GCC 12's false -Wrestrict
      c.pulses_per_rev = spec_.tacho_pulses_per_rev;
    }
    out.push_back(c);
  }
  return out;
}

double SignalGenerator::expected_rms(std::size_t c) const {
  const auto& ax = spec_.axes.at(c);
  // A raised-cosine pulse of half-width w periods: mean square 25 x 0.75 x 2w / 2... = 18.75 w.
  if (ax.axis == 't') return std::sqrt(18.75 * kTachoHalfWidth);
  double ms = ax.dc_m_per_s2 * ax.dc_m_per_s2 +
              ax.white_noise_rms_m_per_s2 * ax.white_noise_rms_m_per_s2 +
              ax.pink_noise_rms_m_per_s2 * ax.pink_noise_rms_m_per_s2;
  for (const auto& l : lines_.at(c)) {
    // A 0 Hz "tone" is the constant a sin(phase).
    ms += l.freq_hz == 0.0 ? std::pow(l.amplitude_m_per_s2 * std::sin(l.phase_rad), 2)
                           : l.amplitude_m_per_s2 * l.amplitude_m_per_s2 / 2.0;
  }
  return std::sqrt(ms);
}

void SignalGenerator::fill(SignalBlock& block) noexcept {
  DAMPRIG_CHECK(block.n_channels() == spec_.axes.size(), "block channel count != spec axes");
  DAMPRIG_CHECK(block.sample_rate_hz() == spec_.sample_rate_hz, "block rate != spec rate");
  const std::size_t n = block.n_samples();
  const double two_pi = 2.0 * std::numbers::pi;
  const double pink_scale = 1.0 / std::sqrt(static_cast<double>(kPinkRows));
  block.set_first_sample_index(next_);
  for (std::size_t c = 0; c < spec_.axes.size(); ++c) {
    const auto& ax = spec_.axes[c];
    const auto& lines = lines_[c];
    const auto& cps = cycles_per_sample_[c];
    auto x = block.channel(c);
    if (ax.axis == 't') {
      // Pulse phase from the integer index, like the tones: no drift over hours.
      const double pulses_per_sample =
          spec_.tacho_pulses_per_rev * spec_.mesh.rpm / 60.0 / spec_.sample_rate_hz;
      for (std::size_t i = 0; i < n; ++i) {
        const double cyc =
            pulses_per_sample * static_cast<double>(next_ + static_cast<std::int64_t>(i));
        double d = cyc - std::floor(cyc);
        if (d > 0.5) d -= 1.0;
        x[i] = std::fabs(d) < kTachoHalfWidth
                   ? 2.5 * (1.0 + std::cos(std::numbers::pi * d / kTachoHalfWidth))
                   : 0.0;
      }
      continue;
    }
    Noise& nz = noise_[c];
    for (std::size_t i = 0; i < n; ++i) {
      const std::int64_t idx = next_ + static_cast<std::int64_t>(i);
      const double di = static_cast<double>(idx);
      double v = ax.dc_m_per_s2;
      for (std::size_t t = 0; t < lines.size(); ++t) {
        const double cyc = cps[t] * di;
        v += lines[t].amplitude_m_per_s2 *
             std::sin(two_pi * (cyc - std::floor(cyc)) + lines[t].phase_rad);
      }
      if (ax.white_noise_rms_m_per_s2 > 0) v += ax.white_noise_rms_m_per_s2 * nz.rng.normal();
      if (ax.pink_noise_rms_m_per_s2 > 0) {
        // Voss-McCartney: row k is redrawn when bit k of the index flips to 1.
        const int row = std::countr_zero(static_cast<std::uint64_t>(idx + 1));
        if (row < kPinkRows) {
          const double fresh = nz.rng.normal() * pink_scale;
          nz.pink_sum += fresh - nz.rows[row];
          nz.rows[row] = fresh;
        }
        v += ax.pink_noise_rms_m_per_s2 * nz.pink_sum;
      }
      x[i] = v;
    }
  }
  next_ += static_cast<std::int64_t>(n);
}

SignalBlock SignalGenerator::next(std::size_t n) {
  SignalBlock b(channels(), n, spec_.sample_rate_hz, next_);
  fill(b);
  return b;
}

}  // namespace damprig::acquisition
