#include "hybridsim/spec/distinct_files.hpp"

#include <filesystem>
#include <system_error>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_file.hpp"

namespace hybridsim {

namespace {

bool names_a_file(const std::string& p) { return !p.empty() && p != "-"; }

// The same file: equivalent() for files that exist (hard links, symlinks, ./x and x), else
// the same normalised path (two outputs not yet created).
bool same_file(const std::string& a, const std::string& b) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::equivalent(a, b, ec) && !ec) return true;
  // weakly_canonical leaves a relative path whose first part does not exist as given.
  return fs::weakly_canonical(fs::absolute(a, ec), ec) == fs::weakly_canonical(fs::absolute(b, ec), ec);
}

}  // namespace

std::vector<FlagPath> loop_inputs(const std::string& loop_file, const std::string& table_file,
                                  const std::string& loop_name, const std::string& table_name) {
  std::vector<FlagPath> in{{loop_name, loop_file}, {table_name, table_file}};
  if (names_a_file(loop_file))
    for (const LoopFileTable& t : loop_file_tables(loop_file))
      in.emplace_back(loop_name + "'s table (" + loop_file + ": " + t.where + ")", t.path);
  return in;
}

void check_distinct_files(const std::vector<FlagPath>& outputs, const std::vector<FlagPath>& inputs) {
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const auto& [flag, path] = outputs[i];
    if (!names_a_file(path)) continue;
    for (const auto& [in_flag, in_path] : inputs)
      if (names_a_file(in_path) && same_file(path, in_path))
        throw InputError(flag + ": " + path + " is also the input " + in_flag +
                         "; writing it would destroy it");
    for (std::size_t j = 0; j < i; ++j)
      if (names_a_file(outputs[j].second) && same_file(path, outputs[j].second))
        throw InputError(flag + ": " + path + " is also the output " + outputs[j].first +
                         "; one would overwrite the other");
  }
}

}  // namespace hybridsim
