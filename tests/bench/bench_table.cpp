// Function-generator lookups per frame: the cursor (search from last frame's cell)
// against the stateless binary search, on smooth and random inputs, side by side.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "hybridsim/spec/table.hpp"

using namespace hybridsim;

namespace {

FunctionTable make_table(bool uniform) {
  std::vector<double> bx, by;
  for (int i = 0; i <= 20; ++i) bx.push_back(uniform ? -1 + 0.1 * i : -1 + 2 * std::pow(i / 20.0, 1.5));
  for (int i = 0; i <= 40; ++i) by.push_back(uniform ? -2 + 0.1 * i : -2 + 4 * std::pow(i / 40.0, 1.5));
  std::vector<double> v;
  for (double x : bx)
    for (double y : by) v.push_back(1 + 2 * x - y + 3 * x * y);
  return FunctionTable("F", {{"x", bx}, {"y", by}}, v, Extrapolation::Linear);
}

std::vector<double> inputs(bool smooth) {
  const std::size_t n = 1 << 16;
  std::vector<double> in(2 * n);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double s = static_cast<double>(k) * 2e-4;
    in[2 * k] = smooth ? 0.95 * std::sin(s) : u(rng);
    in[2 * k + 1] = smooth ? 1.9 * std::cos(0.7 * s) : 2 * u(rng);
  }
  return in;
}

void BM_Cursor(benchmark::State& st, bool uniform, bool smooth) {
  const FunctionTable t = make_table(uniform);
  const auto in = inputs(smooth);
  TableCursor cur(t);
  std::size_t k = 0;
  const std::size_t n = in.size() / 2;
  for (auto _ : st) {
    benchmark::DoNotOptimize(cur.evaluate(&in[2 * k]));
    k = k + 1 == n ? 0 : k + 1;
  }
  st.SetItemsProcessed(st.iterations());
}

void BM_BinarySearch(benchmark::State& st, bool uniform, bool smooth) {
  const FunctionTable t = make_table(uniform);
  const auto in = inputs(smooth);
  std::size_t k = 0;
  const std::size_t n = in.size() / 2;
  for (auto _ : st) {
    benchmark::DoNotOptimize(t.evaluate(&in[2 * k]));
    k = k + 1 == n ? 0 : k + 1;
  }
  st.SetItemsProcessed(st.iterations());
}

}  // namespace

BENCHMARK_CAPTURE(BM_Cursor, uniform_smooth, true, true);
BENCHMARK_CAPTURE(BM_BinarySearch, uniform_smooth, true, true);
BENCHMARK_CAPTURE(BM_Cursor, nonuniform_smooth, false, true);
BENCHMARK_CAPTURE(BM_BinarySearch, nonuniform_smooth, false, true);
BENCHMARK_CAPTURE(BM_Cursor, uniform_random, true, false);
BENCHMARK_CAPTURE(BM_BinarySearch, uniform_random, true, false);
BENCHMARK_CAPTURE(BM_Cursor, nonuniform_random, false, false);
BENCHMARK_CAPTURE(BM_BinarySearch, nonuniform_random, false, false);

BENCHMARK_MAIN();
