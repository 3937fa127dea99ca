#include "damprig/analysis/frf.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "damprig/analysis/real_fft.hpp"
#include "damprig/analysis/window.hpp"
#include "damprig/common/errors.hpp"

namespace damprig::analysis {

namespace {

using cd = std::complex<double>;

// Auto- and cross-spectra summed over the averages; each average's own H1 kept on request.
struct CrossSums {
  std::vector<double> gxx, gyy;
  std::vector<cd> gxy;
  std::size_t n = 0;
  std::vector<std::vector<cd>>* per = nullptr;

  explicit CrossSums(std::size_t bins) : gxx(bins, 0.0), gyy(bins, 0.0), gxy(bins, cd{}) {}
  void add(std::span<const cd> X, std::span<const cd> Y) {
    std::vector<cd> h;
    if (per != nullptr) h.resize(X.size());
    for (std::size_t k = 0; k < X.size(); ++k) {
      gxx[k] += std::norm(X[k]);
      gyy[k] += std::norm(Y[k]);
      gxy[k] += std::conj(X[k]) * Y[k];
      if (per != nullptr) h[k] = std::norm(X[k]) > 0.0 ? Y[k] / X[k] : cd{NAN, NAN};
    }
    if (per != nullptr) per->push_back(std::move(h));
    ++n;
  }
};

FrequencyResponse finish(const CrossSums& s, double df, std::string estimator) {
  FrequencyResponse r;
  r.estimator = std::move(estimator);
  r.averages = s.n;
  const std::size_t nb = s.gxx.size();
  r.frequency_hz.resize(nb);
  r.h1.resize(nb);
  r.h2.resize(nb);
  r.coherence.resize(nb);
  for (std::size_t k = 0; k < nb; ++k) {
    r.frequency_hz[k] = df * static_cast<double>(k);
    const double gxx = s.gxx[k], gyy = s.gyy[k];
    const cd gxy = s.gxy[k];
    // A bin the force never excited has no FRF: NaN, not a division by zero's infinity.
    r.h1[k] = gxx > 0.0 ? gxy / gxx : cd{NAN, NAN};
    r.h2[k] = std::norm(gxy) > 0.0 ? gyy / std::conj(gxy) : cd{NAN, NAN};
    r.coherence[k] = gxx > 0.0 && gyy > 0.0 ? std::norm(gxy) / (gxx * gyy) : NAN;
  }
  return r;
}

bool any_bad(std::span<const std::uint8_t> bad, std::size_t from, std::size_t n) {
  return !bad.empty() &&
         std::any_of(bad.begin() + static_cast<std::ptrdiff_t>(from),
                     bad.begin() + static_cast<std::ptrdiff_t>(from + n),
                     [](std::uint8_t b) { return b != 0; });
}

void require(bool ok, const std::string& field, const std::string& range) {
  if (!ok) throw ConfigError(fmt::format("frf.{}: must be {}", field, range));
}

}  // namespace

FrequencyResponse estimate_frf(std::span<const double> force, std::span<const double> response,
                               double fs, const FrfSpec& spec) {
  if (force.size() != response.size()) {
    throw DataError(fmt::format("FRF: the force has {} samples and the response {}",
                                force.size(), response.size()));
  }
  require(fs > 0.0, "sample_rate_hz", "> 0");
  // Bad samples (NaN from a dropout, or flagged) drop their segment; both channels count.
  std::vector<std::uint8_t> bad(force.size(), 0);
  bool has_bad = false;
  for (std::size_t i = 0; i < force.size(); ++i) {
    if (!std::isfinite(force[i]) || !std::isfinite(response[i])) bad[i] = 1, has_bad = true;
  }
  const std::span<const std::uint8_t> mask =
      has_bad ? std::span<const std::uint8_t>(bad) : std::span<const std::uint8_t>();
  const bool zero_force = std::all_of(force.begin(), force.end(), [](double f) {
    return f == 0.0 || !std::isfinite(f);
  });
  if (zero_force) throw DataError("FRF: the force channel is zero throughout: nothing excited");

  if (spec.method == "welch") {
    const WelchSpec& w = spec.welch;
    require(w.nperseg >= 8, "nperseg", ">= 8");
    require(w.noverlap < w.nperseg, "noverlap", "< nperseg");
    if (force.size() < w.nperseg) {
      throw DataError(fmt::format("FRF: {} samples is shorter than one segment of {}",
                                  force.size(), w.nperseg));
    }
    const auto win = make_window(w.window, w.nperseg, w.periodic);
    RealFft fx(w.nperseg), fy(w.nperseg);
    const std::size_t nb = w.nperseg / 2 + 1, step = w.nperseg - w.noverlap;
    CrossSums s(nb);
    std::size_t skipped = 0;
    for (std::size_t at = 0; at + w.nperseg <= force.size(); at += step) {
      if (any_bad(mask, at, w.nperseg)) {
        ++skipped;
        continue;
      }
      for (auto [fft, src] : {std::pair{&fx, force}, std::pair{&fy, response}}) {
        auto in = fft->input();
        std::copy_n(src.begin() + static_cast<std::ptrdiff_t>(at), w.nperseg, in.begin());
        detrend_inplace(in, w.detrend);
        for (std::size_t i = 0; i < w.nperseg; ++i) in[i] *= win[i];
        fft->execute();
      }
      s.add(fx.spectrum(), fy.spectrum());
    }
    if (s.n == 0) throw DataError("FRF: every segment holds a bad sample");
    auto r = finish(s, fs / static_cast<double>(w.nperseg), "welch");
    r.rejected = skipped;
    return r;
  }
  if (spec.method != "impacts") {
    throw ConfigError(fmt::format("frf.method '{}': must be welch or impacts", spec.method));
  }
  require(spec.record_samples >= 8, "record_samples", ">= 8");
  require(spec.trigger_fraction > 0.0 && spec.trigger_fraction < 1.0, "trigger_fraction",
          "in (0, 1)");
  require(spec.pre_trigger_s >= 0.0, "pre_trigger_s", ">= 0");
  require(spec.force_window_s > 0.0, "force_window_s", "> 0");
  require(spec.response_decay > 0.0 && spec.response_decay <= 1.0, "response_decay", "in (0, 1]");
  const std::size_t n = spec.record_samples;
  const auto pre = static_cast<std::size_t>(std::llround(spec.pre_trigger_s * fs));
  const auto pulse = static_cast<std::size_t>(std::llround(spec.force_window_s * fs));
  require(pre + pulse < n, "force_window_s", "shorter than the record after the pre-trigger");
  double peak = 0.0;
  for (std::size_t i = 0; i < force.size(); ++i)
    if (!bad[i]) peak = std::max(peak, std::abs(force[i]));
  const double trigger = spec.trigger_fraction * peak;
  // The exponential window starts at the trigger (the impact), so it scales the response's
  // poles and nothing else, and reaches response_decay at the record's end.
  const double T = static_cast<double>(n - pre) / fs;
  const double tau = spec.response_decay < 1.0 ? -T / std::log(spec.response_decay) : 0.0;
  std::vector<double> expw(n, 1.0);
  if (tau > 0.0) {
    for (std::size_t i = pre; i < n; ++i)
      expw[i] = std::exp(-static_cast<double>(i - pre) / fs / tau);
  }
  RealFft fx(n), fy(n);
  CrossSums s(n / 2 + 1);
  std::vector<std::vector<cd>> per;
  s.per = &per;
  std::size_t rejected = 0, i = pre;
  while (i < force.size()) {
    if (std::abs(force[i]) < trigger || bad[i]) {
      ++i;
      continue;
    }
    const std::size_t start = i - pre;
    if (start + n > force.size()) break;  // the last hit's record runs past the end
    // A second rise above the trigger after the force window, inside the record: double hit.
    bool doubled = false;
    for (std::size_t k = i + pulse; k < start + n; ++k) {
      if (std::abs(force[k]) >= trigger) {
        doubled = true;
        break;
      }
    }
    if (doubled || any_bad(mask, start, n)) {
      ++rejected;
    } else {
      auto xin = fx.input();
      auto yin = fy.input();
      // The force's offset is read before the hit, so the pulse keeps its own mean.
      double base_f = 0.0, base_y = 0.0;
      for (std::size_t k = 0; k < pre; ++k) {
        base_f += force[start + k];
        base_y += response[start + k];
      }
      if (pre > 0) base_f /= static_cast<double>(pre), base_y /= static_cast<double>(pre);
      for (std::size_t k = 0; k < n; ++k) {
        xin[k] = k < pre + pulse ? force[start + k] - base_f : 0.0;
        yin[k] = (response[start + k] - base_y) * expw[k];
      }
      fx.execute();
      fy.execute();
      s.add(fx.spectrum(), fy.spectrum());
    }
    i = start + n;
  }
  if (s.n == 0) {
    throw DataError(fmt::format("FRF: no usable hammer hit ({} refused as double hits or bad "
                                "samples, trigger {:.4g} = {} of the peak force)",
                                rejected, trigger, spec.trigger_fraction));
  }
  auto r = finish(s, fs / static_cast<double>(n), "impacts");
  r.rejected = rejected;
  r.exponential_tau_s = tau;
  r.per_average = std::move(per);
  return r;
}

FrequencyResponse read_frf_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw IoError(fmt::format("{}: cannot open the FRF file", path.string()));
  FrequencyResponse r;
  r.estimator = "file";
  std::string line;
  int lineno = 0, col_f = -1, col_re = -1, col_im = -1, col_coh = -1;
  bool header = false;
  const auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string f;
    while (std::getline(ss, f, ',')) {
      const auto a = f.find_first_not_of(" \t\r"), b = f.find_last_not_of(" \t\r");
      out.push_back(a == std::string::npos ? std::string() : f.substr(a, b - a + 1));
    }
    return out;
  };
  while (std::getline(in, line)) {
    ++lineno;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos) continue;
    if (line[first] == '#') {
      unsigned long long n = 0;
      if (std::sscanf(line.c_str() + first, "# averages = %llu", &n) == 1) r.averages = n;
      continue;
    }
    const auto fields = split(line);
    if (!header) {
      for (int c = 0; c < static_cast<int>(fields.size()); ++c) {
        const auto& name = fields[static_cast<std::size_t>(c)];
        if (name == "frequency_hz") col_f = c;
        if (name == "re") col_re = c;
        if (name == "im") col_im = c;
        if (name == "coherence") col_coh = c;
      }
      if (col_f < 0 || col_re < 0 || col_im < 0) {
        throw DataError(fmt::format("{}:{}: the header must name frequency_hz, re and im (and "
                                    "optionally coherence); it reads '{}'",
                                    path.string(), lineno, line));
      }
      header = true;
      continue;
    }
    auto number = [&](int c, const char* what) {
      if (c >= static_cast<int>(fields.size())) {
        throw DataError(fmt::format("{}:{}: no {} column", path.string(), lineno, what));
      }
      const std::string& f = fields[static_cast<std::size_t>(c)];
      char* end = nullptr;
      const double v = std::strtod(f.c_str(), &end);
      if (f.empty() || end != f.c_str() + f.size() || !std::isfinite(v)) {
        throw DataError(
            fmt::format("{}:{}: {} '{}' is not a finite number", path.string(), lineno, what, f));
      }
      return v;
    };
    const double f = number(col_f, "frequency_hz");
    if (!r.frequency_hz.empty() && !(f > r.frequency_hz.back())) {
      throw DataError(fmt::format("{}:{}: frequency_hz {:g} does not increase (the row before "
                                  "has {:g}): an FRF's frequencies must be strictly increasing",
                                  path.string(), lineno, f, r.frequency_hz.back()));
    }
    if (f < 0.0) {
      throw DataError(fmt::format("{}:{}: frequency_hz {:g} is negative", path.string(), lineno, f));
    }
    r.frequency_hz.push_back(f);
    r.h1.emplace_back(number(col_re, "re"), number(col_im, "im"));
    if (col_coh >= 0) {
      const double c = number(col_coh, "coherence");
      if (c < 0.0 || c > 1.0) {
        throw DataError(fmt::format("{}:{}: coherence {:g} is outside [0, 1]", path.string(),
                                    lineno, c));
      }
      r.coherence.push_back(c);
    }
  }
  if (!header) throw DataError(fmt::format("{}: no header line (frequency_hz,re,im)", path.string()));
  if (r.frequency_hz.size() < 2) {
    throw DataError(fmt::format("{}: {} rows: an FRF needs at least 2", path.string(),
                                r.frequency_hz.size()));
  }
  return r;
}

