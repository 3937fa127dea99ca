#include "damprig/acquisition/block_table.hpp"

#include <algorithm>
#include <cmath>

namespace damprig::acquisition {
namespace {

struct Line {
  bool ok = false;
  double slope = 0.0;      // seconds per sample
  double intercept = 0.0;  // seconds, at x = 0 (relative to the first point)
  double x0 = 0.0;         // x of the first point
};

// Least squares y = intercept + slope * x on (x - x0, y - y0); centred sums keep the
// nanosecond clock values (1e18 for CLOCK_REALTIME) from swamping the fit.
template <typename GetX, typename GetY>
Line fit_line(const std::vector<BlockRecord>& rows, const std::vector<std::size_t>& use, GetX gx,
              GetY gy) {
  Line l;
  if (use.size() < 2) return l;
  l.x0 = static_cast<double>(gx(rows[use.front()]));
  const std::int64_t y0 = gy(rows[use.front()]);
  const double n = static_cast<double>(use.size());
  double sx = 0, sy = 0;
  for (std::size_t i : use) {
    sx += static_cast<double>(gx(rows[i])) - l.x0;
    sy += static_cast<double>(gy(rows[i]) - y0) * 1e-9;
  }
  const double mx = sx / n, my = sy / n;
  double sxx = 0, sxy = 0;
  for (std::size_t i : use) {
    const double dx = static_cast<double>(gx(rows[i])) - l.x0 - mx;
    const double dy = static_cast<double>(gy(rows[i]) - y0) * 1e-9 - my;
    sxx += dx * dx;
    sxy += dx * dy;
  }
  if (!(sxx > 0)) return l;
  l.slope = sxy / sxx;
  l.intercept = my - l.slope * mx;
  l.ok = l.slope > 0 && std::isfinite(l.slope);
  return l;
}

}  // namespace

RateFit fit_sample_rate(const BlockTable& table) {
  RateFit f;
  f.nominal_rate_hz = table.nominal_rate_hz;
  const auto& rows = table.blocks;
  std::vector<std::size_t> host, device;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].length <= 0) continue;
    if (rows[i].time.host_mono_ns != 0) host.push_back(i);
    if (rows[i].has_device_time()) device.push_back(i);
  }
  const auto end_index = [](const BlockRecord& b) { return b.start_index + b.length; };
  const auto mono = [](const BlockRecord& b) { return b.time.host_mono_ns; };
  const Line h = fit_line(rows, host, end_index, mono);
  if (h.ok) {
    f.ok = true;
    f.n_blocks = static_cast<std::int64_t>(host.size());
    f.span_s = static_cast<double>(rows[host.back()].time.host_mono_ns -
                                   rows[host.front()].time.host_mono_ns) *
               1e-9;
    f.rate_hz = 1.0 / h.slope;
    f.ppm = table.nominal_rate_hz > 0 ? (f.rate_hz / table.nominal_rate_hz - 1.0) * 1e6 : 0.0;
    double ss = 0, mx = 0;
    const std::int64_t y0 = rows[host.front()].time.host_mono_ns;
    for (std::size_t i : host) {
      const double x = static_cast<double>(end_index(rows[i])) - h.x0;
      const double y = static_cast<double>(rows[i].time.host_mono_ns - y0) * 1e-9;
      const double r = y - (h.intercept + h.slope * x);
      ss += r * r;
      mx = std::max(mx, std::abs(r));
    }
    f.residual_rms_s = std::sqrt(ss / static_cast<double>(host.size()));
    f.residual_max_s = mx;
  }
  // The device stamps a block's first sample.
  const auto start_index = [](const BlockRecord& b) { return b.start_index; };
  const auto dev = [](const BlockRecord& b) { return b.time.device_time_ns; };
  const Line d = fit_line(rows, device, start_index, dev);
  if (d.ok) {
    f.device_ok = true;
    f.device_rate_hz = 1.0 / d.slope;
    f.device_ppm =
        table.nominal_rate_hz > 0 ? (f.device_rate_hz / table.nominal_rate_hz - 1.0) * 1e6 : 0.0;
  }
  return f;
}

}  // namespace damprig::acquisition
