// Theory evaluations per second (analyze() on the built-in loop, each mechanism) and the
// wall time of a 20 x 20 sweep (zeta x aT, all four mechanisms: 1600 points), theory
// only and with an emulator run measured at every point.
//   build-*/tests/bench/bench_theory                      (all)
//   build-*/tests/bench/bench_theory --benchmark_filter=Sweep
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/analysis/sweep.hpp"
#include "hybridsim/theory/theory.hpp"

using namespace hybridsim;

namespace {

// analyze() of the built-in loop at aT, the mechanism state.range(0).
void analyse_at(benchmark::State& state, double aT) {
  const auto m = static_cast<Mechanism>(state.range(0));
  const LoopSpec spec = make_mechanism_loop(2 * M_PI, 0.2, aT, m, 0.5);
  double sink = 0;
  for (auto _ : state) {
    const TheoryResult t = analyze(spec);
    sink += t.max_abs_root;
  }
  benchmark::DoNotOptimize(sink);
  state.SetLabel(to_string(m));
  state.counters["evals_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Analyse(benchmark::State& state) { analyse_at(state, 0.1); }
BENCHMARK(BM_Analyse)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);

// A short frame (aT 1e-4): the principal root is refined on the map rebuilt in long double.
void BM_AnalyseShortFrame(benchmark::State& state) { analyse_at(state, 1e-4); }
BENCHMARK(BM_AnalyseShortFrame)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);

// The whole require search (4 mechanisms, 1 %, zeta 0.2).
void BM_Require(benchmark::State& state) {
  FrameRateQuery q;
  for (auto _ : state) benchmark::DoNotOptimize(required_frame_rate(q));
  state.SetLabel("4 mechanisms");
}
BENCHMARK(BM_Require)->Unit(benchmark::kMillisecond);

SweepOptions grid20(bool measure, unsigned threads) {
  SweepOptions o;
  o.zetas.clear();
  o.aTs.clear();
  for (int i = 0; i < 20; ++i) o.zetas.push_back(0.05 + 0.045 * i);                // 0.05 .. 0.905
  for (int i = 0; i < 20; ++i) o.aTs.push_back(0.005 * std::pow(60.0, i / 19.0));  // 0.005 .. 0.3
  o.measure = measure;
  o.threads = threads;
  return o;
}

// state.range(0): measure (0/1); state.range(1): threads (0 = all cores).
void BM_Sweep20x20(benchmark::State& state) {
  const SweepOptions o = grid20(state.range(0) != 0, static_cast<unsigned>(state.range(1)));
  std::size_t points = 0;
  for (auto _ : state) points += run_sweep(o).size();
  state.SetLabel(std::string(o.measure ? "theory+measured" : "theory only") + ", " +
                 (o.threads ? std::to_string(o.threads) + " thread" : std::string("all cores")));
  state.counters["points_per_s"] =
      benchmark::Counter(static_cast<double>(points), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Sweep20x20)->Args({0, 1})->Args({0, 0})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Sweep20x20)
    ->Args({1, 1})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
