#pragma once
// Figures through the Python/matplotlib tools (tools/plot-sweep, tools/plot-run): finding
// the tool and an interpreter with matplotlib, checking the output path before the work,
// and writing the figure under a temporary name renamed into place.
#include <filesystem>
#include <string>
#include <vector>

namespace hybridsim::cli {

/// A plotting tool and the interpreter that runs it, both checked to exist and work.
struct Plotter {
  std::filesystem::path tool;
  std::string python;
  std::string output;  ///< the figure's path (.svg, .png or .pdf)
};

/// Fails early, before the run or sweep, when the figure cannot be made: `output` must end
/// in .svg, .png or .pdf and its directory be writable (InputError naming `flag`); the tool
/// (`$env_var`, else beside the executable or in the source tree) and python3 with
/// matplotlib must be there (RunError naming `flag`, with the Debian package to install).
Plotter check_plotting(const std::string& output, const std::string& flag, const std::string& tool_name,
                       const char* env_var);

/// Runs the tool on `inputs` with the figure written to a temporary name beside the output,
/// then renamed to it: a failed plot leaves no half-written figure. Throws RunError.
void make_plot(const Plotter& p, const std::vector<std::string>& inputs, const std::string& flag);

/// Runs argv (searched in PATH), stdout/stderr inherited or silenced; returns the exit code
/// (127: could not start).
int spawn(const std::vector<std::string>& args, bool silent);

}  // namespace hybridsim::cli
