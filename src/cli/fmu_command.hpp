#pragma once
// `hybridsim fmu FILE.fmu`: what an FMU declares, for writing its loop file (docs/fmi.md).
#include <string>

#include <CLI/CLI.hpp>

namespace hybridsim::cli {

/// Options of `hybridsim fmu`.
struct FmuCommandOptions {
  std::string file;
  std::string json;
};

CLI::App* add_fmu_command(CLI::App& app, FmuCommandOptions& o);
int fmu_command(const FmuCommandOptions& o);

}  // namespace hybridsim::cli
