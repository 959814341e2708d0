#include "commands.hpp"

#include <algorithm>
#include <string>

#include "hybridsim/spec/errors.hpp"
#include "value_types.hpp"

namespace hybridsim::cli {

namespace {

// The loop flags that `theory` accepts through the shared loop options but that do not
// enter the prediction (the linearised loop's frame-to-frame map): refused, so that nobody
// believes the prediction accounts for them.
constexpr const char* kIgnoredByTheory[] = {"--adc-bits",  "--dac-bits",   "--adc-range", "--dac-range",
                                            "--noise",     "--seed",       "--duration",  "--integrator",
                                            "--solver",    "--rtol",       "--atol",      "--input",
                                            "--amplitude", "--input-freq", "--x0",        "--xdot0"};

// Not in theory's --help (an empty group hides an option), but still parsed, so that
// giving one gets refuse_ignored_by_theory's reason rather than "no such flag".
void hide_ignored_by_theory(CLI::App& theory) {
  for (const char* flag : kIgnoredByTheory)
    if (CLI::Option* o = theory.get_option_no_throw(flag)) o->group("");
}

void refuse_ignored_by_theory(const CLI::App& theory) {
  for (const char* flag : kIgnoredByTheory)
    if (theory.count(flag))
      throw InputError(
          std::string(flag) +
          ": not used by theory (the prediction is the linear loop's, without quantization, noise, "
          "forcing or integrator); give it to run");
}

}  // namespace

Commands::Commands(CLI::App& app) {
  run_ = app.add_subcommand("run", "Run the loop (the default subcommand)");
  add_loop_options(*run_, run_opts_.loop);
  const char* out = "Output";
  // The clock's text (clock.hpp) becomes the enum here, at the edge.
  run_->add_option_function<std::string>(
          "--clock",
          [this](const std::string& v) {
            const auto c = parse_clock(v);
            if (!c)
              throw CLI::ValidationError("--clock", "unknown value '" + v + "' (choose realtime, virtual)");
            run_opts_.clock = *c;
          },
          "realtime: the frames at the wall-clock rate, timing reported | virtual: deterministic, as fast as "
          "possible (default realtime)")
      ->type_name("CLOCK")
      ->group(out);
  add_realtime_options(*run_, run_opts_.rt);
  run_->add_option("--csv", run_opts_.csv, "Write one row per frame to FILE ('-' for stdout)")
      ->group(out)
      ->type_name(kFile);
  run_->add_option("--json", run_opts_.json, "Write the summary JSON to FILE ('-' for stdout)")
      ->group(out)
      ->type_name(kFile);
  run_->add_flag("--quiet,-q", run_opts_.quiet, "No human-readable summary")->group(out);
  add_measure_options(*run_, run_opts_);
  add_lcm_options(*run_, run_opts_.lcm);
  std::string run_footer =
      "Examples:\n"
      "  hybridsim --frame 1.6ms --update                 the paper's loop, 1 Hz, zeta 0.2, rate updating\n"
      "  hybridsim --freq 2Hz --zeta 0.5 --frame 10ms --csv frames.csv\n"
      "  hybridsim --update --derivative filtered --tf 0.8ms --json -\n"
      "  hybridsim --no-sample-hold --conversion-time 100us --adc-bits 12 --adc-range 10\n"
      "  hybridsim --loop docs/examples/soft-spring.json --integrator exact\n"
      "  hybridsim run --clock virtual --loop docs/examples/two-modes.json --mode 2 --measure-channel x2\n"
      "Exit codes: 0 ok, 1 the run failed (diverged, solver failure), 2 bad input.\n";

  theory_ =
      app.add_subcommand("theory", "Predict the loop's damping and frequency (Z-transform theory, no run)");
  add_loop_options(*theory_, theory_opts_.loop);
  hide_ignored_by_theory(*theory_);
  theory_
      ->add_option("--op", theory_opts_.op,
                   "Operating point for linearising the tables: x=0.5,xdot=0 (default all 0)")
      ->group("Output")
      ->type_name("NAME=VALUE,...");
  theory_->add_option("--json", theory_opts_.json, "Write the prediction JSON to FILE ('-' for stdout)")
      ->group("Output")
      ->type_name(kFile);
  theory_->add_flag("--quiet,-q", theory_opts_.quiet, "No human-readable output")->group("Output");
  theory_->footer(
      "Examples:\n"
      "  hybridsim theory --aT 0.1 --zeta 0.2               the paper's example, no updating\n"
      "  hybridsim theory --aT 0.1 --update --json -\n"
      "  hybridsim theory --loop docs/examples/soft-spring.json --op x=1 --frame 20ms\n"
      "Exit codes: 0 ok (an unstable loop too: the verdict says so), 2 bad input.");

  analyze_ = add_analyze_command(app, analyze_opts_);
  sweep_ = add_sweep_command(app, sweep_opts_);
  require_ = add_require_command(app, require_opts_);
  plant_ = add_plant_command(app, plant_opts_);
  digital_ = add_digital_command(app, digital_opts_);
  fmu_ = add_fmu_command(app, fmu_opts_);

  // run's help is also the top-level help (`hybridsim --help`): it lists every subcommand.
  run_footer += "Subcommands (hybridsim SUBCOMMAND --help for each):\n";
  for (const CLI::App* s : app.get_subcommands([](const CLI::App*) { return true; })) {
    std::string name = s->get_name();
    name.resize(std::max<std::size_t>(name.size(), 9), ' ');
    run_footer += "  " + name + " " + s->get_description() + "\n";
  }
  run_footer.pop_back();
  run_->footer(run_footer);
}

int Commands::execute() {
  if (run_->parsed()) return run_command(run_opts_);
  if (theory_->parsed()) {
    refuse_ignored_by_theory(*theory_);
    return theory_command(theory_opts_);
  }
  if (analyze_->parsed()) return analyze_command(analyze_opts_);
  if (sweep_->parsed()) return sweep_command(sweep_opts_);
  if (require_->parsed()) return require_command(require_opts_);
  if (plant_->parsed()) return plant_command(plant_opts_);
  if (digital_->parsed()) return digital_command(digital_opts_);
  if (fmu_->parsed()) return fmu_command(fmu_opts_);
  return 2;
}

}  // namespace hybridsim::cli
