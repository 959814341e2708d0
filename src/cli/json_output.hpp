#pragma once
// Writing a subcommand's JSON document to a file or to stdout ("-").
#include <string>

#include <nlohmann/json.hpp>

namespace hybridsim::cli {

/// Writes `j` (indented) to `path`, "-" meaning stdout. Throws InputError when the file
/// cannot be opened and RunError when the write fails, naming `flag` and the path.
void write_json_output(const std::string& path, const nlohmann::json& j, const std::string& flag = "--json");

}  // namespace hybridsim::cli
