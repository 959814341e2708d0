// The library pipeline's calls as a C++ program makes them: what hybridsim.theory() does
// under Python (settings applied, prepare, the theory document), for the Python overhead
// benchmark (tests/bench/bench_python.py compares the two in one run).
//   build-*/tests/bench/bench_study
#include <benchmark/benchmark.h>

#include <nlohmann/json.hpp>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/loop_settings.hpp"
#include "hybridsim/study/prepared_loop.hpp"
#include "hybridsim/study/study_report.hpp"

using namespace hybridsim;

namespace {

// theory(aT=0.1, update=True): the built-in loop, its settings, prepare, the document.
void BM_TheoryDocument(benchmark::State& state) {
  const LoopSpec builtin = make_builtin_loop({});
  LoopSettings s;
  s.aT.set(0.1, "aT");
  s.update.set(true, "update");
  std::size_t sink = 0;
  for (auto _ : state) {
    LoopSpec spec = builtin;
    apply_settings(spec, s, SettingsUse::Analyze);
    const PreparedLoop p = prepare(spec);
    sink += theory_document(spec, p).size();
  }
  benchmark::DoNotOptimize(sink);
}
BENCHMARK(BM_TheoryDocument)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
