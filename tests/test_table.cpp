// FunctionTable and TableCursor: interpolation, extrapolation, gradients, validation,
// cell location and range/NaN accounting.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/table.hpp"
#include "error_of.hpp"

namespace hybridsim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// A multilinear function of up to 4 inputs (missing inputs are 0): every table on
/// any grid reproduces it exactly, inside the range and, extrapolating linearly, outside.
double f_multi(const double* x, std::size_t d) {
  const double a = x[0];
  const double b = d > 1 ? x[1] : 0.0;
  const double c = d > 2 ? x[2] : 0.0;
  const double e = d > 3 ? x[3] : 0.0;
  return 1.0 + 2.0 * a - b + 3.0 * a * b + 0.5 * a * b * c - 0.7 * c + 1.5 * e + 0.25 * a * b * c * e -
         0.3 * b * e;
}

/// Analytic gradient of f_multi.
void f_multi_grad(const double* x, std::size_t d, double* g) {
  const double a = x[0];
  const double b = d > 1 ? x[1] : 0.0;
  const double c = d > 2 ? x[2] : 0.0;
  const double e = d > 3 ? x[3] : 0.0;
  const double ga = 2.0 + 3.0 * b + 0.5 * b * c + 0.25 * b * c * e;
  const double gb = -1.0 + 3.0 * a + 0.5 * a * c + 0.25 * a * c * e - 0.3 * e;
  const double gc = 0.5 * a * b - 0.7 + 0.25 * a * b * e;
  const double ge = 1.5 + 0.25 * a * b * c - 0.3 * b;
  const double all[4] = {ga, gb, gc, ge};
  for (std::size_t k = 0; k < d; ++k) g[k] = all[k];
}

std::vector<double> uniform_bp(double lo, double hi, std::size_t n) {
  std::vector<double> bp(n);
  for (std::size_t i = 0; i < n; ++i)
    bp[i] = lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(n - 1);
  return bp;
}

std::vector<double> random_bp(std::mt19937_64& rng, double lo, std::size_t n) {
  std::uniform_real_distribution<double> w(0.05, 2.0);
  std::vector<double> bp(n);
  bp[0] = lo;
  for (std::size_t i = 1; i < n; ++i) bp[i] = bp[i - 1] + w(rng);
  return bp;
}

/// Tabulates fn on the grid of `axes` (row-major, last axis fastest).
template <class Fn>
FunctionTable tabulate(std::vector<TableAxis> axes, Fn fn, Extrapolation e = Extrapolation::Linear) {
  const std::size_t d = axes.size();
  std::size_t count = 1;
  for (const auto& a : axes) count *= a.breakpoints.size();
  std::vector<double> values(count);
  for (std::size_t k = 0; k < count; ++k) {
    double x[4];
    std::size_t rest = k;
    for (std::size_t a = d; a-- > 0;) {
      const std::size_t n = axes[a].breakpoints.size();
      x[a] = axes[a].breakpoints[rest % n];
      rest /= n;
    }
    values[k] = fn(x, d);
  }
  return FunctionTable("T", std::move(axes), std::move(values), e);
}

const char* kNames[4] = {"x", "y", "z", "w"};

std::vector<TableAxis> make_axes(std::size_t d, bool uniform, std::mt19937_64& rng) {
  static const std::size_t sizes[4] = {7, 5, 4, 3};
  static const double los[4] = {-2.0, -1.0, 0.5, -3.0};
  std::vector<TableAxis> axes(d);
  for (std::size_t a = 0; a < d; ++a) {
    axes[a].name = kNames[a];
    axes[a].breakpoints =
        uniform ? uniform_bp(los[a], los[a] + 3.0, sizes[a]) : random_bp(rng, los[a], sizes[a]);
  }
  return axes;
}

// ---------------------------------------------------------------------------------------
// FunctionTable

