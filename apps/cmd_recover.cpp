// damprig recover: a damaged recording's committed rows, gaps, block table and metadata into a
// new clean file; the damaged file is only read.
#include <iostream>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_outputs.hpp"
#include "cli_support.hpp"
#include "damprig/acquisition/recover.hpp"
#include "damprig/common/errors.hpp"
#include "damprig/common/log.hpp"

namespace damprig::cli {
namespace {

struct RecoverOptions {
  std::string input;
  std::string output;
  bool force = false;
};

nlohmann::json recovery_json(const acquisition::RecoveryReport& r) {
  return {{"input", r.input.string()},
          {"output", r.output.string()},
          {"state", r.state},
          {"file_bytes", r.file_bytes},
          {"expected_bytes", r.expected_bytes},
          {"sample_rate_hz", r.sample_rate_hz},
          {"rows_committed", r.rows_committed},
          {"rows_recovered", r.rows_recovered},
          {"rows_lost", r.rows_lost},
          {"seconds_recovered",
           r.sample_rate_hz > 0 ? static_cast<double>(r.rows_recovered) / r.sample_rate_hz : 0.0},
          {"gaps_recovered", r.gaps_recovered},
          {"blocks_recovered", r.blocks_recovered},
          {"blocks_lost", r.blocks_lost},
          {"notes", r.notes}};
}

void run(const RecoverOptions& o, const GlobalOptions& global) {
  guard_output(o.output, OutputKind::kRecording, {o.input}, o.force);
  const auto r = acquisition::recover_recording(o.input, o.output);
  if (r.rows_lost > 0 || r.blocks_lost > 0) {
    log_warning(fmt::format("{}: {} committed rows and {} block rows lay past the truncation and "
                            "are lost",
                            o.input, r.rows_lost, r.blocks_lost));
  }
  if (global.json) {
    std::cout << recovery_json(r).dump(2) << '\n';
    return;
  }
  if (global.quiet) return;
  const double s = r.sample_rate_hz > 0 ? static_cast<double>(r.rows_recovered) / r.sample_rate_hz
                                        : 0.0;
  const char* state = r.state == "truncated" ? "truncated"
                      : r.state == "clean"   ? "closed cleanly (nothing was damaged)"
                                             : "not closed by its writer";
  fmt::print("{}: {}", o.input, state);
  if (r.state == "truncated") {
    fmt::print(" ({} of {} bytes)", r.file_bytes, r.expected_bytes);
  }
  fmt::print("\n{}: {} rows ({:.3f} s) of {} committed, {} gaps, {} block rows recovered; {} "
             "rows lost\n",
             o.output, r.rows_recovered, s, r.rows_committed, r.gaps_recovered,
             r.blocks_recovered, r.rows_lost);
  for (const auto& n : r.notes) fmt::print("  note: {}\n", n);
}

void add_recover_command(CLI::App& app, GlobalOptions& global) {
  auto o = std::make_shared<RecoverOptions>();
  auto* cmd = app.add_subcommand(
      "recover", "Salvage a damaged HDF5 recording (killed writer, full disk) into a new file");
  cmd->add_option("input", o->input, "The damaged recording (only read)")->required();
  cmd->add_option("-o,--output", o->output, "The recovered recording (.h5)")->required();
  cmd->add_flag("-f,--force", o->force, "Replace an existing output (never the input)");
  cmd->footer(
      "Every committed row, the gap table, the block table and the metadata that survive are "
      "written to a clean file; what was lost is reported. docs/file-format.md "
      "\"Recovering a damaged file\".");
  cmd->callback([o, &global] { run(*o, global); });
}

}  // namespace
DAMPRIG_COMMAND("12-recover", add_recover_command);
}  // namespace damprig::cli
