#include "cli_measured.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "damprig/acquisition/recording_io.hpp"
#include "damprig/acquisition/uff.hpp"
#include "damprig/calibration/recording_features.hpp"
#include "damprig/calibration/sha256.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"
#include "damprig/common/numbers.hpp"
#include "damprig/common/recording.hpp"

namespace damprig::cli {
namespace {
namespace cal = damprig::calibration;
namespace fs = std::filesystem;

nlohmann::json read_json(const std::string& p) {
  std::ifstream in(p);
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw IoError(fmt::format("{}: not valid JSON: {}", p, e.what()));
  }
  return j;
}

// A campaign manifest's trial files, or the path itself.
std::vector<fs::path> measured_files(const std::string& p) {
  if (fs::path(p).extension() != ".json") return {fs::path(p)};
  const nlohmann::json j = read_json(p);
  if (j.value("format", std::string()) != "damprig-campaign") {
    throw IoError(fmt::format("{}: neither a damprig-features file nor a campaign manifest", p));
  }
  std::vector<fs::path> files;
  for (const auto& t : j.at("trials")) {
    files.push_back(fs::path(p).parent_path() / t.at("file").get<std::string>());
  }
  return files;
}
}  // namespace

// Measured inputs: damprig-features files are read as they are; recordings and campaigns go
// through the analysis profile into the same features the rig simulator produces.
cal::MeasuredData load_measured(const std::vector<std::string>& paths, const cal::Simulator& sim,
                                bool refuse_features_files) {
  cal::MeasuredData all;
  std::vector<std::string> recordings;
  for (const auto& p : paths) {
    if (cal::is_features_file(p)) {
      if (refuse_features_files) {
        throw ConfigError(fmt::format("{}: a features file does not say which recordings it came "
                                      "from; give the campaign or its recordings",
                                      p));
      }
      auto d = cal::read_measured_features(p);
      for (auto& f : d.features) all.features.push_back(std::move(f));
      all.sources.push_back({p, cal::sha256_file(p)});
    } else {
      recordings.push_back(p);
    }
  }
  if (!recordings.empty()) {
    const auto* source = dynamic_cast<const cal::RecordingFeatureSource*>(&sim);
    if (source == nullptr) {
      throw ConfigError(
          fmt::format("calibrate: {}: the scene's simulator ({}) takes measured "
                      "features files, not recordings",
                      recordings.front(), sim.description()));
    }
    // A campaign manifest stands for its trial files.
    std::vector<fs::path> files;
    for (const auto& p : recordings) {
      if (fs::path(p).extension() == ".json") all.sources.push_back({p, cal::sha256_file(p)});
      for (auto& f : measured_files(p)) files.push_back(std::move(f));
    }
    std::vector<cal::TrialMetrics> trials;
    for (const auto& f : files) {
      all.sources.push_back({f.string(), cal::sha256_file(f)});
      trials.push_back(source->trial_metrics(acquisition::read_recording(f), f.string()));
    }
    auto from_recordings = cal::assemble_measured(trials, source->ratio_to_baseline());
    for (auto& f : from_recordings.features) all.features.push_back(std::move(f));
  }
  cal::compute_statistics(all);
  return all;
}

std::vector<double> measured_speeds(const std::vector<std::string>& paths) {
  // A manifest names each condition's speed: its recordings are read once, later, for their
  // features (which refuse a trial whose own speed matches no condition).
  std::vector<double> rpms;
  for (const auto& p : paths) {
    if (fs::path(p).extension() != ".json") {
      rpms.push_back(acquisition::read_recording(p).meta.operating_point.rpm);
      continue;
    }
    const nlohmann::json j = read_json(p);
    std::set<std::string> recorded;
    for (const auto& t : j.at("trials")) recorded.insert(t.at("condition_id").get<std::string>());
    for (const auto& c : j.at("conditions")) {
      if (recorded.count(c.at("id").get<std::string>()) != 0) rpms.push_back(c.at("rpm").get<double>());
    }
  }
  return rpms;
}

