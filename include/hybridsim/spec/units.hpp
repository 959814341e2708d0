#pragma once
// Durations and frequencies with units, as the command line and loop files give them.
#include <numbers>
#include <string>
#include <utility>
#include <vector>

namespace hybridsim {

/// 2 pi: the radians in a cycle (Hz to rad/s, frames per cycle).
inline constexpr double kTwoPi = 2 * std::numbers::pi;

/// "1.6ms", "1.6 ms", "250us", "2s", "0.5" (bare: seconds) -> seconds. Units: s, ms,
/// us (or µs), ns, min. "inf" -> +infinity when allow_inf. Throws InputError "FLAG: ...".
double parse_duration(const std::string& text, const std::string& flag, bool allow_inf = false);

/// "1Hz", "2.5 kHz", "6.283rad/s" -> rad/s. A unit is required (Hz and rad/s differ by 2 pi).
double parse_frequency(const std::string& text, const std::string& flag);

/// A plain number ("0.2", "1e-10"), finite. Throws InputError "FLAG: ...".
double parse_number(const std::string& text, const std::string& flag);

/// Shortest round-trip text of a double.
std::string format_double(double v);

/// The same with ".0" on integral values ("2.0", "0.5", "1e-07", "inf"), for messages
/// that quote numbers from user files.
std::string format_decimal(double v);

/// Six significant digits, as an ostream prints them by default ("0.00160833", "1e+06"):
/// for messages and reports that show a computed figure, not a user's input.
std::string format_short(double v);

/// `s` without leading and trailing blanks (spaces, tabs).
std::string trim_blanks(const std::string& s);

/// "alpha=2deg,q=0,theta=0.1rad" -> (name, value) pairs, angles in radians ("deg", "rad";
/// a bare number as it is). Throws InputError naming `flag` and the item.
std::vector<std::pair<std::string, double>> parse_named_values(const std::string& text,
                                                               const std::string& flag);

/// A bound as a fraction: "1%" or "0.01" -> 0.01, strictly between 0 and 1. Throws InputError
/// naming `flag` and the text.
double parse_fraction(const std::string& text, const std::string& flag);

}  // namespace hybridsim