TEST(TableTest, MultilinearIsExactInAllDimensionsIncludingExtrapolation) {
  std::mt19937_64 rng(12345);
  for (std::size_t d = 1; d <= 4; ++d) {
    for (bool uniform : {true, false}) {
      SCOPED_TRACE("d=" + std::to_string(d) + (uniform ? " uniform" : " non-uniform"));
      const FunctionTable t = tabulate(make_axes(d, uniform, rng), f_multi);
      ASSERT_EQ(t.inputs(), d);
      TableCursor cur(t);
      for (int k = 0; k < 2000; ++k) {
        double x[4];
        for (std::size_t a = 0; a < d; ++a) {
          const auto& bp = t.axes()[a].breakpoints;
          const double span = bp.back() - bp.front();
          std::uniform_real_distribution<double> u(bp.front() - 0.5 * span, bp.back() + 0.5 * span);
          x[a] = u(rng);
        }
        const double expect = f_multi(x, d);
        const double got = t.evaluate(x);
        EXPECT_NEAR(got, expect, 1e-11 * (1.0 + std::fabs(expect)));
        EXPECT_EQ(cur.evaluate(x), got);  // the cursor computes bit-identical results
      }
    }
  }
}

TEST(TableTest, ExactOnBreakpoints) {
  std::mt19937_64 rng(7);
  for (std::size_t d = 1; d <= 4; ++d) {
    for (bool uniform : {true, false}) {
      std::vector<TableAxis> axes = make_axes(d, uniform, rng);
      // Arbitrary (non-multilinear) values: a lookup at a grid point must return them.
      std::uniform_real_distribution<double> u(-10.0, 10.0);
      const FunctionTable t = tabulate(axes, [&](const double*, std::size_t) { return u(rng); });
      for (Extrapolation e : {Extrapolation::Linear, Extrapolation::Clamp}) {
        const FunctionTable te(t.name(), t.axes(), t.values(), e);
        TableCursor cur(te);
        const std::size_t count = te.values().size();
        for (std::size_t k = 0; k < count; ++k) {
          std::size_t idx[4];
          double x[4];
          std::size_t rest = k;
          for (std::size_t a = d; a-- > 0;) {
            const std::size_t n = te.axes()[a].breakpoints.size();
            idx[a] = rest % n;
            x[a] = te.axes()[a].breakpoints[idx[a]];
            rest /= n;
          }
          EXPECT_EQ(te.at(idx), te.values()[k]);
          EXPECT_EQ(te.evaluate(x), te.values()[k]) << "grid point " << k << " d=" << d;
          EXPECT_EQ(cur.evaluate(x), te.values()[k]) << "grid point " << k << " d=" << d;
        }
      }
    }
  }
}

TEST(TableTest, UniformFlagDetection) {
  auto make = [](std::vector<double> bp) {
    std::vector<double> v(bp.size(), 0.0);
    return FunctionTable("T", {TableAxis{"x", std::move(bp)}}, std::move(v), Extrapolation::Linear);
  };
  EXPECT_TRUE(make({0, 1, 2, 3}).axes()[0].uniform);
  EXPECT_TRUE(make({5, 7}).axes()[0].uniform);
  std::vector<double> tenths;
  for (int i = 0; i <= 10; ++i) tenths.push_back(-0.3 + 0.1 * i);  // not exact in binary
  EXPECT_TRUE(make(tenths).axes()[0].uniform);
  EXPECT_FALSE(make({0, 1, 3}).axes()[0].uniform);
  EXPECT_FALSE(make({0, 1, 2, 3.000001}).axes()[0].uniform);
}

TEST(TableTest, NonUniformPiecewiseLinearAndLinearExtrapolation) {
  // 1-D, not linear overall: f = x^2 sampled at 0, 1, 3.
  const FunctionTable t("sq", {TableAxis{"x", {0.0, 1.0, 3.0}}}, {0.0, 1.0, 9.0}, Extrapolation::Linear);
  auto ev = [&](double x) { return t.evaluate(&x); };
  EXPECT_DOUBLE_EQ(ev(0.5), 0.5);
  EXPECT_DOUBLE_EQ(ev(2.0), 5.0);  // halfway from 1 to 9
  EXPECT_DOUBLE_EQ(ev(2.5), 7.0);
  EXPECT_DOUBLE_EQ(ev(-1.0), -1.0);        // first cell extended: slope 1
  EXPECT_DOUBLE_EQ(ev(4.0), 13.0);         // last cell extended: slope 4
  EXPECT_FALSE(std::isfinite(ev(-kInf)));  // infinite input: not a usable value
}

