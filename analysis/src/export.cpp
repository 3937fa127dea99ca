#include "damprig/analysis/export.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "damprig/analysis/trial_stats.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::analysis {
namespace {

std::string power_unit(const std::string& u, bool density) {
  return fmt::format("({})^2{}", u, density ? "/Hz" : "");
}

// The speed the record's orders were read at, as a table's attributes, and an order column
// (frequency over the shaft's rotation frequency at that speed) after the frequency column.
struct SpeedColumn {
  double shaft_hz = kNaN;
  std::string shaft;
};

SpeedColumn speed_column(const RecordingResult& r) {
  SpeedColumn s;
  s.shaft = r.meta.gears.rpm_shaft;
  if (r.speed.source != "none" && std::isfinite(r.speed.rpm) && r.speed.rpm > 0)
    s.shaft_hz = r.meta.gears.shaft_frequency_hz(r.speed.rpm, s.shaft);
  return s;
}

void add_speed(ExportTable& t, const RecordingResult& r, const SpeedColumn& sc,
               bool order_column = true) {
  t.numbers.emplace_back("rpm", r.speed.source == "none" ? kNaN : r.speed.rpm);
  t.numbers.emplace_back("rpm_sigma", r.speed.source == "none" ? kNaN : r.speed.rpm_sigma);
  t.numbers.emplace_back("nominal_rpm", r.speed.nominal_rpm);
  t.texts.emplace_back("speed_source", r.speed.source);
  t.texts.emplace_back("rpm_shaft", sc.shaft);
  if (order_column && std::isfinite(sc.shaft_hz)) {
    const auto& f = t.data.front();
    std::vector<double> ord(f.size());
    for (std::size_t k = 0; k < f.size(); ++k) ord[k] = f[k] / sc.shaft_hz;
    t.columns.insert(t.columns.begin() + 1, "order_" + sc.shaft);
    t.units.insert(t.units.begin() + 1, "1/rev");
    t.data.insert(t.data.begin() + 1, std::move(ord));
    t.description += fmt::format("; order_{0}: frequency in orders of the {0} shaft at the speed "
                                 "the mesh orders were read at (attribute rpm)",
                                 sc.shaft);
  }
}

// The tables of one recording.
std::vector<ExportTable> recording_tables(const RecordingResult& r, const std::string& group) {
  std::vector<ExportTable> out;
  if (r.channels.empty()) return out;
  const SpeedColumn sc = speed_column(r);
  // Amplitude spectrum, when kept for every channel with the same length.
  const auto& c0 = r.channels.front();
  bool amp = !c0.amplitude.empty();
  for (const auto& c : r.channels) amp = amp && c.amplitude.size() == c0.amplitude.size();
  if (amp) {
    ExportTable t{group, "amplitude", {"frequency"}, {"Hz"}, {}, "", {}, {}};
    const double df = r.sample_rate_hz / static_cast<double>(c0.spectrum_length);
    std::vector<double> f(c0.amplitude.size());
    for (std::size_t k = 0; k < f.size(); ++k) f[k] = static_cast<double>(k) * df;
    t.data.push_back(std::move(f));
    for (const auto& c : r.channels) {
      t.columns.push_back(channel_key(c));
      t.units.push_back(c.unit);
      t.data.push_back(c.amplitude);
    }
    t.description = fmt::format(
        "peak amplitude spectrum of the segment [{:g}, {:g}) s, periodic window, {} points",
        r.segment_start_s, r.segment_end_s, c0.spectrum_length);
    add_speed(t, r, sc);
    out.push_back(std::move(t));
  }
  {
    ExportTable t{group, "psd", {"frequency"}, {"Hz"}, {}, "", {}, {}};
    std::vector<double> f(c0.psd.values.size());
    for (std::size_t k = 0; k < f.size(); ++k) f[k] = static_cast<double>(k) * c0.psd.df_hz;
    t.data.push_back(std::move(f));
    for (const auto& c : r.channels) {
      t.columns.push_back(channel_key(c));
      t.units.push_back(power_unit(c.unit, true));
      auto v = c.psd.values;
      v.resize(c0.psd.values.size(), kNaN);
      t.data.push_back(std::move(v));
    }
    t.description =
        fmt::format("Welch PSD, {} segments, df = {:g} Hz", c0.psd.n_segments, c0.psd.df_hz);
    add_speed(t, r, sc);
    out.push_back(std::move(t));
  }
  // Envelope spectrum, when every channel has one of the same length.
  bool env = c0.envelope.computed && !c0.envelope.spectrum.amplitude.empty();
  for (const auto& c : r.channels)
    env = env && c.envelope.spectrum.amplitude.size() == c0.envelope.spectrum.amplitude.size();
  if (env) {
    const auto& e0 = c0.envelope.spectrum;
    ExportTable t{group, "envelope", {"frequency"}, {"Hz"}, {}, "", {}, {}};
    std::vector<double> f(e0.amplitude.size());
    for (std::size_t k = 0; k < f.size(); ++k) f[k] = static_cast<double>(k) * e0.df_hz;
    t.data.push_back(std::move(f));
    for (const auto& c : r.channels) {
      t.columns.push_back(channel_key(c));
      t.units.push_back(c.unit);
      t.data.push_back(c.envelope.spectrum.amplitude);
    }
    t.description = fmt::format(
        "envelope spectrum (peak amplitude) of the band [{:g}, {:g}] Hz, {} blocks of {:g} s "
        "power-averaged, df = {:g} Hz",
        c0.envelope.band_lo_hz, c0.envelope.band_hi_hz, e0.n_blocks, 1.0 / e0.df_hz, e0.df_hz);
    t.numbers.emplace_back("band_lo_hz", c0.envelope.band_lo_hz);
    t.numbers.emplace_back("band_hi_hz", c0.envelope.band_hi_hz);
    add_speed(t, r, sc);
    out.push_back(std::move(t));
  }
  if (!c0.bands.empty()) {
    ExportTable t{group, "third_octave", {"center", "lower", "upper"}, {"Hz", "Hz", "Hz"}, {}, "", {}, {}};
    std::vector<double> fc, lo, hi;
    for (const auto& b : c0.bands) {
      fc.push_back(b.center_hz);
      lo.push_back(b.lower_hz);
      hi.push_back(b.upper_hz);
    }
    t.data = {fc, lo, hi};
    for (const auto& c : r.channels) {
      std::vector<double> rms, db;
      for (std::size_t i = 0; i < c0.bands.size(); ++i) {
        rms.push_back(i < c.bands.size() ? c.bands[i].rms : kNaN);
        db.push_back(i < c.bands.size() ? c.bands[i].level_db : kNaN);
      }
      t.columns.push_back(channel_key(c) + "_rms");
      t.units.push_back(c.unit);
      t.data.push_back(std::move(rms));
      t.columns.push_back(channel_key(c) + "_level");
      t.units.push_back("dB re 1e-6 m/s^2");
      t.data.push_back(std::move(db));
    }
    t.description = "IEC 61260-1 base-10 1/3-octave bands of the Welch PSD";
    add_speed(t, r, sc, false);
    out.push_back(std::move(t));
  }
  if (r.orders && !r.orders->channels.empty() &&
      !r.orders->channels.front().order_spectrum.empty()) {
    const auto& o = *r.orders;
    ExportTable t{group, "orders", {"order"}, {"1/rev"}, {}, "", {}, {}};
    const std::size_t n = o.channels.front().order_spectrum.size();
    std::vector<double> ord(n);
    for (std::size_t k = 0; k < n; ++k) ord[k] = static_cast<double>(k) / o.revolutions;
    t.data.push_back(std::move(ord));
    for (const auto& c : o.channels) {
      t.columns.push_back(c.axis != '-' ? std::string(1, c.axis) : c.name);
      t.units.push_back(r.channels.front().unit);
      auto v = c.order_spectrum;
      v.resize(n, kNaN);
      t.data.push_back(std::move(v));
    }
    t.description = fmt::format(
        "order spectrum of the {} shaft over {} revolutions ({:.1f}-{:.1f} rpm), {} samples per "
        "revolution, peak amplitude",
        o.shaft, o.revolutions, o.rpm_min, o.rpm_max, o.samples_per_rev);
    t.numbers.emplace_back("rpm_min", o.rpm_min);
    t.numbers.emplace_back("rpm_max", o.rpm_max);
    t.texts.emplace_back("speed_source", o.source);
    out.push_back(std::move(t));
  }
  return out;
}

}  // namespace

