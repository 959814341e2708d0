#pragma once
// `hybridsim sweep` and `hybridsim require`: their flags and entry points.
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim::cli {

/// Flags of `hybridsim sweep` (strings where hybridsim parses them, so errors name the flag).
struct SweepCommandOptions {
  std::string zeta, aT;                ///< defaults 0.05:0.95:0.05 and 0.1 (built-in loop only)
  std::string loop_file, frame, mode;  ///< --loop: frame times and modes instead of zeta and aT
  std::string op;                      ///< --op: a loop with equations linearised there
  std::string mechanisms = "all", tf_ratio = "0.5";
  std::string freq, a;
  SolverSpec::Integrator integrator = SolverSpec::Integrator::Exact;
  bool no_measure = false;
  std::string csv, plot, json;
  std::string threads = "0";
  bool quiet = false;
};

/// Flags of `hybridsim require`.
struct RequireCommandOptions {
  std::string freq, a, zeta;    ///< zeta default 0.2 (built-in loop only)
  std::string loop_file, mode;  ///< --loop FILE and --mode N|all
  std::string op;               ///< --op: a loop with equations linearised there
  std::string max_error = "1%";
  DampingErrorKind damping_error = DampingErrorKind::Relative;
  std::string mechanisms = "all", tf_ratio = "0.5";
  std::string json;
  bool quiet = false;
};

CLI::App* add_sweep_command(CLI::App& app, SweepCommandOptions& o);
int sweep_command(const SweepCommandOptions& o);

/// `sweep --loop`: each mode's errors over the frames (sweep_loop.cpp).
int sweep_loop_command(const SweepCommandOptions& o);

CLI::App* add_require_command(CLI::App& app, RequireCommandOptions& o);
int require_command(const RequireCommandOptions& o);

/// Refuses the built-in loop's flags next to --loop: a loop file has no single a or zeta
/// (`given`: flag name and its value, empty when not given).
void refuse_with_loop(const std::vector<std::pair<std::string, std::string>>& given, const std::string& what);

/// `require --loop`: the per-mode answer, printed and/or written as JSON.
int require_loop_command(const RequireCommandOptions& o);

/// The loop file of require/sweep --loop as a linear loop: a loop with equations
/// linearised at `op` ("alpha=2deg,..."; empty: the file's trim or a trim solve), as
/// theory --loop does; `op` with a linear loop file is refused.
LoopSpec linear_loop_for(const std::string& loop_file, const std::string& op);

/// Registers --op on require and sweep (with --loop; loops with equations).
void add_operating_point_option(CLI::App& app, std::string& op);

}  // namespace hybridsim::cli