TEST(TableTest, ClampHoldsTheEdgeValues) {
  std::mt19937_64 rng(99);
  const FunctionTable t = tabulate(make_axes(2, false, rng), f_multi, Extrapolation::Clamp);
  EXPECT_EQ(t.extrapolation(), Extrapolation::Clamp);
  const auto& bx = t.axes()[0].breakpoints;
  const auto& by = t.axes()[1].breakpoints;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 500; ++k) {
    const double x[2] = {bx.front() + (bx.back() - bx.front()) * (0.5 + 1.5 * u(rng)),
                         by.front() + (by.back() - by.front()) * (0.5 + 1.5 * u(rng))};
    const double xc[2] = {std::clamp(x[0], bx.front(), bx.back()), std::clamp(x[1], by.front(), by.back())};
    EXPECT_NEAR(t.evaluate(x), f_multi(xc, 2), 1e-11 * (1.0 + std::fabs(f_multi(xc, 2))));
    EXPECT_EQ(t.evaluate(x), t.evaluate(xc));
    double g[2], gc[2];
    t.gradient(x, g);
    f_multi_grad(xc, 2, gc);
    for (int a = 0; a < 2; ++a) {
      const bool outside = x[a] != xc[a];
      if (outside) {
        EXPECT_EQ(g[a], 0.0);
      } else {
        EXPECT_NEAR(g[a], gc[a], 1e-9 * (1.0 + std::fabs(gc[a])));
      }
    }
  }
  // Infinite inputs clamp too.
  const double inf_in[2] = {kInf, -kInf};
  const double edge[2] = {bx.back(), by.front()};
  EXPECT_EQ(t.evaluate(inf_in), t.evaluate(edge));
}

TEST(TableTest, GradientOfMultilinearFunctionIsExact) {
  std::mt19937_64 rng(4242);
  for (std::size_t d = 1; d <= 4; ++d) {
    for (bool uniform : {true, false}) {
      const FunctionTable t = tabulate(make_axes(d, uniform, rng), f_multi);
      for (int k = 0; k < 500; ++k) {
        double x[4], g[4], ge[4];
        for (std::size_t a = 0; a < d; ++a) {
          const auto& bp = t.axes()[a].breakpoints;
          const double span = bp.back() - bp.front();
          std::uniform_real_distribution<double> u(bp.front() - 0.3 * span, bp.back() + 0.3 * span);
          x[a] = u(rng);
        }
        t.gradient(x, g);
        f_multi_grad(x, d, ge);
        for (std::size_t a = 0; a < d; ++a)
          EXPECT_NEAR(g[a], ge[a], 1e-9 * (1.0 + std::fabs(ge[a]))) << "d=" << d << " a=" << a;
      }
    }
  }
}

TEST(TableTest, GradientIsTheSlopeOfTheContainingCell) {
  const FunctionTable lin("sq", {TableAxis{"x", {0.0, 1.0, 3.0}}}, {0.0, 1.0, 9.0}, Extrapolation::Linear);
  const FunctionTable cl("sq", lin.axes(), lin.values(), Extrapolation::Clamp);
  auto g = [](const FunctionTable& t, double x) {
    double out;
    t.gradient(&x, &out);
    return out;
  };
  EXPECT_DOUBLE_EQ(g(lin, 0.5), 1.0);
  EXPECT_DOUBLE_EQ(g(lin, 1.0), 4.0);  // a breakpoint belongs to the cell above it
  EXPECT_DOUBLE_EQ(g(lin, 3.0), 4.0);  // the last breakpoint to the last cell
  EXPECT_DOUBLE_EQ(g(lin, -2.0), 1.0);
  EXPECT_DOUBLE_EQ(g(lin, 7.0), 4.0);
  EXPECT_DOUBLE_EQ(g(cl, 3.0), 4.0);
  EXPECT_EQ(g(cl, 3.5), 0.0);
  EXPECT_EQ(g(cl, -0.1), 0.0);

  // 2-D: f = x*y on [0,1]x[0,2]: df/dx = y, df/dy = x.
  const FunctionTable xy("xy", {TableAxis{"x", {0.0, 1.0}}, TableAxis{"y", {0.0, 2.0}}}, {0.0, 0.0, 0.0, 2.0},
                         Extrapolation::Linear);
  const double in[2] = {0.25, 1.5};
  double gr[2];
  xy.gradient(in, gr);
  EXPECT_DOUBLE_EQ(gr[0], 1.5);
  EXPECT_DOUBLE_EQ(gr[1], 0.25);
  const double nan_in[2] = {0.25, kNaN};
  xy.gradient(nan_in, gr);
  EXPECT_TRUE(std::isnan(gr[0]));
  EXPECT_TRUE(std::isnan(gr[1]));
}

