#pragma once
// The command-line flags that describe a loop, shared by every subcommand that runs or
// analyses one, and their translation into the one LoopSpec.
#include <string>

#include <CLI/CLI.hpp>

#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim::cli {

/// Raw flag values (strings where units are parsed by hybridsim, so errors name the flag).
struct LoopOptions {
  std::string loop_file, table_file;
  std::string freq, a, zeta = "0.2";
  std::string frame, aT, duration = "10s";
  bool update = false;
  std::string derivative = "analog", tf, horizon, dac_delay;
  bool no_sample_hold = false;
  std::string conversion_time = "0";
  int adc_bits = 0, dac_bits = 0;
  std::string adc_range = "10", dac_range = "100", noise = "0";
  std::uint64_t seed = 1;
  std::string input = "initial", amplitude = "1", input_freq, x0, xdot0 = "0";
  std::string integrator = "cvode", solver = "adams", rtol, atol;
};

/// Registers the loop flags on `app`.
void add_loop_options(CLI::App& app, LoopOptions& o);

/// Builds and validates the LoopSpec; throws InputError naming the flag.
LoopSpec make_spec(const LoopOptions& o);

}  // namespace hybridsim::cli
