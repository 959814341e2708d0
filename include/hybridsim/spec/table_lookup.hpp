#pragma once
// The table cursor's per-frame lookup, inline: the digital computer instantiates it at the
// dimension and extrapolation mode of its table, so a frame's lookup has no dispatch.
// Internal to the library.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "hybridsim/spec/table.hpp"

namespace hybridsim {
namespace detail {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Fraction of the way through cell i of an axis at input v (outside [0, 1] when
/// extrapolating linearly). Exactly 0 at bp[i] and exactly 1 at bp[i+1].
inline double cell_fraction(double v, const double* bp, const double* inv_width, std::size_t i, bool clamp,
                            double lo, double hi) {
  if (clamp) v = v < lo ? lo : (v > hi ? hi : v);
  const double t = (v - bp[i]) * inv_width[i];
  return v == bp[i + 1] ? 1.0 : t;
}

/// Multilinear interpolation of the 2^D corners starting at p (strides per axis, the
/// last stride is 1) at cell fractions t.
template <std::size_t D>
inline double mlerp(const double* p, const std::size_t* strides, const double* t) {
  if constexpr (D == 1) {
    return (1.0 - t[0]) * p[0] + t[0] * p[1];
  } else {
    const double a = mlerp<D - 1>(p, strides + 1, t + 1);
    const double b = mlerp<D - 1>(p + strides[0], strides + 1, t + 1);
    return (1.0 - t[0]) * a + t[0] * b;
  }
}

/// The cursor's search on a non-uniform axis when v (lo <= v < hi) has left cell i:
/// walks up to 3 cells, then falls back to binary search on the rest of the axis.
/// Out of line: the common case never gets here.
[[gnu::noinline]] std::size_t walk_cell(const double* bp, std::size_t i, std::size_t last, double v);

/// f.template operator()<D, Clamp>() for a table of `inputs` (1 to 4) inputs and the given
/// extrapolation mode, or none() for any other count (an empty table): one switch maps a
/// table's run-time shape to the lookup instantiated for it.
template <class F, class None>
[[gnu::always_inline]] inline auto with_table_shape(std::size_t inputs, bool clamp, F&& f, None&& none) {
  switch (2 * inputs + (clamp ? 1 : 0)) {
    case 2:
      return f.template operator()<1, false>();
    case 3:
      return f.template operator()<1, true>();
    case 4:
      return f.template operator()<2, false>();
    case 5:
      return f.template operator()<2, true>();
    case 6:
      return f.template operator()<3, false>();
    case 7:
      return f.template operator()<3, true>();
    case 8:
      return f.template operator()<4, false>();
    case 9:
      return f.template operator()<4, true>();
    default:
      return none();
  }
}

}  // namespace detail

[[gnu::always_inline]] inline std::size_t TableCursor::locate(std::size_t a, double v) {
  const Axis& ax = axis_[a];
  const double* bp = ax.bp;
  // Most frames stay in the last frame's cell; a value inside a cell is inside the range,
  // so no range count can be missed by answering first.
  const std::size_t last = cell_[a];
  if (v >= bp[last] && v < bp[last + 1]) return last;
  if (v < ax.lo) {
    ++below_[a];
    return 0;
  }
  if (v >= ax.hi) {
    if (v > ax.hi) ++above_[a];
    return ax.last_cell;
  }
  // Here lo <= v < hi, so every search below stays inside [0, last_cell].
  if (ax.uniform) {
    // (v - lo) * inv_step is in [0, n-1]: the signed conversion is the cheap one.
    std::size_t i = static_cast<std::size_t>(static_cast<std::int64_t>((v - ax.lo) * ax.inv_step));
    if (i > ax.last_cell) i = ax.last_cell;
    // Rounding can put the estimate one cell off (the spacing tolerance guarantees no
    // more); the loops make the result exact regardless.
    while (v < bp[i]) --i;
    while (v >= bp[i + 1]) ++i;
    return i;
  }
  return detail::walk_cell(bp, last, ax.last_cell, v);
}

template <std::size_t D, bool Clamp>
inline double TableCursor::evaluate_n(const double* input) {
#pragma GCC unroll 4
  for (std::size_t a = 0; a < D; ++a) {
    if (std::isnan(input[a])) {
      ++nan_;
      return detail::kNaN;
    }
  }
  double t[D];
  std::size_t off = 0;
#pragma GCC unroll 4
  for (std::size_t a = 0; a < D; ++a) {
    const std::size_t i = locate(a, input[a]);
    cell_[a] = i;
    const Axis& ax = axis_[a];
    t[a] = detail::cell_fraction(input[a], ax.bp, ax.inv_width, i, Clamp, ax.lo, ax.hi);
    off += i * strides_[a];
  }
  return detail::mlerp<D>(values_ + off, strides_, t);
}

}  // namespace hybridsim