TEST(TableTest, FindCellSemantics) {
  const FunctionTable t("T", {TableAxis{"x", {0.0, 1.0, 2.5, 4.0}}}, {0, 1, 2, 3}, Extrapolation::Linear);
  EXPECT_EQ(t.find_cell(0, -5.0), 0u);
  EXPECT_EQ(t.find_cell(0, 0.0), 0u);
  EXPECT_EQ(t.find_cell(0, 0.999), 0u);
  EXPECT_EQ(t.find_cell(0, 1.0), 1u);
  EXPECT_EQ(t.find_cell(0, 2.4999), 1u);
  EXPECT_EQ(t.find_cell(0, 2.5), 2u);
  EXPECT_EQ(t.find_cell(0, 4.0), 2u);
  EXPECT_EQ(t.find_cell(0, 100.0), 2u);
  EXPECT_EQ(t.find_cell(0, kInf), 2u);
  EXPECT_EQ(t.find_cell(0, -kInf), 0u);
}

TEST(TableTest, NanInputGivesNan) {
  const FunctionTable t("T", {TableAxis{"x", {0.0, 1.0}}, TableAxis{"y", {0.0, 1.0}}}, {0, 1, 2, 3},
                        Extrapolation::Clamp);
  const double a[2] = {kNaN, 0.5};
  const double b[2] = {0.5, kNaN};
  EXPECT_TRUE(std::isnan(t.evaluate(a)));
  EXPECT_TRUE(std::isnan(t.evaluate(b)));
  EXPECT_TRUE(std::isnan(FunctionTable().evaluate(a)));  // an empty table has no value
}

TEST(TableTest, AccessorsAndExtrapolationNames) {
  const FunctionTable t("F", {TableAxis{"x", {0.0, 1.0}}, TableAxis{"v", {0.0, 1.0, 2.0}}},
                        {0, 1, 2, 3, 4, 5}, Extrapolation::Clamp);
  EXPECT_EQ(t.name(), "F");
  EXPECT_EQ(t.inputs(), 2u);
  EXPECT_EQ(t.axes()[1].name, "v");
  const std::size_t idx[2] = {1, 2};
  EXPECT_EQ(t.at(idx), 5.0);
  EXPECT_STREQ(to_string(Extrapolation::Linear), "linear");
  EXPECT_STREQ(to_string(Extrapolation::Clamp), "clamp");
  EXPECT_EQ(parse_extrapolation("linear", "x"), Extrapolation::Linear);
  EXPECT_EQ(parse_extrapolation("Clamp", "x"), Extrapolation::Clamp);
  EXPECT_EQ(error_of([] { parse_extrapolation("cubic", "loop.json: table.extrapolation"); }),
            "loop.json: table.extrapolation: unknown extrapolation 'cubic' (expected 'linear' "
            "or 'clamp')");
}

