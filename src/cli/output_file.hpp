#pragma once
// An output a flag names: a file, or stdout for "-".
#include <fstream>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace hybridsim::cli {

/// Opened at construction, so that a bad path fails before any work is done (a sweep can
/// run for minutes); finish() flushes and reports a failed write. Errors name the flag
/// and the path: InputError "FLAG: PATH: cannot open for writing", RunError "FLAG: PATH:
/// write failed".
class OutputFile {
 public:
  OutputFile(const std::string& path, std::string flag);
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  std::ostream& stream();
  void finish();

 private:
  std::string path_, flag_;
  std::ofstream file_;
};

/// A flag and the path it names ("" or "-": none, or stdout).
using FlagPath = std::pair<std::string, std::string>;

/// InputError "OUT: PATH is also INPUT" / "OUT: PATH is also OTHER" when an output names the
/// same file as an input of the run or as another output (the same path, or links to one
/// file): opening it for writing would destroy the input, or one output would overwrite the
/// other. Call before opening any output.
void check_distinct_files(const std::vector<FlagPath>& outputs, const std::vector<FlagPath>& inputs);

}  // namespace hybridsim::cli
