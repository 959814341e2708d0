#pragma once
// An output a flag names: a file, or stdout for "-".
#include <memory>
#include <sstream>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "hybridsim/telemetry/pending_file.hpp"

namespace hybridsim::cli {

/// Opened at construction, so that a bad path fails before any work is done (a sweep can
/// run for minutes); the text goes to memory and finish() writes it to PATH.partial and
/// renames that into place (pending_file.hpp), so PATH appears only complete. Errors name
/// the flag and the path: InputError "FLAG: PATH: cannot open for writing (REASON)",
/// RunError "FLAG: PATH: write failed (REASON)". Not finished, nothing is left behind.
class OutputFile {
 public:
  OutputFile(const std::string& path, std::string flag);
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  std::ostream& stream();
  void finish();
  /// finish() that returns the error instead of throwing it ("" when written).
  std::string try_finish();
  const std::string& path() const { return path_; }

 private:
  std::string path_, flag_;
  std::unique_ptr<PendingFile> file_;
  std::ostringstream text_;
};

/// A flag and the path it names ("" or "-": none, or stdout).
using FlagPath = std::pair<std::string, std::string>;

/// The files a loop given by --loop FILE and --table FILE reads: those two, and each table
/// the loop file names (loop_file_tables, labelled "--loop's table (FILE: functions[0].table)"),
/// as check_distinct_files' inputs.
std::vector<FlagPath> loop_inputs(const std::string& loop_file, const std::string& table_file = "");

/// InputError "OUT: PATH is also INPUT" / "OUT: PATH is also OTHER" when an output names the
/// same file as an input of the run or as another output (the same path, or links to one
/// file): opening it for writing would destroy the input, or one output would overwrite the
/// other. Call before opening any output.
void check_distinct_files(const std::vector<FlagPath>& outputs, const std::vector<FlagPath>& inputs);

}  // namespace hybridsim::cli
