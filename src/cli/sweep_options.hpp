#pragma once
// `hybridsim sweep` and `hybridsim require`: their flags and entry points.
#include <string>

#include <CLI/CLI.hpp>

#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim::cli {

/// Flags of `hybridsim sweep` (strings where hybridsim parses them, so errors name the flag).
struct SweepCommandOptions {
  std::string zeta = "0.05:0.95:0.05", aT = "0.1";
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
  std::string freq, a, zeta = "0.2";
  std::string max_error = "1%";
  DampingErrorKind damping_error = DampingErrorKind::Relative;
  std::string mechanisms = "all", tf_ratio = "0.5";
  std::string json;
  bool quiet = false;
};

CLI::App* add_sweep_command(CLI::App& app, SweepCommandOptions& o);
int sweep_command(const SweepCommandOptions& o);

CLI::App* add_require_command(CLI::App& app, RequireCommandOptions& o);
int require_command(const RequireCommandOptions& o);

/// "1%" -> 0.01, "0.01" -> 0.01; throws InputError "FLAG: ..." unless 0 < value < 1.
double parse_fraction(const std::string& text, const std::string& flag);

}  // namespace hybridsim::cli
