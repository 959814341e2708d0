#pragma once
// --freq / --a, the natural frequency of the built-in loop, shared by run, theory, sweep
// and require so that it is registered and read the same way everywhere.
#include <string>

#include <CLI/CLI.hpp>

namespace hybridsim::cli {

/// The two CLI11 options, so callers can add their own relations (--loop excludes both).
struct FrequencyFlags {
  CLI::Option* freq = nullptr;
  CLI::Option* a = nullptr;
};

/// Registers --freq (with unit) and --a (rad/s, or with unit), which exclude each other.
FrequencyFlags add_frequency_options(CLI::App& app, std::string& freq, std::string& a,
                                     const std::string& freq_help);

/// The natural frequency in rad/s from the raw flag values (default 1 Hz when neither is
/// given); InputError naming the flag when it is not a positive, finite frequency.
double parse_loop_frequency(const std::string& freq, const std::string& a);

}  // namespace hybridsim::cli
