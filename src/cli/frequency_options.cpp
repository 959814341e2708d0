#include "frequency_options.hpp"

#include <cmath>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/units.hpp"
#include "value_types.hpp"

namespace hybridsim::cli {

FrequencyFlags add_frequency_options(CLI::App& app, std::string& freq, std::string& a,
                                     const std::string& freq_help) {
  FrequencyFlags f;
  f.freq = app.add_option("--freq", freq, freq_help)->type_name(kFrequency);
  f.a =
      app.add_option("--a", a, "Natural frequency a in rad/s (alternative to --freq)")->type_name(kFrequency);
  f.a->excludes(f.freq);
  return f;
}

double parse_loop_frequency(const std::string& freq, const std::string& a) {
  double w = 2 * M_PI;
  if (!freq.empty()) w = parse_frequency(freq, "--freq");
  // A bare number is rad/s for --a (its definition), where --freq insists on a unit.
  if (!a.empty())
    w = a.find_first_not_of("0123456789.eE+-") == std::string::npos ? parse_number(a, "--a")
                                                                    : parse_frequency(a, "--a");
  const char* flag = a.empty() ? "--freq" : "--a";
  if (!(w > 0)) throw InputError(std::string(flag) + ": must be positive");
  // The loop's stiffness is a^2: past ~1e154 rad/s it is not a number.
  if (!std::isfinite(w * w)) throw InputError(std::string(flag) + ": too large (a^2 overflows)");
  // ... and below ~1e-154 a^2 is 0: the loop has no stiffness (1e-320Hz failed in the
  // table's breakpoints, and require answered null).
  if (!(w * w > 0) || !std::isnormal(w * w))
    throw InputError(std::string(flag) + ": too small (a^2 underflows to 0), got " + (a.empty() ? freq : a));
  return w;
}

}  // namespace hybridsim::cli
