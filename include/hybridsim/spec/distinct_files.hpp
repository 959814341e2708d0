#pragma once
// Outputs that would destroy an input: a run's CSV, JSON or log written over its own loop
// file or a table that loop file names. One check for the CLI's commands and the Python
// module, so neither can overwrite what it reads.
#include <string>
#include <utility>
#include <vector>

namespace hybridsim {

/// A name (a flag, a keyword) and the path it gives ("" or "-": none, or stdout).
using FlagPath = std::pair<std::string, std::string>;

/// The files a loop given as `loop_file` (named `loop_name`, e.g. "--loop") and
/// `table_file` (`table_name`) reads: those two, and each table the loop file names
/// (loop_file_tables, labelled "LOOP_NAME's table (FILE: functions[0].table)").
std::vector<FlagPath> loop_inputs(const std::string& loop_file, const std::string& table_file = "",
                                  const std::string& loop_name = "--loop",
                                  const std::string& table_name = "--table");

/// InputError "OUT: PATH is also the input IN" / "... the output OTHER" when an output
/// names the same file as an input or as another output (the same path, or links to one
/// file). Call before opening any output.
void check_distinct_files(const std::vector<FlagPath>& outputs, const std::vector<FlagPath>& inputs);

}  // namespace hybridsim
