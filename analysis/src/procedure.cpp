#include "damprig/analysis/procedure.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <optional>
#include <thread>

#include <fmt/format.h>

#include "damprig/analysis/order_tracking.hpp"
#include "damprig/analysis/real_fft.hpp"
#include "damprig/analysis/sos_filter.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/thread_pool.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/numbers.hpp"

namespace damprig::analysis {
namespace {

// Intervals of `bad` (already widened) that overlap [b, e), as offsets into that segment.
std::vector<BadInterval> clip_to_segment(const std::vector<BadInterval>& bad, std::size_t b,
                                         std::size_t e) {
  std::vector<BadInterval> out;
  for (const auto& x : bad) {
    if (x.end <= b || x.begin >= e) continue;
    out.push_back({std::max(x.begin, b) - b, std::min(x.end, e) - b, x.cause});
  }
  return out;
}

std::string describe_bad(const ChannelQuality& q, double fs) {
  std::vector<std::string> parts;
  if (q.n_nan) parts.push_back(fmt::format("{} NaN", q.n_nan));
  if (q.n_inf) parts.push_back(fmt::format("{} Inf", q.n_inf));
  if (q.n_clipped)
    parts.push_back(fmt::format("{} clipped in {} run(s)", q.n_clipped, q.n_clipped_runs));
  if (q.n_gap) parts.push_back(fmt::format("{} in recorded gaps", q.n_gap));
  std::string first;
  if (!q.bad.empty()) {
    first = fmt::format(", first {} at sample {} (t = {:.6f} s)", to_string(q.bad.front().cause),
                        q.bad.front().begin, static_cast<double>(q.bad.front().begin) / fs);
  }
  return fmt::format("{} bad samples{}", fmt::join(parts, ", "), first);
}

// Longest run of good samples in [0, n) given sorted, merged bad intervals.
std::pair<std::size_t, std::size_t> longest_good_run(const std::vector<BadInterval>& bad,
                                                     std::size_t n) {
  std::size_t best_b = 0, best_len = 0, cur = 0;
  for (const auto& x : bad) {
    if (x.begin > cur && x.begin - cur > best_len) {
      best_b = cur;
      best_len = x.begin - cur;
    }
    cur = std::max(cur, x.end);
  }
  if (n > cur && n - cur > best_len) {
    best_b = cur;
    best_len = n - cur;
  }
  return {best_b, best_len};
}

std::vector<double> gather_unmasked(std::span<const double> s,
                                    const std::vector<std::uint8_t>& mk) {
  std::vector<double> v;
  v.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (!mk[i]) v.push_back(s[i]);
  }
  return v;
}

// Runs f(begin, end) on `threads` contiguous groups of [0, n) (the calling thread takes the
// first); the first exception thrown by any group is rethrown after all have finished.
// f(begin, end) over `threads` contiguous groups of [0, n), on the shared pool (a region
// started inside another region, e.g. a calibration's model run, runs its groups inline); the
// first exception (in group order) is rethrown after all have finished.
template <class F>
void parallel_groups(int threads, std::size_t n, F&& f) {
  const auto t = static_cast<std::size_t>(std::max(1, threads));
  if (t <= 1 || n <= 1) {
    f(std::size_t{0}, n);
    return;
  }
  std::vector<std::exception_ptr> errors(t);
  ThreadPool::shared().run(t, t, [&](std::size_t, std::size_t g) {
    try {
      f(g * n / t, (g + 1) * n / t);
    } catch (...) {
      errors[g] = std::current_exception();
    }
  });
  for (auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

// f(worker, channel) for every channel, channels handed out one at a time to at most
// `threads` workers of the shared pool; the first exception (in channel order) is rethrown
// after all have finished.
template <class F>
void parallel_channels(int threads, std::size_t n, F&& f) {
  std::vector<std::exception_ptr> errors(n);
  ThreadPool::shared().run(n, static_cast<std::size_t>(std::max(1, threads)),
                           [&](std::size_t worker, std::size_t c) {
                             try {
                               f(static_cast<int>(worker), c);
                             } catch (...) {
                               errors[c] = std::current_exception();
                             }
                           });
  for (auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace

std::vector<std::pair<std::string, double>> RecordingResult::scalar_metrics() const {
  std::vector<std::pair<std::string, double>> m;
  m.emplace_back("radial_rms", radial_rms);
  m.emplace_back("radial_velocity_mm_s", radial_velocity_mm_s);
  for (const auto& c : channels) m.emplace_back("rms." + channel_key(c), c.filtered.rms);
  for (const auto& c : channels)
    m.emplace_back("velocity_rms_mm_s." + channel_key(c), c.velocity_rms_mm_s);
  for (const auto& c : channels) m.emplace_back("peak." + channel_key(c), c.filtered.peak);
  for (const auto& c : channels) m.emplace_back("crest." + channel_key(c), c.filtered.crest);
  for (const auto& c : channels) m.emplace_back("kurtosis." + channel_key(c), c.filtered.kurtosis);
  for (const auto& l : radial_gmf) {
    if (l.sideband != 0) continue;
    m.emplace_back(fmt::format("gmf.h{}.amplitude.radial", l.order), l.amplitude);
    m.emplace_back(fmt::format("gmf.h{}.band_rms.radial", l.order), l.band_rms);
    // The sidebands of one harmonic in one number (root sum of squares of their band RMS):
    // modulation by the shaft, which bead impacts and a slipping bed change, with less
    // trial scatter than any single sideband line.
    double sb_ms = 0.0;
    int n_sb = 0;
    for (const auto& s : radial_gmf) {
      if (s.order != l.order || s.sideband == 0) continue;
      sb_ms += s.band_rms * s.band_rms;  // NaN (outside the band) makes the sum NaN
      ++n_sb;
    }
    if (n_sb > 0)
      m.emplace_back(fmt::format("gmf.h{}.sidebands.band_rms.radial", l.order), std::sqrt(sb_ms));
  }
  for (const auto& b : radial_bands) {
    if (b.resolved) m.emplace_back(fmt::format("third_octave.{}hz.radial", nominal_label(b)), b.rms);
  }
  return m;
}

struct ProfileRunner::Cache {
  double fs = 0.0;
  std::vector<DesignedFilter> filters;
  WelchSpec welch_spec;                                 // the profile's, scaled to fs
  std::vector<std::unique_ptr<WelchEstimator>> welch;   // one per worker thread
  std::vector<std::unique_ptr<SegmentSpectrum>> whole;  // one per worker thread
  EnvelopeSpec envelope_spec;                              // the profile's, at fs
  std::vector<std::unique_ptr<EnvelopeEstimator>> envelope;  // one per worker thread
};

ProfileRunner::ProfileRunner(AnalysisProfile profile, AnalyzeOptions options)
    : profile_(std::move(profile)), options_(options), cache_(std::make_unique<Cache>()) {}

ProfileRunner::~ProfileRunner() = default;

RecordingResult analyze_recording(const AnalysisProfile& profile, Recording rec, std::string label,
                                  const AnalyzeOptions& options) {
  ProfileRunner runner(profile, options);
  return runner.run(std::move(rec), std::move(label));
}

RecordingResult ProfileRunner::run(Recording rec, std::string label) {
  const AnalysisProfile& profile = profile_;
  const AnalyzeOptions& options = options_;
  Cache& cache = *cache_;
  RecordingResult r;
  r.label = std::move(label);
  SignalBlock& data = rec.data;
  const double fs = data.sample_rate_hz();
  const std::size_t n = data.n_samples();
  r.sample_rate_hz = fs;
  r.n_samples = n;
  // The analysis band is fixed in Hz; the rate only has to carry it (fs >= 2.56 f_max, the
  // analyser convention), and sample counts written for another rate scale with it.
  const double f_max = profile.f_max_hz > 0 ? profile.f_max_hz : fs / 2.56;
  if (fs < 2.56 * f_max * (1.0 - 1e-12)) {
    throw DataError(fmt::format(
        "{}: sample rate {:g} Hz is below 2.56 x the {:g} Hz analysis band of profile '{}' "
        "({:g} Hz); record at >= {:g} Hz or set record.f_max_hz <= {:g}",
        r.label, fs, f_max, profile.name, 2.56 * f_max, 2.56 * f_max, fs / 2.56));
  }
  WelchSpec welch_spec = profile.welch;
  if (profile.sample_rate_hz > 0 && std::fabs(fs - profile.sample_rate_hz) > 1e-9 * fs) {
    const double scale = fs / profile.sample_rate_hz;
    welch_spec.nperseg = std::max<std::size_t>(
        2, static_cast<std::size_t>(std::llround(profile.welch.nperseg * scale)));
    welch_spec.noverlap =
        std::min(welch_spec.nperseg - 1, static_cast<std::size_t>(std::llround(
                                             static_cast<double>(profile.welch.noverlap) * scale)));
    r.notes.push_back(fmt::format(
        "sample rate {:g} Hz: Welch segments of {} samples with {} overlap (the profile's {} / {} "
        "at {:g} Hz), so the PSD keeps its {:.4g} Hz resolution",
        fs, welch_spec.nperseg, welch_spec.noverlap, profile.welch.nperseg, profile.welch.noverlap,
        profile.sample_rate_hz,
        profile.sample_rate_hz / static_cast<double>(profile.welch.nperseg)));
  }
  if (data.n_channels() == 0 || n == 0) {
    throw DataError(fmt::format("{}: the recording holds no samples", r.label));
  }
  // What the reader assumed, converted or was told on the command line stands with the result.
  for (const auto& [key, value] : rec.meta.extra) {
    if (key == "given") r.notes.push_back("metadata given on the command line: " + value);
    if (key.rfind("import.", 0) == 0) r.notes.push_back(fmt::format("import: {}", value));
  }

  // Analysis segment, in samples of the record.
  std::size_t seg_b = 0, seg_e = 0;
  if (profile.segment.mode == "middle") {
    const auto m = static_cast<std::size_t>(std::llround(profile.segment.duration_s * fs));
    if (m > n || m == 0) {
      throw DataError(fmt::format(
          "{}: record of {:g} s ({} samples) is shorter than the {:g} s segment of profile '{}'",
          r.label, static_cast<double>(n) / fs, n, profile.segment.duration_s, profile.name));
    }
    seg_b = (n - m) / 2;
    seg_e = seg_b + m;
  } else {
    seg_b = static_cast<std::size_t>(std::llround(profile.segment.start_s * fs));
    seg_e = static_cast<std::size_t>(std::llround(profile.segment.end_s * fs));
    if (seg_e > n || seg_e <= seg_b) {
      throw DataError(fmt::format("{}: segment [{:g}, {:g}) s lies outside the {:g} s record",
                                  r.label, profile.segment.start_s, profile.segment.end_s,
                                  static_cast<double>(n) / fs));
    }
  }
  const std::size_t m = seg_e - seg_b;
  r.segment_begin = seg_b;
  r.segment_end = seg_e;
  r.segment_start_s = static_cast<double>(seg_b) / fs;
  r.segment_end_s = static_cast<double>(seg_e) / fs;

  if (cache.fs != fs) {
    cache.filters = design_filters(profile, fs);
    cache.welch_spec = welch_spec;
    cache.welch.clear();
    cache.whole.clear();
    cache.envelope.clear();
    cache.fs = fs;
    if (profile.envelope_enabled) {
      EnvelopeSpec& es = cache.envelope_spec;
      es.band_lo_hz = profile.envelope_band_lo_hz;
      es.band_hi_hz = profile.envelope_band_hi_hz > 0 ? profile.envelope_band_hi_hz : f_max;
      es.nperseg = static_cast<std::size_t>(std::llround(fs / profile.envelope_resolution_hz));
      es.noverlap = static_cast<std::size_t>(
          std::llround(profile.envelope_overlap * static_cast<double>(es.nperseg)));
      es.f_max_hz = profile.envelope_f_max_hz;
      if (!(es.band_hi_hz <= f_max * (1 + 1e-12)) || !(es.band_lo_hz < es.band_hi_hz)) {
        throw ConfigError(fmt::format(
            "profile '{}': envelope band [{:g}, {:g}] Hz must lie inside the {:g} Hz analysis "
            "band (envelope.band_lo_hz < band_hi_hz <= f_max)",
            profile.name, es.band_lo_hz, es.band_hi_hz, f_max));
      }
    }
  }
  r.filters = cache.filters;
  std::size_t settle = 0;
  for (const auto& f : r.filters) settle += settling_samples(f.sos, profile.settle_decay);
  // The filters' start and end transients must have died out before the segment begins and
  // after it ends, or the segment's RMS and crest carry them.
  if (!r.filters.empty() && (seg_b < settle || n - seg_e < settle)) {
    const std::string what = fmt::format(
        "the segment [{:g}, {:g}) s of the {:g} s record leaves {:g} s before it and {:g} s after "
        "it, but the filters take {:g} s to settle (to {:g} of a step)",
        r.segment_start_s, r.segment_end_s, static_cast<double>(n) / fs,
        static_cast<double>(seg_b) / fs, static_cast<double>(n - seg_e) / fs,
        static_cast<double>(settle) / fs, profile.settle_decay);
    if (profile.segment.short_record == "refuse") {
      throw DataError(
          fmt::format("{}: {}; record at least {:g} s, or set segment.short_record = "
                      "\"note\" to analyse it anyway",
                      r.label, what, static_cast<double>(seg_e - seg_b + 2 * settle) / fs));
    }
    r.notes.push_back(what + ": the filters' edge transients reach into the segment");
  }

  r.meta = rec.meta;
  const double meta_rpm = rec.meta.operating_point.rpm;
  if (std::isfinite(meta_rpm) && meta_rpm <= 0) {
    throw DataError(fmt::format(
        "{}: rpm = {:g}: a shaft speed must be > 0 (leave it unset when it is not known)", r.label,
        meta_rpm));
  }
  // A tacho channel is the shaft's own clock: it gives the speed before anything else and the
  // angle for order tracking. It is taken out of the vibration channels.
  std::vector<double> tacho;
  double tacho_ppr = 0.0;
  for (std::size_t c = 0; c < data.n_channels(); ++c) {
    const ChannelInfo& ci = data.info(c);
    if (ci.axis != 't' && !(ci.pulses_per_rev > 0)) continue;
    if (tacho.empty()) {
      const auto x = data.channel(c);
      tacho.assign(x.begin(), x.end());
      tacho_ppr = ci.pulses_per_rev > 0 ? ci.pulses_per_rev : 1.0;
      r.tacho_channel = ci.name;
    }
  }
  if (!r.tacho_channel.empty()) {
    std::vector<ChannelInfo> keep;
    for (const auto& ci : data.channels()) {
      if (ci.axis != 't' && !(ci.pulses_per_rev > 0)) keep.push_back(ci);
    }
    if (keep.empty())
      throw DataError(fmt::format("{}: only tacho channels, no vibration", r.label));
    SignalBlock vib(keep, n, fs, data.first_sample_index());
    std::size_t o = 0;
    for (std::size_t c = 0; c < data.n_channels(); ++c) {
      const ChannelInfo& ci = data.info(c);
      if (ci.axis == 't' || ci.pulses_per_rev > 0) continue;
      const auto x = data.channel(c);
      std::copy(x.begin(), x.end(), vib.channel(o++).begin());
    }
    data = std::move(vib);
  }
  std::optional<ShaftAngle> angle;
  double tacho_rpm = kNaN;
  if (!tacho.empty()) {
    // A tacho with gaps or bad samples would miss pulses, and every angle after a missed pulse
    // would be a pulse off: such a tacho is not used.
    std::size_t bad = 0;
    for (const double v : tacho) bad += !std::isfinite(v);
    std::vector<double> pulses;
    bool refused = false;
    if (bad == 0 && rec.gaps.empty()) pulses = tacho_pulse_times(tacho, fs);
    if (bad > 0 || !rec.gaps.empty()) {
      refused = true;
      r.notes.push_back(fmt::format(
          "tacho channel {}: {} bad samples and {} recorded gaps; a missed pulse would shift every "
          "later angle, so the tacho is not used",
          r.tacho_channel, bad, rec.gaps.size()));
    } else if (pulses.size() >= 4) {
      // A missed pulse doubles one interval against its neighbours; a run-up changes
      // neighbouring intervals by a few percent only.
      for (std::size_t i = 1; i + 1 < pulses.size(); ++i) {
        const double here = pulses[i] - pulses[i - 1];
        const double before = i >= 2 ? pulses[i - 1] - pulses[i - 2] : pulses[i + 1] - pulses[i];
        const double after = pulses[i + 1] - pulses[i];
        if (here > 1.6 * std::min(before, after)) {
          refused = true;
          r.notes.push_back(fmt::format(
              "tacho channel {}: the pulse interval at {:.4f} s is {:.3g} s against {:.3g} s "
              "around it (a missed pulse or a stop); the tacho is not used",
              r.tacho_channel, pulses[i], here, std::min(before, after)));
          pulses.clear();
          break;
        }
      }
    }
    if (pulses.size() >= 3) {
      angle.emplace(std::move(pulses), tacho_ppr);
      const double t0 = std::max(r.segment_start_s, angle->first_time());
      const double t1 = std::min(r.segment_end_s, angle->last_time());
      if (t1 - t0 > 0.5 * (r.segment_end_s - r.segment_start_s))
        tacho_rpm = angle->mean_rpm(t0, t1);
    }
    if (!std::isfinite(tacho_rpm) && !refused) {
      r.notes.push_back(
          fmt::format("tacho channel {}: too few pulses over the segment for a speed; not used",
                      r.tacho_channel));
    }
    if (!std::isfinite(tacho_rpm)) angle.reset();
  }
  // The speed the mesh lines are centred on: the metadata's, else the tacho's.
  const double rpm = std::isfinite(meta_rpm) ? meta_rpm : tacho_rpm;
  r.gmf_hz = rec.meta.gears.mesh_frequency_hz(rpm);
  r.shaft_hz = rec.meta.gears.shaft_frequency_hz(rpm, profile.sideband_shaft);
  r.nominal_gmf_hz = r.gmf_hz;
  const double nominal_shaft_hz = r.shaft_hz;
  const bool have_gmf = std::isfinite(r.gmf_hz) && r.gmf_hz > 0;
  if (!have_gmf) {
    r.notes.push_back("gear-mesh frequency unknown (teeth or rpm missing): no GMF table");
  }
  // The lines of the mesh table at the nominal speed, in harmonic_table's order; each channel
  // keeps the bins around them (widened by the speed search) so that the table can be read
  // once the record's own speed is known, without keeping whole spectra.
  HarmonicSpec nominal_lines;
  nominal_lines.band_hi_hz = f_max;
  nominal_lines.gmf_hz = r.gmf_hz;
  nominal_lines.harmonics = profile.gmf_harmonics;
  nominal_lines.band_bins = profile.gmf_band_bins;
  nominal_lines.shaft_hz = std::isfinite(r.shaft_hz) ? r.shaft_hz : 0.0;
  nominal_lines.sidebands = profile.gmf_sidebands;
  nominal_lines.window = profile.spectrum_window;
  const bool use_tacho = std::isfinite(tacho_rpm) && profile.gmf_speed_source != "nominal";
  const bool search_speed = profile.gmf_speed_source == "signal" && !use_tacho;
  // Slices must hold the lines at both the nominal and the tacho speed.
  const double search_fraction = search_speed
                                     ? profile.gmf_speed_search
                                     : (use_tacho ? std::fabs(tacho_rpm / rpm - 1.0) + 1e-3 : 0.0);
  std::vector<ChannelSlices> slices(data.n_channels());
  std::vector<std::pair<std::size_t, double>> spectrum_shape(data.n_channels(), {0, 0.0});

  // Spectrum length: the whole segment, or its first 2-3-5-7-smooth length.
  const std::size_t spec_len = profile.spectrum_length == "fast" ? prev_fast_fft_size(m) : m;
  if (spec_len != m) {
    r.notes.push_back(
        fmt::format("amplitude spectrum over the first {} of {} segment samples (fast FFT length)",
                    spec_len, m));
  }
  r.welch_df_hz = fs / static_cast<double>(welch_spec.nperseg);
  r.welch_nperseg = welch_spec.nperseg;
  r.welch_noverlap = welch_spec.noverlap;
  const std::size_t nch = data.n_channels();
  r.channels.resize(nch);

  // Phase 1, per channel: quality scan, refusal, bridging of bad samples, segment masks and
  // the raw segment's statistics.
  std::vector<std::vector<BadInterval>> in_segs(nch);
  std::vector<std::vector<std::uint8_t>> masks(nch);
  for (std::size_t c = 0; c < nch; ++c) {
    ChannelResult& cr = r.channels[c];
    const ChannelInfo& info = data.info(c);
    cr.name = info.name;
    cr.axis = info.axis;
    cr.unit = info.unit;
    cr.quality = scan_channel(rec, c, profile.quality);
    auto x = data.channel(c);

    // Bad samples contaminate the filtered record for `settle` samples on each side.
    const auto zone = widen_and_merge(cr.quality.bad, r.filters.empty() ? 0 : settle, n);
    const auto in_seg = clip_to_segment(zone, seg_b, seg_e);
    const auto raw_in_seg = clip_to_segment(widen_and_merge(cr.quality.bad, 0, n), seg_b, seg_e);
    if (!in_seg.empty() && profile.quality_policy == "refuse") {
      throw DataError(fmt::format(
          "{}: channel {}: {}; with the filters' settling of {} samples they reach the analysis "
          "segment [{:g}, {:g}) s (set quality.policy = \"valid_parts\" to analyse the rest)",
          r.label, cr.name, describe_bad(cr.quality, fs), settle, r.segment_start_s,
          r.segment_end_s));
    }
    if (!cr.quality.clean()) {
      bridge_bad_samples(x, cr.quality.bad);
      r.notes.push_back(fmt::format(
          "channel {}: {}; bridged by linear interpolation before filtering{}", cr.name,
          describe_bad(cr.quality, fs),
          in_seg.empty() ? ", contaminated zone outside the segment"
                         : fmt::format(", {} contaminated segment samples excluded", [&] {
                             std::size_t k = 0;
                             for (const auto& b : in_seg) k += b.end - b.begin;
                             return k;
                           }())));
    }
    std::vector<std::uint8_t> raw_mask;
    if (!in_seg.empty()) {
      masks[c].assign(m, 0);
      for (const auto& b : in_seg)
        std::fill(masks[c].begin() + static_cast<std::ptrdiff_t>(b.begin),
                  masks[c].begin() + static_cast<std::ptrdiff_t>(b.end), 1);
      raw_mask.assign(m, 0);
      for (const auto& b : raw_in_seg)
        std::fill(raw_mask.begin() + static_cast<std::ptrdiff_t>(b.begin),
                  raw_mask.begin() + static_cast<std::ptrdiff_t>(b.end), 1);
    }
    // Raw segment statistics (DC included), before any filtering.
    auto raw = x.subspan(seg_b, m);
    if (raw_mask.empty()) {
      std::tie(cr.raw_mean, cr.raw_rms) = mean_and_rms(raw);
    } else {
      const auto v = gather_unmasked(raw, raw_mask);
      std::tie(cr.raw_mean, cr.raw_rms) = mean_and_rms(v);
    }
    in_segs[c] = in_seg;
  }

  // Phase 2: the whole record through the filter chain, all channels of a zero-phase stage in
  // lockstep (sos_filter.hpp), then the segment.
  const int threads =
      std::clamp(options.threads, 1, static_cast<int>(std::max<std::size_t>(nch, 1)));
  {
    std::vector<std::span<double>> all;
    for (std::size_t c = 0; c < nch; ++c) all.push_back(data.channel(c));
    for (const auto& f : r.filters) {
      if (f.zero_phase) {
        // With several threads the channels split into contiguous groups, each in lockstep.
        parallel_groups(threads, nch, [&](std::size_t b, std::size_t e) {
          sosfiltfilt_inplace(f.sos, std::span<const std::span<double>>(all.data() + b, e - b));
        });
      } else {
        parallel_groups(threads, nch, [&](std::size_t b, std::size_t e) {
          for (std::size_t c = b; c < e; ++c) {
            SosState st(f.sos);
            st.set_steady_state(all[c][0]);
            st.process(all[c], all[c]);
          }
        });
      }
    }
  }

  // Phase 3, per channel and in parallel: time metrics, Welch, velocity, bands, the
  // whole-segment spectrum and the bins the mesh table needs. Each worker has its own
  // estimators; notes are kept per channel and joined in channel order, so the result does not
  // depend on the thread count.
  if (cache.welch.size() < static_cast<std::size_t>(threads)) cache.welch.resize(threads);
  if (cache.whole.size() < static_cast<std::size_t>(threads)) cache.whole.resize(threads);
  for (int t = 0; t < threads; ++t) {
    if (!cache.welch[t]) cache.welch[t] = std::make_unique<WelchEstimator>(cache.welch_spec, fs);
  }
  if (profile.envelope_enabled) {
    if (cache.envelope.size() < static_cast<std::size_t>(threads)) cache.envelope.resize(threads);
    for (int t = 0; t < threads; ++t) {
      if (!cache.envelope[t])
        cache.envelope[t] = std::make_unique<EnvelopeEstimator>(cache.envelope_spec, fs);
    }
  }
  std::vector<std::vector<std::string>> channel_notes(nch);
  const auto per_channel = [&](int worker, std::size_t c) {
    ChannelResult& cr = r.channels[c];
    auto& notes = channel_notes[c];
    const auto& mask = masks[c];
    const auto& in_seg = in_segs[c];
    WelchEstimator& welch = *cache.welch[static_cast<std::size_t>(worker)];
    std::unique_ptr<SegmentSpectrum>& whole = cache.whole[static_cast<std::size_t>(worker)];
    auto seg = data.channel(c).subspan(seg_b, m);
    detrend_inplace(seg, profile.segment_detrend);

    if (mask.empty()) {
      cr.filtered = moments(seg);
      cr.n_used = m;
    } else {
      const auto v = gather_unmasked(seg, mask);
      if (v.empty()) {
        throw DataError(
            fmt::format("{}: channel {}: no valid sample left in the segment", r.label, cr.name));
      }
      cr.filtered = moments(v);
      cr.n_used = v.size();
    }

    cr.psd = welch.compute(seg, mask);
    if (cr.psd.n_segments_skipped) {
      notes.push_back(fmt::format("channel {}: Welch used {} of {} segments (others hold bad data)",
                                  cr.name, cr.psd.n_segments,
                                  cr.psd.n_segments + cr.psd.n_segments_skipped));
    }
    cr.welch_mean_square = pairwise_sum(cr.psd.values) * cr.psd.df_hz;
    cr.velocity_rms_mm_s = velocity_rms_mm_s(cr.psd.values, cr.psd.df_hz, profile.velocity_f_lo_hz,
                                             profile.velocity_f_hi_hz);
    if (profile.envelope_enabled) {
      EnvelopeEstimator& env = *cache.envelope[static_cast<std::size_t>(worker)];
      cr.envelope.computed = true;
      cr.envelope.band_lo_hz = env.spec().band_lo_hz;
      cr.envelope.band_hi_hz = env.spec().band_hi_hz;
      cr.envelope.spectrum = env.compute(seg, mask);
      const auto& es = cr.envelope.spectrum;
      // A segment shorter than one block is said once for the record, below.
      if (es.n_blocks_skipped) {
        notes.push_back(fmt::format("channel {}: envelope spectrum from {} of {} blocks (others "
                                    "hold bad data)",
                                    cr.name, es.n_blocks, es.n_blocks + es.n_blocks_skipped));
      }
      cr.envelope.peak_freq_hz = cr.envelope.peak_amplitude = kNaN;
      for (std::size_t k = 0; k < es.amplitude.size(); ++k) {
        if (static_cast<double>(k) * es.df_hz < 1.0) continue;
        if (!(es.amplitude[k] <= cr.envelope.peak_amplitude)) {
          cr.envelope.peak_amplitude = es.amplitude[k];
          cr.envelope.peak_freq_hz = static_cast<double>(k) * es.df_hz;
        }
      }
    }
    if (profile.third_octave) {
      cr.bands = third_octave_bands(cr.psd.values, cr.psd.df_hz, profile.bands_f_lo_hz,
                                    profile.bands_f_hi_hz, profile.band_reference);
    }

    // Whole-segment spectrum: the segment, or its longest valid run under valid_parts.
    std::size_t sb = 0, sl = spec_len;
    if (!mask.empty()) {
      std::tie(sb, sl) = longest_good_run(in_seg, m);
      if (profile.spectrum_length == "fast") sl = prev_fast_fft_size(sl);
      notes.push_back(
          fmt::format("channel {}: amplitude spectrum over the longest valid run, "
                      "{} samples from segment offset {}",
                      cr.name, sl, sb));
    }
    if (sl >= 2) {
      if (!whole || whole->size() != sl) {
        // Planning is serialised inside RealFft; the buffer is this worker's.
        whole.reset();
        whole = std::make_unique<SegmentSpectrum>(sl, profile.spectrum_window,
                                                  profile.spectrum_periodic, fs);
      }
      whole->transform(seg.subspan(sb, sl));
      cr.spectrum_length = sl;
      if (have_gmf) {
        const SegmentSpectrum& w = *whole;
        spectrum_shape[c] = {w.n_bins(), w.df_hz()};
        ChannelSlices& cs = slices[c];
        cs.df_hz = w.df_hz();
        cs.harmonics = profile.gmf_harmonics;
        // Harmonic windows first (slices[h - 1]), then one per sideband.
        std::vector<double> centres;
        for (int h = 1; h <= profile.gmf_harmonics; ++h) centres.push_back(h * r.gmf_hz);
        const int m_max = nominal_lines.shaft_hz > 0 ? profile.gmf_sidebands : 0;
        for (int h = 1; h <= profile.gmf_harmonics; ++h) {
          for (int mm = -m_max; mm <= m_max; ++mm) {
            if (mm != 0) centres.push_back(h * r.gmf_hz + mm * nominal_lines.shaft_hz);
          }
        }
        const auto margin = static_cast<std::size_t>(profile.gmf_band_bins) + 2;
        for (const double f : centres) {
          SpectrumSlice slc;
          if (f > 0) {
            const auto [b, e] =
                search_window_bins(f, search_fraction, w.df_hz(), margin, w.n_bins());
            slc.first_bin = b;
            for (std::size_t k = b; k < e; ++k) {
              slc.amplitude.push_back(w.amplitude(k));
              slc.density.push_back(w.density(k));
            }
          }
          cs.slices.push_back(std::move(slc));
        }
      }
      if (options.keep_amplitude_spectrum) {
        cr.amplitude.resize(whole->n_bins());
        whole->amplitudes(cr.amplitude);
      }
    }
  };
  parallel_channels(threads, nch, per_channel);
  for (const auto& cn : channel_notes) r.notes.insert(r.notes.end(), cn.begin(), cn.end());
  if (profile.envelope_enabled && nch > 0 && r.channels[0].envelope.spectrum.n_blocks == 0 &&
      r.channels[0].envelope.spectrum.n_blocks_skipped == 0) {
    r.notes.push_back(fmt::format(
        "no envelope spectrum: the {:g} s segment is shorter than one envelope block of {:g} s "
        "(set envelope.resolution_hz >= {:.3g}, or envelope.enabled = false)",
        static_cast<double>(m) / fs, static_cast<double>(cache.envelope_spec.nperseg) / fs,
        fs / static_cast<double>(m)));
  }
  for (std::size_t c = 0; c < nch; ++c) {
    if (spectrum_shape[c].second > 0) r.spectrum_df_hz = spectrum_shape[c].second;
  }

  // The record's own speed, then the mesh table at it (and at the nominal bin, for comparison).
  if (have_gmf) {
    r.speed.nominal_rpm = rpm;
    r.speed.rpm = rpm;
    r.speed.source = "nominal";
    double df = 0.0;
    for (const auto& [nb, d] : spectrum_shape) df = df > 0 ? df : d;
    if (use_tacho) {
      const double ratio = tacho_rpm / rpm;
      r.speed.source = "tacho";
      r.speed.rpm = tacho_rpm;
      // The two end pulses' crossing times, each good to about 0.3 samples.
      const double span = std::min(r.segment_end_s, angle->last_time()) -
                          std::max(r.segment_start_s, angle->first_time());
      r.speed.rpm_sigma = tacho_rpm * std::sqrt(2.0) * 0.3 / (fs * span);
      r.speed.offset_bins = df > 0 ? (ratio - 1.0) * r.nominal_gmf_hz / df : 0.0;
      r.gmf_hz = r.nominal_gmf_hz * ratio;
      r.shaft_hz = nominal_shaft_hz * ratio;
      if (std::fabs(r.speed.offset_bins) > 1.0) {
        r.notes.push_back(fmt::format(
            "speed from tacho {}: {:.3f} rpm against the nominal {:g} rpm (GMF {:+.2f} bins "
            "off); mesh orders read at the tacho's speed",
            r.tacho_channel, tacho_rpm, rpm, r.speed.offset_bins));
      }
    } else if (search_speed) {
      MeshSpeedSearch ms;
      ms.nominal_gmf_hz = r.gmf_hz;
      ms.harmonics = profile.gmf_harmonics;
      ms.search_fraction = profile.gmf_speed_search;
      ms.min_snr_db = profile.gmf_min_snr_db;
      ms.window = profile.spectrum_window;
      std::vector<ChannelSlices> with_spectrum;
      for (std::size_t c = 0; c < slices.size(); ++c) {
        if (spectrum_shape[c].first > 0) with_spectrum.push_back(slices[c]);
      }
      const MeshSpeedEstimate est = estimate_mesh_speed(ms, with_spectrum);
      if (est.found) {
        r.speed.source = "signal";
        r.speed.rpm = rpm * est.ratio;
        r.speed.rpm_sigma = std::fabs(rpm) * est.ratio_sigma;
        r.speed.lines = est.lines;
        r.speed.best_snr_db = est.best_snr_db;
        r.speed.offset_bins = df > 0 ? (est.ratio - 1.0) * r.nominal_gmf_hz / df : 0.0;
        r.gmf_hz = r.nominal_gmf_hz * est.ratio;
        r.shaft_hz = nominal_shaft_hz * est.ratio;
        if (std::fabs(r.speed.offset_bins) > 1.0) {
          r.notes.push_back(fmt::format(
              "speed from the mesh lines: {:.3f} +- {:.3f} rpm against the nominal {:g} rpm "
              "(GMF {:+.2f} bins off); mesh orders read at the found speed",
              r.speed.rpm, r.speed.rpm_sigma, rpm, r.speed.offset_bins));
        }
      } else {
        r.notes.push_back(
            fmt::format("speed: {}; mesh orders read at the nominal {:g} rpm", est.reason, rpm));
      }
    }
    HarmonicSpec found = nominal_lines;
    found.gmf_hz = r.gmf_hz;
    found.shaft_hz = std::isfinite(r.shaft_hz) ? r.shaft_hz : 0.0;
    // One definition for every trial of a profile: with speed_source = "signal" the line is
    // read kernel-corrected at the frequency read, found or nominal, so trials whose search
    // failed do not mix an uncorrected reading into the trimmed mean.
    found.correct_scalloping = profile.gmf_speed_source != "nominal";
    for (std::size_t c = 0; c < r.channels.size(); ++c) {
      const auto [nb, d] = spectrum_shape[c];
      if (nb == 0) continue;
      const ChannelSlices& cs = slices[c];
      auto amp = [&cs](std::size_t k) { return cs.amplitude(k); };
      auto den = [&cs](std::size_t k) { return cs.density(k); };
      auto& table = r.channels[c].gmf;
      table = harmonic_table(found, nb, d, amp, den);
      const auto nominal = harmonic_table(nominal_lines, nb, d, amp, den);
      for (auto& l : table) {
        if (l.outside_band || l.unresolved) continue;
        const auto it = std::find_if(nominal.begin(), nominal.end(), [&](const HarmonicLine& n) {
          return n.order == l.order && n.sideband == l.sideband;
        });
        if (it == nominal.end()) {
          l.nominal_freq_hz = l.nominal_amplitude = l.nominal_band_rms = kNaN;
        } else {
          l.nominal_freq_hz = it->freq_hz;
          l.nominal_amplitude = it->bin_amplitude;
          l.nominal_band_rms = it->band_rms;
        }
      }
    }
  }

  // Envelope lines at the shaft orders, at the speed the mesh orders were read at.
  if (have_gmf && profile.envelope_shaft_orders > 0) {
    for (auto& c : r.channels) {
      auto& env = c.envelope;
      if (!env.computed || env.spectrum.n_blocks == 0) continue;
      const double df = env.spectrum.df_hz;
      for (const char* shaft : {"input", "output"}) {
        const double f1 = rec.meta.gears.shaft_frequency_hz(r.speed.rpm, shaft);
        if (!(f1 > 0)) continue;
        for (int k = 1; k <= profile.envelope_shaft_orders; ++k) {
          EnvelopeLine l;
          l.shaft = shaft;
          l.order = k;
          l.freq_hz = k * f1;
          const double x = l.freq_hz / df;
          const auto bin = static_cast<std::size_t>(std::llround(x));
          if (bin >= env.spectrum.amplitude.size()) {
            l.outside = true;
            l.amplitude = kNaN;
          } else {
            l.amplitude = env.spectrum.amplitude[bin] /
                          window_kernel(WindowKind::kHann, x - static_cast<double>(bin));
          }
          env.lines.push_back(l);
        }
      }
    }
  }

  {
    // Lines the band cannot carry are listed, flagged and empty; say which.
    std::vector<std::string> out;
    for (const auto& c : r.channels) {
      for (const auto& l : c.gmf) {
        if (l.outside_band && l.sideband == 0)
          out.push_back(fmt::format("x{} ({:.1f} Hz)", l.order, l.freq_hz));
      }
      if (!out.empty()) break;
    }
    if (!out.empty()) {
      r.notes.push_back(
          fmt::format("mesh harmonics {} lie outside the {:g} Hz analysis band: listed "
                      "as outside band, no values",
                      fmt::join(out, ", "), f_max));
    }
    // Sidebands closer to their harmonic than its band reaches would read the harmonic's own
    // energy: they are listed as unresolved, and say what would resolve them.
    for (const auto& c : r.channels) {
      const auto it = std::find_if(c.gmf.begin(), c.gmf.end(),
                                   [](const HarmonicLine& l) { return l.unresolved; });
      if (it == c.gmf.end()) continue;
      const double df = r.spectrum_df_hz;
      r.notes.push_back(fmt::format(
          "shaft sidebands ({:.3g} Hz from their harmonics) lie inside the harmonics' +-{} bin "
          "bands at {:.3g} Hz resolution: listed as unresolved, no values (a segment of at "
          "least {:.3g} s resolves them)",
          std::fabs(it->freq_hz - it->order * r.gmf_hz), profile.gmf_band_bins, df,
          (2.0 * profile.gmf_band_bins + 1.0) / std::fabs(it->freq_hz - it->order * r.gmf_hz)));
      break;
    }
  }

  // Without a tacho, a speed track from the first mesh line can stand in for it.
  std::string order_source = "tacho";
  if (!angle && have_gmf && profile.orders_speed_track == "mesh_lines") {
    std::size_t best = 0;
    for (std::size_t c = 1; c < r.channels.size(); ++c) {
      if (r.channels[c].filtered.rms > r.channels[best].filtered.rms) best = c;
    }
    auto track = mesh_line_speed_track(data.channel(best).subspan(seg_b, m), fs, r.nominal_gmf_hz,
                                       rpm, profile.orders_window_s, profile.orders_first_search);
    for (auto& p : track) p.first += r.segment_start_s;
    // The track finds the line; its phase gives the angle (the mesh order of the rpm shaft).
    const int teeth = rec.meta.gears.rpm_shaft == "output" ? rec.meta.gears.gear_teeth
                                                           : rec.meta.gears.pinion_teeth;
    auto pulses = mesh_phase_pulses(data.channel(best).subspan(seg_b, m), fs, r.segment_start_s,
                                    track, teeth, 0.2);
    if (track.size() >= 2 && pulses.size() >= 3) {
      angle.emplace(std::move(pulses), 1.0);
      order_source = "mesh_lines";
      r.notes.push_back(fmt::format(
          "orders tracked on a speed track from the mesh line of channel {} ({} windows of {:g} s, "
          "{:.1f}-{:.1f} rpm)",
          r.channels[best].name, track.size(), profile.orders_window_s,
          std::min_element(track.begin(), track.end(),
                           [](const auto& a, const auto& b) { return a.second < b.second; })
              ->second,
          std::max_element(track.begin(), track.end(), [](const auto& a, const auto& b) {
            return a.second < b.second;
          })->second));
    } else {
      r.notes.push_back(
          "orders: the mesh line could not be followed through the segment; no order "
          "tracking");
    }
  }

  // Computed order tracking against the tacho (or the speed track), over whole revolutions.
  if (angle) {
    OrderResult o;
    o.source = order_source;
    o.shaft = rec.meta.gears.rpm_shaft;
    o.teeth = o.shaft == "output" ? rec.meta.gears.gear_teeth : rec.meta.gears.pinion_teeth;
    o.rpm_min = 1e300;
    o.rpm_max = 0.0;
    for (const auto& [t, v] : angle->speed_track()) {
      if (t < r.segment_start_s || t > r.segment_end_s) continue;
      o.rpm_min = std::min(o.rpm_min, v);
      o.rpm_max = std::max(o.rpm_max, v);
    }
    if (o.rpm_max > 0) {
      // Enough samples per revolution to carry f_max at the slowest speed (2.56 f_max / f_shaft).
      const double need = 2.56 * f_max / (o.rpm_min / 60.0);
      o.samples_per_rev = 64;
      while (o.samples_per_rev < need && o.samples_per_rev < 16384) o.samples_per_rev *= 2;
      for (std::size_t c = 0; c < r.channels.size(); ++c) {
        if (!masks[c].empty()) {
          // Bridged samples would enter the order spectrum and the TSA unmarked.
          r.notes.push_back(fmt::format("channel {}: bad samples in the segment, no order tracking",
                                        r.channels[c].name));
          continue;
        }
        ChannelOrders co;
        co.name = r.channels[c].name;
        co.axis = r.channels[c].axis;
        const AngleSignal as = resample_to_angle(data.channel(c), fs, *angle, r.segment_start_s,
                                                 r.segment_end_s, o.samples_per_rev);
        o.revolutions = as.revolutions;
        if (as.revolutions < 1) continue;
        auto amp = order_amplitude_spectrum(as);
        for (int h = 1; h <= profile.gmf_harmonics && o.teeth > 0; ++h) {
          const auto k = static_cast<std::size_t>(h) * static_cast<std::size_t>(o.teeth) *
                         static_cast<std::size_t>(as.revolutions);
          const double order_hz = h * o.teeth * o.rpm_max / 60.0;
          co.mesh_amplitude.push_back(k < amp.size() && order_hz <= f_max ? amp[k] : kNaN);
        }
        const auto tsa = synchronous_average(as);
        double st = 0.0, sr = 0.0;
        for (std::size_t i = 0; i < as.values.size(); ++i) {
          const double v = tsa[i % tsa.size()];
          st += v * v;
          sr += (as.values[i] - v) * (as.values[i] - v);
        }
        co.tsa_rms = std::sqrt(st / static_cast<double>(as.values.size()));
        co.residual_rms = std::sqrt(sr / static_cast<double>(as.values.size()));
        if (options.keep_order_spectrum) co.order_spectrum = std::move(amp);
        o.channels.push_back(std::move(co));
      }
      r.orders = std::move(o);
    }
  }

  // Radial combination from the mounting's axis roles.
  auto find = [&](char a) { return a == '-' ? -1 : data.find_axis(a); };
  r.horizontal = find(rec.meta.axes.horizontal);
  r.vertical = find(rec.meta.axes.vertical);
  r.axial = find(rec.meta.axes.axial);
  if (r.horizontal >= 0 && r.vertical >= 0) {
    const auto& h = r.channels[static_cast<std::size_t>(r.horizontal)];
    const auto& v = r.channels[static_cast<std::size_t>(r.vertical)];
    r.radial_rms = radial(h.filtered.rms, v.filtered.rms);
    r.radial_velocity_mm_s = radial(h.velocity_rms_mm_s, v.velocity_rms_mm_s);
    for (std::size_t i = 0; i < std::min(h.gmf.size(), v.gmf.size()); ++i) {
      RadialLine l;
      l.order = h.gmf[i].order;
      l.sideband = h.gmf[i].sideband;
      l.freq_hz = h.gmf[i].freq_hz;
      l.amplitude = radial(h.gmf[i].amplitude, v.gmf[i].amplitude);
      l.band_rms = std::sqrt(h.gmf[i].band_mean_square + v.gmf[i].band_mean_square);
      l.nominal_freq_hz = h.gmf[i].nominal_freq_hz;
      l.nominal_amplitude = radial(h.gmf[i].nominal_amplitude, v.gmf[i].nominal_amplitude);
      l.nominal_band_rms = std::hypot(h.gmf[i].nominal_band_rms, v.gmf[i].nominal_band_rms);
      l.outside_band = h.gmf[i].outside_band || v.gmf[i].outside_band;
      l.unresolved = h.gmf[i].unresolved || v.gmf[i].unresolved;
      r.radial_gmf.push_back(l);
    }
    for (std::size_t i = 0; i < std::min(h.bands.size(), v.bands.size()); ++i) {
      OctaveBand b = h.bands[i];
      if (v.bands[i].index != b.index) continue;
      b.mean_square += v.bands[i].mean_square;
      b.rms = std::sqrt(b.mean_square);
      const double ratio = b.rms / 1e-6;
      b.level_db = ratio > 0 ? 20.0 * std::log10(ratio) : -INFINITY;
      b.resolved = h.bands[i].resolved && v.bands[i].resolved;
      r.radial_bands.push_back(b);
    }
  } else {
    r.radial_rms = kNaN;
    r.radial_velocity_mm_s = kNaN;
    r.notes.push_back(fmt::format("no radial values: axes h = '{}', v = '{}' not both present",
                                  rec.meta.axes.horizontal, rec.meta.axes.vertical));
  }
  if (r.orders) {
    const ChannelOrders* h = nullptr;
    const ChannelOrders* v = nullptr;
    for (const auto& c : r.orders->channels) {
      if (c.axis == rec.meta.axes.horizontal) h = &c;
      if (c.axis == rec.meta.axes.vertical) v = &c;
    }
    if (h && v) {
      for (std::size_t k = 0; k < std::min(h->mesh_amplitude.size(), v->mesh_amplitude.size()); ++k)
        r.orders->radial_mesh_amplitude.push_back(
            radial(h->mesh_amplitude[k], v->mesh_amplitude[k]));
    }
  }
  return r;
}

std::vector<RecordingResult> analyze_recordings(
    const AnalysisProfile& profile, AnalyzeOptions options, std::size_t n,
    const std::function<Recording(std::size_t)>& load,
    const std::function<std::string(std::size_t)>& label, int threads) {
  threads = std::max(1, threads);
  const int file_threads =
      static_cast<int>(std::min<std::size_t>(n, static_cast<std::size_t>(threads)));
  options.threads = n <= 1 ? threads : 1;
  std::vector<RecordingResult> out(n);
  std::vector<std::exception_ptr> errors(n);
  std::atomic<bool> failed{false};
  // One runner (its FFT plans and buffers) per worker of the shared pool.
  std::vector<std::unique_ptr<ProfileRunner>> runners(static_cast<std::size_t>(file_threads));
  ThreadPool::shared().run(n, static_cast<std::size_t>(file_threads),
                           [&](std::size_t worker, std::size_t i) {
                             if (failed) return;
                             try {
                               auto& runner = runners[worker];
                               if (!runner) runner = std::make_unique<ProfileRunner>(profile, options);
                               out[i] = runner->run(load(i), label(i));
                             } catch (...) {
                               errors[i] = std::current_exception();
                               failed = true;
                             }
                           });
  for (auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return out;
}

std::string condition_key(const RecordingMeta& meta) {
  if (!meta.condition_id.empty()) return meta.condition_id;
  std::string k = fmt::format("rpm{:g}", meta.operating_point.rpm);
  if (std::isfinite(meta.operating_point.load_n_m))
    k += fmt::format("_load{:g}", meta.operating_point.load_n_m);
  else if (std::isfinite(meta.operating_point.power_w))
    k += fmt::format("_power{:g}", meta.operating_point.power_w);
  k += "_" + meta.damper.kind;
  if (!meta.damper.material.empty()) k += "_" + meta.damper.material;
  if (std::isfinite(meta.damper.fill_ratio)) k += fmt::format("_fill{:g}", meta.damper.fill_ratio);
  return k;
}

AnalysisReport summarize(const AnalysisProfile& profile, std::vector<RecordingResult> results,
                         const std::vector<bool>& baseline_flags) {
  AnalysisReport rep;
  rep.profile_name = profile.name;
  rep.profile_source = profile.source;
  rep.recordings = std::move(results);
  const bool any_flag =
      std::any_of(baseline_flags.begin(), baseline_flags.end(), [](bool b) { return b; });

  std::map<std::pair<int, std::string>, std::size_t> index;  // (baseline?, key) -> condition
  for (std::size_t i = 0; i < rep.recordings.size(); ++i) {
    const auto& meta = rep.recordings[i].meta;
    const bool flagged = i < baseline_flags.size() && baseline_flags[i];
    const bool is_base = any_flag ? flagged : meta.damper.kind == profile.baseline_damper;
    const auto key = std::make_pair(is_base ? 1 : 0, condition_key(meta));
    auto it = index.find(key);
    if (it == index.end()) {
      it = index.emplace(key, rep.conditions.size()).first;
      ConditionResult c;
      c.id = key.second;
      c.is_baseline = is_base;
      c.rpm = meta.operating_point.rpm;
      c.damper_kind = meta.damper.kind;
      rep.conditions.push_back(std::move(c));
    }
    rep.conditions[it->second].recordings.push_back(i);
  }

  for (auto& c : rep.conditions) {
    if (static_cast<int>(c.recordings.size()) != profile.expected_trials) {
      log_warning(fmt::format("condition '{}': {} trial(s), profile '{}' expects {}", c.id,
                              c.recordings.size(), profile.name, profile.expected_trials));
    }
    const auto names = rep.recordings[c.recordings.front()].scalar_metrics();
    for (std::size_t k = 0; k < names.size(); ++k) {
      std::vector<double> v;
      for (std::size_t i : c.recordings) {
        const auto all = rep.recordings[i].scalar_metrics();
        const auto it = std::find_if(all.begin(), all.end(),
                                     [&](const auto& p) { return p.first == names[k].first; });
        v.push_back(it == all.end() ? kNaN : it->second);
      }
      c.metrics.push_back({names[k].first, trial_stats(v), false, {}});
    }
  }

  // Baseline of each condition: same rpm, else the only baseline.
  std::vector<std::size_t> bases;
  for (std::size_t i = 0; i < rep.conditions.size(); ++i) {
    if (rep.conditions[i].is_baseline) bases.push_back(i);
  }
  for (auto& c : rep.conditions) {
    if (c.is_baseline || bases.empty()) continue;
    if (!std::isfinite(c.rpm)) {
      c.notes.push_back("no reduction: the recordings give no rpm, so no baseline can be matched");
      continue;
    }
    const ConditionResult* b = nullptr;
    for (std::size_t i : bases) {
      const auto& cand = rep.conditions[i];
      if (std::fabs(cand.rpm - c.rpm) <= 1e-6 * std::max(1.0, std::fabs(c.rpm))) b = &cand;
    }
    if (!b && bases.size() == 1 && std::isfinite(rep.conditions[bases.front()].rpm)) {
      b = &rep.conditions[bases.front()];
      const std::string note = fmt::format(
          "reduction against baseline '{}' at {:g} rpm, not at this condition's {:g} rpm (no "
          "baseline at the same speed): it mixes the damper's effect with the speed's",
          b->id, b->rpm, c.rpm);
      log_warning(fmt::format("condition '{}': {}", c.id, note));
      c.notes.push_back(note);
    }
    if (!b) {
      c.notes.push_back(fmt::format("no reduction: no baseline condition at {:g} rpm", c.rpm));
      continue;
    }
    c.baseline_id = b->id;
    for (auto& m : c.metrics) {
      const auto it = std::find_if(b->metrics.begin(), b->metrics.end(),
                                   [&](const MetricSummary& x) { return x.name == m.name; });
      if (it == b->metrics.end() || !std::isfinite(it->stats.trimmed_mean) ||
          it->stats.trimmed_mean == 0.0) {
        continue;
      }
      m.has_reduction = true;
      m.reduction = reduction_vs_baseline(m.stats, it->stats);
    }
  }
  return rep;
}

}  // namespace damprig::analysis