TEST(TableTest, ValidationErrorsNameTheProblem) {
  using V = std::vector<double>;
  auto make = [](std::vector<TableAxis> axes, V values) {
    return [axes, values] { FunctionTable("F", axes, values, Extrapolation::Linear, "F.csv"); };
  };
  EXPECT_EQ(error_of(make({}, {1.0})), "F.csv: table 'F' has no inputs (need 1 to 4)");
  EXPECT_EQ(
      error_of(make({{"a", {0, 1}}, {"b", {0, 1}}, {"c", {0, 1}}, {"d", {0, 1}}, {"e", {0, 1}}}, V(32, 0.0))),
      "F.csv: table 'F' has 5 inputs (at most 4 are supported)");
  EXPECT_EQ(error_of(make({{"x", {0}}}, {1.0})), "F.csv: axis 'x' has 1 breakpoint (need at least 2)");
  EXPECT_EQ(error_of(make({{"x", {}}}, {})), "F.csv: axis 'x' has 0 breakpoints (need at least 2)");
  EXPECT_EQ(error_of(make({{"x", {0, 1, 2, 2, 3}}}, V(5, 0.0))),
            "F.csv: axis 'x' breakpoints not strictly increasing at index 3 (2.0 after 2.0)");
  EXPECT_EQ(error_of(make({{"x", {0, 1}}, {"y", {0, 1.5, 0.5}}}, V(6, 0.0))),
            "F.csv: axis 'y' breakpoints not strictly increasing at index 2 (0.5 after 1.5)");
  EXPECT_EQ(error_of(make({{"x", {0, kNaN}}}, V(2, 0.0))),
            "F.csv: axis 'x' breakpoint 1 is not finite (nan)");
  EXPECT_EQ(error_of(make({{"x", {-kInf, 0}}}, V(2, 0.0))),
            "F.csv: axis 'x' breakpoint 0 is not finite (-inf)");
  EXPECT_EQ(error_of(make({{"x", {0, 1}}, {"y", {0, 1, 2}}}, V(5, 0.0))),
            "F.csv: table 'F' needs 6 values for its 2 x 3 grid, got 5");
  EXPECT_EQ(error_of(make({{"x", {0, 1}}, {"y", {0, 1, 2}}}, {0, 0, 0, 0, kInf, 0})),
            "F.csv: table 'F' value 4 (at x = 1.0, y = 1.0) is not finite (inf)");
  EXPECT_EQ(error_of(make({{"x", {-1e308, 1e308}}}, V(2, 0.0))),
            "F.csv: axis 'x' breakpoint range is too large (-1e+308 to 1e+308)");
  EXPECT_EQ(error_of(make({{"x", {0, 1e-320}}}, V(2, 0.0))),
            "F.csv: axis 'x' breakpoints 0.0 and 1e-320 are too close");
  // The default origin.
  EXPECT_EQ(error_of([] {
              FunctionTable("F", {TableAxis{"x", {1, 0}}}, {0, 0}, Extrapolation::Linear);
            }),
            "table: axis 'x' breakpoints not strictly increasing at index 1 (0.0 after 1.0)");
}

// ---------------------------------------------------------------------------------------
// TableCursor

/// Checks that the cursor's cells agree with binary search and its value with the
/// stateless lookup, for a sequence of inputs.
void check_sequence(const FunctionTable& t, const std::vector<std::vector<double>>& seq) {
  TableCursor cur(t);
  const std::size_t d = t.inputs();
  std::size_t failures = 0;
  for (std::size_t k = 0; k < seq.size() && failures < 10; ++k) {
    const double* x = seq[k].data();
    const double v = cur.evaluate(x);
    for (std::size_t a = 0; a < d; ++a) {
      if (cur.last_cells()[a] != t.find_cell(a, x[a])) {
        ++failures;
        ADD_FAILURE() << "step " << k << " axis " << a << " input " << x[a] << ": cursor cell "
                      << cur.last_cells()[a] << ", find_cell " << t.find_cell(a, x[a]);
      }
    }
    if (v != t.evaluate(x)) {
      ++failures;
      ADD_FAILURE() << "step " << k << ": cursor " << v << " table " << t.evaluate(x);
    }
  }
}

std::vector<TableAxis> cursor_axes(std::size_t d, bool uniform, std::mt19937_64& rng) {
  static const std::size_t sizes[4] = {41, 17, 9, 6};
  std::vector<TableAxis> axes(d);
  for (std::size_t a = 0; a < d; ++a) {
    axes[a].name = kNames[a];
    // Tenths are not exact in binary: the uniform estimate must be fixed up.
    axes[a].breakpoints =
        uniform
            ? uniform_bp(-0.3 * static_cast<double>(a + 1),
                         0.1 * static_cast<double>(sizes[a] - 1) - 0.3 * static_cast<double>(a + 1), sizes[a])
            : random_bp(rng, -1.0, sizes[a]);
  }
  return axes;
}

