#pragma once
// An output a flag names: a file, or stdout for "-".
#include <memory>
#include <sstream>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "hybridsim/spec/distinct_files.hpp"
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

// FlagPath, loop_inputs and check_distinct_files: hybridsim/spec/distinct_files.hpp.

}  // namespace hybridsim::cli
