#pragma once
// Registration and execution of hybridsim's subcommands.
#include <CLI/CLI.hpp>

#include "fmu_command.hpp"
#include "hil_options.hpp"
#include "lcm_options.hpp"
#include "loop_options.hpp"
#include "realtime_options.hpp"
#include "sweep_options.hpp"

namespace hybridsim::cli {

/// Options of `hybridsim run`.
struct RunOptions {
  LoopOptions loop;
  Clock clock = Clock::Realtime;
  RealtimeCliOptions rt;
  std::string csv, json;
  std::string plot;  ///< run --plot FILE (run_plot.hpp)
  /// What to measure: a channel (name or index; empty: channel 0) and a mode of the
  /// continuous loop (number; empty: the dominant one).
  std::string measure_channel, mode;
  bool quiet = false;
  LcmOptions lcm;
};

/// Options of `hybridsim theory`.
struct TheoryCommandOptions {
  LoopOptions loop;
  std::string json, op;
  bool quiet = false;
};

/// Owns every subcommand's options; execute() runs the one the user chose.
class Commands {
 public:
  explicit Commands(CLI::App& app);
  int execute();

 private:
  CLI::App* run_ = nullptr;
  RunOptions run_opts_;
  CLI::App* theory_ = nullptr;
  TheoryCommandOptions theory_opts_;
  CLI::App* analyze_ = nullptr;
  AnalyzeOptions analyze_opts_;
  CLI::App* sweep_ = nullptr;
  SweepCommandOptions sweep_opts_;
  CLI::App* require_ = nullptr;
  RequireCommandOptions require_opts_;
  CLI::App* plant_ = nullptr;
  PlantCommandOptions plant_opts_;
  CLI::App* digital_ = nullptr;
  DigitalCommandOptions digital_opts_;
  CLI::App* fmu_ = nullptr;
  FmuCommandOptions fmu_opts_;
};

/// `hybridsim run`.
int run_command(const RunOptions& o);
/// run's --measure-channel and --mode (run_command.cpp).
void add_measure_options(CLI::App& run, RunOptions& o);
/// `hybridsim theory`.
int theory_command(const TheoryCommandOptions& o);

}  // namespace hybridsim::cli
