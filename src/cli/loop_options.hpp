#pragma once
// The command-line flags that describe a loop, shared by every subcommand that runs or
// analyses one, and their translation into the one LoopSpec.
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim::cli {

/// Flag values: enums checked by the parser, strings where hybridsim parses units (so
/// errors name the flag).
struct LoopOptions {
  std::string loop_file, table_file;
  std::string freq, a, zeta = "0.2";
  std::string frame, aT, duration = "10s";
  bool update = false;
  Derivative derivative = Derivative::Analog;
  std::string tf, horizon, dac_delay;
  bool no_sample_hold = false;
  std::string conversion_time = "0";
  int adc_bits = 0, dac_bits = 0;
  std::string adc_range = "10", dac_range = "100", noise = "0";
  std::uint64_t seed = 1;
  InputSpec::Kind input = InputSpec::Kind::Initial;
  std::string amplitude = "1", input_freq, x0, xdot0 = "0";
  SolverSpec::Integrator integrator = SolverSpec::Integrator::Cvode;
  SolverSpec::Method solver = SolverSpec::Method::Adams;
  std::string rtol, atol;
  /// The parser these were read by (add_loop_options sets it): a loop file's settings
  /// apply only to the flags the command line did not give.
  const CLI::App* app = nullptr;
};

/// Registers the loop flags on `app`, with their relations (--freq or --a, --frame or
/// --aT, --loop excludes the built-in loop's flags, the updating flags need --update).
void add_loop_options(CLI::App& app, LoopOptions& o);

/// Builds and validates the LoopSpec; throws InputError naming the flag (or the loop
/// file's key that gave its value). runs = false (theory): the frame may exceed the
/// duration, which nothing uses.
LoopSpec make_spec(const LoopOptions& o, bool runs = true);

/// "--loop F --table G": the files the loop came from, for messages (empty for the
/// built-in loop without a table).
std::string loop_origin(const LoopOptions& o);

}  // namespace hybridsim::cli
