#include "damprig/report/report_builder.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <span>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"
#include "report_internal.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::report {

using namespace damprig::analysis;
namespace {

using nlohmann::json;

// Chart values carry 6 significant digits: far below a pixel, and about a third of the text of
// a full double (the serializer prints the shortest string that reads back the rounded value).
json r6(double x) {
  if (!std::isfinite(x)) return nullptr;
  return std::strtod(fmt::format("{:.6g}", x).c_str(), nullptr);
}
json arr6(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(r6(x));
  return a;
}
// Exact value for tables and cross-checks: the analysis JSON prints the same double.
json exact(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json series(const std::string& label, const std::vector<double>& v, const char* style) {
  return {{"label", label}, {"values", arr6(v)}, {"style", style}};
}

json new_plot(const std::string& id, const char* kind, const std::string& title) {
  return {{"id", id},
          {"kind", kind},
          {"title", title},
          {"subtitle", ""},
          {"x_label", ""},
          {"y_label", ""},
          {"x_log", false},
          {"y_log", false},
          {"log_toggle", false},
          {"series", json::array()},
          {"markers", json::array()},
          {"shades", json::array()},
          {"warnings", json::array()}};
}

// Gear-mesh harmonics and shaft sidebands that fall below f_max.
json mesh_markers(const AnalysisProfile& p, const RecordingResult& r, double f_max) {
  json m = json::array();
  if (!std::isfinite(r.gmf_hz) || r.gmf_hz <= 0) return m;
  for (int h = 1; h <= p.gmf_harmonics; ++h) {
    const double f = h * r.gmf_hz;
    if (f > f_max) break;
    m.push_back({{"x", f}, {"label", fmt::format("{}×GMF", h)}, {"kind", "gmf"}});
    if (!std::isfinite(r.shaft_hz) || r.shaft_hz <= 0) continue;
    for (int s = 1; s <= p.gmf_sidebands; ++s) {
      for (int sign : {-1, 1}) {
        const double fs = f + sign * s * r.shaft_hz;
        if (fs <= 0 || fs > f_max) continue;
        m.push_back({{"x", fs},
                     {"label", fmt::format("{}×GMF{}{}×f{}", h, sign < 0 ? "−" : "+", s,
                                           p.sideband_shaft == "output" ? "out" : "in")},
                     {"kind", "sideband"}});
      }
    }
  }
  return m;
}

// Groups of (x, y) points onto one shared, sorted x axis with NaN where a group has no point.
struct Union {
  std::vector<double> x;
  std::vector<std::vector<double>> y;
};
Union union_axis(const std::vector<std::vector<std::pair<double, double>>>& groups) {
  std::set<double> xs;
  for (const auto& g : groups)
    for (const auto& [x, y] : g)
      if (std::isfinite(x)) xs.insert(x);
  Union u;
  u.x.assign(xs.begin(), xs.end());
  for (const auto& g : groups) {
    std::vector<double> col(u.x.size(), kNaN);
    for (const auto& [x, y] : g) {
      const auto it = std::lower_bound(u.x.begin(), u.x.end(), x);
      if (it != u.x.end() && *it == x) col[static_cast<std::size_t>(it - u.x.begin())] = y;
    }
    u.y.push_back(std::move(col));
  }
  return u;
}

const MetricSummary* find_metric(const ConditionResult& c, const std::string& name) {
  for (const auto& m : c.metrics)
    if (m.name == name) return &m;
  return nullptr;
}

// What a spectrum chart draws, per channel, and the bin width it is drawn on.
std::span<const double> amplitude_of(const ChannelResult& c) { return c.amplitude; }
std::span<const double> psd_of(const ChannelResult& c) { return c.psd.values; }
std::span<const double> envelope_of(const ChannelResult& c) { return c.envelope.spectrum.amplitude; }
double amplitude_df(const RecordingResult& r) { return r.spectrum_df_hz; }
double psd_df(const RecordingResult& r) { return r.welch_df_hz; }
double envelope_df(const RecordingResult& r) {
  for (const auto& c : r.channels)
    if (c.envelope.computed) return c.envelope.spectrum.df_hz;
  return 0.0;
}
using ValuesOf = std::span<const double> (*)(const ChannelResult&);
using BinOf = double (*)(const RecordingResult&);

// The series of a condition's spectrum chart: each channel of `r` on the first one's bins
// (channels of another length named in `omitted`), then, dashed, the baseline's channels on
// the same bins.
struct ChannelSeries {
  std::vector<std::span<const double>> values;
  std::vector<std::string> labels;
  std::vector<std::string> omitted;
  std::size_t own = 0;  // the first `own` series are r's
  bool overlaid = false;
};

ChannelSeries own_and_baseline(const RecordingResult& r, const RecordingResult* base,
                               ValuesOf values_of, BinOf df_of) {
  ChannelSeries out;
  for (const auto& ch : r.channels) {
    const auto v = values_of(ch);
    if (v.empty()) continue;
    if (!out.values.empty() && v.size() != out.values.front().size()) {
      out.omitted.push_back(ch.name);
      continue;
    }
    out.values.push_back(v);
    out.labels.push_back(ch.name);
  }
  out.own = out.values.size();
  if (out.values.empty() || base == nullptr || base == &r || df_of(*base) != df_of(r)) return out;
  for (const auto& ch : base->channels) {
    const auto v = values_of(ch);
    if (v.size() != out.values.front().size()) continue;
    out.values.push_back(v);
    out.labels.push_back(fmt::format("{} baseline", ch.name));
    out.overlaid = true;
  }
  return out;
}

class DocumentBuilder {
 public:
  explicit DocumentBuilder(const Report& rep) : rep_(rep) {}

  json build() {
    json doc;
    doc["title"] = rep_.options.title;
    doc["plots"] = json::array();
    // Built in page order, so the plot list is the order in which the page shows them.
    doc["trends"] = trends();
    json conds = json::array();
    for (std::size_t ci = 0; ci < rep_.analysis.conditions.size(); ++ci) {
      conds.push_back(condition(ci));
    }
    doc["conditions"] = conds;
    json ovs = json::array();
    for (std::size_t k = 0; k < rep_.overlay_recordings.size(); ++k) ovs.push_back(overlay(k));
    doc["overlays"] = ovs;
    doc["calibration"] = calibration();
    doc["speed_vs_error"] = table_plots(rep_.speed_vs_error, "speed-error", "Speed against error",
                                        "one point per row of the table");
    doc["validation"] = table_plots(rep_.validation, "validation", "Model against the rig",
                                    "one point per row: the paper's number against the model's");
    doc["plots"] = plots_;
    return doc;
  }

 private:
  void add(json plot) { plots_.push_back(std::move(plot)); }

  json condition(std::size_t ci) {
    const auto& c = rep_.analysis.conditions[ci];
    const std::string pre = fmt::format("c{}", ci);
    json out = {{"id", c.id}, {"plots", json::array()}};
    const std::size_t ri = detail::representative(rep_, c);
    const auto& r = rep_.analysis.recordings[ri];
    const auto& pl = rep_.plots[ri];

    // Data quality findings of every trial stand at this condition's trace.
    json warnings = json::array();
    for (std::size_t i : c.recordings) {
      const auto& ri_res = rep_.analysis.recordings[i];
      for (const auto& f : detail::quality_findings(ri_res)) {
        warnings.push_back(fmt::format("{}{}: {}", detail::display_name(ri_res.label),
                                       i == ri ? " (shown below)" : "", f));
      }
      for (const auto& n : ri_res.notes) {
        if (n.rfind("channel ", 0) == 0)
          warnings.push_back(fmt::format("{}: {}", detail::display_name(ri_res.label), n));
      }
    }

    out["plots"].push_back(trial_scatter(pre, c));
    out["plots"].push_back(trace(pre, r, pl, warnings));
    // The damper condition's spectrum over its baseline's (the baseline's representative trial).
    const RecordingResult* base = nullptr;
    for (const auto& b : rep_.analysis.conditions) {
      if (!c.baseline_id.empty() && b.is_baseline && b.id == c.baseline_id)
        base = &rep_.analysis.recordings[detail::representative(rep_, b)];
    }
    if (const auto id = amplitude(pre, r, base, c.baseline_id); !id.empty())
      out["plots"].push_back(id);
    if (const auto id = psd(pre, r); !id.empty()) out["plots"].push_back(id);
    if (const auto id = envelope_chart(pre, r, base, c.baseline_id); !id.empty())
      out["plots"].push_back(id);
    if (pl.has_spectrogram) out["plots"].push_back(spectrogram(pre, r, pl));
    return out;
  }

  std::string trial_scatter(const std::string& pre, const ConditionResult& c) {
    json p = new_plot(pre + "-trials", "xy",
                      fmt::format("Trials of {}: RMS per trial, dropped max/min marked", c.id));
    const auto& rec = rep_.analysis.recordings;
    std::vector<double> x;
    for (std::size_t k = 0; k < c.recordings.size(); ++k) x.push_back(static_cast<double>(k + 1));
    p["x"] = arr6(x);
    json ticks = json::array();
    for (std::size_t i : c.recordings) ticks.push_back(fmt::format("trial {}", rec[i].meta.trial));
    p["x_ticks"] = ticks;
    p["x_label"] = "trial";
    p["y_label"] = fmt::format("RMS ({})", rec[c.recordings.front()].channels.empty()
                                               ? ""
                                               : rec[c.recordings.front()].channels[0].unit);
    std::vector<std::string> names = {"radial_rms"};
    for (const auto& ch : rec[c.recordings.front()].channels) names.push_back("rms." + analysis::channel_key(ch));
    for (const auto& name : names) {
      const auto* m = find_metric(c, name);
      if (!m) continue;
      std::vector<double> v;
      for (std::size_t i : c.recordings) v.push_back(detail::metric_value(rec[i], name));
      const auto drop = trimmed_indices(v);
      std::vector<double> kept = v, dropped(v.size(), kNaN), mean(v.size(), m->stats.trimmed_mean);
      for (std::size_t d : drop) {
        dropped[d] = v[d];
        kept[d] = kNaN;
      }
      const auto label = detail::metric_label(name, rec[c.recordings.front()]).label;
      json s = series(label, kept, "points");
      s["group"] = name;
      p["series"].push_back(s);
      s = series(label + " dropped", dropped, "hollow");
      s["group"] = name;
      p["series"].push_back(s);
      s = series(label + " trimmed mean", mean, "dash");
      s["group"] = name;
      p["series"].push_back(s);
    }
    p["subtitle"] =
        "each trial's value; hollow markers: the maximum and minimum dropped by the trimmed mean "
        "(dashed line)";
    add(p);
    return pre + "-trials";
  }

  std::string trace(const std::string& pre, const RecordingResult& r, const RecordingPlots& pl,
                    const json& warnings) {
    json p = new_plot(pre + "-trace", "xy",
                      fmt::format("Time trace: {}", detail::display_name(r.label)));
    p["x_label"] = "time (s)";
    p["y_label"] = pl.channels.empty() ? "" : fmt::format("acceleration ({})", pl.channels[0].unit);
    // A tacho's pulses (volts) are no acceleration: they stay off this axis, named below.
    std::vector<double> t, v;
    std::vector<std::string> tachos;
    bool first = true;
    for (std::size_t c = 0; c < pl.envelopes.size(); ++c) {
      if (pl.channels[c].axis == 't' || pl.channels[c].pulses_per_rev > 0) {
        tachos.push_back(pl.channels[c].name);
        continue;
      }
      envelope_points(pl.envelopes[c], first ? t : scratch_t_, v);
      first = false;
      p["series"].push_back(series(pl.channels[c].name, v, "line"));
    }
    p["x"] = arr6(t);
    const double t0 = pl.envelopes.empty()
                          ? 0.0
                          : static_cast<double>(pl.envelopes[0].first_sample_index) /
                                pl.envelopes[0].sample_rate_hz;
    p["shades"].push_back({{"x0", t0 + r.segment_start_s},
                           {"x1", t0 + r.segment_end_s},
                           {"label", "analysed segment"},
                           {"kind", "segment"}});
    for (const auto& ch : r.channels) {
      for (const auto& b : ch.quality.bad) {
        p["shades"].push_back({{"x0", t0 + static_cast<double>(b.begin) / r.sample_rate_hz},
                               {"x1", t0 + static_cast<double>(b.end) / r.sample_rate_hz},
                               {"label", fmt::format("{} {}", ch.name, to_string(b.cause))},
                               {"kind", "bad"}});
      }
    }
    const std::size_t b = pl.envelopes.empty() ? 1 : pl.envelopes[0].bucket_samples;
    p["subtitle"] =
        b == 1 ? fmt::format("raw record, every sample ({} samples); shaded: analysed segment",
                             r.n_samples)
               : fmt::format(
                     "raw record as a min/max envelope: {} samples in buckets of {} "
                     "(every extreme kept); shaded: analysed segment",
                     r.n_samples, b);
    if (!tachos.empty()) {
      p["subtitle"] = p["subtitle"].get<std::string>() +
                      fmt::format("; tacho channel {} not drawn (key-phasor pulses)",
                                  fmt::format("'{}'", fmt::join(tachos, "', '")));
    }
    p["warnings"] = warnings;
    add(p);
    return pre + "-trace";
  }

  double f_max(double nyquist) const {
    return rep_.options.spectrum_max_hz > 0 ? std::min(rep_.options.spectrum_max_hz, nyquist)
                                            : nyquist;
  }

  std::string amplitude(const std::string& pre, const RecordingResult& r,
                        const RecordingResult* base = nullptr, const std::string& base_id = {}) {
    const auto cs = own_and_baseline(r, base, amplitude_of, amplitude_df);
    if (cs.values.empty()) return {};
    const auto& s = cs.values;
    const auto& labels = cs.labels;
    const auto& omitted = cs.omitted;
    const std::size_t own = cs.own;
    const bool overlaid = cs.overlaid;
    const double fm = f_max(r.sample_rate_hz / 2);
    const auto d = peak_decimate(s, r.spectrum_df_hz, fm, rep_.options.spectrum_points);
    json p = new_plot(pre + "-amplitude", "xy",
                      fmt::format("Amplitude spectrum: {}", detail::display_name(r.label)));
    p["x"] = arr6(d.freq_hz);
    for (std::size_t i = 0; i < labels.size(); ++i)
      p["series"].push_back(series(labels[i], d.values[i], i < own ? "line" : "dash"));
    if (overlaid) {
      p["title"] =
          fmt::format("Amplitude spectrum: {} over baseline {} ({}, dashed)",
                      detail::display_name(r.label), base_id, detail::display_name(base->label));
    }
    p["x_label"] = "frequency (Hz)";
    p["y_label"] = fmt::format("peak amplitude ({})", r.channels[0].unit);
    p["log_toggle"] = true;
    p["markers"] = mesh_markers(rep_.profile, r, fm);
    p["subtitle"] = fmt::format(
        "filtered analysis segment, one {} window over {} samples (df = {:g} Hz), one-sided peak "
        "format 2|X|/sum(w){}",
        to_string(rep_.profile.spectrum_window), r.channels[0].spectrum_length, r.spectrum_df_hz,
        d.bucket_bins > 1 ? fmt::format("; each point is the largest of {} bins", d.bucket_bins)
                          : std::string());
    if (!omitted.empty()) {
      p["warnings"].push_back(
          fmt::format("{}: spectrum of another length (valid-parts run), not "
                      "drawn here",
                      fmt::join(omitted, ", ")));
    }
    add(p);
    return pre + "-amplitude";
  }

  std::string psd(const std::string& pre, const RecordingResult& r) {
    std::vector<std::span<const double>> s;
    std::vector<std::string> labels;
    for (const auto& ch : r.channels) {
      if (ch.psd.values.empty()) continue;
      if (!s.empty() && ch.psd.values.size() != s.front().size()) continue;
      s.emplace_back(ch.psd.values);
      labels.push_back(ch.name);
    }
    if (s.empty()) return {};
    const double fm = f_max(r.sample_rate_hz / 2);
    const auto d = peak_decimate(s, r.welch_df_hz, fm, rep_.options.spectrum_points);
    json p =
        new_plot(pre + "-psd", "xy", fmt::format("Welch PSD: {}", detail::display_name(r.label)));
    p["x"] = arr6(d.freq_hz);
    for (std::size_t i = 0; i < labels.size(); ++i)
      p["series"].push_back(series(labels[i], d.values[i], "line"));
    p["x_label"] = "frequency (Hz)";
    p["y_label"] = fmt::format("PSD (({})²/Hz)", r.channels[0].unit);
    p["y_log"] = true;
    p["log_toggle"] = true;
    p["markers"] = mesh_markers(rep_.profile, r, fm);
    // The segment and overlap this record used (the profile's, scaled to its rate).
    const auto& w = rep_.profile.welch;
    p["subtitle"] = fmt::format(
        "filtered analysis segment, {} segments of {} samples, {} overlap, {} window, {} average, "
        "one-sided density 2|X|²/(fs sum w²){}",
        r.channels[0].psd.n_segments, r.welch_nperseg, r.welch_noverlap, to_string(w.window),
        to_string(w.average),
        d.bucket_bins > 1 ? fmt::format("; each point is the largest of {} bins", d.bucket_bins)
                          : std::string());
    add(p);
    return pre + "-psd";
  }

  // Chosen recordings over each other: one chart per spectrum kind, a line per recording and
  // channel, on the first recording's bins (recordings on other bins are left out, named).
  json overlay(std::size_t k) {
    const auto& idx = rep_.overlay_recordings[k];
    const auto& spec = rep_.options.overlays[k];
    const auto& recs = rep_.analysis.recordings;
    std::vector<std::string> names;
    for (std::size_t i : idx) names.push_back(detail::display_name(recs[i].label));
    json out = {{"title", fmt::format("{}", fmt::join(names, " vs "))},
                {"channel", spec.channel},
                {"plots", json::array()}};
    const std::string pre = fmt::format("ov{}", k);
    const auto keep = [&](const ChannelResult& c) {
      return spec.channel.empty() || c.name == spec.channel ||
             analysis::channel_key(c) == spec.channel;
    };
    struct Kind {
      const char* id;
      const char* title;
      ValuesOf values;
      BinOf df;
    };
    const std::vector<Kind> kinds = {
        {"amplitude", "Amplitude spectrum", amplitude_of, amplitude_df},
        {"psd", "Welch PSD", psd_of, psd_df},
        {"envelope", "Envelope spectrum", envelope_of, envelope_df},
    };
    const auto& first = recs[idx.front()];
    for (const auto& kind : kinds) {
      std::vector<std::span<const double>> s;
      std::vector<std::string> labels;
      std::vector<std::string> left_out;
      const double df = kind.df(first);
      std::size_t len = 0;
      for (std::size_t i : idx) {
        const auto& r = recs[i];
        bool any = false, other_grid = false;
        for (const auto& c : r.channels) {
          if (!keep(c)) continue;
          const auto v = kind.values(c);
          if (v.empty()) continue;
          if (len == 0) len = v.size();
          if (v.size() != len || kind.df(r) != df) {
            other_grid = true;
            continue;
          }
          s.push_back(v);
          labels.push_back(fmt::format("{} {}", detail::display_name(r.label), c.name));
          any = true;
        }
        if (other_grid && !any)
          left_out.push_back(detail::display_name(r.label));
      }
      if (s.empty() || !(df > 0)) continue;
      const double fm = kind.id == std::string("envelope")
                            ? static_cast<double>(len - 1) * df
                            : f_max(first.sample_rate_hz / 2);
      const auto d = peak_decimate(s, df, fm, rep_.options.spectrum_points);
      const std::string id = pre + "-" + kind.id;
      json p = new_plot(id, "xy", fmt::format("{}: {}", kind.title, fmt::join(names, " vs ")));
      p["x"] = arr6(d.freq_hz);
      for (std::size_t i = 0; i < labels.size(); ++i)
        p["series"].push_back(series(labels[i], d.values[i], "line"));
      p["x_label"] = "frequency (Hz)";
      const std::string unit = first.channels.empty() ? "" : first.channels[0].unit;
      p["y_label"] = kind.id == std::string("psd")
                         ? fmt::format("PSD (({})²/Hz)", unit)
                         : fmt::format("peak amplitude ({})", unit);
      if (kind.id == std::string("psd")) p["y_log"] = true;
      p["log_toggle"] = true;
      if (kind.id != std::string("envelope")) p["markers"] = mesh_markers(rep_.profile, first, fm);
      p["subtitle"] = fmt::format(
          "chosen recordings on the bins of {} (df = {:g} Hz){}{}", names.front(), df,
          kind.id == std::string("envelope") ? "" : "; mesh markers at its speed",
          d.bucket_bins > 1 ? fmt::format("; each point is the largest of {} bins", d.bucket_bins)
                            : std::string());
      if (!left_out.empty()) {
        p["warnings"].push_back(fmt::format(
            "{}: another frequency grid (segment length or rate), not drawn here",
            fmt::join(left_out, ", ")));
      }
      add(p);
      out["plots"].push_back(id);
    }
    return out;
  }

  // The envelope spectrum (what repeats: shaft orders, impacts), over the baseline's.
  std::string envelope_chart(const std::string& pre, const RecordingResult& r,
                             const RecordingResult* base, const std::string& base_id) {
    const auto cs = own_and_baseline(r, base, envelope_of, envelope_df);
    if (cs.values.empty()) return {};
    const auto& s = cs.values;
    const auto& labels = cs.labels;
    const std::size_t own = cs.own;
    const bool overlaid = cs.overlaid;
    const analysis::ChannelEnvelope* e0 = nullptr;
    for (const auto& ch : r.channels)
      if (!e0 && !envelope_of(ch).empty()) e0 = &ch.envelope;
    const double df = e0->spectrum.df_hz;
    const double fm = static_cast<double>(s.front().size() - 1) * df;
    const auto d = peak_decimate(s, df, fm, rep_.options.spectrum_points);
    json p = new_plot(pre + "-envelope", "xy",
                      fmt::format("Envelope spectrum: {}", detail::display_name(r.label)));
    if (overlaid) {
      p["title"] =
          fmt::format("Envelope spectrum: {} over baseline {} ({}, dashed)",
                      detail::display_name(r.label), base_id, detail::display_name(base->label));
    }
    p["x"] = arr6(d.freq_hz);
    for (std::size_t i = 0; i < labels.size(); ++i)
      p["series"].push_back(series(labels[i], d.values[i], i < own ? "line" : "dash"));
    p["x_label"] = "frequency (Hz)";
    p["y_label"] = fmt::format("envelope peak amplitude ({})", r.channels[0].unit);
    p["log_toggle"] = true;
    json m = json::array();
    for (const auto& l : e0->lines) {
      if (l.outside || !(l.freq_hz <= fm)) continue;
      m.push_back({{"x", l.freq_hz},
                   {"label", fmt::format("{}×f{}", l.order, l.shaft == "output" ? "out" : "in")},
                   {"kind", "shaft"}});
    }
    p["markers"] = m;
    p["subtitle"] = fmt::format(
        "band {:g}-{:g} Hz demodulated (|analytic signal|), {} blocks of {:g} s power-averaged, "
        "df = {:g} Hz; markers: shaft orders at {:.2f} rpm ({}){}",
        e0->band_lo_hz, e0->band_hi_hz, e0->spectrum.n_blocks, 1.0 / df, df, r.speed.rpm,
        r.speed.source,
        d.bucket_bins > 1 ? fmt::format("; each point is the largest of {} bins", d.bucket_bins)
                          : std::string());
    add(p);
    return pre + "-envelope";
  }

  std::string spectrogram(const std::string& pre, const RecordingResult& r,
                          const RecordingPlots& pl) {
    const auto& sg = pl.spectrogram;
    json p = new_plot(pre + "-spectrogram", "heatmap",
                      fmt::format("Spectrogram: {}", detail::display_name(r.label)));
    p["kind"] = "heatmap";
    p["x"] = arr6(sg.times_s);
    p["y"] = arr6(sg.freq_hz);
    json z = json::array();
    for (double v : sg.level_db)
      z.push_back(std::isfinite(v) ? json(std::round(v * 10) / 10) : json());
    p["z"] = z;
    p["x_label"] = "time (s)";
    p["y_label"] = "frequency (Hz)";
    p["z_label"] = "PSD (dB re 1 (m/s²)²/Hz)";
    json ym = json::array();
    if (std::isfinite(r.gmf_hz) && r.gmf_hz > 0) {
      for (int h = 1; h <= rep_.profile.gmf_harmonics; ++h) {
        if (h * r.gmf_hz > sg.freq_hz.back()) break;
        ym.push_back({{"y", h * r.gmf_hz},
                      {"label", fmt::format("{}×GMF at {} rpm", h,
                                            r.speed.source == "signal" || r.speed.source == "tacho"
                                                ? "the found"
                                                : "the nominal")}});
      }
    }
    p["y_markers"] = ym;
    const double df = sg.freq_hz.size() > 1 ? sg.freq_hz[1] : 0.0;
    p["subtitle"] =
        sg.welch_columns
            ? fmt::format(
                  "{} of the raw record; {} columns of {:.4g} s, each a Welch average of {} "
                  "Hann segments (df = {:g} Hz)",
                  pl.spectrogram_of, sg.times_s.size(), sg.column_s.front(), sg.segments_per_column,
                  df)
            : fmt::format(
                  "{} of the raw record; Hann segments, 50 % overlap, {} columns "
                  "(df = {:g} Hz)",
                  pl.spectrogram_of, sg.times_s.size(), df);
    add(p);
    return pre + "-spectrogram";
  }

  json trends() {
    json out = {{"plots", json::array()}, {"materials", json::array()}};
    const auto& conds = rep_.analysis.conditions;
    const auto& rec = rep_.analysis.recordings;
    std::set<double> rpms, fills;
    for (const auto& c : conds) {
      if (std::isfinite(c.rpm)) rpms.insert(c.rpm);
      const double f = rec[c.recordings.front()].meta.damper.fill_ratio;
      if (std::isfinite(f)) fills.insert(f);
    }
    const std::string unit = rec.empty() || rec[0].channels.empty() ? "" : rec[0].channels[0].unit;
    if (rpms.size() >= 2) {
      // RMS against speed, one series per damper (baseline = without the particle damper).
      std::map<std::string, std::vector<std::pair<double, double>>> rms, red;
      for (const auto& c : conds) {
        const auto& meta = rec[c.recordings.front()].meta;
        const std::string g = detail::damper_label(meta) + (c.is_baseline ? " (baseline)" : "");
        if (const auto* m = find_metric(c, "radial_rms")) {
          rms[g].emplace_back(c.rpm, m->stats.trimmed_mean);
          if (m->has_reduction) red[g].emplace_back(c.rpm, m->reduction.percent);
        }
      }
      out["plots"].push_back(group_plot("trend-rms-rpm", "Radial RMS against speed", "speed (rpm)",
                                        fmt::format("radial RMS, trimmed mean ({})", unit), rms));
      if (!red.empty()) {
        out["plots"].push_back(group_plot("trend-reduction-rpm",
                                          "Reduction of radial RMS against speed", "speed (rpm)",
                                          "reduction vs baseline (%)", red));
      }
    }
    if (fills.size() >= 2) {
      std::map<std::string, std::vector<std::pair<double, double>>> g;
      for (const auto& c : conds) {
        const auto& meta = rec[c.recordings.front()].meta;
        if (!std::isfinite(meta.damper.fill_ratio)) continue;
        if (const auto* m = find_metric(c, "radial_rms")) {
          g[fmt::format("{:g} rpm {}", c.rpm, meta.damper.material)].emplace_back(
              100 * meta.damper.fill_ratio, m->stats.trimmed_mean);
        }
      }
      out["plots"].push_back(group_plot("trend-rms-fill", "Radial RMS against fill ratio",
                                        "fill ratio (%)",
                                        fmt::format("radial RMS, trimmed mean ({})", unit), g));
    }
    return out;
  }

  std::string group_plot(const std::string& id, const std::string& title, const std::string& xl,
                         const std::string& yl,
                         const std::map<std::string, std::vector<std::pair<double, double>>>& g) {
    std::vector<std::vector<std::pair<double, double>>> groups;
    json p = new_plot(id, "xy", title);
    for (const auto& [name, pts] : g) groups.push_back(pts);
    const auto u = union_axis(groups);
    p["x"] = arr6(u.x);
    std::size_t k = 0;
    for (const auto& [name, pts] : g) p["series"].push_back(series(name, u.y[k++], "linepoints"));
    p["x_label"] = xl;
    p["y_label"] = yl;
    p["subtitle"] = "one point per condition (trimmed mean over its trials)";
    add(p);
    return id;
  }

  json calibration() {
    if (!rep_.calibration) return nullptr;
    const auto& cal = *rep_.calibration;
    json out = {{"plots", json::array()}};
    if (!cal.landscape.empty() && cal.landscape.y.empty()) {
      // One fitted parameter: the landscape is a curve, with the estimate and its interval.
      const auto& l = cal.landscape;
      // The engine's quantity text also explains the 2D indexing, which a curve does not need.
      const std::string value_name = l.value_name.substr(0, l.value_name.find(';'));
      json p = new_plot("cal-landscape", "xy", fmt::format("{} over {}", value_name, l.x_name));
      p["x"] = arr6(l.x);
      std::vector<double> v(l.value.begin(), l.value.begin() + static_cast<long>(l.x.size()));
      p["series"].push_back(series(value_name, v, "line"));
      for (const auto& q : cal.parameters) {
        if (q.name != l.x_name) continue;
        const double lo = *std::min_element(v.begin(), v.end());
        std::vector<double> mark(l.x.size(), kNaN);
        // The estimate and the interval ends as ticks at the bottom of the curve's range.
        for (double at : {q.ci_low, q.estimate, q.ci_high}) {
          const auto k = static_cast<std::size_t>(
              std::min_element(l.x.begin(), l.x.end(),
                               [&](double a, double b) { return std::abs(a - at) < std::abs(b - at); }) -
              l.x.begin());
          mark[k] = lo;
        }
        p["series"].push_back(series("estimate and credible interval", mark, "points"));
      }
      p["x_label"] = l.x_name;
      p["y_label"] = value_name;
      p["subtitle"] = "grid values as given in the calibration result; points: the interval "
                      "ends and the estimate (nearest grid value)";
      add(p);
      out["plots"].push_back("cal-landscape");
    } else if (!cal.landscape.empty()) {
      const auto& l = cal.landscape;
      json p = new_plot("cal-landscape", "heatmap",
                        fmt::format("{} over ({}, {})", l.value_name, l.x_name, l.y_name));
      p["x"] = arr6(l.x);
      p["y"] = arr6(l.y);
      // Column-major over x like the spectrogram, so the page draws both the same way.
      json z = json::array();
      for (std::size_t i = 0; i < l.x.size(); ++i)
        for (std::size_t j = 0; j < l.y.size(); ++j) z.push_back(r6(l.value[j * l.x.size() + i]));
      p["z"] = z;
      p["x_label"] = l.x_name;
      p["y_label"] = l.y_name;
      p["z_label"] = l.value_name;
      json pts = json::array();
      const auto find = [&](const std::string& n) -> const CalibratedParameter* {
        for (const auto& q : cal.parameters)
          if (q.name == n) return &q;
        return nullptr;
      };
      const auto *px = find(l.x_name), *py = find(l.y_name);
      if (px && py) {
        pts.push_back({{"x", px->estimate},
                       {"y", py->estimate},
                       {"x0", exact(px->ci_low)},
                       {"x1", exact(px->ci_high)},
                       {"y0", exact(py->ci_low)},
                       {"y1", exact(py->ci_high)},
                       {"label", "estimate with credible intervals"}});
      }
      p["points"] = pts;
      p["subtitle"] =
          "grid values as given in the calibration result; cross: the estimate, box: "
          "its credible intervals";
      add(p);
      out["plots"].push_back("cal-landscape");
    }
    if (!cal.features.empty()) {
      json p = new_plot("cal-features", "xy", "Measured against simulated features");
      std::vector<double> x, meas, sim, lo, hi;
      json ticks = json::array();
      for (std::size_t i = 0; i < cal.features.size(); ++i) {
        const auto& f = cal.features[i];
        x.push_back(static_cast<double>(i + 1));
        ticks.push_back(f.condition + ": " + f.name);
        meas.push_back(f.measured);
        sim.push_back(f.simulated);
        lo.push_back(f.measured - f.measured_sd);
        hi.push_back(f.measured + f.measured_sd);
      }
      p["x"] = arr6(x);
      p["x_ticks"] = ticks;
      p["series"].push_back(series("measured", meas, "points"));
      p["series"].push_back(series("simulated", sim, "hollow"));
      p["series"].push_back(series("measured − 1 sd", lo, "tick"));
      p["series"].push_back(series("measured + 1 sd", hi, "tick"));
      p["x_label"] = "condition: feature";
      p["y_label"] = "value";
      p["log_toggle"] = true;
      p["subtitle"] = "measured (filled, ± 1 sd ticks) and simulated (hollow) per feature";
      add(p);
      out["plots"].push_back("cal-features");
    }
    return out;
  }

  // A table section's chart: plot_x against plot_y, one series per plot_series value.
  json table_plots(const std::optional<SpeedErrorTable>& table, const std::string& id_prefix,
                   const std::string& default_title, const std::string& subtitle) {
    if (!table) return nullptr;
    const auto& t = *table;
    json out = {{"plots", json::array()}};
    if (t.plot_x.empty() || t.plot_y.empty()) return out;
    auto col = [&](const std::string& key) {
      for (std::size_t i = 0; i < t.columns.size(); ++i)
        if (t.columns[i].key == key) return i;
      return std::size_t{0};
    };
    const std::size_t cx = col(t.plot_x), cy = col(t.plot_y);
    std::map<std::string, std::vector<std::pair<double, double>>> g;
    for (const auto& row : t.rows) {
      if (!row[cx].is_number || !row[cy].is_number) continue;
      const std::string name = t.plot_series.empty() ? t.plot_y : row[col(t.plot_series)].text;
      g[name].emplace_back(row[cx].number, row[cy].number);
    }
    auto label = [&](std::size_t i) {
      return t.columns[i].unit.empty()
                 ? t.columns[i].label
                 : fmt::format("{} ({})", t.columns[i].label, t.columns[i].unit);
    };
    const std::string id =
        group_plot(id_prefix, t.title.empty() ? default_title : t.title, label(cx), label(cy), g);
    plots_.back()["x_log"] = t.log_x;
    plots_.back()["y_log"] = t.log_y;
    plots_.back()["log_toggle"] = true;
    plots_.back()["subtitle"] = subtitle;
    out["plots"].push_back(id);
    return out;
  }

  const Report& rep_;
  json plots_ = json::array();
  std::vector<double> scratch_t_;
};

}  // namespace

namespace detail {

MetricLabel metric_label(const std::string& name, const RecordingResult& r) {
  const std::string unit = r.channels.empty() ? "m/s^2" : r.channels[0].unit;
  auto role = [&](const std::string& key) -> std::string {
    if (key.size() != 1) return "";
    if (key[0] == r.meta.axes.horizontal) return " (horizontal)";
    if (key[0] == r.meta.axes.vertical) return " (vertical)";
    if (key[0] == r.meta.axes.axial) return " (axial)";
    return "";
  };
  auto tail = [&](std::string_view prefix) { return name.substr(prefix.size()); };
  if (name == "radial_rms") return {"radial RMS √(h² + v²)", unit, true};
  if (name == "radial_velocity_mm_s") return {"radial velocity RMS", "mm/s", true};
  if (name.rfind("rms.", 0) == 0) return {"RMS " + tail("rms.") + role(tail("rms.")), unit, true};
  if (name.rfind("velocity_rms_mm_s.", 0) == 0) {
    const auto k = tail("velocity_rms_mm_s.");
    return {"velocity RMS " + k + role(k), "mm/s", true};
  }
  if (name.rfind("peak.", 0) == 0) return {"peak |x| " + tail("peak."), unit, false};
  if (name.rfind("crest.", 0) == 0) return {"crest factor " + tail("crest."), "-", false};
  if (name.rfind("kurtosis.", 0) == 0) return {"kurtosis " + tail("kurtosis."), "-", false};
  if (name.rfind("gmf.h", 0) == 0) {
    const auto dot = name.find('.', 5);
    const std::string h = name.substr(5, dot - 5);
    if (name.find(".sidebands.") != std::string::npos)
      return {"GMF ×" + h + " sidebands, root sum of squares of band RMS (radial)", unit, false};
    if (name.find(".amplitude.") != std::string::npos)
      return {"GMF ×" + h + " peak amplitude (radial)", unit, true};
    return {"GMF ×" + h + " band RMS (radial)", unit, false};
  }
  return {name, "", false};
}

double metric_value(const RecordingResult& r, const std::string& name) {
  for (const auto& [n, v] : r.scalar_metrics())
    if (n == name) return v;
  return kNaN;
}

std::size_t representative(const Report& report, const ConditionResult& c) {
  for (std::size_t i : c.recordings) {
    for (const auto& ch : report.analysis.recordings[i].channels)
      if (!ch.quality.clean()) return i;
  }
  return c.recordings.front();
}

std::string display_name(const std::string& label) {
  const auto name = std::filesystem::path(label).filename().string();
  return name.empty() ? label : name;
}

std::string damper_label(const RecordingMeta& meta) {
  std::string s = meta.damper.kind;
  if (!meta.damper.material.empty()) s += " " + meta.damper.material;
  if (std::isfinite(meta.damper.bead_diameter_m))
    s += fmt::format(" {:g} mm", 1e3 * meta.damper.bead_diameter_m);
  if (std::isfinite(meta.damper.fill_ratio))
    s += fmt::format(" {:g} %", 100 * meta.damper.fill_ratio);
  return s;
}

std::vector<std::string> quality_findings(const RecordingResult& r) {
  std::vector<std::string> out;
  for (const auto& ch : r.channels) {
    const auto& q = ch.quality;
    if (q.clean()) continue;
    std::vector<std::string> parts;
    if (q.n_nan) parts.push_back(fmt::format("{} NaN", q.n_nan));
    if (q.n_inf) parts.push_back(fmt::format("{} Inf", q.n_inf));
    if (q.n_clipped)
      parts.push_back(
          fmt::format("{} clipped samples in {} run(s)", q.n_clipped, q.n_clipped_runs));
    if (q.n_gap) parts.push_back(fmt::format("{} samples in recorded gaps", q.n_gap));
    const auto& b = q.bad.front();
    out.push_back(fmt::format("{}: {}; first {} at t = {:.6g} s", ch.name, fmt::join(parts, ", "),
                              to_string(b.cause), static_cast<double>(b.begin) / r.sample_rate_hz));
  }
  return out;
}

nlohmann::json build_document(const Report& report) { return DocumentBuilder(report).build(); }

}  // namespace detail

ReportBuilder::ReportBuilder(AnalysisProfile profile, ReportOptions options)
    : profile_(std::move(profile)), options_(std::move(options)) {
  if (options_.trace_buckets == 0) throw ConfigError("report trace_buckets = 0: must be >= 1");
  if (options_.spectrum_points == 0) throw ConfigError("report spectrum_points = 0: must be >= 1");
  if (options_.spectrogram.max_columns == 0)
    throw ConfigError("report spectrogram columns = 0: must be >= 1");
  if (options_.spectrogram.nperseg < 8)
    throw ConfigError(
        fmt::format("report spectrogram nperseg = {}: must be >= 8", options_.spectrogram.nperseg));
}

void ReportBuilder::add(Recording rec, std::string label, bool baseline) {
  RecordingPlots p;
  const SignalBlock& d = rec.data;
  p.channels = d.channels();
  p.duration_s = d.duration_s();
  p.frames_lost = static_cast<std::size_t>(std::max<std::int64_t>(0, rec.frames_lost()));
  if (d.sample_rate_hz() > 0) {
    for (std::size_t c = 0; c < d.n_channels(); ++c) {
      p.envelopes.push_back(min_max_envelope(d.channel(c), d.sample_rate_hz(),
                                             d.first_sample_index(), options_.trace_buckets));
    }
  }
  if (options_.spectrograms && d.n_channels() > 0 &&
      d.n_samples() >= options_.spectrogram.nperseg) {
    const int h = d.find_axis(rec.meta.axes.horizontal), v = d.find_axis(rec.meta.axes.vertical);
    if (h >= 0 && v >= 0) {
      p.spectrogram = compute_spectrogram(
          d.channel(static_cast<std::size_t>(h)), d.channel(static_cast<std::size_t>(v)),
          d.sample_rate_hz(), d.first_sample_index(), options_.spectrogram);
      p.spectrogram_of =
          fmt::format("radial power ({} + {})", d.info(static_cast<std::size_t>(h)).name,
                      d.info(static_cast<std::size_t>(v)).name);
    } else {
      p.spectrogram = compute_spectrogram(d.channel(0), {}, d.sample_rate_hz(),
                                          d.first_sample_index(), options_.spectrogram);
      p.spectrogram_of = d.info(0).name;
    }
    p.has_spectrogram = true;
  }
  AnalyzeOptions ao;
  ao.keep_amplitude_spectrum = true;
  results_.push_back(analyze_recording(profile_, std::move(rec), std::move(label), ao));
  plots_.push_back(std::move(p));
  baseline_.push_back(baseline);
}

Report ReportBuilder::finish() && {
  if (results_.empty() && !calibration_ && !speed_vs_error_ && !validation_) {
    throw DataError(
        "report: no recording, calibration result, speed-vs-error or validation table given");
  }
  Report r;
  r.options = options_;
  r.analysis = summarize(profile_, std::move(results_), baseline_);
  r.profile = std::move(profile_);
  r.plots = std::move(plots_);
  r.calibration = std::move(calibration_);
  r.speed_vs_error = std::move(speed_vs_error_);
  r.validation = std::move(validation_);
  for (std::size_t k = 0; k < r.options.overlays.size(); ++k) {
    const auto& ov = r.options.overlays[k];
    std::vector<std::size_t> idx;
    for (const auto& name : ov.recordings) {
      std::vector<std::size_t> hits;
      for (std::size_t i = 0; i < r.analysis.recordings.size(); ++i) {
        const auto& label = r.analysis.recordings[i].label;
        const std::filesystem::path lp(label);
        if (label == name || lp.filename().string() == name || lp.stem().string() == name)
          hits.push_back(i);
      }
      if (hits.empty()) {
        std::vector<std::string> have;
        for (const auto& rr : r.analysis.recordings)
          have.push_back(std::filesystem::path(rr.label).filename().string());
        throw ConfigError(fmt::format("--overlay {}: no recording '{}' in the report (it holds: {})",
                                      fmt::join(ov.recordings, ","), name,
                                      fmt::join(have, ", ")));
      }
      if (hits.size() > 1) {
        throw ConfigError(fmt::format(
            "--overlay: '{}' names {} recordings ({}, ...); give the path as on the command line",
            name, hits.size(), r.analysis.recordings[hits[0]].label));
      }
      idx.push_back(hits.front());
    }
    if (idx.size() < 2) {
      throw ConfigError(fmt::format("--overlay {}: needs two or more recordings, comma-separated",
                                    fmt::join(ov.recordings, ",")));
    }
    if (!ov.channel.empty()) {
      bool found = false;
      for (std::size_t i : idx)
        for (const auto& c : r.analysis.recordings[i].channels)
          found = found || c.name == ov.channel || analysis::channel_key(c) == ov.channel;
      if (!found) {
        throw ConfigError(fmt::format("--overlay-channel {}: none of {} has such a channel",
                                      ov.channel, fmt::join(ov.recordings, ", ")));
      }
    }
    r.overlay_recordings.push_back(std::move(idx));
  }
  r.generated_utc = utc_now().first;
  return r;
}

std::string report_data_json(const Report& report) { return detail::build_document(report).dump(); }

std::vector<ReportPlotInfo> report_plots(const Report& report) {
  const auto doc = detail::build_document(report);
  std::vector<ReportPlotInfo> out;
  for (const auto& p : doc["plots"]) {
    out.push_back(
        {p["id"].get<std::string>(), p["kind"].get<std::string>(), p["title"].get<std::string>()});
  }
  return out;
}

}  // namespace damprig::report