// FRFs from a UFF file (dataset 58, function type 4). Its own namespace: the CLI compiles in
// unity batches, where the anonymous helpers of the other files share the translation unit.
namespace uff_frf {
namespace {
namespace acq = damprig::acquisition;

std::string lowered(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_uff_path(const std::string& path) {
  const std::string ext = lowered(fs::path(path).extension().string());
  return ext == ".uff" || ext == ".unv";
}

std::string response_dof(const acq::UffFunction& f) {
  return acq::uff_dof_name(f.response_node, f.response_direction);
}

std::string reference_dof(const acq::UffFunction& f) {
  return acq::uff_dof_name(f.reference_node, f.reference_direction);
}

// An FRF as a person recognises it: its DOFs and what ID line 1 calls it.
std::string dofs(const acq::UffFunction& f) {
  return fmt::format("response {} reference {} '{}'", response_dof(f), reference_dof(f), f.id[0]);
}

// The same in a list of candidates, with the line each opens at.
std::string describe(const acq::UffFunction& f) {
  return fmt::format("{} (line {})", dofs(f), f.line);
}

// What the file holds, by function type: "2 FRF (type 4), 1 coherence (type 6)".
std::string holdings(const std::vector<acq::UffFunction>& functions) {
  std::map<int, int> count;
  for (const auto& f : functions) ++count[f.function_type];
  std::vector<std::string> held;
  for (const auto& [type, n] : count) {
    held.push_back(fmt::format("{} {} (type {})", n, acq::uff_function_name(type), type));
  }
  return fmt::format("{}", fmt::join(held, ", "));
}

// A DOF asked for on the command line: the name uff_dof_name gives ("n7_+y"), the same node
// along +axis for a record in -axis (its sign is flipped on read), or an axis letter.
bool dof_matches(int node, int direction, const std::string& want) {
  const std::string w = lowered(want);
  if (w.size() == 1 && w[0] >= 'x' && w[0] <= 'z') return std::abs(direction) == w[0] - 'x' + 1;
  return w == lowered(acq::uff_dof_name(node, direction)) ||
         w == lowered(acq::uff_dof_name(node, std::abs(direction)));
}

// The unit an axis label names in brackets or alone: "Acceleration (g)", "Accel [m/s^2]", "g".
std::string unit_in_label(const std::string& label) {
  std::string l = label;
  while (!l.empty() && l.back() == ' ') l.pop_back();
  if (!l.empty() && (l.back() == ')' || l.back() == ']')) {
    const auto open = l.find_last_of(l.back() == ')' ? '(' : '[');
    if (open != std::string::npos) return acq::uff_unit(l.substr(open + 1, l.size() - open - 2));
  }
  const std::string u = acq::uff_unit(l);
  return u == "g" || u == "m/s^2" ? u : std::string();
}

bool is_force_unit(const std::string& u) {
  const std::string l = lowered(u);
  return l == "n" || l == "newton" || l == "lbf" || l == "lb" || l == "kgf" || l == "kn" ||
         l == "kip" || l == "ozf" || l == "dyn";
}

// The factor from the file's units to (m/s^2)/N, the accelerance damprig fits. Record 9 names
// the response's unit and record 10 the force's, read by the rule the time histories follow
// (acquisition::uff_unit); some writers put the whole ratio in record 9 ("g/N").
double accelerance_factor(const acq::UffFunction& f, const std::string& where,
                          std::vector<std::string>& assumed) {
  std::string num = acq::uff_unit(f.ordinate.unit);
  std::string den = acq::uff_unit(f.denominator.unit);
  if (den.empty()) {
    const auto slash = num.rfind('/');
    if (slash != std::string::npos && is_force_unit(num.substr(slash + 1))) {
      std::string a = num.substr(0, slash);
      if (a.size() > 2 && a.front() == '(' && a.back() == ')') a = a.substr(1, a.size() - 2);
      den = acq::uff_unit(num.substr(slash + 1));
      num = acq::uff_unit(a);
    }
  }
  const std::string at = fmt::format("{}:{}: FRF {}", where, f.line, dofs(f));
  const char* source = "record 9";
  if (num.empty()) {
    num = unit_in_label(f.ordinate.label);
    if (!num.empty()) source = "the axis label of record 9";
  }
  double factor = 1.0;
  if (num == "g") {
    factor = kStandardGravity;
  } else if (num.empty()) {
    // No label: the recording's rule (m/s^2 for a response without units), for the data types
    // an accelerance can carry.
    const int t = f.ordinate.data_type;
    if (t != 0 && t != 1 && t != 12) {
      throw DataError(fmt::format("{}: response data type {} (record 9) without units label: "
                                  "damprig reads accelerance FRFs (data type 12, acceleration, "
                                  "in m/s^2 or g per N)",
                                  at, t));
    }
    assumed.push_back("response in m/s^2 (record 9 has no units label)");
  } else if (num != "m/s^2") {
    throw DataError(fmt::format("{}: response unit '{}' ({}, data type {}): damprig reads "
                                "accelerance FRFs, acceleration in m/s^2 or g per N",
                                at, num, source, f.ordinate.data_type));
  }
  if (den.empty()) {
    const int t = f.denominator.data_type;
    if (t != 0 && t != 1 && t != 13) {
      throw DataError(fmt::format("{}: denominator data type {} (record 10) without units "
                                  "label: an accelerance FRF is per excitation force (data type "
                                  "13) in N",
                                  at, t));
    }
    // Data type 13 is a force, and a force without units is N (the recording's rule).
    if (t != 13) assumed.push_back("per N (record 10 has no units label)");
  } else if (den != "N") {
    throw DataError(fmt::format("{}: force unit '{}' (record 10): damprig reads FRFs per N; "
                                "export the FRF in SI units (m/s^2 or g per N)",
                                at, den));
  }
  return factor;
}

// The frequencies of a function's abscissa, which must be frequency in Hz, >= 0 and strictly
// increasing.
std::vector<double> frequencies(const acq::UffFunction& f, const std::string& where) {
  const std::string at = fmt::format("{}:{}: FRF {}", where, f.line, dofs(f));
  const std::string unit = acq::uff_unit(f.abscissa.unit);
  const int t = f.abscissa.data_type;
  if (unit.empty() ? (t != 0 && t != 1 && t != 18) : lowered(unit) != "hz") {
    throw DataError(fmt::format("{}: abscissa in '{}' (record 8, data type {}): an FRF's "
                                "abscissa must be frequency in Hz",
                                at, unit.empty() ? f.abscissa.unit : unit, t));
  }
  if (f.n_points < 2) {
    throw DataError(fmt::format("{}: {} point: an FRF needs at least 2", at, f.n_points));
  }
  std::vector<double> hz(f.n_points);
  for (std::size_t k = 0; k < f.n_points; ++k) {
    hz[k] = f.even ? f.abscissa_min + static_cast<double>(k) * f.abscissa_increment : f.x[k];
    if (!std::isfinite(hz[k]) || hz[k] < 0.0) {
      throw DataError(fmt::format("{}: frequency {:g} Hz at point {}: must be finite and >= 0",
                                  at, hz[k], k + 1));
    }
    if (k > 0 && !(hz[k] > hz[k - 1])) {
      throw DataError(fmt::format("{}: frequency {:g} Hz at point {} does not increase (the "
                                  "point before has {:g} Hz): an FRF's frequencies must be "
                                  "strictly increasing",
                                  at, hz[k], k + 1, hz[k - 1]));
    }
  }
  return hz;
}

bool same_abscissa(const acq::UffFunction& a, const acq::UffFunction& b) {
  if (a.n_points != b.n_points || a.even != b.even) return false;
  // Both were printed from the same numbers, though perhaps with other digits (E13.5 in
  // record 7 against a writer's wider fields): equal to a part in 1e6.
  const auto close = [](double x, double y, double scale) {
    return std::abs(x - y) <= 1e-6 * scale;
  };
  if (a.even) {
    const double span = a.abscissa_increment * static_cast<double>(a.n_points);
    return close(a.abscissa_increment, b.abscissa_increment, a.abscissa_increment) &&
           close(a.abscissa_min, b.abscissa_min, span);
  }
  for (std::size_t k = 0; k < a.n_points; ++k) {
    if (!close(a.x[k], b.x[k], std::max(std::abs(a.x[k]), std::abs(a.x.back())))) return false;
  }
  return true;
}

// The ordinary coherence (type 6) of the FRF's DOFs on its abscissa, if the file has one.
std::vector<double> coherence_of(const std::vector<acq::UffFunction>& functions,
                                 const acq::UffFunction& frf, const std::string& where) {
  std::vector<const acq::UffFunction*> found;
  for (const auto& g : functions) {
    if (g.function_type != 6 || g.response_node != frf.response_node ||
        std::abs(g.response_direction) != std::abs(frf.response_direction) ||
        g.reference_node != frf.reference_node ||
        std::abs(g.reference_direction) != std::abs(frf.reference_direction)) {
      continue;
    }
    if (!same_abscissa(g, frf)) {
      log_info(fmt::format("{}:{}: the coherence of {} / {} has another abscissa than the FRF "
                           "(line {}): not carried",
                           where, g.line, response_dof(g), reference_dof(g), frf.line));
      continue;
    }
    found.push_back(&g);
  }
  if (found.empty()) return {};
  if (found.size() > 1) {
    throw DataError(fmt::format("{}: two coherence functions (lines {} and {}) for the FRF "
                                "{}: keep one",
                                where, found[0]->line, found[1]->line, describe(frf)));
  }
  const acq::UffFunction& g = *found.front();
  for (std::size_t k = 0; k < g.re.size(); ++k) {
    // Non-finite values (a DC bin) are kept: the FRF file leaves such rows out.
    if (std::isfinite(g.re[k]) && (g.re[k] < 0.0 || g.re[k] > 1.0)) {
      throw DataError(fmt::format("{}:{}: coherence {:g} at point {} is outside [0, 1]", where,
                                  g.line, g.re[k], k + 1));
    }
  }
  return g.re;
}

// The FRF of a UFF file chosen by the response and reference DOFs.
analysis::FrequencyResponse read(const FrfInput& in,
                                 const std::vector<acq::UffFunction>& functions) {
  const std::string& where = in.path;
  std::vector<const acq::UffFunction*> frfs, chosen;
  for (const auto& f : functions) {
    if (f.function_type == 4) frfs.push_back(&f);
  }
  for (const acq::UffFunction* f : frfs) {
    if (!in.response_channel.empty() &&
        !dof_matches(f->response_node, f->response_direction, in.response_channel)) {
      continue;
    }
    if (!in.force_channel.empty() &&
        !dof_matches(f->reference_node, f->reference_direction, in.force_channel)) {
      continue;
    }
    chosen.push_back(f);
  }
  std::vector<std::string> list;
  for (const acq::UffFunction* f : chosen.empty() ? frfs : chosen) list.push_back(describe(*f));
  const std::string asked = fmt::format(
      "{}{}{}", in.response_channel.empty() ? "" : "response " + in.response_channel,
      !in.response_channel.empty() && !in.force_channel.empty() ? " and " : "",
      in.force_channel.empty() ? "" : "reference " + in.force_channel);
  if (chosen.empty()) {
    throw DataError(fmt::format("{}: no FRF with {}; the file's FRFs: {}", where, asked,
                                fmt::join(list, "; ")));
  }
  if (chosen.size() > 1) {
    throw DataError(fmt::format(
        "{}: {} FRFs{}: {}; choose one by its response DOF or axis (damprig frf "
        "--response-channel, and --force-channel for the reference), or write it with `damprig "
        "frf {} --response-channel DOF -o H.csv` for identify --frf",
        where, chosen.size(), asked.empty() ? "" : " with " + asked, fmt::join(list, "; "),
        where));
  }
  const acq::UffFunction& f = *chosen.front();
  if (!f.is_complex()) {
    throw DataError(fmt::format("{}:{}: FRF {} has a real ordinate (record 7 type {}): an FRF "
                                "needs complex values (ordinate type 5 or 6)",
                                where, f.line, dofs(f), f.ordinate_type));
  }
  std::vector<std::string> assumed;
  const double factor = accelerance_factor(f, where, assumed);
  // A DOF along -axis measures the negative of the +axis quantity (response) or was driven by
  // the negative of the +axis force (reference): each flips the sign of H, so that the FRF
  // read is the one between +axis response and +axis force, as every damprig channel points.
  const double sign = (f.response_direction < 0 ? -1.0 : 1.0) *
                      (f.reference_direction < 0 ? -1.0 : 1.0);
  analysis::FrequencyResponse r;
  r.frequency_hz = frequencies(f, where);
  r.h1.resize(f.n_points);
  for (std::size_t k = 0; k < f.n_points; ++k) {
    r.h1[k] = sign * factor * std::complex<double>(f.re[k], f.im[k]);
  }
  r.coherence = coherence_of(functions, f, where);
  r.estimator = "uff58";
  r.averages = 0;  // dataset 58 does not say how many averages the FRF took
  if (!assumed.empty()) {
    log_warning(fmt::format("{}:{}: FRF {}: {} assumed", where, f.line, dofs(f),
                            fmt::join(assumed, ", ")));
  }
  log_info(fmt::format("{}: UFF FRF {}: {} points, {:g}-{:g} Hz{}{}{}", where, describe(f),
                       f.n_points, r.frequency_hz.front(), r.frequency_hz.back(),
                       factor != 1.0 ? fmt::format(", x {:g} to (m/s^2)/N", factor) : "",
                       sign < 0 ? ", sign flipped to +axis response per +axis force" : "",
                       r.coherence.empty() ? ", no coherence" : ", with its coherence"));
  return r;
}

}  // namespace
}  // namespace uff_frf

namespace {

// The FRF estimated from a recording's force and response channels.
analysis::FrequencyResponse estimate_from_recording(const FrfInput& in, const Recording& rec) {
  const SignalBlock& d = rec.data;
  int force = -1, response = -1;
  for (std::size_t c = 0; c < d.n_channels(); ++c) {
    const auto& info = d.info(c);
    const bool match =
        in.force_channel.empty() ? info.unit == "N" : info.name == in.force_channel;
    if (!match) continue;
    if (force >= 0) {
      throw DataError(fmt::format("{}: channels {} and {} could both be the force; name one "
                                  "with --force-channel",
                                  in.path, d.info(static_cast<std::size_t>(force)).name,
                                  info.name));
    }
    force = static_cast<int>(c);
  }
  if (force < 0) {
    throw DataError(fmt::format("{}: no force channel ({}): a hammer test records the "
                                "hammer's force beside the response",
                                in.path,
                                in.force_channel.empty() ? "no channel in N"
                                                         : "no channel " + in.force_channel));
  }
  const std::string want =
      in.response_channel.empty() ? std::string(1, rec.meta.axes.vertical) : in.response_channel;
  for (std::size_t c = 0; c < d.n_channels(); ++c) {
    const auto& info = d.info(c);
    if (static_cast<int>(c) == force) continue;
    if (info.name == want || (want.size() == 1 && info.axis == want[0])) {
      response = static_cast<int>(c);
      break;
    }
  }
  if (response < 0) {
    throw DataError(fmt::format("{}: no response channel '{}' (name or axis letter)", in.path,
                                want));
  }
  analysis::FrfSpec spec = in.spec;
  spec.record_samples =
      static_cast<std::size_t>(std::llround(in.record_s * d.sample_rate_hz()));
  try {
    return analysis::estimate_frf(d.channel(static_cast<std::size_t>(force)),
                                  d.channel(static_cast<std::size_t>(response)),
                                  d.sample_rate_hz(), spec);
  } catch (const DataError& e) {
    throw DataError(fmt::format("{}: {}", in.path, e.what()));
  }
}

}  // namespace

analysis::FrequencyResponse load_frf(const FrfInput& in) {
  if (fs::path(in.path).extension() == ".csv") {
    // A CSV is an FRF file when its header names the FRF's columns; a recording exported as
    // CSV has channel columns instead and goes through the estimator like any recording.
    std::ifstream f(in.path);
    std::string line;
    while (std::getline(f, line) && (line.empty() || line[0] == '#')) {
    }
    if (line.find("frequency_hz") != std::string::npos) return analysis::read_frf_csv(in.path);
  }
  if (uff_frf::is_uff_path(in.path)) {
    // A UFF file holds the FRFs its software estimated, or a hammer test's time histories.
    const auto functions = acquisition::read_uff_functions(in.path);
    const bool has_frf = std::any_of(functions.begin(), functions.end(),
                                     [](const auto& f) { return f.function_type == 4; });
    if (has_frf) return uff_frf::read(in, functions);
    const bool has_time =
        std::any_of(functions.begin(), functions.end(),
                    [](const auto& f) { return acquisition::uff_is_time_history(f); });
    if (!has_time) {
      if (functions.empty()) {
        throw DataError(
            fmt::format("{}: no dataset 58 (function at nodal DOF) in the file", in.path));
      }
      const bool transmissibility = std::any_of(
          functions.begin(), functions.end(), [](const auto& f) { return f.function_type == 5; });
      throw DataError(fmt::format(
          "{}: no FRF (dataset 58 function type 4) and no time history in the file; it holds "
          "{}{}",
          in.path, uff_frf::holdings(functions),
          transmissibility ? ". A transmissibility (type 5) is a response per response, not "
                             "per force: only FRFs of type 4 are read"
                           : ""));
    }
    // The time histories as read_recording gives them (g to m/s^2 included), parsed once.
    Recording rec = acquisition::uff_recording(functions, in.path);
    acquisition::apply_read_options(rec, {}, in.path);
    return estimate_from_recording(in, rec);
  }
  return estimate_from_recording(in, acquisition::read_recording(in.path));
}

}  // namespace damprig::cli
