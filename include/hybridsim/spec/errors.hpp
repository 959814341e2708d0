#pragma once
// Error types shared by every module. The CLI maps them to exit codes:
// InputError -> 2 (bad flag, unit, file), RunError -> 1 (a run that could not finish).
#include <stdexcept>
#include <string>

namespace hybridsim {

/// Bad user input: a flag, a value, a loop or table file. The message names what was
/// wrong (flag or file:line and the problem) in one line.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A run that cannot continue (solver failure, NaN reaching the digital computer).
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace hybridsim
