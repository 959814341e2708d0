#pragma once
// Registration and execution of hybridsim's subcommands.
#include <CLI/CLI.hpp>

#include "loop_options.hpp"

namespace hybridsim::cli {

/// Options of `hybridsim run`.
struct RunOptions {
  LoopOptions loop;
  std::string clock = "virtual";
  std::string csv, json;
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
};

/// `hybridsim run`.
int run_command(const RunOptions& o);

}  // namespace hybridsim::cli
