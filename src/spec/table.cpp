// N-dimensional function tables: validation, multilinear interpolation, gradients and
// the per-frame lookup cursor.
#include "hybridsim/spec/table.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/units.hpp"
#include "hybridsim/spec/table_lookup.hpp"

namespace hybridsim {

using detail::cell_fraction;
using detail::kNaN;
using detail::mlerp;

namespace {

/// Relative tolerance on the cell widths for an axis to count as uniform.
constexpr double kUniformTol = 1e-12;

std::string squote(const std::string& s) { return "'" + s + "'"; }

/// Corner-difference recursion for the gradient: like mlerp, but along axis `dax` it
/// takes the difference of the two faces instead of interpolating between them.
double mlerp_diff(const double* p, const std::size_t* strides, const double* t, std::size_t level,
                  std::size_t dims, std::size_t dax) {
  if (level == dims) return *p;
  const double a = mlerp_diff(p, strides, t, level + 1, dims, dax);
  const double b = mlerp_diff(p + strides[level], strides, t, level + 1, dims, dax);
  if (level == dax) return b - a;
  return (1.0 - t[level]) * a + t[level] * b;
}

}  // namespace

const char* to_string(Extrapolation e) {
  switch (e) {
    case Extrapolation::Linear:
      return "linear";
    case Extrapolation::Clamp:
      return "clamp";
  }
  return "unknown";
}

Extrapolation parse_extrapolation(const std::string& s, const std::string& what) {
  std::string t;
  for (char c : s) {
    if (!std::isspace(static_cast<unsigned char>(c)))
      t += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  if (t == "linear") return Extrapolation::Linear;
  if (t == "clamp") return Extrapolation::Clamp;
  throw InputError(what + ": unknown extrapolation " + squote(s) + " (expected 'linear' or 'clamp')");
}

// ---------------------------------------------------------------------------------------
// FunctionTable

FunctionTable::FunctionTable(std::string name, std::vector<TableAxis> axes, std::vector<double> values,
                             Extrapolation extrapolation, const std::string& origin)
    : name_(std::move(name)),
      axes_(std::move(axes)),
      values_(std::move(values)),
      extrapolation_(extrapolation) {
  auto fail = [&](const std::string& msg) { throw InputError(origin + ": " + msg); };
  const std::size_t d = axes_.size();
  if (d == 0) fail("table " + squote(name_) + " has no inputs (need 1 to 4)");
  if (d > kMaxInputs)
    fail("table " + squote(name_) + " has " + std::to_string(d) + " inputs (at most 4 are supported)");

  std::size_t count = 1;
  bool overflow = false;
  for (const TableAxis& ax : axes_) {
    const auto& bp = ax.breakpoints;
    const std::string an = "axis " + squote(ax.name);
    if (bp.size() < 2)
      fail(an + " has " + std::to_string(bp.size()) + " breakpoint" + (bp.size() == 1 ? "" : "s") +
           " (need at least 2)");
    for (std::size_t i = 0; i < bp.size(); ++i) {
      if (!std::isfinite(bp[i]))
        fail(an + " breakpoint " + std::to_string(i) + " is not finite (" + format_decimal(bp[i]) + ")");
      if (i > 0 && !(bp[i] > bp[i - 1]))
        fail(an + " breakpoints not strictly increasing at index " + std::to_string(i) + " (" +
             format_decimal(bp[i]) + " after " + format_decimal(bp[i - 1]) + ")");
    }
    if (!std::isfinite(bp.back() - bp.front()))
      fail(an + " breakpoint range is too large (" + format_decimal(bp.front()) + " to " +
           format_decimal(bp.back()) + ")");
    if (__builtin_mul_overflow(count, bp.size(), &count)) overflow = true;
  }
  if (overflow || values_.size() != count) {
    std::string dims;
    for (const TableAxis& ax : axes_)
      dims += (dims.empty() ? "" : " x ") + std::to_string(ax.breakpoints.size());
    fail("table " + squote(name_) + " needs " + (overflow ? "too many" : std::to_string(count)) +
         " values for its " + dims + " grid, got " + std::to_string(values_.size()));
  }

  strides_.assign(d, 1);
  for (std::size_t a = d - 1; a > 0; --a) strides_[a - 1] = strides_[a] * axes_[a].breakpoints.size();

  for (std::size_t k = 0; k < values_.size(); ++k) {
    if (std::isfinite(values_[k])) continue;
    std::string at;
    std::size_t rest = k;
    for (std::size_t a = 0; a < d; ++a) {
      const std::size_t i = rest / strides_[a];
      rest %= strides_[a];
      at += (a ? ", " : "") + axes_[a].name + " = " + format_decimal(axes_[a].breakpoints[i]);
    }
    fail("table " + squote(name_) + " value " + std::to_string(k) + " (at " + at + ") is not finite (" +
         format_decimal(values_[k]) + ")");
  }

  info_.resize(d);
  for (std::size_t a = 0; a < d; ++a) {
    TableAxis& ax = axes_[a];
    AxisInfo& in = info_[a];
    const auto& bp = ax.breakpoints;
    const std::size_t n = bp.size();
    in.lo = bp.front();
    in.hi = bp.back();
    in.last_cell = n - 2;
    in.inv_width.resize(n - 1);
    const double h = (in.hi - in.lo) / static_cast<double>(n - 1);
    bool uniform = true;
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const double w = bp[i + 1] - bp[i];
      in.inv_width[i] = 1.0 / w;
      if (!std::isfinite(in.inv_width[i]) || !(w > 0.0))
        fail("axis " + squote(ax.name) + " breakpoints " + format_decimal(bp[i]) + " and " +
             format_decimal(bp[i + 1]) + " are too close");
      if (std::fabs(w - h) > kUniformTol * h) uniform = false;
    }
    in.uniform = uniform;
    in.inv_step = static_cast<double>(n - 1) / (in.hi - in.lo);
    ax.uniform = uniform;
  }
}

double FunctionTable::at(const std::size_t* index) const {
  std::size_t off = 0;
  for (std::size_t a = 0; a < axes_.size(); ++a) off += index[a] * strides_[a];
  return values_[off];
}

std::size_t FunctionTable::find_cell(std::size_t axis, double v) const {
  const auto& bp = axes_[axis].breakpoints;
  const auto pos = std::upper_bound(bp.begin(), bp.end(), v) - bp.begin();
  const std::size_t last = bp.size() - 2;
  if (pos <= 0) return 0;
  return std::min(static_cast<std::size_t>(pos - 1), last);
}

namespace {
template <std::size_t D>
inline double interpolate_n(const double* values, const std::size_t* strides, const double* const* bp,
                            const double* const* inv_width, const double* lo, const double* hi, bool clamp,
                            const double* input, const std::size_t* cell) {
  double t[D];
  std::size_t off = 0;
  for (std::size_t a = 0; a < D; ++a) {
    t[a] = cell_fraction(input[a], bp[a], inv_width[a], cell[a], clamp, lo[a], hi[a]);
    off += cell[a] * strides[a];
  }
  return mlerp<D>(values + off, strides, t);
}
}  // namespace

double FunctionTable::interpolate(const double* input, const std::size_t* cell) const {
  const std::size_t d = axes_.size();
  const double* bp[kMaxInputs];
  const double* iw[kMaxInputs];
  double lo[kMaxInputs], hi[kMaxInputs];
  for (std::size_t a = 0; a < d; ++a) {
    bp[a] = axes_[a].breakpoints.data();
    iw[a] = info_[a].inv_width.data();
    lo[a] = info_[a].lo;
    hi[a] = info_[a].hi;
  }
  const bool clamp = extrapolation_ == Extrapolation::Clamp;
  const double* v = values_.data();
  const std::size_t* s = strides_.data();
  switch (d) {
    case 1:
      return interpolate_n<1>(v, s, bp, iw, lo, hi, clamp, input, cell);
    case 2:
      return interpolate_n<2>(v, s, bp, iw, lo, hi, clamp, input, cell);
    case 3:
      return interpolate_n<3>(v, s, bp, iw, lo, hi, clamp, input, cell);
    case 4:
      return interpolate_n<4>(v, s, bp, iw, lo, hi, clamp, input, cell);
    default:
      return kNaN;
  }
}

double FunctionTable::evaluate(const double* input) const {
  const std::size_t d = axes_.size();
  if (d == 0) return kNaN;
  std::size_t cell[kMaxInputs];
  for (std::size_t a = 0; a < d; ++a) {
    if (std::isnan(input[a])) return kNaN;
    cell[a] = find_cell(a, input[a]);
  }
  return interpolate(input, cell);
}

void FunctionTable::gradient(const double* input, double* grad) const {
  const std::size_t d = axes_.size();
  for (std::size_t a = 0; a < d; ++a) {
    if (std::isnan(input[a])) {
      std::fill(grad, grad + d, kNaN);
      return;
    }
  }
  const bool clamp = extrapolation_ == Extrapolation::Clamp;
  std::size_t cell[kMaxInputs];
  double t[kMaxInputs];
  std::size_t off = 0;
  for (std::size_t a = 0; a < d; ++a) {
    const AxisInfo& in = info_[a];
    cell[a] = find_cell(a, input[a]);
    t[a] = cell_fraction(input[a], axes_[a].breakpoints.data(), in.inv_width.data(), cell[a], clamp, in.lo,
                         in.hi);
    off += cell[a] * strides_[a];
  }
  for (std::size_t a = 0; a < d; ++a) {
    const AxisInfo& in = info_[a];
    if (clamp && (input[a] < in.lo || input[a] > in.hi)) {
      grad[a] = 0.0;
      continue;
    }
    grad[a] = mlerp_diff(values_.data() + off, strides_.data(), t, 0, d, a) * in.inv_width[cell[a]];
  }
}

// ---------------------------------------------------------------------------------------
// TableCursor

TableCursor::TableCursor(const FunctionTable& table)
    : table_(&table),
      n_(table.inputs()),
      clamp_(table.extrapolation() == Extrapolation::Clamp),
      values_(table.values_.data()),
      below_(table.inputs(), 0),
      above_(table.inputs(), 0) {
  for (std::size_t a = 0; a < n_; ++a) {
    const FunctionTable::AxisInfo& in = table.info_[a];
    Axis& ax = axis_[a];
    ax.bp = table.axes_[a].breakpoints.data();
    ax.inv_width = in.inv_width.data();
    ax.lo = in.lo;
    ax.hi = in.hi;
    ax.inv_step = in.inv_step;
    ax.last_cell = in.last_cell;
    ax.uniform = in.uniform;
    strides_[a] = table.strides_[a];
  }
}

std::uint64_t TableCursor::out_of_range_total() const {
  std::uint64_t total = 0;
  for (std::size_t a = 0; a < below_.size(); ++a) total += below_[a] + above_[a];
  return total;
}

namespace detail {
std::size_t walk_cell(const double* bp, std::size_t i, std::size_t last, double v) {
  if (v < bp[i]) {
    for (int k = 0; k < 3; ++k) {
      --i;
      if (v >= bp[i]) return i;
    }
    // bp[i] > v >= bp[0]: the cell is below i.
    return static_cast<std::size_t>(std::upper_bound(bp, bp + i + 1, v) - bp) - 1;
  }
  for (int k = 0; k < 3; ++k) {
    ++i;
    if (v < bp[i + 1]) return i;
  }
  // bp[i+1] <= v < bp[last+1]: the cell is above i.
  return static_cast<std::size_t>(std::upper_bound(bp + i + 2, bp + last + 2, v) - bp) - 1;
}
}  // namespace detail

double TableCursor::evaluate(const double* input) {
  // One instantiation per dimension and extrapolation mode: the hot loop has no
  // run-time dimension or mode tests.
  return detail::with_table_shape(
      n_, clamp_, [&]<std::size_t D, bool Clamp>() { return evaluate_n<D, Clamp>(input); },
      [] { return kNaN; });  // an empty table
}

}  // namespace hybridsim