std::vector<ExportTable> export_tables(const AnalysisReport& report) {
  std::vector<ExportTable> out;
  std::vector<std::vector<ExportTable>> per(report.recordings.size());
  std::vector<std::string> used;
  // Names must be unique: two folders can both hold a trial01.h5, and a baseline condition can
  // share its key with a test condition.
  const auto unique = [&used](std::string name) {
    std::string u = name;
    for (int k = 2; std::find(used.begin(), used.end(), u) != used.end(); ++k)
      u = fmt::format("{}_{}", name, k);
    used.push_back(u);
    return u;
  };
  for (std::size_t i = 0; i < report.recordings.size(); ++i) {
    const auto& r = report.recordings[i];
    std::string stem = r.label;
    const auto slash = stem.find_last_of('/');
    if (slash != std::string::npos) stem = stem.substr(slash + 1);
    const auto dot = stem.find_last_of('.');
    if (dot != std::string::npos && dot > 0) stem = stem.substr(0, dot);
    per[i] = recording_tables(r, unique("recordings/" + stem));
    out.insert(out.end(), per[i].begin(), per[i].end());
  }
  // Conditions: the trimmed mean, bin by bin, of the trials whose table has the first
  // trial's shape.
  for (const auto& c : report.conditions) {
    if (c.recordings.empty()) continue;
    const std::string group = unique("conditions/" + c.id + (c.is_baseline ? "_baseline" : ""));
    for (const auto& first : per[c.recordings.front()]) {
      ExportTable t = first;
      t.group = group;
      std::vector<const ExportTable*> trials;
      for (std::size_t i : c.recordings) {
        for (const auto& x : per[i]) {
          if (x.name == first.name && x.columns == first.columns &&
              x.data.front().size() == first.data.front().size())
            trials.push_back(&x);
        }
      }
      // Axis columns (frequency, band edges, order) stay as they are.
      const std::size_t axes = first.name == "third_octave" ? 3 : 1;
      std::vector<double> v(trials.size());
      for (std::size_t col = axes; col < t.data.size(); ++col) {
        for (std::size_t row = 0; row < t.data[col].size(); ++row) {
          for (std::size_t k = 0; k < trials.size(); ++k) v[k] = trials[k]->data[col][row];
          t.data[col][row] = trial_stats(v).trimmed_mean;
        }
      }
      t.description = fmt::format("trimmed mean over {} of {} trials, bin by bin, of: {}",
                                  trials.size(), c.recordings.size(), first.description);
      // The trials' speeds: their trimmed mean, and each one.
      t.numbers.clear();
      t.texts.clear();
      std::vector<double> rpms;
      std::vector<std::string> sources;
      for (std::size_t i : c.recordings) {
        const auto& rr = report.recordings[i];
        rpms.push_back(rr.speed.source == "none" ? kNaN : rr.speed.rpm);
        if (std::find(sources.begin(), sources.end(), rr.speed.source) == sources.end())
          sources.push_back(rr.speed.source);
      }
      t.numbers.emplace_back("rpm", trial_stats(rpms).trimmed_mean);
      t.texts.emplace_back("speed_source", fmt::format("{}", fmt::join(sources, ", ")));
      t.texts.emplace_back("trial_rpm", fmt::format("{:.4f}", fmt::join(rpms, ", ")));
      out.push_back(std::move(t));
    }
  }
  return out;
}

std::string export_csv(const ExportTable& t) {
  std::string s;
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    s += fmt::format("{}{} [{}]", c ? "," : "", t.columns[c], t.units[c]);
  }
  s += '\n';
  const std::size_t rows = t.data.empty() ? 0 : t.data.front().size();
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < t.data.size(); ++c) {
      const double v = r < t.data[c].size() ? t.data[c][r] : kNaN;
      if (c) s += ',';
      if (std::isfinite(v)) s += fmt::format("{:.17g}", v);
    }
    s += '\n';
  }
  return s;
}

std::string export_stem(const ExportTable& t) {
  std::string s = t.group + "_" + t.name;
  for (char& ch : s) {
    const bool ok = (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') ||
                    (ch >= '0' && ch <= '9') || ch == '.' || ch == '-' || ch == '_';
    if (!ok) ch = '_';
  }
  return s;
}

}  // namespace damprig::analysis
