#pragma once
// Strict JSON objects: a loop file's objects accept only their known keys, so a misspelt
// key ("inital") is an error at load time instead of a silently ignored setting.
#include <initializer_list>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace hybridsim {

/// Levenshtein distance (insertions, deletions, substitutions; case-sensitive).
std::size_t edit_distance(const std::string& a, const std::string& b);

/// The candidate nearest to `key` by edit distance when it is near enough to be a likely
/// misspelling (distance <= max(2, |key| / 3), or equal ignoring case); "" otherwise.
std::string nearest_key(const std::string& key, const std::vector<std::string>& candidates);

/// Throws InputError "ORIGIN: WHERE.KEY: unknown key (did you mean 'NEAR'?) ..." for the
/// first key of the object `obj` that is not in `allowed`. `where` is the object's key
/// path ("functions[0]"; "" for the top level).
void check_keys(const nlohmann::json& obj, const std::string& origin, const std::string& where,
                std::initializer_list<const char*> allowed);

}  // namespace hybridsim
