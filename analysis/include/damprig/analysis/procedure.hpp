#pragma once
// Running a profile on recordings: one Recording -> RecordingResult (filter the whole record,
// then trim, then every metric), many results -> per-condition trial statistics and the
// reduction against a baseline, and the report as JSON (docs/analysis-json.md), a terminal
// table and CSV. No file I/O happens here; callers read recordings and write the strings.
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "damprig/analysis/data_quality.hpp"
#include "damprig/analysis/mesh_speed.hpp"
#include "damprig/analysis/order_tracking.hpp"
#include "damprig/analysis/profile.hpp"
#include "damprig/analysis/spectral_metrics.hpp"
#include "damprig/analysis/spectrum.hpp"
#include "damprig/analysis/statistics.hpp"
#include "damprig/analysis/trial_stats.hpp"
#include "damprig/common/recording.hpp"

namespace damprig::analysis {

/// A line of a channel's envelope spectrum: order k of a shaft, at the speed the mesh orders
/// were read at (RecordingResult::speed).
struct EnvelopeLine {
  std::string shaft;       ///< "input" | "output"
  int order = 0;           ///< k in k x shaft speed
  double freq_hz = 0.0;
  double amplitude = 0.0;  ///< nearest bin divided by the Hann kernel at the offset, unit
  bool outside = false;    ///< above the kept bins (EnvelopeSpec::f_max_hz): NaN
};

/// Envelope analysis of one channel (profile [envelope]).
struct ChannelEnvelope {
  bool computed = false;
  double band_lo_hz = 0.0, band_hi_hz = 0.0;  ///< demodulated band
  EnvelopeSpectrum spectrum;                  ///< always kept: f_max / df bins
  std::vector<EnvelopeLine> lines;            ///< empty when the speed or teeth are unknown
  double peak_freq_hz = 0.0;    ///< strongest bin above 1 Hz (NaN without a block)
  double peak_amplitude = 0.0;
};

/// Results of one channel over the analysis segment (after filtering).
struct ChannelResult {
  std::string name;       ///< ChannelInfo::name
  char axis = '-';        ///< sensor axis
  std::string unit;       ///< ChannelInfo::unit
  double raw_mean = 0.0;  ///< mean of the unfiltered segment (DC), unit
  double raw_rms = 0.0;   ///< RMS of the unfiltered segment including DC, unit
  Moments filtered;       ///< mean, RMS, std, peak, crest, kurtosis of the filtered segment
  double welch_mean_square = 0.0;   ///< df * sum of the Welch PSD, unit^2
  double velocity_rms_mm_s = 0.0;   ///< profile velocity band, mm/s
  std::vector<HarmonicLine> gmf;    ///< from the whole-segment spectrum
  std::vector<OctaveBand> bands;    ///< from the Welch PSD
  PowerSpectrum psd;                ///< Welch PSD (unit^2/Hz)
  std::vector<double> amplitude;    ///< whole-segment peak amplitude spectrum (if kept)
  ChannelEnvelope envelope;         ///< envelope spectrum and shaft-order lines
  ChannelQuality quality;           ///< scan of the whole record
  std::size_t n_used = 0;           ///< segment samples that entered the time metrics
  std::size_t spectrum_length = 0;  ///< samples in the whole-segment FFT
};

/// The key a channel goes by in JSON and tables: its axis letter, or its name if it has none.
inline std::string channel_key(const ChannelResult& c) {
  return c.axis != '-' ? std::string(1, c.axis) : c.name;
}

/// One line of the radial gear-mesh table: h and v combined in quadrature.
struct RadialLine {
  int order = 0;
  int sideband = 0;
  double freq_hz = 0.0;
  double amplitude = 0.0;  ///< sqrt(A_h^2 + A_v^2)
  double band_rms = 0.0;   ///< sqrt(ms_h + ms_v)
  double nominal_freq_hz = 0.0;
  double nominal_amplitude = 0.0;  ///< the same at the nominal bin (HarmonicLine::nominal_*)
  double nominal_band_rms = 0.0;
  bool outside_band = false;  ///< above the analysis band: values NaN
  bool unresolved = false;    ///< a sideband inside its harmonic's band: values NaN
};

/// The speed a record's mesh orders were read at, and where it came from.
struct RecordingSpeed {
  std::string source = "none";  ///< "signal" (its mesh lines), "nominal", or "none" (unknown)
  double nominal_rpm = 0.0;     ///< OperatingPoint::rpm of the metadata
  double rpm = 0.0;             ///< speed the orders were read at
  double rpm_sigma = 0.0;       ///< one standard deviation of rpm (0 for "nominal")
  double offset_bins = 0.0;     ///< (found - nominal) GMF in bins of the amplitude spectrum
  int lines = 0;                ///< mesh lines that gave the estimate
  double best_snr_db = 0.0;     ///< height of the strongest line above its noise
};

/// Order tracking of one vibration channel against the tacho (order_tracking.hpp).
struct ChannelOrders {
  std::string name;
  char axis = '-';
  std::vector<double> mesh_amplitude;  ///< peak amplitude at orders h x teeth, h = 1..H, unit
  double tsa_rms = 0.0;       ///< RMS of the time-synchronous average (the shaft's own part)
  double residual_rms = 0.0;  ///< RMS of the resampled segment minus its TSA
  std::vector<double> order_spectrum;  ///< peak amplitude at order k / revolutions (if kept)
};

/// Computed order tracking over the segment, when the recording has a tacho.
struct OrderResult {
  std::string source = "tacho";  ///< "tacho", or "mesh_lines" (a speed track from the signal)
  std::string shaft;             ///< the tacho's shaft: GearTrain::rpm_shaft
  int teeth = 0;                 ///< teeth of the gear on that shaft (mesh order = h x teeth)
  int samples_per_rev = 0;
  int revolutions = 0;                  ///< whole revolutions in the segment
  double rpm_min = 0.0, rpm_max = 0.0;  ///< speed track over the segment
  std::vector<ChannelOrders> channels;
  std::vector<double> radial_mesh_amplitude;  ///< sqrt(A_h^2 + A_v^2) per harmonic
};

/// Everything the profile computes for one recording.
struct RecordingResult {
  std::string label;  ///< file name or other identifier
  RecordingMeta meta;
  double sample_rate_hz = 0.0;
  std::size_t n_samples = 0;      ///< record length
  std::size_t segment_begin = 0;  ///< first analysed sample (offset in the record)
  std::size_t segment_end = 0;    ///< one past the last
  double segment_start_s = 0.0;   ///< segment_begin / fs
  double segment_end_s = 0.0;     ///< segment_end / fs
  double gmf_hz = 0.0;            ///< GMF the table was read at; NaN when teeth or rpm are unknown
  double shaft_hz = 0.0;          ///< rotation frequency of the sideband shaft at that speed, Hz
  double nominal_gmf_hz = 0.0;    ///< GMF at the metadata's nominal rpm
  RecordingSpeed speed;
  std::string tacho_channel;          ///< name of the tacho channel used, empty if none
  std::optional<OrderResult> orders;  ///< with a tacho, or orders.speed_track = "mesh_lines"
  double spectrum_df_hz = 0.0;    ///< whole-segment FFT resolution
  double welch_df_hz = 0.0;
  /// The Welch segment and overlap used, samples: the profile's, scaled to this record's rate.
  std::size_t welch_nperseg = 0, welch_noverlap = 0;
  std::vector<ChannelResult> channels;
  int horizontal = -1, vertical = -1, axial = -1;  ///< channel indices from meta.axes; -1 if absent
  double radial_rms = 0.0;            ///< sqrt(rms_h^2 + rms_v^2); NaN if h or v absent
  double radial_velocity_mm_s = 0.0;  ///< sqrt(v_h^2 + v_v^2)
  std::vector<RadialLine> radial_gmf;
  /// 1/3-octave bands of h and v combined (mean squares summed), where both channels have
  /// the band; only resolved bands enter scalar_metrics() ("third_octave.<nominal>hz.radial",
  /// RMS in the signal unit).
  std::vector<OctaveBand> radial_bands;
  std::vector<DesignedFilter> filters;
  std::vector<std::string> notes;  ///< facts a reader must know (bad data handling, lengths)

