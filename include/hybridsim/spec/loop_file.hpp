#pragma once
// Loop files: another analog patch with its ADC channels and function tables, as JSON
// (format in docs/loop-file.md). Timing, converters, updating and solver may be given in
// the file too, as defaults for the command line's flags (LoopFileSetting).
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// A value that a loop file's "timing", "update", "adc", "dac" or "solver" section gives
/// for a command-line flag: the flag takes it unless the command line gives the flag.
struct LoopFileSetting {
  std::string flag;   ///< the flag it stands for: "--frame", "--update", "--adc-bits"
  std::string value;  ///< as the flag would take it: "10ms", "true", "12", "filtered"
  std::string where;  ///< "PATH: timing.frame", to name it in messages
};

/// The longest expression (an equation, a channel's "reads") a loop file may hold:
/// muparser refuses 20000 characters and more (docs/robustness.md).
inline constexpr std::size_t kMaxExpressionChars = 19999;

/// The largest loop a loop file may describe, checked before anything is built from it:
/// the theory's frame map has one state per patch state and per DAC (function), and its
/// cost grows as the cube (or worse) of that order (docs/robustness.md).
inline constexpr std::size_t kMaxLoopOrder = 1000;  ///< states + functions
inline constexpr std::size_t kMaxChannels = 1000;

/// Reads a loop file into `spec` (patch, channels, functions, name), keeping the rest of
/// `spec` (timing, converters, ...) as it is. Throws InputError "PATH: where: problem";
/// a file that is not regular or is over InputCaps::kLoopFile is refused the same way.
/// `settings`, when given, receives the file's flag settings (empty when it has none).
void load_loop_file(const std::string& path, LoopSpec& spec,
                    std::vector<LoopFileSetting>* settings = nullptr);

/// The same from the file's text (`path` names it in messages, `base_dir` resolves table
/// files given by name).
void loop_from_text(const std::string& text, const std::string& path, const std::string& base_dir,
                    LoopSpec& spec, std::vector<LoopFileSetting>* settings = nullptr);

/// The same from a parsed document; `origin` names it in messages, `base_dir` resolves
/// table files given by name.
void loop_from_json(const nlohmann::json& j, const std::string& origin, const std::string& base_dir,
                    LoopSpec& spec, std::vector<LoopFileSetting>* settings = nullptr);

/// A table file that a loop file names: a function's "table" given as a file name.
struct LoopFileTable {
  std::string path;   ///< resolved as load_loop_file resolves it (beside the loop file)
  std::string where;  ///< the key that names it: "functions[0].table"
};

/// The table files the loop file at `path` names, resolved as load_loop_file resolves them:
/// the inputs a command reads besides the loop file itself, which no output may overwrite.
/// A file that cannot be read or parsed names none (load_loop_file reports it); nothing
/// else in the file is checked.
std::vector<LoopFileTable> loop_file_tables(const std::string& path);

/// The same from a parsed document, `base_dir` resolving table files given by name.
std::vector<LoopFileTable> loop_file_tables(const nlohmann::json& j, const std::string& base_dir);

/// The flag settings of a parsed loop file's sections, each key checked (unknown keys and
/// values of the wrong type are InputErrors naming ORIGIN and the key path).
std::vector<LoopFileSetting> loop_file_settings(const nlohmann::json& j, const std::string& origin);

}  // namespace hybridsim
