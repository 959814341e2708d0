#include "hybridsim/spec/units.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim {

namespace {

// Splits "1.6ms" into 1.6 and "ms"; throws when the number part is missing or bad, saying
// what was expected (`what`: "a number", or "a number with a unit").
std::pair<double, std::string> split(const std::string& text, const std::string& flag, const char* what) {
  const std::string t = trim_blanks(text);
  if (t.empty()) throw InputError(flag + ": empty value");
  double v = 0;
  const char* b = t.data();
  const char* e = t.data() + t.size();
  auto r = std::from_chars(b, e, v);
  if (r.ec == std::errc::result_out_of_range)
    throw InputError(flag + ": '" + text +
                     "' is out of range (a number's magnitude must be within about 1e-308 to 1e308)");
  if (r.ec != std::errc() || r.ptr == b) throw InputError(flag + ": '" + text + "' is not " + what);
  if (!std::isfinite(v)) throw InputError(flag + ": '" + text + "' is not finite");
  return {v, trim_blanks(std::string(r.ptr, e))};
}

/// v * scale, refused when the unit's scale takes a finite value past the largest double
/// ("1e308min" is not infinity).
double scaled(double v, double scale, const std::string& text, const std::string& flag) {
  const double r = v * scale;
  if (!std::isfinite(r))
    throw InputError(flag + ": '" + text + "' is too large (overflows a double in its unit)");
  return r;
}

}  // namespace

double parse_number(const std::string& text, const std::string& flag) {
  auto [v, unit] = split(text, flag, "a number");
  if (!unit.empty()) throw InputError(flag + ": '" + text + "' is not a plain number");
  return v;
}

double parse_duration(const std::string& text, const std::string& flag, bool allow_inf) {
  const std::string t = trim_blanks(text);
  if (allow_inf && (t == "inf" || t == "infinity")) return std::numeric_limits<double>::infinity();
  auto [v, unit] = split(text, flag, "a number with a unit");
  static const std::vector<std::pair<std::string, double>> units = {
      {"", 1.0}, {"s", 1.0}, {"ms", 1e-3}, {"us", 1e-6}, {"\xC2\xB5s", 1e-6}, {"ns", 1e-9}, {"min", 60.0}};
  for (const auto& [name, scale] : units)
    if (unit == name) return scaled(v, scale, text, flag);
  throw InputError(flag + ": unknown unit '" + unit + "' in '" + text + "' (use s, ms, us, ns or min)");
}

double parse_frequency(const std::string& text, const std::string& flag) {
  auto [v, unit] = split(text, flag, "a number with a unit");
  static const std::vector<std::pair<std::string, double>> units = {
      {"Hz", kTwoPi}, {"hz", kTwoPi}, {"kHz", kTwoPi * 1e3}, {"rad/s", 1.0}};
  if (unit.empty()) throw InputError(flag + ": '" + text + "' needs a unit: Hz, kHz or rad/s");
  for (const auto& [name, scale] : units)
    if (unit == name) return scaled(v, scale, text, flag);
  throw InputError(flag + ": unknown unit '" + unit + "' in '" + text + "' (use Hz, kHz or rad/s)");
}

std::string trim_blanks(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::string format_decimal(double v) {
  std::string s = format_double(v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string format_short(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

std::string format_double(double v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::vector<std::pair<std::string, double>> parse_named_values(const std::string& text,
                                                               const std::string& flag) {
  std::vector<std::pair<std::string, double>> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = trim_blanks(text.substr(start, comma - start));
    start = comma + 1;
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw InputError(flag + ": '" + item + "' is not NAME=VALUE");
    const std::string name = trim_blanks(item.substr(0, eq));
    std::string value = trim_blanks(item.substr(eq + 1));
    double scale = 1;
    // Angles: the equations work in radians, a user thinks of an angle of attack in degrees.
    for (const auto& [unit, factor] :
         {std::pair<const char*, double>{"deg", std::acos(-1.0) / 180}, {"rad", 1.0}}) {
      const std::string u = unit;
      if (value.size() > u.size() && value.compare(value.size() - u.size(), u.size(), u) == 0) {
        value = trim_blanks(value.substr(0, value.size() - u.size()));
        scale = factor;
        break;
      }
    }
    for (const auto& prev : out)
      if (prev.first == name) throw InputError(flag + ": '" + name + "' given twice");
    out.emplace_back(name, scale * parse_number(value, flag + " " + name));
  }
  return out;
}

double parse_fraction(const std::string& text, const std::string& flag) {
  std::string t = text;
  while (!t.empty() && t.back() == ' ') t.pop_back();
  const bool pct = !t.empty() && t.back() == '%';
  if (pct) t.pop_back();
  const double v = parse_number(t, flag) / (pct ? 100.0 : 1.0);
  if (!(v > 0) || !(v < 1))
    throw InputError(flag + ": must be between 0 and 100% (e.g. 1% or 0.01), got '" + text + "'");
  return v;
}

}  // namespace hybridsim
