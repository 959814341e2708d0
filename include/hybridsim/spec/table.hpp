#pragma once
// N-dimensional function tables with multilinear interpolation: the digital
// computer's function generator.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace hybridsim {

/// What a lookup does outside the breakpoint range of an axis.
enum class Extrapolation { Linear, Clamp };

const char* to_string(Extrapolation e);
/// Parses "linear" or "clamp"; throws InputError naming `what` otherwise.
Extrapolation parse_extrapolation(const std::string& s, const std::string& what);

/// One input axis of a table: strictly increasing breakpoints (at least 2).
struct TableAxis {
  std::string name;                 ///< channel the axis reads (e.g. "x")
  std::vector<double> breakpoints;  ///< strictly increasing, finite
  bool uniform = false;             ///< set by FunctionTable: equal spacing to 1e-12 relative
};

/// A scalar function of 1..kMaxInputs inputs, tabulated on a rectilinear grid and
/// interpolated multilinearly. Values are stored row-major: the LAST axis varies fastest.
class FunctionTable {
 public:
  static constexpr std::size_t kMaxInputs = 4;

  FunctionTable() = default;
  /// Validates and takes the grid; throws InputError (prefixed by `origin`, e.g. a file
  /// name) for: 0 or > kMaxInputs axes, an axis with < 2 breakpoints, non-finite or
  /// non-increasing breakpoints, wrong value count, non-finite values.
  FunctionTable(std::string name, std::vector<TableAxis> axes, std::vector<double> values,
                Extrapolation extrapolation, const std::string& origin = "table");

  const std::string& name() const { return name_; }
  std::size_t inputs() const { return axes_.size(); }
  const std::vector<TableAxis>& axes() const { return axes_; }
  const std::vector<double>& values() const { return values_; }
  Extrapolation extrapolation() const { return extrapolation_; }

  /// Value at grid point given by one index per axis (row-major, last fastest).
  double at(const std::size_t* index) const;

  /// Cell index along `axis` for input v by binary search: the i with
  /// bp[i] <= v < bp[i+1], clipped to [0, n-2] (so out-of-range inputs use the edge cell).
  std::size_t find_cell(std::size_t axis, double v) const;

  /// Stateless lookup (binary search on every axis). NaN input -> NaN result.
  double evaluate(const double* input) const;

  /// Multilinear partial derivatives at `input` (the slope of the cell containing it;
  /// with Clamp, zero along an axis where the input is outside the range).
  void gradient(const double* input, double* grad) const;

 private:
  friend class TableCursor;
  /// Precomputed per-axis lookup data (derived from the breakpoints).
  struct AxisInfo {
    double lo = 0.0, hi = 0.0;  ///< first and last breakpoint
    double inv_step = 0.0;      ///< (n-1) / (hi-lo), used on uniform axes
    std::size_t last_cell = 0;  ///< n - 2
    bool uniform = false;
    std::vector<double> inv_width;  ///< 1 / (bp[i+1] - bp[i]) per cell
  };
  double interpolate(const double* input, const std::size_t* cell) const;

  std::string name_;
  std::vector<TableAxis> axes_;
  std::vector<double> values_;
  std::vector<std::size_t> strides_;
  std::vector<AxisInfo> info_;
  Extrapolation extrapolation_ = Extrapolation::Linear;
};

/// Per-frame lookup state for one table: remembers each axis' last cell, because a
/// sampled input moves little from frame to frame; the search walks from there (O(1)
/// on uniform axes) and falls back to binary search after a few cells. Counts
/// out-of-range inputs per axis and NaN inputs.
class TableCursor {
 public:
  /// The table must outlive the cursor and stay unmodified (the cursor caches pointers
  /// into it).
  explicit TableCursor(const FunctionTable& table);

  /// Looks up `input` (table.inputs() values); never allocates. The result is
  /// bit-identical to table().evaluate(input). NaN in any input: returns NaN and counts
  /// the lookup once in nan_inputs() (no range counts, cells unchanged); the caller must
  /// not use the result silently.
  double evaluate(const double* input);

  const FunctionTable& table() const { return *table_; }
  /// Inputs below the first / above the last breakpoint, per axis, since construction
  /// (an input equal to an end breakpoint is in range).
  const std::vector<std::uint64_t>& below_range() const { return below_; }
  const std::vector<std::uint64_t>& above_range() const { return above_; }
  std::uint64_t out_of_range_total() const;
  std::uint64_t nan_inputs() const { return nan_; }
  /// Cells of the last lookup (for tests comparing with FunctionTable::find_cell).
  const std::size_t* last_cells() const { return cell_; }

 private:
  /// Lookup data of one axis, cached from the table (which must outlive the cursor and
  /// stay unmodified).
  struct Axis {
    const double* bp = nullptr;         ///< breakpoints
    const double* inv_width = nullptr;  ///< 1 / cell width
    double lo = 0.0, hi = 0.0, inv_step = 0.0;
    std::size_t last_cell = 0;
    bool uniform = false;
  };
  // The lookup at a dimension and mode fixed at compile time: evaluate() dispatches to it,
  // and the digital computer calls it directly for its usual single table (definitions in
  // the library's table_lookup.hpp).
  friend class DigitalComputer;
  std::size_t locate(std::size_t axis, double v);
  template <std::size_t D, bool Clamp>
  double evaluate_n(const double* input);

  const FunctionTable* table_;
  std::size_t n_ = 0;  ///< table inputs
  bool clamp_ = false;
  const double* values_ = nullptr;
  std::size_t strides_[FunctionTable::kMaxInputs] = {};
  Axis axis_[FunctionTable::kMaxInputs] = {};
  std::size_t cell_[FunctionTable::kMaxInputs] = {};
  std::vector<std::uint64_t> below_, above_;
  std::uint64_t nan_ = 0;
};

}  // namespace hybridsim
