// The HTML page: tables are written here (readable without scripts, and what the browser test
// compares with the analysis JSON); the inlined script only draws the charts of the data
// document into the placeholders.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <fmt/format.h>

#include "damprig/common/version.hpp"
#include "damprig/report/report_builder.hpp"
#include "report_internal.hpp"

namespace damprig::report {

using namespace damprig::analysis;
namespace {

using nlohmann::json;

std::string esc(std::string_view s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      case '\'':
        o += "&#39;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

// Display with 5 significant digits; the exact double travels in data-value.
std::string show(double x) { return std::isfinite(x) ? fmt::format("{:.5g}", x) : "–"; }
std::string exact_attr(double x) { return std::isfinite(x) ? json(x).dump() : "null"; }

// Percentages of trial statistics carry no more than a tenth of a percent of meaning.
std::string show_percent(double x) { return std::isfinite(x) ? fmt::format("{:.1f}", x) : "–"; }

// A numeric cell the browser test can check against `damprig analyze --json` (data-value is
// the exact double; the text is rounded for reading).
std::string num_cell(double x, const std::string& attrs, const std::string& cls = "num",
                     std::string (*text)(double) = show) {
  return fmt::format("<td class=\"{}\" {} data-value=\"{}\">{}</td>", cls, attrs, exact_attr(x),
                     text(x));
}

std::string text_or_dash(const std::string& s) { return s.empty() ? "–" : esc(s); }

// Why a parameter is not identified, in a table cell's words (the verdict says it in full).
std::string why_not(const CalibratedParameter& p, bool model_form_discrepancy) {
  if (model_form_discrepancy) return "no (model-form discrepancy)";
  if (p.verdict.starts_with("not verified")) return "no (emulator not verified at the estimate)";
  if (!p.bound.empty()) return fmt::format("no (bounded {})", esc(p.bound));
  return "no (flat posterior)";
}

std::string profile_parameters(const AnalysisProfile& p) {
  std::vector<std::pair<std::string, std::string>> kv;
  auto add = [&](std::string k, std::string v) { kv.emplace_back(std::move(k), std::move(v)); };
  add("record.sample_rate_hz",
      p.sample_rate_hz > 0 ? fmt::format("{:g}", p.sample_rate_hz) : "any");
  add("record.duration_s", fmt::format("{:g} (nominal)", p.record_duration_s));
  add("segment.mode", p.segment.mode);
  if (p.segment.mode == "middle") {
    add("segment.duration_s", fmt::format("{:g}", p.segment.duration_s));
  } else {
    add("segment.start_s / end_s", fmt::format("{:g} / {:g}", p.segment.start_s, p.segment.end_s));
  }
  add("segment.detrend", to_string(p.segment_detrend));
  add("filter.cascade", p.cascade ? "true" : "false");
  for (std::size_t i = 0; i < p.filters.size(); ++i) {
    const auto& f = p.filters[i];
    add(fmt::format("filter.stages[{}]", i),
        fmt::format("{} order {} at {} Hz, {}, corner_definition = {}", to_string(f.band), f.order,
                    fmt::join(f.corners_hz, " / "), f.zero_phase ? "zero phase" : "causal",
                    f.corner_definition));
  }
  add("spectrum.window", fmt::format("{} ({})", to_string(p.spectrum_window),
                                     p.spectrum_periodic ? "periodic" : "symmetric"));
  add("spectrum.length", p.spectrum_length);
  add("welch.nperseg / noverlap", fmt::format("{} / {}", p.welch.nperseg, p.welch.noverlap));
  add("welch.window", fmt::format("{} ({})", to_string(p.welch.window),
                                  p.welch.periodic ? "periodic" : "symmetric"));
  add("welch.detrend / scaling / average",
      fmt::format("{} / {} / {}", to_string(p.welch.detrend), to_string(p.welch.scaling),
                  to_string(p.welch.average)));
  add("gmf.harmonics / band_bins", fmt::format("{} / ±{}", p.gmf_harmonics, p.gmf_band_bins));
  add("gmf.sidebands / sideband_shaft", fmt::format("±{} / {}", p.gmf_sidebands, p.sideband_shaft));
  add("velocity band",
      fmt::format("{:g} – {:g} Hz (edges included)", p.velocity_f_lo_hz, p.velocity_f_hi_hz));
  add("bands", p.third_octave ? fmt::format("1/3 octave, {:g} – {:g} Hz, reference {:g} m/s²",
                                            p.bands_f_lo_hz, p.bands_f_hi_hz, p.band_reference)
                              : "off");
  add("trials.expected / baseline_damper",
      fmt::format("{} / {}", p.expected_trials, p.baseline_damper));
  add("quality.policy", p.quality_policy);
  add("quality.clip_fraction / clip_min_run",
      fmt::format("{:g} / {}", p.quality.clip_fraction, p.quality.clip_min_run));
  add("quality.settle_decay", fmt::format("{:g}", p.settle_decay));
  std::string o = "<table class=\"kv\"><tbody>";
  for (const auto& [k, v] : kv) {
    o += fmt::format("<tr><th>{}</th><td>{}</td></tr>", esc(k), esc(v));
  }
  return o + "</tbody></table>";
}

class Page {
 public:
  explicit Page(const Report& rep) : rep_(rep), doc_(detail::build_document(rep)) {
    for (const auto& p : doc_["plots"]) plots_[p["id"].get<std::string>()] = &p;
  }

  std::string render() {
    std::string body;
    body += header();
    body += recordings();
    body += trends();
    for (std::size_t i = 0; i < rep_.analysis.conditions.size(); ++i) body += condition(i);
    body += overlays();
    body += calibration();
    body += table_section(rep_.speed_vs_error, "speed-vs-error", "speed_vs_error",
                          "Speed against error");
    body += table_section(rep_.validation, "validation", "validation", "Model against the rig");
    std::string data = doc_.dump();
    // "</" would end the script element early; JSON allows the escaped slash.
    for (std::size_t p = data.find("</"); p != std::string::npos; p = data.find("</", p + 2))
      data.replace(p, 2, "<\\/");
    std::string o;
    o.reserve(body.size() + data.size() + 200000);
    o += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n";
    // No source is allowed to load: everything is inline, so the report opens offline.
    o += "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; "
         "script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src data:\">\n";
    o += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
    o += fmt::format("<meta name=\"generator\" content=\"damprig {}\">\n", kVersion);
    o += fmt::format("<title>{}</title>\n", esc(rep_.options.title));
    o += "<style>\n";
    o += detail::asset_uplot_css();
    o += "\n</style>\n<style>\n";
    o += detail::asset_report_css();
    o += "\n</style>\n</head>\n<body>\n";
    o += nav();
    o += "<main>\n" + body + "</main>\n";
    o += "<script type=\"application/json\" id=\"damprig-data\">" + data + "</script>\n";
    o += "<script>\n";
    o += detail::asset_uplot_js();
    o += "\n</script>\n<script>\n";
    o += detail::asset_report_js();
    o += "\n</script>\n</body></html>\n";
    return o;
  }

 private:
  std::string figure(const std::string& id) const {
    const auto it = plots_.find(id);
    if (it == plots_.end()) return {};
    const json& p = *it->second;
    std::string w;
    for (const auto& m : p["warnings"]) w += "<li>" + esc(m.get<std::string>()) + "</li>";
    return fmt::format(
        "<figure class=\"chart\" id=\"fig-{0}\"><figcaption>{1}</figcaption>{2}"
        "<div class=\"plot\" data-plot=\"{0}\" data-kind=\"{3}\"></div>"
        "<p class=\"subtitle\">{4}</p></figure>\n",
        esc(id), esc(p["title"].get<std::string>()),
        w.empty() ? "" : "<ul class=\"warnings\" role=\"alert\">" + w + "</ul>",
        esc(p["kind"].get<std::string>()), esc(p["subtitle"].get<std::string>()));
  }

  std::string nav() const {
    std::string o = "<nav><strong>Contents</strong><ul>";
    o += "<li><a href=\"#overview\">Overview &amp; profile</a></li>";
    o += "<li><a href=\"#recordings\">Recordings</a></li>";
    if (!doc_["trends"]["plots"].empty()) o += "<li><a href=\"#trends\">Trends</a></li>";
    for (std::size_t i = 0; i < rep_.analysis.conditions.size(); ++i) {
      o += fmt::format("<li><a href=\"#cond-{}\">{}</a></li>", i,
                       esc(rep_.analysis.conditions[i].id));
    }
    if (!doc_["overlays"].empty()) o += "<li><a href=\"#overlays\">Overlays</a></li>";
    if (rep_.calibration) o += "<li><a href=\"#calibration\">Calibration</a></li>";
    if (rep_.speed_vs_error) o += "<li><a href=\"#speed-vs-error\">Speed vs error</a></li>";
    if (rep_.validation) o += "<li><a href=\"#validation\">Validation</a></li>";
    return o + "</ul></nav>\n";
  }

  std::string header() const {
    const auto& rec = rep_.analysis.recordings;
    std::set<std::string> rigs, sensors, versions;
    for (std::size_t i = 0; i < rec.size(); ++i) {
      if (!rec[i].meta.rig_id.empty()) rigs.insert(rec[i].meta.rig_id);
      if (!rec[i].meta.software_version.empty())
        versions.insert(rec[i].meta.software_version +
                        (rec[i].meta.git_hash.empty() ? "" : " (" + rec[i].meta.git_hash + ")"));
      for (const auto& ch : rep_.plots[i].channels) {
        std::string s = ch.sensor_id.empty() ? "(no id)" : ch.sensor_id;
        if (ch.sensitivity_mv_per_g > 0) s += fmt::format(", {:g} mV/g", ch.sensitivity_mv_per_g);
        if (ch.full_scale > 0) s += fmt::format(", full scale {:g} {}", ch.full_scale, ch.unit);
        sensors.insert(s);
      }
    }
    auto joined = [](const std::set<std::string>& s) {
      std::vector<std::string> v;
      for (const auto& x : s) v.push_back(esc(x));
      return v.empty() ? std::string("–") : fmt::format("{}", fmt::join(v, "; "));
    };
    std::string o = fmt::format(
        "<header><h1>{}</h1><p class=\"meta\">generated {} by damprig {} "
        "({}), charts by uPlot {}</p></header>\n",
        esc(rep_.options.title), esc(rep_.generated_utc), kVersion, kGitHash,
        detail::uplot_version());
    o += "<section id=\"overview\"><h2>Overview</h2><table class=\"kv\"><tbody>";
    o += fmt::format("<tr><th>rig</th><td>{}</td></tr>", joined(rigs));
    o += fmt::format("<tr><th>sensor</th><td>{}</td></tr>", joined(sensors));
    o += fmt::format("<tr><th>recorded with</th><td>{}</td></tr>", joined(versions));
    o += fmt::format("<tr><th>report software</th><td>damprig {} ({})</td></tr>", kVersion,
                     kGitHash);
    o += fmt::format("<tr><th>recordings / conditions</th><td>{} / {}</td></tr>", rec.size(),
                     rep_.analysis.conditions.size());
    o += "</tbody></table>\n";

    // Operating points, one row per condition.
    if (!rep_.analysis.conditions.empty()) {
      o += "<h3>Operating points</h3><table class=\"data\"><thead><tr><th>condition</th>"
           "<th>rpm</th><th>load (N m)</th><th>GMF (Hz)</th><th>damper</th><th>material</th>"
           "<th>bead (mm)</th><th>fill (%)</th><th>holes</th><th>trials</th><th>compared with</th>"
           "</tr></thead><tbody>";
      for (const auto& c : rep_.analysis.conditions) {
        const auto& r = rec[c.recordings.front()];
        const auto& d = r.meta.damper;
        o += fmt::format(
            "<tr><td>{}{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
            "<td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(c.id), c.is_baseline ? " <span class=\"tag\">baseline</span>" : "",
            condition_rpm(c), show(r.meta.operating_point.load_n_m), show(r.gmf_hz), esc(d.kind),
            text_or_dash(d.material), show(1e3 * d.bead_diameter_m), show(100 * d.fill_ratio),
            d.holes, c.recordings.size(), text_or_dash(c.baseline_id));
      }
      o += "</tbody></table>\n";
    }

    const auto& p = rep_.profile;
    o += fmt::format(
        "<h3>Analysis profile <code>{}</code></h3><p>{} <span class=\"muted\">({})"
        "</span></p>",
        esc(p.name), esc(p.description), esc(p.source));
    o += profile_parameters(p);
    if (!rec.empty() && !rec[0].filters.empty()) {
      o += fmt::format("<h4>Designed filters at {:g} Hz</h4><ul>", rec[0].sample_rate_hz);
      for (const auto& f : rec[0].filters) {
        std::vector<std::string> corners;
        for (const auto& c : f.design_corners_hz)
          corners.push_back(fmt::format("{:.6g}", fmt::join(c, "/")));
        o +=
            fmt::format("<li>{} — {} second-order sections, {}; per-pass design corners {} Hz</li>",
                        esc(f.description), f.sos.n_sections(),
                        f.zero_phase ? "zero phase (forward-backward)" : "causal",
                        esc(fmt::format("{}", fmt::join(corners, ", "))));
      }
      o += "</ul>";
    }
    o += "<h4>Conventions</h4><ul class=\"conventions\">"
         "<li><b>Zero-phase filters</b> run forward and backward, which squares |H|: with "
         "<code>corner_definition = \"per_pass\"</code> the gain at each nominal corner is −6 dB "
         "(−3 dB per pass); <code>zero_phase_minus3db</code> moves the per-pass corners so the "
         "zero-phase gain is −3 dB there. The whole record is filtered before the segment is "
         "cut.</li>"
         "<li><b>Amplitude spectrum</b>: one-sided peak format A = 2|X|/Σw (1× at DC and "
         "Nyquist); a bin-centred sine of amplitude a reads a; RMS format is A/√2.</li>"
         "<li><b>PSD</b>: Welch, one-sided density 2|X|²/(f<sub>s</sub> Σw²) in (unit)²/Hz; "
         "Σ S df equals the mean square (Parseval).</li>"
         "<li><b>Radial</b> values combine the horizontal and vertical axes in quadrature, "
         "√(h² + v²).</li>"
         "<li><b>Velocity RMS</b>: √(df Σ S/(2πf)²) over the profile band, edges included.</li>"
         "<li><b>Trimmed mean</b>: per metric, the largest and the smallest trial are dropped "
         "(n ≥ 3) and the rest averaged; SEM = s/√k of the k kept values.</li>"
         "<li><b>Reduction</b> vs baseline R = 100 (1 − T/T<sub>B</sub>) %, with "
         "u<sub>R</sub> = 100 (T/T<sub>B</sub>) √((u<sub>T</sub>/T)² + "
         "(u<sub>B</sub>/T<sub>B</sub>)²)."
         "</li></ul>";
    if (!p.source_text.empty()) {
      o += "<details><summary>Profile file as read</summary><pre class=\"toml\">" +
           esc(p.source_text) + "</pre></details>";
    }
    return o + "</section>\n";
  }

  // A condition's rpm is its set point. Without one (a record with a tacho but no rpm in its
  // metadata) the cell says so and gives the speed the recordings measured, which groups and
  // baselines never use.
  std::string condition_rpm(const ConditionResult& c) const {
    if (std::isfinite(c.rpm)) return show(c.rpm);
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    std::string source;
    for (std::size_t i : c.recordings) {
      const auto& sp = rep_.analysis.recordings[i].speed;
      if (sp.source != "tacho" && sp.source != "signal") continue;
      lo = std::min(lo, sp.rpm);
      hi = std::max(hi, sp.rpm);
      source = sp.source == "tacho" ? "the tacho" : "the mesh lines";
    }
    if (!std::isfinite(lo)) return "– (no set point)";
    return esc(lo == hi ? fmt::format("– (no set point; {:.6g} measured by {})", lo, source)
                        : fmt::format("– (no set point; {:.6g}–{:.6g} measured by {})", lo, hi,
                                      source));
  }

  // Where the mesh orders were read: the speed, its uncertainty and its source, and the order
  // tracking's speed range. Marked when the speed is more than a bin off the nominal one.
  static std::string speed_cell(const RecordingResult& r) {
    const auto& sp = r.speed;
    std::string text;
    if (sp.source == "none") {
      text = "– (unknown: no orders)";
    } else if (sp.source == "nominal") {
      text = fmt::format("{} (nominal: no tacho, no clear mesh line)", show(sp.rpm));
    } else {
      text = fmt::format("{:.6g} ± {:.2g} ({}{}, {:+.2f} bins from nominal)", sp.rpm,
                         sp.rpm_sigma, sp.source == "signal" ? "mesh lines" : sp.source,
                         sp.source == "signal" ? fmt::format(", {} lines", sp.lines) : "",
                         sp.offset_bins);
    }
    if (r.orders) {
      text += fmt::format("; tracked from {} {:.6g}–{:.6g}",
                          r.orders->source == "tacho" ? "the tacho" : "the mesh lines",
                          r.orders->rpm_min, r.orders->rpm_max);
    }
    const bool off = std::isfinite(sp.offset_bins) && std::abs(sp.offset_bins) > 1.0;
    return fmt::format("<td class=\"{}\" data-field=\"speed\"{}>{}</td>", off ? "bad" : "",
                       off ? " title=\"more than one bin from the nominal speed\"" : "",
                       esc(text));
  }

  std::string recordings() const {
    const auto& rec = rep_.analysis.recordings;
    if (rec.empty()) return {};
    std::string o =
        "<section id=\"recordings\"><h2>Recordings</h2><table class=\"data\" "
        "id=\"recording-table\">"
        "<thead><tr><th>file</th><th>condition</th><th>trial</th><th>rpm (nominal)</th>"
        "<th>orders read at (rpm)</th><th>length (s)</th>"
        "<th>rate (Hz)</th><th>segment (s)</th><th>GMF (Hz)</th><th>radial RMS</th>"
        "<th>radial velocity (mm/s)</th><th>data quality</th></tr></thead><tbody>";
    for (std::size_t i = 0; i < rec.size(); ++i) {
      const auto& r = rec[i];
      const auto f = detail::quality_findings(r);
      const std::string attrs = fmt::format("data-file=\"{}\"", esc(r.label));
      o += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td>{}<td>{}</td><td>{:g}</td>"
          "<td>{:g} – {:g}</td><td>{}</td>{}{}<td class=\"{}\">{}</td></tr>",
          esc(detail::display_name(r.label)), esc(condition_key(r.meta)), r.meta.trial,
          show(r.meta.operating_point.rpm), speed_cell(r), show(rep_.plots[i].duration_s),
          r.sample_rate_hz,
          r.segment_start_s, r.segment_end_s, show(r.gmf_hz),
          num_cell(r.radial_rms, attrs + " data-field=\"radial_rms\""),
          num_cell(r.radial_velocity_mm_s, attrs + " data-field=\"radial_velocity_mm_s\""),
          f.empty() ? "ok" : "bad",
          f.empty() ? "clean" : esc(fmt::format("{}", fmt::join(f, "; "))));
    }
    return o + "</tbody></table></section>\n";
  }

  std::string trends() const {
    const auto& t = doc_["trends"];
    const auto& conds = rep_.analysis.conditions;
    const auto& rec = rep_.analysis.recordings;
    bool materials = false;
    for (const auto& c : conds)
      materials |= !rec[c.recordings.front()].meta.damper.material.empty();
    if (t["plots"].empty() && !materials) return {};
    std::string o = "<section id=\"trends\"><h2>Trends across conditions</h2>";
    for (const auto& id : t["plots"]) o += figure(id.get<std::string>());
    if (materials) {
      o += "<h3>By bead material</h3><table class=\"data\"><thead><tr><th>material</th>"
           "<th>condition</th><th>rpm</th><th>radial RMS</th><th>reduction (%)</th><th>± u (%)</th>"
           "</tr></thead><tbody>";
      for (const auto& c : conds) {
        const auto& d = rec[c.recordings.front()].meta.damper;
        if (d.material.empty()) continue;
        const MetricSummary* m = nullptr;
        for (const auto& x : c.metrics)
          if (x.name == "radial_rms") m = &x;
        if (!m) continue;
        o += fmt::format(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td>"
            "<td class=\"num\">{}</td><td class=\"num\">{}</td></tr>",
            esc(d.material), esc(c.id), show(c.rpm), show(m->stats.trimmed_mean),
            m->has_reduction ? show_percent(m->reduction.percent) : "–",
            m->has_reduction ? show_percent(m->reduction.uncertainty_percent) : "–");
      }
      o += "</tbody></table>";
    }
    return o + "</section>\n";
  }

  std::string metric_table(const ConditionResult& c, bool main) const {
    const auto& rec = rep_.analysis.recordings;
    const auto& first = rec[c.recordings.front()];
    std::string o = fmt::format(
        "<table class=\"data metrics\" data-cond=\"{}\"><thead><tr>"
        "<th>metric</th><th>unit</th>",
        esc(c.id));
    for (std::size_t i : c.recordings) {
      o += fmt::format("<th title=\"{}\">trial {}</th>", esc(rec[i].label), rec[i].meta.trial);
    }
    o += "<th>trimmed mean</th><th>SEM</th><th>std</th><th>reduction (%)</th><th>± u (%)</th>"
         "</tr></thead><tbody>";
    for (const auto& m : c.metrics) {
      const auto lab = detail::metric_label(m.name, first);
      if (lab.main != main) continue;
      const std::string base =
          fmt::format("data-cond=\"{}\" data-metric=\"{}\"", esc(c.id), esc(m.name));
      o += fmt::format("<tr><th title=\"{}\">{}</th><td>{}</td>", esc(m.name), esc(lab.label),
                       esc(lab.unit));
      std::vector<double> v;
      for (std::size_t i : c.recordings) v.push_back(detail::metric_value(rec[i], m.name));
      const auto drop = trimmed_indices(v);
      for (std::size_t k = 0; k < v.size(); ++k) {
        const bool dropped = std::find(drop.begin(), drop.end(), k) != drop.end();
        o += num_cell(v[k],
                      base + fmt::format(" data-field=\"trial\" data-file=\"{}\"{}",
                                         esc(rec[c.recordings[k]].label),
                                         dropped ? " title=\"dropped by the trimmed mean\"" : ""),
                      dropped ? "num dropped" : "num");
      }
      o += num_cell(m.stats.trimmed_mean, base + " data-field=\"trimmed_mean\"", "num strong");
      o += num_cell(m.stats.trimmed_sem, base + " data-field=\"trimmed_sem\"");
      o += num_cell(m.stats.std, base + " data-field=\"std\"");
      if (m.has_reduction) {
        o += num_cell(m.reduction.percent, base + " data-field=\"reduction_percent\"", "num strong",
                      show_percent);
        o += num_cell(m.reduction.uncertainty_percent,
                      base + " data-field=\"reduction_uncertainty_percent\"", "num", show_percent);
      } else {
        o += "<td class=\"num\">–</td><td class=\"num\">–</td>";
      }
      o += "</tr>";
    }
    return o + "</tbody></table>";
  }

  std::string condition(std::size_t ci) const {
    const auto& c = rep_.analysis.conditions[ci];
    const auto& jc = doc_["conditions"][ci];
    std::string o =
        fmt::format("<section id=\"cond-{}\" class=\"condition\"><h2>Condition {}{}</h2>", ci,
                    esc(c.id), c.is_baseline ? " <span class=\"tag\">baseline</span>" : "");
    o += fmt::format(
        "<p>{} trial(s) at {} rpm, damper {}{}.</p>", c.recordings.size(), show(c.rpm),
        esc(detail::damper_label(rep_.analysis.recordings[c.recordings.front()].meta)),
        c.baseline_id.empty() ? std::string() : ", reduction against " + esc(c.baseline_id));
    o += metric_table(c, true);
    if (rep_.profile.gmf_speed_source != "nominal") {
      // The table and the amplitude chart read the same line in two ways; say how they differ.
      const double worst = 1.0 / analysis::window_kernel(rep_.profile.spectrum_window, 0.5);
      o += fmt::format(
          "<p class=\"muted\">GMF peak amplitudes are read at the speed found for each trial and "
          "divided by the {} window's kernel at the line's offset from its bin (the scalloping "
          "correction), so they can exceed the nearest bin drawn in the amplitude chart by up "
          "to {:.2f} dB ({:.0f} %); the radial value is sqrt(h² + v²).</p>",
          analysis::to_string(rep_.profile.spectrum_window), 20 * std::log10(worst),
          100 * (worst - 1));
    }
    o += "<details><summary>Peak, crest factor, kurtosis, GMF band RMS</summary>" +
         metric_table(c, false) + "</details>";
    for (const auto& id : jc["plots"]) o += figure(id.get<std::string>());
    return o + "</section>\n";
  }

  std::string calibration() const {
    if (!rep_.calibration) return {};
    const auto& cal = *rep_.calibration;
    std::string o = fmt::format(
        "<section id=\"calibration\"><h2>Calibration</h2><p>from {}"
        "{}; intervals hold {:g} % probability.</p>",
        esc(cal.source), cal.model_level.empty() ? "" : ", model level " + esc(cal.model_level),
        100 * cal.ci_level);
    if (!cal.complete) {
      o += "<ul class=\"warnings\" role=\"alert\"><li>the calibration did not complete: "
           "estimates and intervals are provisional</li></ul>";
    }
    if (cal.levels.size() > 1) {
      o += "<p>Two levels (multi-fidelity):";
      for (std::size_t i = 0; i < cal.levels.size(); ++i) {
        const auto& l = cal.levels[i];
        o += fmt::format("{} {} runs at {} ({:.0f} s of model time)", i ? ";" : "", l.runs,
                         esc(l.level), l.run_time_s);
      }
      o += ".</p>";
    }
    if (!cal.model_form.empty()) {
      o += fmt::format("<p class=\"{}\" id=\"calibration-model-form\">{}</p>",
                       cal.model_form_discrepancy ? "bad" : "muted", esc(cal.model_form));
    }
    if (!cal.verification.empty()) {
      o += fmt::format("<p class=\"{}\" id=\"calibration-verification\">{}</p>",
                       cal.verification_failed ? "bad" : "muted", esc(cal.verification));
    }
    o += "<table class=\"data\" id=\"calibration-parameters\"><thead><tr><th>parameter</th>"
         "<th>unit</th><th>estimate</th><th>interval low</th><th>interval high</th>"
         "<th>identifiable</th></tr></thead><tbody>";
    for (const auto& p : cal.parameters) {
      const std::string a = fmt::format("data-param=\"{}\"", esc(p.name));
      o += fmt::format("<tr><th>{}</th><td>{}</td>{}{}{}<td class=\"{}\">{}</td></tr>", esc(p.name),
                       text_or_dash(p.unit), num_cell(p.estimate, a + " data-field=\"estimate\""),
                       num_cell(p.ci_low, a + " data-field=\"ci_low\""),
                       num_cell(p.ci_high, a + " data-field=\"ci_high\""),
                       p.identifiable ? "ok" : "bad",
                       p.identifiable ? "yes" : why_not(p, cal.model_form_discrepancy));
    }
    o += "</tbody></table>";
    bool any_verdict = false;
    for (const auto& p : cal.parameters) any_verdict = any_verdict || !p.verdict.empty();
    if (any_verdict) {
      o += "<ul class=\"verdicts\">";
      for (const auto& p : cal.parameters) {
        if (p.verdict.empty()) continue;
        o += fmt::format("<li><b>{}</b>: {}{}</li>", esc(p.name), esc(p.verdict),
                         p.regimes.empty() ? "" : "; " + esc(p.regimes));
      }
      o += "</ul>";
    }
    if (!cal.carried_features.empty()) {
      o += "<p>Features that carried the fit (Fisher information at the estimate): ";
      for (std::size_t i = 0; i < cal.carried_features.size(); ++i)
        o += (i ? ", " : "") + esc(cal.carried_features[i]);
      o += ".</p>";
    }
    if (!cal.correlation.empty()) {
      const std::size_t k = cal.correlation_names.size();
      o += "<h3>Posterior correlation</h3><table class=\"data\"><thead><tr><th></th>";
      for (const auto& n : cal.correlation_names) o += "<th>" + esc(n) + "</th>";
      o += "</tr></thead><tbody>";
      for (std::size_t i = 0; i < k; ++i) {
        o += "<tr><th>" + esc(cal.correlation_names[i]) + "</th>";
        for (std::size_t j = 0; j < k; ++j)
          o += fmt::format("<td class=\"num\">{:.3f}</td>", cal.correlation[i * k + j]);
        o += "</tr>";
      }
      o += "</tbody></table>";
    }
    for (const auto& id : doc_["calibration"]["plots"]) o += figure(id.get<std::string>());
    if (!cal.features.empty()) {
      o += "<h3>Features</h3><table class=\"data\"><thead><tr><th>condition</th><th>feature</th>"
           "<th>unit</th><th>measured</th><th>sd</th><th>simulated</th><th>sim/meas</th>"
           "</tr></thead><tbody>";
      for (const auto& f : cal.features) {
        o += fmt::format(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"num\">{}</td>"
            "<td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td>"
            "</tr>",
            esc(f.condition), esc(f.name), text_or_dash(f.unit), show(f.measured),
            show(f.measured_sd), show(f.simulated), show(f.simulated / f.measured));
      }
      o += "</tbody></table>";
    }
    return o + "</section>\n";
  }

  // Recordings chosen with --overlay, drawn over each other.
  std::string overlays() const {
    if (doc_["overlays"].empty()) return {};
    std::string o = "<section id=\"overlays\"><h2>Overlays</h2>";
    for (const auto& ov : doc_["overlays"]) {
      const auto ch = ov["channel"].get<std::string>();
      o += fmt::format("<h3>{}</h3><p class=\"muted\">{}</p>", esc(ov["title"].get<std::string>()),
                       ch.empty() ? "every channel" : "channel " + esc(ch));
      for (const auto& id : ov["plots"]) o += figure(id.get<std::string>());
    }
    return o + "</section>\n";
  }

  // A table read from a file (speed against error, validation), its notes and its chart.
  std::string table_section(const std::optional<SpeedErrorTable>& table, const char* section_id,
                            const char* doc_key, const char* default_title) const {
    if (!table) return {};
    const auto& t = *table;
    std::string o = fmt::format(
        "<section id=\"{}\"><h2>{}</h2><p class=\"muted\">"
        "from {}</p><table class=\"data\"><thead><tr>",
        section_id, esc(t.title.empty() ? default_title : t.title), esc(t.source));
    for (const auto& c : t.columns) {
      o += "<th>" + esc(c.label) + (c.unit.empty() ? "" : " (" + esc(c.unit) + ")") + "</th>";
    }
    o += "</tr></thead><tbody>";
    for (const auto& row : t.rows) {
      o += "<tr>";
      for (const auto& cell : row) {
        o += cell.is_number ? fmt::format("<td class=\"num\">{}</td>", esc(cell.text))
                            : "<td>" + esc(cell.text) + "</td>";
      }
      o += "</tr>";
    }
    o += "</tbody></table>";
    for (const auto& n : t.notes) o += "<p class=\"muted\">" + esc(n) + "</p>";
    for (const auto& id : doc_[doc_key]["plots"]) o += figure(id.get<std::string>());
    return o + "</section>\n";
  }

  const Report& rep_;
  json doc_;
  std::map<std::string, const json*> plots_;
};

}  // namespace

std::string render_report_html(const Report& report) { return Page(report).render(); }

}  // namespace damprig::report