void write_frf_csv(const std::filesystem::path& path, const FrequencyResponse& r,
                   const std::string& provenance) {
  std::ofstream out(path);
  out << "# FRF written by damprig: " << provenance << "\n";
  out << "# estimator = " << r.estimator << "\n";
  out << "# averages = " << r.averages << "\n";
  if (r.rejected > 0) out << "# rejected = " << r.rejected << "\n";
  if (r.exponential_tau_s > 0.0) {
    out << fmt::format("# exponential window tau = {:.6g} s (adds 1/(tau omega) to the damping "
                       "ratio)\n",
                       r.exponential_tau_s);
  }
  const bool h2 = r.h2.size() == r.h1.size(), coh = r.coherence.size() == r.h1.size();
  out << "frequency_hz,re,im,magnitude,phase_deg" << (coh ? ",coherence" : "")
      << (h2 ? ",h2_re,h2_im" : "") << "\n";
  for (std::size_t k = 0; k < r.h1.size(); ++k) {
    const cd h = r.h1[k];
    // The DC bin of a hammer record has no response to speak of; NaN rows are left out.
    if (!std::isfinite(h.real()) || !std::isfinite(h.imag())) continue;
    if (coh && !std::isfinite(r.coherence[k])) continue;
    out << fmt::format("{:.10g},{:.10g},{:.10g},{:.10g},{:.6g}", r.frequency_hz[k], h.real(),
                       h.imag(), std::abs(h), std::arg(h) * 180.0 / 3.14159265358979323846);
    if (coh) out << fmt::format(",{:.10g}", r.coherence[k]);
    if (h2) out << fmt::format(",{:.10g},{:.10g}", r.h2[k].real(), r.h2[k].imag());
    out << "\n";
  }
  if (!out) throw IoError(fmt::format("{}: cannot write the FRF file", path.string()));
}

}  // namespace damprig::analysis
