#pragma once
// Loop files: another analog patch with its ADC channels and function tables, as JSON
// (format in docs/loop-file.md). Timing, converters, update and solver come from flags.
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// Reads a loop file into `spec` (patch, channels, functions, name), keeping the rest of
/// `spec` (timing, converters, ...) as it is. Throws InputError "PATH: where: problem";
/// a file that is not regular or is over InputCaps::kLoopFile is refused the same way.
void load_loop_file(const std::string& path, LoopSpec& spec);

/// The same from the file's text (`path` names it in messages, `base_dir` resolves table
/// files given by name).
void loop_from_text(const std::string& text, const std::string& path, const std::string& base_dir,
                    LoopSpec& spec);

/// The same from a parsed document; `origin` names it in messages, `base_dir` resolves
/// table files given by name.
void loop_from_json(const nlohmann::json& j, const std::string& origin, const std::string& base_dir,
                    LoopSpec& spec);

}  // namespace hybridsim