  /// Named scalar metrics used for trial statistics, e.g. "radial_rms", "rms.x",
  /// "velocity_rms_mm_s.x", "gmf.h1.amplitude.radial". Stable order.
  std::vector<std::pair<std::string, double>> scalar_metrics() const;
};

/// Options that do not change any number, only what is kept.
struct AnalyzeOptions {
  bool keep_amplitude_spectrum = false;  ///< store ChannelResult::amplitude (n/2 + 1 doubles)
  bool keep_order_spectrum = false;      ///< store ChannelOrders::order_spectrum
  /// Threads over the channels of one record (filter groups, then metrics and spectra per
  /// channel). Results are identical for every count; each extra thread holds its own
  /// whole-segment FFT buffer (8 bytes per segment sample).
  int threads = 1;
};

/// Runs `profile` on one recording. The recording is taken by value and filtered in place,
/// so passing it with std::move costs no copy. Steps: quality scan of the whole record;
/// refusal (policy "refuse") if a bad sample's filter-contaminated zone reaches the segment;
/// bad samples bridged by interpolation so they cannot spread NaN; the filter chain over the
/// whole record; trim to the segment; detrend; time metrics, Welch PSD, whole-segment Hann
/// spectrum, GMF table, velocity and bands per channel; radial combination.
/// Throws DataError (bad data under "refuse", wrong rate, segment outside the record) and
/// ConfigError (filter design impossible at this rate).
RecordingResult analyze_recording(const AnalysisProfile& profile, Recording recording,
                                  std::string label, const AnalyzeOptions& options = {});

/// Runs one profile over many recordings and keeps what can be reused between them: the
/// designed filters, the Welch estimator and the whole-segment window, FFT plan and buffer
/// (an hour-long segment's window and buffer are 150 MB each, and first-touching fresh pages
/// costs more than the transform). Reuse happens only when the next recording has the same
/// sample rate and segment length; results are identical either way. Not thread-safe: use one
/// runner per thread.
class ProfileRunner {
 public:
  explicit ProfileRunner(AnalysisProfile profile, AnalyzeOptions options = {});
  ~ProfileRunner();
  ProfileRunner(const ProfileRunner&) = delete;
  ProfileRunner& operator=(const ProfileRunner&) = delete;

