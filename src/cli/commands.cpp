#include "commands.hpp"

namespace hybridsim::cli {

Commands::Commands(CLI::App& app) {
  run_ = app.add_subcommand("run", "Run the loop (the default subcommand)");
  add_loop_options(*run_, run_opts_.loop);
  const char* out = "Output";
  run_->add_option("--clock", run_opts_.clock, "virtual: deterministic, as fast as possible (default virtual)")->group(out);
  run_->add_option("--csv", run_opts_.csv, "Write one row per frame to FILE ('-' for stdout)")->group(out);
  run_->add_option("--json", run_opts_.json, "Write the summary JSON to FILE ('-' for stdout)")->group(out);
  run_->add_flag("--quiet,-q", run_opts_.quiet, "No human-readable summary")->group(out);
  run_->footer(
      "Examples:\n"
      "  hybridsim --frame 1.6ms --update                 the paper's loop, 1 Hz, zeta 0.2, rate updating\n"
      "  hybridsim --freq 2Hz --zeta 0.5 --frame 10ms --csv frames.csv\n"
      "  hybridsim --update --derivative filtered --tf 0.8ms --json -\n"
      "  hybridsim --no-sample-hold --conversion-time 100us --adc-bits 12 --adc-range 10\n"
      "  hybridsim --loop docs/examples/pitch.json --integrator exact\n"
      "Exit codes: 0 ok, 1 the run failed (diverged, solver failure), 2 bad input.");
}

int Commands::execute() {
  if (run_->parsed()) return run_command(run_opts_);
  return 2;
}

}  // namespace hybridsim::cli
