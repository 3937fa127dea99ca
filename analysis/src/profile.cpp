#include "damprig/analysis/profile.hpp"

#include <cmath>
#include <fstream>
#include <iterator>

#include <fmt/format.h>

#include "damprig/common/errors.hpp"

namespace damprig::analysis {

namespace detail {
extern const char* const kChung2023Text;  // generated from configs/analysis/chung2023.toml
}

namespace {

FilterStage read_stage(ConfigReader& r) {
  FilterStage s;
  const std::string type = r.choice("type", {"lowpass", "highpass", "bandpass", "bandstop"});
  s.band = filter_band_from_string(type);
  s.order = static_cast<int>(r.integer("order", Range::closed(1, 20)));
  const bool two = s.band == FilterBand::kBandPass || s.band == FilterBand::kBandStop;
  if (two) {
    s.corners_hz = r.numbers("corners_hz", Range::positive());
    if (s.corners_hz.size() != 2 || !(s.corners_hz[0] < s.corners_hz[1])) {
      r.fail("corners_hz", "must be two increasing frequencies [low, high] in Hz");
    }
  } else {
    s.corners_hz = {r.number("corner_hz", Range::positive())};
  }
  s.zero_phase = r.boolean_or("zero_phase", true);
  s.corner_definition =
      r.choice_or("corner_definition", {"per_pass", "zero_phase_minus3db"}, "per_pass");
  if (!s.zero_phase && s.corner_definition != "per_pass") {
    r.fail("corner_definition", "zero_phase_minus3db needs zero_phase = true");
  }
  r.finish();
  return s;
}

}  // namespace

AnalysisProfile load_profile(const ConfigDocument& doc) {
  AnalysisProfile p;
  ConfigReader root = ConfigReader::root(doc, "");
  p.name = root.string("name");
  p.description = root.string_or("description", "");

  if (auto r = root.optional_table("record")) {
    p.sample_rate_hz = r->number_or("sample_rate_hz", 0.0, Range::non_negative());
    p.f_max_hz = r->number_or("f_max_hz", 0.0, Range::non_negative());
    p.record_duration_s = r->number_or("duration_s", 0.0, Range::non_negative());
    r->finish();
  }
  {
    ConfigReader r = root.table("segment");
    p.segment.mode = r.choice("mode", {"middle", "range"});
    if (p.segment.mode == "middle") {
      p.segment.duration_s = r.number("duration_s", Range::positive());
    } else {
      p.segment.start_s = r.number("start_s", Range::non_negative());
      p.segment.end_s = r.number("end_s", Range::positive());
      if (!(p.segment.end_s > p.segment.start_s)) r.fail("end_s", "must be > start_s");
    }
    p.segment_detrend =
        detrend_from_string(r.choice_or("detrend", {"none", "mean", "linear"}, "none"));
    p.segment.short_record = r.choice_or("short_record", {"note", "refuse"}, "note");
    r.finish();
  }
  if (auto r = root.optional_table("filter")) {
    p.cascade = r->boolean_or("cascade", true);
    for (auto& s : r->tables("stages")) p.filters.push_back(read_stage(s));
    if (p.cascade) {
      for (const auto& s : p.filters) {
        if (s.zero_phase != p.filters.front().zero_phase) {
          r->fail("cascade", "stages of one cascade must all be zero_phase or all causal");
        }
      }
    }
    r->finish();
  }
  if (auto r = root.optional_table("spectrum")) {
    p.spectrum_window = window_kind_from_string(r->string_or("window", "hann"));
    p.spectrum_periodic = r->boolean_or("periodic", true);
    p.spectrum_length = r->choice_or("length", {"segment", "fast"}, "segment");
    r->finish();
  }
  if (auto r = root.optional_table("welch")) {
    p.welch.nperseg =
        static_cast<std::size_t>(r->integer_or("nperseg", 8192, Range::closed(2, 1 << 26)));
    p.welch.noverlap = static_cast<std::size_t>(
        r->integer_or("noverlap", static_cast<std::int64_t>(p.welch.nperseg / 2),
                      Range::closed(0, static_cast<double>(p.welch.nperseg) - 1)));
    p.welch.window = window_kind_from_string(r->string_or("window", "hann"));
    p.welch.periodic = r->boolean_or("periodic", true);
    p.welch.detrend =
        detrend_from_string(r->choice_or("detrend", {"none", "constant", "linear"}, "none"));
    p.welch.scaling =
        psd_scaling_from_string(r->choice_or("scaling", {"density", "spectrum"}, "density"));
    p.welch.average =
        averaging_from_string(r->choice_or("average", {"mean", "median", "peak_hold"}, "mean"));
    r->finish();
  }
  if (auto r = root.optional_table("gmf")) {
    p.gmf_harmonics = static_cast<int>(r->integer_or("harmonics", 4, Range::closed(0, 100)));
    p.gmf_band_bins = static_cast<int>(r->integer_or("band_bins", 2, Range::closed(0, 1000)));
    p.gmf_sidebands = static_cast<int>(r->integer_or("sidebands", 1, Range::closed(0, 50)));
    p.sideband_shaft = r->choice_or("sideband_shaft", {"input", "output"}, "input");
    p.gmf_speed_source = r->choice_or("speed_source", {"signal", "nominal"}, "signal");
    p.gmf_speed_search = r->number_or("speed_search", 0.01, Range::closed(1e-6, 0.2));
    p.gmf_min_snr_db = r->number_or("min_snr_db", 10.0, Range::closed(0.0, 100.0));
    r->finish();
  }
  if (auto r = root.optional_table("orders")) {
    p.orders_speed_track = r->choice_or("speed_track", {"tacho", "mesh_lines"}, "tacho");
    p.orders_window_s = r->number_or("window_s", 1.0, Range::closed(0.05, 60.0));
    p.orders_first_search = r->number_or("first_search", 0.3, Range::closed(0.001, 0.9));
    r->finish();
  }
  if (auto r = root.optional_table("envelope")) {
    p.envelope_enabled = r->boolean_or("enabled", true);
    p.envelope_band_lo_hz = r->number_or("band_lo_hz", 500.0, Range::positive());
    p.envelope_band_hi_hz = r->number_or("band_hi_hz", 0.0, Range::non_negative());
    if (p.envelope_band_hi_hz > 0 && !(p.envelope_band_hi_hz > p.envelope_band_lo_hz))
      r->fail("band_hi_hz", "must be > band_lo_hz (or 0 for the analysis band's f_max)");
    p.envelope_resolution_hz = r->number_or("resolution_hz", 0.25, Range::closed(1e-3, 100.0));
    p.envelope_overlap = r->number_or("overlap", 0.5, Range::closed(0.0, 0.95));
    p.envelope_f_max_hz = r->number_or("f_max_hz", 500.0, Range::positive());
    p.envelope_shaft_orders =
        static_cast<int>(r->integer_or("shaft_orders", 3, Range::closed(0, 50)));
    r->finish();
  }
  if (auto r = root.optional_table("velocity")) {
    p.velocity_f_lo_hz = r->number_or("f_lo_hz", 10.0, Range::positive());
    p.velocity_f_hi_hz = r->number_or("f_hi_hz", 1000.0, Range::positive());
    if (!(p.velocity_f_hi_hz > p.velocity_f_lo_hz)) r->fail("f_hi_hz", "must be > f_lo_hz");
    r->finish();
  }
  if (auto r = root.optional_table("bands")) {
    p.third_octave = r->boolean_or("third_octave", true);
    p.bands_f_lo_hz = r->number_or("f_lo_hz", 10.0, Range::positive());
    p.bands_f_hi_hz = r->number_or("f_hi_hz", 2000.0, Range::positive());
    if (!(p.bands_f_hi_hz > p.bands_f_lo_hz)) r->fail("f_hi_hz", "must be > f_lo_hz");
    p.band_reference = r->number_or("reference_m_per_s2", 1e-6, Range::positive());
    r->finish();
  }
  if (auto r = root.optional_table("trials")) {
    p.expected_trials = static_cast<int>(r->integer_or("expected", 5, Range::closed(1, 1000)));
    p.baseline_damper = r->choice_or(
        "baseline_damper", {"none", "equivalent_mass", "bolted_mass", "particles", "slug"}, "equivalent_mass");
    r->finish();
  }
  if (auto r = root.optional_table("quality")) {
    p.quality_policy = r->choice_or("policy", {"refuse", "valid_parts"}, "refuse");
    p.quality.clip_fraction = r->number_or("clip_fraction", 0.999, Range::open_closed(0, 1));
    p.quality.clip_min_run =
        static_cast<std::size_t>(r->integer_or("clip_min_run", 3, Range::closed(1, 1e9)));
    p.settle_decay = r->number_or("settle_decay", 1e-6, Range{0.0, 1.0, true, true});
    r->finish();
  }
  root.finish();
  p.source = doc.source;
  return p;
}

AnalysisProfile load_profile_file(const std::filesystem::path& path) {
  ConfigDocument doc = load_config_file(path);
  AnalysisProfile p = load_profile(doc);
  std::ifstream in(path, std::ios::binary);
  p.source_text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return p;
}

std::string_view builtin_chung2023_text() noexcept { return detail::kChung2023Text; }

AnalysisProfile chung2023_profile() {
  AnalysisProfile p = load_profile(parse_config(builtin_chung2023_text(), "builtin:chung2023"));
  p.source_text = std::string(builtin_chung2023_text());
  return p;
}

std::vector<DesignedFilter> design_filters(const AnalysisProfile& profile, double fs) {
  std::vector<DesignedFilter> out;
  auto describe = [](const FilterStage& s) {
    std::string c = s.corners_hz.size() == 1
                        ? fmt::format("{:g} Hz", s.corners_hz[0])
                        : fmt::format("{:g}-{:g} Hz", s.corners_hz[0], s.corners_hz[1]);
    return fmt::format("{} order {} at {} ({}{})", to_string(s.band), s.order, c,
                       s.zero_phase ? "zero-phase, " : "causal, ",
                       !s.zero_phase ? "-3 dB at the corner"
                       : s.corner_definition == "per_pass"
                           ? "-6 dB at the corner"
                           : "-3 dB at the corner after both passes");
  };
  for (const auto& s : profile.filters) {
    std::vector<double> corners =
        s.corner_definition == "zero_phase_minus3db"
            ? zero_phase_minus3db_corners(s.order, s.band, s.corners_hz, fs)
            : s.corners_hz;
    SosCoefficients sos = design_butterworth(s.order, s.band, corners, fs);
    if (profile.cascade && !out.empty()) {
      auto& d = out.back();
      d.sos.sections.insert(d.sos.sections.end(), sos.sections.begin(), sos.sections.end());
      d.description += " + " + describe(s);
      d.stages.push_back(s);
      d.design_corners_hz.push_back(corners);
    } else {
      out.push_back({describe(s), std::move(sos), s.zero_phase, {s}, {corners}});
    }
  }
  return out;
}

}  // namespace damprig::analysis