TEST(TableCursorTest, CellsMatchBinarySearchOnRandomInputs) {
  std::mt19937_64 rng(2024);
  for (std::size_t d = 1; d <= 4; ++d) {
    for (bool uniform : {true, false}) {
      SCOPED_TRACE("d=" + std::to_string(d) + (uniform ? " uniform" : " non-uniform"));
      const FunctionTable t = tabulate(cursor_axes(d, uniform, rng), f_multi);
      EXPECT_EQ(t.axes()[0].uniform, uniform);
      std::vector<std::vector<double>> seq;
      for (int k = 0; k < 5000; ++k) {
        std::vector<double> x(d);
        for (std::size_t a = 0; a < d; ++a) {
          const auto& bp = t.axes()[a].breakpoints;
          const double span = bp.back() - bp.front();
          std::uniform_real_distribution<double> u(bp.front() - 0.2 * span, bp.back() + 0.2 * span);
          std::uniform_int_distribution<std::size_t> pick(0, bp.size() - 1);
          const int kind = static_cast<int>(rng() % 8);
          if (kind == 0) {
            x[a] = bp[pick(rng)];  // exactly on a breakpoint
          } else if (kind == 1) {
            x[a] = std::nextafter(bp[pick(rng)], -kInf);  // just below one
          } else if (kind == 2) {
            x[a] = std::nextafter(bp[pick(rng)], kInf);  // just above one
          } else {
            x[a] = u(rng);
          }
        }
        seq.push_back(std::move(x));
      }
      check_sequence(t, seq);
    }
  }
}

TEST(TableCursorTest, CellsMatchBinarySearchOnSmoothInputs) {
  std::mt19937_64 rng(77);
  for (std::size_t d = 1; d <= 4; ++d) {
    for (bool uniform : {true, false}) {
      const FunctionTable t = tabulate(cursor_axes(d, uniform, rng), f_multi);
      // Slow sines (many frames per cell, the walk's common case) and faster ones
      // (several cells per frame: the walk gives up and falls back to binary search),
      // each sweeping a bit past both ends of the range.
      for (double cycles : {1.0, 7.0, 400.0}) {
        SCOPED_TRACE("d=" + std::to_string(d) + (uniform ? " uniform" : " non-uniform") +
                     " cycles=" + std::to_string(cycles));
        const int frames = 20000;
        std::vector<std::vector<double>> seq;
        for (int k = 0; k < frames; ++k) {
          std::vector<double> x(d);
          for (std::size_t a = 0; a < d; ++a) {
            const auto& bp = t.axes()[a].breakpoints;
            const double mid = 0.5 * (bp.front() + bp.back());
            const double amp = 0.6 * (bp.back() - bp.front());
            const double phase =
                2.0 * std::numbers::pi * cycles * k / frames * (1.0 + 0.37 * static_cast<double>(a)) +
                static_cast<double>(a);
            x[a] = mid + amp * std::sin(phase);
          }
          seq.push_back(std::move(x));
        }
        check_sequence(t, seq);
      }
    }
  }
}

TEST(TableCursorTest, WalksAndJumpsOnNonUniformAxis) {
  // Breakpoints 0, 1, 3, 6, 10, ... (widths 1, 2, 3, ...): walking up/down 1..3 cells
  // and jumping further, in both directions.
  std::vector<double> bp{0.0};
  for (int i = 1; i < 30; ++i) bp.push_back(bp.back() + i);
  const FunctionTable t("T", {TableAxis{"x", bp}}, std::vector<double>(bp.size(), 1.0),
                        Extrapolation::Linear);
  ASSERT_FALSE(t.axes()[0].uniform);
  std::vector<std::vector<double>> seq;
  for (std::size_t from = 0; from + 1 < bp.size(); ++from) {
    for (std::size_t to = 0; to + 1 < bp.size(); ++to) {
      seq.push_back({0.5 * (bp[from] + bp[from + 1])});
      seq.push_back({bp[to]});
      seq.push_back({0.5 * (bp[to] + bp[to + 1])});
    }
  }
  seq.push_back({bp.back()});
  seq.push_back({-1.0});
  seq.push_back({bp.back() + 1.0});
  seq.push_back({bp[1]});
  check_sequence(t, seq);
}

