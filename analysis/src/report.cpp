// Serialisation of an AnalysisReport: JSON (schema in docs/analysis-json.md), table, CSV.
#include <cmath>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "damprig/analysis/procedure.hpp"

namespace damprig::analysis {
namespace {

using nlohmann::json;

// JSON has no NaN: unknown values are null.
json num(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json stats_json(const TrialStats& s) {
  return {{"n", s.n},
          {"trimmed_mean", num(s.trimmed_mean)},
          {"trimmed", s.trimmed},
          {"trimmed_sem", num(s.trimmed_sem)},
          {"mean", num(s.mean)},
          {"std", num(s.std)},
          {"median", num(s.median)},
          {"min", num(s.min)},
          {"max", num(s.max)}};
}

json recording_json(const RecordingResult& r) {
  json j;
  j["file"] = r.label;
  j["condition"] = condition_key(r.meta);
  j["trial"] = r.meta.trial;
  j["rpm"] = num(r.meta.operating_point.rpm);
  j["damper"] = r.meta.damper.kind;
  j["sample_rate_hz"] = r.sample_rate_hz;
  j["n_samples"] = r.n_samples;
  j["segment_s"] = {r.segment_start_s, r.segment_end_s};
  j["segment_samples"] = {r.segment_begin, r.segment_end};
  j["gmf_hz"] = num(r.gmf_hz);
  j["nominal_gmf_hz"] = num(r.nominal_gmf_hz);
  j["shaft_hz"] = num(r.shaft_hz);
  j["tacho_channel"] = r.tacho_channel.empty() ? json(nullptr) : json(r.tacho_channel);
  if (r.orders) {
    const auto& o = *r.orders;
    json ch = json::object();
    for (const auto& c : o.channels) {
      json amps = json::array();
      for (const double a : c.mesh_amplitude) amps.push_back(num(a));
      ch[c.axis != '-' ? std::string(1, c.axis) : c.name] = {{"mesh_amplitude", amps},
                                                             {"tsa_rms", num(c.tsa_rms)},
                                                             {"residual_rms", num(c.residual_rms)}};
    }
    json rad = json::array();
    for (const double a : o.radial_mesh_amplitude) rad.push_back(num(a));
    j["orders"] = {{"source", o.source},
                   {"shaft", o.shaft},
                   {"teeth", o.teeth},
                   {"samples_per_rev", o.samples_per_rev},
                   {"revolutions", o.revolutions},
                   {"rpm_min", num(o.rpm_min)},
                   {"rpm_max", num(o.rpm_max)},
                   {"channels", ch},
                   {"radial_mesh_amplitude", rad}};
  } else {
    j["orders"] = nullptr;
  }
  j["speed"] = {{"source", r.speed.source},
                {"nominal_rpm", num(r.speed.nominal_rpm)},
                {"rpm", num(r.speed.rpm)},
                {"rpm_sigma", num(r.speed.rpm_sigma)},
                {"offset_bins", num(r.speed.offset_bins)},
                {"lines", r.speed.lines},
                {"best_snr_db", num(r.speed.best_snr_db)}};
  j["spectrum_df_hz"] = r.spectrum_df_hz;
  j["welch_df_hz"] = r.welch_df_hz;
  j["welch_nperseg"] = r.welch_nperseg;
  j["welch_noverlap"] = r.welch_noverlap;
  json ch = json::object(), vel = json::object(), quality = json::object();
  for (const auto& c : r.channels) {
    json bands = json::array();
    for (const auto& b : c.bands) {
      bands.push_back({{"center_hz", b.center_hz},
                       {"lower_hz", b.lower_hz},
                       {"upper_hz", b.upper_hz},
                       {"rms", num(b.rms)},
                       {"level_db", num(b.level_db)},
                       {"n_bins", b.n_bins},
                       {"resolved", b.resolved}});
    }
    json gmf = json::array();
    for (const auto& l : c.gmf) {
      gmf.push_back({{"order", l.order},
                     {"sideband", l.sideband},
                     {"freq_hz", l.freq_hz},
                     {"bin_freq_hz", l.bin_freq_hz},
                     {"amplitude", num(l.amplitude)},
                     {"bin_amplitude", num(l.bin_amplitude)},
                     {"band_rms", num(l.band_rms)},
                     {"band_mean_square", num(l.band_mean_square)},
                     {"nominal_freq_hz", num(l.nominal_freq_hz)},
                     {"nominal_amplitude", num(l.nominal_amplitude)},
                     {"nominal_band_rms", num(l.nominal_band_rms)},
                     {"outside_band", l.outside_band},
                     {"unresolved", l.unresolved}});
    }
    json envelope = nullptr;
    if (c.envelope.computed) {
      json lines = json::array();
      for (const auto& l : c.envelope.lines) {
        lines.push_back({{"shaft", l.shaft},
                         {"order", l.order},
                         {"freq_hz", l.freq_hz},
                         {"amplitude", num(l.amplitude)},
                         {"outside", l.outside}});
      }
      const auto& es = c.envelope.spectrum;
      envelope = {{"band_lo_hz", c.envelope.band_lo_hz},
                  {"band_hi_hz", c.envelope.band_hi_hz},
                  {"df_hz", es.df_hz},
                  {"blocks", es.n_blocks},
                  {"blocks_skipped", es.n_blocks_skipped},
                  {"mean", es.n_blocks ? num(es.mean) : json(nullptr)},
                  {"peak_freq_hz", num(c.envelope.peak_freq_hz)},
                  {"peak_amplitude", num(c.envelope.peak_amplitude)},
                  {"shaft_lines", lines}};
    }
    ch[channel_key(c)] = {{"name", c.name},
                     {"unit", c.unit},
                     {"rms", num(c.filtered.rms)},
                     {"mean", num(c.filtered.mean)},
                     {"peak", num(c.filtered.peak)},
                     {"crest", num(c.filtered.crest)},
                     {"kurtosis", num(c.filtered.kurtosis)},
                     {"raw_mean", num(c.raw_mean)},
                     {"raw_rms", num(c.raw_rms)},
                     {"welch_mean_square", num(c.welch_mean_square)},
                     {"velocity_rms_mm_s", num(c.velocity_rms_mm_s)},
                     {"samples_used", c.n_used},
                     {"spectrum_length", c.spectrum_length},
                     {"welch_segments", c.psd.n_segments},
                     {"gmf_harmonics", gmf},
                     {"third_octave", bands},
                     {"envelope", envelope}};
    vel[channel_key(c)] = num(c.velocity_rms_mm_s);
    quality[channel_key(c)] = {
        {"nan", c.quality.n_nan},         {"inf", c.quality.n_inf},
        {"clipped", c.quality.n_clipped}, {"clipped_runs", c.quality.n_clipped_runs},
        {"gap", c.quality.n_gap},         {"clean", c.quality.clean()}};
  }
  j["channels"] = ch;
  j["velocity_rms_mm_s"] = vel;
  j["quality"] = quality;
  j["radial_rms"] = num(r.radial_rms);
  j["radial_velocity_mm_s"] = num(r.radial_velocity_mm_s);
  json harm = json::array(), side = json::array();
  for (const auto& l : r.radial_gmf) {
    json e = {{"order", l.order},
              {"sideband", l.sideband},
              {"freq_hz", l.freq_hz},
              {"amplitude", num(l.amplitude)},
              {"band_rms", num(l.band_rms)},
              {"nominal_freq_hz", num(l.nominal_freq_hz)},
              {"nominal_amplitude", num(l.nominal_amplitude)},
              {"nominal_band_rms", num(l.nominal_band_rms)},
              {"outside_band", l.outside_band},
              {"unresolved", l.unresolved}};
    (l.sideband == 0 ? harm : side).push_back(e);
  }
  j["gmf_harmonics"] = harm;
  j["gmf_sidebands"] = side;
  json radial_bands = json::array();
  for (const auto& b : r.radial_bands) {
    radial_bands.push_back({{"nominal_hz", nominal_label(b)},
                            {"center_hz", b.center_hz},
                            {"rms", num(b.rms)},
                            {"level_db", num(b.level_db)},
                            {"resolved", b.resolved}});
  }
  j["radial_third_octave"] = radial_bands;
  json filters = json::array();
  for (const auto& f : r.filters) {
    json sos = json::array();
    for (const auto& s : f.sos.sections) sos.push_back(std::vector<double>(s.begin(), s.end()));
    filters.push_back({{"description", f.description},
                       {"zero_phase", f.zero_phase},
                       {"design_corners_hz", f.design_corners_hz},
                       {"sos", sos}});
  }
  j["filters"] = filters;
  j["notes"] = r.notes;
  return j;
}

}  // namespace

std::string report_to_json(const AnalysisReport& rep, int indent) {
  json j;
  j["schema"] = "damprig.analysis/2";
  j["profile"] = {{"name", rep.profile_name}, {"source", rep.profile_source}};
  j["conventions"] = {
      {"amplitude",
       "one-sided peak: 2|X|/sum(w) (1x at DC/Nyquist); a bin-centred sine of "
       "amplitude a reads a"},
      {"psd", "one-sided density 2|X|^2/(fs sum w^2), (m/s^2)^2/Hz"},
      {"gmf_band", "band_rms = sqrt(df * sum of the whole-segment density over +-band_bins)"},
      {"velocity", "sqrt(df * sum S/(2 pi f)^2) over the profile band, edges included, mm/s"},
      {"third_octave", "IEC 61260-1 base-10 mid-bands, bins in [lower, upper)"},
      {"envelope",
       "|analytic signal| of the band, per block of fs/resolution samples, block mean removed, "
       "periodic-Hann peak amplitude, power-averaged; lines kernel-corrected at k x shaft speed"},
      {"zero_phase", "forward-backward filtering squares |H|: per_pass corners are -6 dB"},
      {"trimmed_mean", "per metric, drop one max and one min (n >= 3)"},
      {"reduction", "100 (1 - T/T_base); u = 100 (T/T_base) sqrt((u_T/T)^2 + (u_B/T_B)^2)"}};
  json recs = json::array();
  for (const auto& r : rep.recordings) recs.push_back(recording_json(r));
  j["recordings"] = recs;
  json conds = json::array();
  for (const auto& c : rep.conditions) {
    json metrics = json::object();
    for (const auto& m : c.metrics) {
      json e = stats_json(m.stats);
      if (m.has_reduction) {
        e["reduction_percent"] = num(m.reduction.percent);
        e["reduction_uncertainty_percent"] = num(m.reduction.uncertainty_percent);
      }
      metrics[m.name] = e;
    }
    json files = json::array();
    for (std::size_t i : c.recordings) files.push_back(rep.recordings[i].label);
    conds.push_back({{"id", c.id},
                     {"is_baseline", c.is_baseline},
                     {"baseline", c.baseline_id.empty() ? json(nullptr) : json(c.baseline_id)},
                     {"rpm", num(c.rpm)},
                     {"damper", c.damper_kind},
                     {"n_trials", c.recordings.size()},
                     {"notes", c.notes},
                     {"files", files},
                     {"metrics", metrics}});
  }
  j["conditions"] = conds;
  return j.dump(indent);
}

std::string report_to_table(const AnalysisReport& rep) {
  std::string out = fmt::format("profile {} ({})\n", rep.profile_name, rep.profile_source);
  for (const auto& r : rep.recordings) {
    out += fmt::format(
        "\n{}  condition {}  trial {}  {:g} Hz  segment [{:g}, {:g}) s  GMF {:.3f} Hz\n", r.label,
        condition_key(r.meta), r.meta.trial, r.sample_rate_hz, r.segment_start_s, r.segment_end_s,
        r.gmf_hz);
    // Without an rpm in the metadata the tacho's speed stands in for the nominal one; say so
    // rather than print it as a set point.
    const std::string nominal = std::isfinite(r.meta.operating_point.rpm)
                                    ? fmt::format("nominal {:g} rpm", r.speed.nominal_rpm)
                                    : std::string("no nominal rpm in the metadata");
    if (r.speed.source == "signal") {
      out += fmt::format("  speed {:.3f} +- {:.3f} rpm from {} mesh line(s) ({})\n", r.speed.rpm,
                         r.speed.rpm_sigma, r.speed.lines, nominal);
    } else if (r.speed.source == "tacho") {
      out += fmt::format("  speed {:.3f} +- {:.3f} rpm from the tacho channel '{}' ({})\n",
                         r.speed.rpm, r.speed.rpm_sigma, r.tacho_channel, nominal);
    }
    if (r.orders && !r.orders->radial_mesh_amplitude.empty()) {
      std::string amps;
      for (std::size_t k = 0; k < r.orders->radial_mesh_amplitude.size(); ++k)
        amps += fmt::format("  x{} {:.6g}", k + 1, r.orders->radial_mesh_amplitude[k]);
      out += fmt::format("  tracked mesh orders ({} revolutions, {:.1f}-{:.1f} rpm, radial):{}\n",
                         r.orders->revolutions, r.orders->rpm_min, r.orders->rpm_max, amps);
    }
    out += fmt::format("  {:<8} {:>12} {:>12} {:>8} {:>9} {:>12} {:>12}\n", "channel", "rms m/s^2",
                       "peak m/s^2", "crest", "kurtosis", "vel mm/s", "raw mean");
    for (const auto& c : r.channels) {
      out += fmt::format("  {:<8} {:>12.6g} {:>12.6g} {:>8.4g} {:>9.4g} {:>12.6g} {:>12.6g}\n",
                         c.name, c.filtered.rms, c.filtered.peak, c.filtered.crest,
                         c.filtered.kurtosis, c.velocity_rms_mm_s, c.raw_mean);
    }
    out += fmt::format("  radial rms {:.6g} m/s^2, radial velocity {:.6g} mm/s\n", r.radial_rms,
                       r.radial_velocity_mm_s);
    const auto line_text = [](int order, double f, bool outside, double a, double b,
                              const std::string& what) {
      if (outside)
        return fmt::format("  GMF x{} {:>10.3f} Hz  outside band ({})\n", order, f, what);
      return fmt::format("  GMF x{} {:>10.3f} Hz  amplitude {:.6g}  band rms {:.6g} ({})\n", order,
                         f, a, b, what);
    };
    for (const auto& l : r.radial_gmf) {
      if (l.sideband != 0) continue;
      out += line_text(l.order, l.freq_hz, l.outside_band, l.amplitude, l.band_rms, "radial");
    }
    // Without both radial axes (a single-axis sensor) the table is per channel.
    if (r.radial_gmf.empty()) {
      for (const auto& c : r.channels) {
        for (const auto& l : c.gmf) {
          if (l.sideband != 0) continue;
          out += line_text(l.order, l.freq_hz, l.outside_band, l.amplitude, l.band_rms, c.name);
        }
      }
    }
    for (const auto& n : r.notes) out += "  note: " + n + "\n";
  }
  for (const auto& c : rep.conditions) {
    out += fmt::format("\ncondition {}{}: {} trial(s){}\n", c.id,
                       c.is_baseline ? " (baseline)" : "", c.recordings.size(),
                       c.baseline_id.empty() ? "" : fmt::format(", against {}", c.baseline_id));
    for (const auto& n : c.notes) out += "  note: " + n + "\n";
    for (const auto& m : c.metrics) {
      if (m.name.rfind("peak.", 0) == 0 || m.name.rfind("crest.", 0) == 0 ||
          m.name.rfind("kurtosis.", 0) == 0) {
        continue;
      }
      out += fmt::format("  {:<28} trimmed mean {:>12.6g}  std {:>10.4g}", m.name,
                         m.stats.trimmed_mean, m.stats.std);
      if (m.has_reduction) {
        out += fmt::format("  reduction {:>7.2f} % +- {:.2f}", m.reduction.percent,
                           m.reduction.uncertainty_percent);
      }
      out += "\n";
    }
  }
  return out;
}

std::string report_to_csv(const AnalysisReport& rep) {
  std::ostringstream os;
  os << "kind,id,metric,value,trimmed_mean,mean,std,median,n,reduction_percent,"
        "reduction_uncertainty_percent\n";
  auto f = [](double x) { return std::isfinite(x) ? fmt::format("{:.17g}", x) : std::string(); };
  for (const auto& r : rep.recordings) {
    for (const auto& [name, v] : r.scalar_metrics()) {
      os << "recording," << r.label << "," << name << "," << f(v) << ",,,,,,,\n";
    }
  }
  for (const auto& c : rep.conditions) {
    for (const auto& m : c.metrics) {
      os << "condition," << c.id << "," << m.name << ",," << f(m.stats.trimmed_mean) << ","
         << f(m.stats.mean) << "," << f(m.stats.std) << "," << f(m.stats.median) << "," << m.stats.n
         << "," << (m.has_reduction ? f(m.reduction.percent) : "") << ","
         << (m.has_reduction ? f(m.reduction.uncertainty_percent) : "") << "\n";
    }
  }
  return os.str();
}

}  // namespace damprig::analysis
