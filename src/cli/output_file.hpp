#pragma once
// An output a flag names: a file, or stdout for "-".
#include <fstream>
#include <ostream>
#include <string>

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

}  // namespace hybridsim::cli
