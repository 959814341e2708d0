#pragma once
// Loading function tables from user files (CSV and JSON; format in docs/tables.md).
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "hybridsim/spec/table.hpp"

namespace hybridsim {

/// Loads a table from `path`: ".json" files as JSON, anything else as CSV.
/// Throws InputError "PATH:LINE: problem" for a missing, empty or malformed file, and
/// "PATH: problem" for one that is not a regular file or is over InputCaps::kTable.
FunctionTable load_table_file(const std::string& path);

/// The table in `text`, the contents of the file `path` (".json": JSON, else CSV), with
/// the same messages as load_table_file.
FunctionTable table_from_text(const std::string& text, const std::string& path);

/// Parses the JSON table object (the same schema a loop file embeds under "table").
/// `origin` prefixes error messages (file name).
FunctionTable table_from_json(const nlohmann::json& j, const std::string& origin);

/// Parses CSV table text; `origin` is the file name used in messages.
FunctionTable table_from_csv(const std::string& text, const std::string& origin);

/// A JSON library error's text on one line, without its "[json.exception...] " tag
/// ("syntax error while parsing value ...", "number overflow parsing '1e999'").
std::string json_reason(std::string what);

}  // namespace hybridsim
