#pragma once
// A check of a whole-number flag on its text, before CLI11 converts it: CLI11's own words
// for a value out of range are "Value 0 not in range 0.000000 to 1797693..." (309 digits)
// or "Could not convert", and a 20-digit value overflows its type. Ours name the range.
#include <cerrno>
#include <cstdlib>
#include <string>

#include <CLI/CLI.hpp>

namespace hybridsim::cli {

/// Accepts the decimal integers lo..hi; otherwise "must be a whole number from LO to HI
/// (UNIT), got V" (CLI11 puts the flag's name before it).
inline CLI::Validator whole_number_in(long long lo, long long hi, const std::string& unit) {
  return CLI::Validator(
      [lo, hi, unit](std::string& v) {
        const std::string want = "must be a whole number from " + std::to_string(lo) + " to " +
                                 std::to_string(hi) + (unit.empty() ? "" : " (" + unit + ")") + ", got '" +
                                 v + "'";
        errno = 0;
        char* end = nullptr;
        const long long x = std::strtoll(v.c_str(), &end, 10);
        if (v.empty() || end == v.c_str() || *end != '\0' || errno == ERANGE || x < lo || x > hi) return want;
        return std::string();
      },
      "");
}

}  // namespace hybridsim::cli
