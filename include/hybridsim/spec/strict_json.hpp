#pragma once
// JSON of a user's file parsed strictly: an object that repeats a key is refused (the JSON
// library keeps the last value silently, so `"c": 0.4, "c": 0.9` would run with 0.9).
#include <string>

#include <nlohmann/json.hpp>

namespace hybridsim {

/// json::parse of `text`, throwing InputError "ORIGIN: PATH: duplicate key 'K' (a key may
/// appear once in an object)" for the first repeated key, PATH being its key path
/// ("parameters.c", "functions[1].table.name"). Syntax errors stay json::parse_error and
/// too large numbers json::out_of_range, for the caller to place in the file.
nlohmann::json parse_strict_json(const std::string& text, const std::string& origin);

}  // namespace hybridsim
