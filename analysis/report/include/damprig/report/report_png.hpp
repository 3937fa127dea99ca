#pragma once
// Rendering each chart of a written report to PNG with headless Chromium, driven by
// web/render_png.mjs (playwright-core from web/node_modules, Debian's /usr/bin/chromium).
#include <filesystem>
#include <string>
#include <vector>

namespace damprig::report {

/// Size and density of the PNGs.
struct PngOptions {
  int width_px = 900;         ///< CSS width of each chart, px
  int height_px = 320;        ///< CSS height of each chart's plotting area, px
  double device_scale = 2.0;  ///< device pixels per CSS px: 2 gives 192 DPI at 96 CSS px/in
  std::string chromium = "/usr/bin/chromium";
  std::string node = "node";
  /// Folder holding render_png.mjs and node_modules; empty: $DAMPRIG_WEB_DIR, else, for an
  /// installed executable P/bin/X, P/share/damprig/web, and for one inside the build tree, the
  /// web/ folder of the source tree the library was built from.
  std::filesystem::path web_dir;
  double timeout_s = 120.0;  ///< whole rendering, s
  /// "png": screenshots of each figure; "svg": vector figures drawn from the chart data by the
  /// report's script (heatmaps keep their raster, embedded).
  std::string format = "png";
};

/// Renders every chart of `html` into `out_dir` (created if missing) as
/// <plot id>-<caption>.<format> and returns the files written, in page order. Throws IoError if node, the script, its
/// node_modules or Chromium is missing, if the page logs an error, or if rendering fails or
/// times out; the message carries the renderer's own error output.
std::vector<std::filesystem::path> render_report_pngs(const std::filesystem::path& html,
                                                      const std::filesystem::path& out_dir,
                                                      const PngOptions& options = {});

}  // namespace damprig::report
