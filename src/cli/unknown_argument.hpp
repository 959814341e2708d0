#pragma once
// What a user meant by an argument the command line did not expect: a misspelt flag or
// subcommand ("did you mean"), a value with a space in it, a value given to a switch.
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace hybridsim::cli {

/// Edit distance (insertions, deletions, substitutions, adjacent transpositions) between
/// a and b: how far a typo is from a name.
std::size_t typo_distance(const std::string& a, const std::string& b);

/// The candidate nearest `word` when it is near enough to be a typo of it (distance at
/// most 1 for short names, 2 from 5 characters, a third of the length beyond), else "".
std::string nearest_name(const std::string& word, const std::vector<std::string>& candidates);

/// One line saying which argument `sub` (the subcommand that was parsed) did not expect
/// and what was probably meant, for the arguments `args` as the user typed them (after the
/// subcommand). Empty when none of them is left over.
std::string explain_unexpected(const CLI::App& sub, const std::vector<std::string>& args);

/// "unknown subcommand 'thoery' (did you mean 'theory'?)" when `word` is near one of the
/// subcommands, else "".
std::string explain_unknown_subcommand(const std::string& word, const std::vector<std::string>& subcommands);

}  // namespace hybridsim::cli
