#pragma once
// The frame-rate searches' two tools: a log grid to scan and a log-scale bisection of the
// first crossing. Private to the analysis layer.
#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

namespace hybridsim::detail {

/// Bisection on a log scale between lo (pred true) and hi (pred false): the boundary.
inline double bisect_log(double lo, double hi, const std::function<bool(double)>& pred) {
  for (int i = 0; i < 200 && hi / lo - 1 > 1e-13; ++i) {
    const double mid = std::sqrt(lo * hi);
    if (pred(mid))
      lo = mid;
    else
      hi = mid;
  }
  return std::sqrt(lo * hi);
}

/// The log grid from lo to hi (both included).
inline std::vector<double> log_grid(double lo, double hi, int per_decade) {
  std::vector<double> g;
  const int n = std::max(1, static_cast<int>(std::ceil(std::log10(hi / lo) * per_decade)));
  for (int i = 0; i <= n; ++i) g.push_back(lo * std::pow(hi / lo, static_cast<double>(i) / n));
  g.back() = hi;
  return g;
}

}  // namespace hybridsim::detail
