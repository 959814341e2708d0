#pragma once
// The end of a run for the CLI: what became of its outputs, and the exit code.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/telemetry/csv_writer.hpp"

namespace hybridsim::cli {

/// What a run lost: one line per output that did not get all its data.
struct RunLosses {
  std::vector<std::string> lines;
  bool any() const { return !lines.empty(); }
};

/// The summary's "outputs": {"csv": {path, rows, rows_lost, complete, error} or null}.
/// Adds the CSV's error, if any, to `losses`.
nlohmann::json outputs_json(const CsvOutcome* csv, RunLosses& losses);

/// Marks a run stopped by `signal` (0: none) in its summary: run.stopped_by_signal,
/// run.signal; and config.frames null for `--duration inf` (it had no frame count).
void mark_stop(nlohmann::json& summary, const RunStats& r, int signal, bool forever);

/// The exit code of a run that ended (docs/robustness.md): 1 when data was lost (each loss
/// printed as "hybridsim: error: ..."), else 128 + the signal for a finite run a signal
/// stopped (0 for `--duration inf`, which only a signal ends), else `code`.
int run_exit_code(const RunLosses& losses, const RunStats& r, int signal, bool forever, int code);

}  // namespace hybridsim::cli
