#pragma once
// An analysis profile is the whole procedure of a report as data: which part of the record to
// keep, which filters, windows, Welch parameters, gear-mesh orders, velocity band, octave
// bands, trial statistics and data-quality policy. It is read from a TOML file with the strict
// ConfigReader (configs/analysis/*.toml); the chung2023 profile is also built into the
// library so that a missing file never changes results.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "damprig/analysis/butterworth.hpp"
#include "damprig/analysis/data_quality.hpp"
#include "damprig/analysis/spectrum.hpp"
#include "damprig/analysis/window.hpp"
#include "damprig/common/config.hpp"

namespace damprig::analysis {

/// One Butterworth stage of the profile's filter chain.
struct FilterStage {
  FilterBand band = FilterBand::kHighPass;
  int order = 4;
  std::vector<double> corners_hz;  ///< nominal corner(s) from the profile, Hz
  bool zero_phase = true;          ///< forward-backward (sosfiltfilt) vs causal (sosfilt)
  /// "per_pass": each pass is designed at the corner, so a zero-phase stage is -6 dB there;
  /// "zero_phase_minus3db": per-pass corners moved so the zero-phase gain is -3 dB there.
  std::string corner_definition = "per_pass";
};

/// Which samples of the record are analysed.
struct SegmentSpec {
  std::string mode = "middle";  ///< "middle": centred duration_s; "range": [start_s, end_s)
  double duration_s = 10.0;     ///< middle: length kept, s
  double start_s = 0.0;         ///< range: first second kept
  double end_s = 0.0;           ///< range: end, s (exclusive)
  /// A record whose segment leaves less than the filters' settling on either side: "note"
  /// (analyse, say so with the numbers) or "refuse" (DataError with the numbers).
  std::string short_record = "note";
};

/// The whole procedure. Field defaults are the chung2023 values.
struct AnalysisProfile {
  std::string name = "chung2023";
  std::string description;
  /// Rate the profile's sample counts (Welch nperseg, noverlap) are written for; at any other
  /// rate they scale by fs / sample_rate_hz so that the frequency resolution stays. 0 = as given.
  double sample_rate_hz = 0.0;
  /// Upper edge of the analysis band, Hz: a record needs fs >= 2.56 f_max (the analyser
  /// convention); mesh lines above it are listed as outside the band. 0 = fs / 2.56.
  double f_max_hz = 0.0;
  double record_duration_s = 0.0;  ///< nominal record length (informational), s
  SegmentSpec segment;
  std::vector<FilterStage> filters;
  /// true: all stages form one SOS cascade filtered once (one padding, like scipy applied to
  /// the stacked sos array); false: stages run one after the other. Needs equal zero_phase.
  bool cascade = true;
  Detrend segment_detrend = Detrend::kNone;  ///< applied to the filtered segment
  WindowKind spectrum_window = WindowKind::kHann;
  bool spectrum_periodic = true;
  /// "segment": one FFT of the whole segment; "fast": the first n' <= n samples with n' a
  /// 2-3-5-7-smooth length (stated in the result; makes hour-long segments fast).
  std::string spectrum_length = "segment";
  WelchSpec welch;
  int gmf_harmonics = 4;
  int gmf_band_bins = 2;
  int gmf_sidebands = 1;
  std::string sideband_shaft = "input";  ///< shaft whose rotation spaces the sidebands
  /// Where the mesh frequency comes from: "signal" (the record's own mesh lines, within
  /// +-gmf_speed_search of the nominal speed; the nominal speed when no line is found) or
  /// "nominal" (the nominal bin, as published procedures read it).
  std::string gmf_speed_source = "signal";
  double gmf_speed_search = 0.01;  ///< fraction of the nominal speed searched, (0, 0.2]
  double gmf_min_snr_db = 10.0;    ///< a line's height above its window's median, dB
  /// Order tracking without a tacho: "tacho" (only with one) or "mesh_lines" (a speed track
  /// from the first mesh harmonic in windows of orders_window_s, the first searched within
  /// +-orders_first_search of the nominal speed).
  std::string orders_speed_track = "tacho";
  double orders_window_s = 1.0;
  double orders_first_search = 0.3;
  /// Envelope spectrum per channel (order_tracking.hpp, EnvelopeEstimator): the band
  /// [envelope_band_lo_hz, envelope_band_hi_hz] (0 = the analysis band's f_max) demodulated
  /// in blocks of fs / envelope_resolution_hz samples overlapping by envelope_overlap, bins
  /// kept up to envelope_f_max_hz, lines read at orders 1..envelope_shaft_orders of both shafts.
  bool envelope_enabled = true;
  double envelope_band_lo_hz = 500.0;
  double envelope_band_hi_hz = 0.0;
  double envelope_resolution_hz = 0.25;
  double envelope_overlap = 0.5;
  double envelope_f_max_hz = 500.0;
  int envelope_shaft_orders = 3;
  double velocity_f_lo_hz = 10.0;
  double velocity_f_hi_hz = 1000.0;
  bool third_octave = true;
  double bands_f_lo_hz = 10.0;
  double bands_f_hi_hz = 2000.0;
  double band_reference = 1e-6;  ///< dB reference, m/s^2 (ISO 1683)
  int expected_trials = 5;
  std::string baseline_damper = "equivalent_mass";  ///< DamperConfig::kind of the baseline
  QualitySpec quality;
  std::string quality_policy = "refuse";  ///< "refuse" | "valid_parts"
  double settle_decay = 1e-6;  ///< a bad sample contaminates until the filter decays this far
  std::string source_text;     ///< the TOML text the profile was read from
  std::string source;          ///< file name or "builtin:chung2023"
};

/// Reads a profile from a parsed TOML document. Throws ConfigError with file:line, key path
/// and allowed range for any unknown key, wrong type or value out of range.
AnalysisProfile load_profile(const ConfigDocument& doc);
/// Reads a profile file. Throws IoError / ConfigError.
AnalysisProfile load_profile_file(const std::filesystem::path& path);
/// The text of configs/analysis/chung2023.toml, built into the library at compile time.
std::string_view builtin_chung2023_text() noexcept;
/// load_profile of builtin_chung2023_text().
AnalysisProfile chung2023_profile();

/// The designed filter chain of a profile at a sample rate: one entry per SOS cascade that
/// is actually run (one when cascade = true). Throws ConfigError on an impossible design.
struct DesignedFilter {
  std::string description;  ///< e.g. "highpass 4th order 2 Hz + lowpass ..."
  SosCoefficients sos;
  bool zero_phase = true;
  std::vector<FilterStage> stages;
  std::vector<std::vector<double>> design_corners_hz;  ///< per stage, per-pass corners used
};
std::vector<DesignedFilter> design_filters(const AnalysisProfile& profile, double sample_rate_hz);

}  // namespace damprig::analysis