  /// analyze_recording() with the cached resources; same contract and exceptions.
  RecordingResult run(Recording recording, std::string label);
  const AnalysisProfile& profile() const noexcept { return profile_; }

 private:
  struct Cache;
  AnalysisProfile profile_;
  AnalyzeOptions options_;
  std::unique_ptr<Cache> cache_;
};

/// Analyses `n` recordings, `threads` at a time, and returns the results in input order.
/// `load(i)` reads recording i (called from the worker threads: it must be thread-safe) and
/// `label(i)` names it. One ProfileRunner per worker keeps plans and buffers between files.
/// With one recording, the threads go to its channels instead (AnalyzeOptions::threads), so
/// the cores are never oversubscribed. Results are identical for every thread count. The
/// first exception (in input order) is rethrown after the workers stop; files after a failed
/// one are not started.
std::vector<RecordingResult> analyze_recordings(
    const AnalysisProfile& profile, AnalyzeOptions options, std::size_t n,
    const std::function<Recording(std::size_t)>& load,
    const std::function<std::string(std::size_t)>& label, int threads);

/// One metric summarised over the trials of a condition.
struct MetricSummary {
  std::string name;
  TrialStats stats;
  bool has_reduction = false;
  Reduction reduction;  ///< against the condition's baseline (trimmed means)
};

/// Trials grouped into one condition.
struct ConditionResult {
  std::string id;  ///< condition_id, or a key built from rpm, load, damper
  bool is_baseline = false;
  std::string baseline_id;              ///< condition compared against; empty if none
  std::vector<std::size_t> recordings;  ///< indices into AnalysisReport::recordings
  double rpm = 0.0;
  std::string damper_kind;
  std::vector<MetricSummary> metrics;
  std::vector<std::string> notes;  ///< baseline choices a reader must know (another speed, none)
};

/// Results of a whole analysis run.
struct AnalysisReport {
  std::string profile_name;
  std::string profile_source;
  std::vector<RecordingResult> recordings;
  std::vector<ConditionResult> conditions;
};

/// Condition key of a recording: meta.condition_id if set, else
/// "rpm<rpm>_load<load>_<damper kind>[_<material>][_fill<ratio>]".
std::string condition_key(const RecordingMeta& meta);

/// Groups results into conditions and computes trial statistics and reductions.
/// `baseline_flags[i]` marks recordings given as the baseline (e.g. --baseline files); if no
/// recording is flagged, conditions whose damper kind is profile.baseline_damper are baselines.
/// Each other condition is compared with the baseline condition at the same rpm. Without one,
/// the only baseline condition at another speed is used with a warning and a note naming both
/// speeds; with several, or when the condition's rpm is unknown, it gets no reduction and a
/// note says why. A condition with a trial count other than profile.expected_trials is
/// summarised anyway and logged as a warning.
AnalysisReport summarize(const AnalysisProfile& profile, std::vector<RecordingResult> results,
                         const std::vector<bool>& baseline_flags);

/// The report as JSON (schema in docs/analysis-json.md). `indent` < 0 gives one line.
std::string report_to_json(const AnalysisReport& report, int indent = 2);
/// A fixed-width terminal table: per file, then per condition.
std::string report_to_table(const AnalysisReport& report);
/// CSV, one row per recording and one per condition metric (documented in the json doc).
std::string report_to_csv(const AnalysisReport& report);

}  // namespace damprig::analysis