TEST(TableCursorTest, CountsOutOfRangePerAxis) {
  const FunctionTable t("T", {TableAxis{"x", {0.0, 1.0}}, TableAxis{"y", {0.0, 1.0, 2.0}}},
                        {0, 1, 2, 3, 4, 5}, Extrapolation::Linear);
  TableCursor cur(t);
  auto ev = [&](double x, double y) {
    const double in[2] = {x, y};
    return cur.evaluate(in);
  };
  ev(0.5, 1.0);     // inside
  ev(0.0, 2.0);     // on both ends: inside
  ev(1.0, 0.0);     // inside
  ev(-0.1, 1.0);    // x below
  ev(-0.1, 2.5);    // x below, y above
  ev(1.5, -1.0);    // x above, y below
  ev(2.0, 3.0);     // x above, y above
  ev(kInf, -kInf);  // x above, y below
  ASSERT_EQ(cur.below_range().size(), 2u);
  EXPECT_EQ(cur.below_range()[0], 2u);
  EXPECT_EQ(cur.above_range()[0], 3u);
  EXPECT_EQ(cur.below_range()[1], 2u);
  EXPECT_EQ(cur.above_range()[1], 2u);
  EXPECT_EQ(cur.out_of_range_total(), 9u);
  EXPECT_EQ(cur.nan_inputs(), 0u);
  // Linear extrapolation of f = 3x + y from the edge cells.
  EXPECT_DOUBLE_EQ(ev(2.0, 3.0), 9.0);
  EXPECT_DOUBLE_EQ(ev(-1.0, -1.0), -4.0);
  EXPECT_EQ(cur.out_of_range_total(), 13u);
  EXPECT_EQ(&cur.table(), &t);
}

TEST(TableCursorTest, NanInputReturnsNanAndIsCounted) {
  const FunctionTable t("T", {TableAxis{"x", {0.0, 1.0}}, TableAxis{"y", {0.0, 1.0, 2.0}}},
                        {0, 1, 2, 3, 4, 5}, Extrapolation::Clamp);
  TableCursor cur(t);
  const double good[2] = {0.5, 1.5};
  const double expect = cur.evaluate(good);
  EXPECT_EQ(cur.last_cells()[0], 0u);
  EXPECT_EQ(cur.last_cells()[1], 1u);
  const double bad1[2] = {kNaN, 1.5};
  const double bad2[2] = {-5.0, kNaN};  // out of range on x, but the lookup is void
  EXPECT_TRUE(std::isnan(cur.evaluate(bad1)));
  EXPECT_TRUE(std::isnan(cur.evaluate(bad2)));
  EXPECT_EQ(cur.nan_inputs(), 2u);
  EXPECT_EQ(cur.out_of_range_total(), 0u);
  EXPECT_EQ(cur.last_cells()[1], 1u);     // unchanged
  EXPECT_EQ(cur.evaluate(good), expect);  // and the cursor still works
  EXPECT_EQ(cur.nan_inputs(), 2u);
}

TEST(TableCursorTest, ClampCursorMatchesTable) {
  std::mt19937_64 rng(5);
  for (bool uniform : {true, false}) {
    const FunctionTable t = tabulate(cursor_axes(3, uniform, rng), f_multi, Extrapolation::Clamp);
    TableCursor cur(t);
    std::normal_distribution<double> n(0.0, 3.0);
    for (int k = 0; k < 3000; ++k) {
      const double x[3] = {n(rng), n(rng), n(rng)};
      EXPECT_EQ(cur.evaluate(x), t.evaluate(x));
    }
    EXPECT_GT(cur.out_of_range_total(), 0u);
  }
}

TEST(TableCursorTest, EmptyTableCursorReturnsNan) {
  const FunctionTable empty;
  TableCursor cur(empty);
  const double x[1] = {0.0};
  EXPECT_TRUE(std::isnan(cur.evaluate(x)));
  EXPECT_EQ(cur.out_of_range_total(), 0u);
}

}  // namespace
}  // namespace hybridsim
