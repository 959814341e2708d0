#pragma once
// One number of a report table, printf-formatted; "-" for a figure that does not exist
// (NaN: no limit found, a mode without a frequency).
#include <cmath>
#include <cstdio>
#include <string>

namespace hybridsim::cli {

inline std::string num(double v, const char* f) {
  if (!std::isfinite(v)) return "-";
  char b[48];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

}  // namespace hybridsim::cli
