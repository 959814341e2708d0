// Virtual-clock loop throughput: the CVODE path and the exact (matrix-exponential) path
// side by side in one run, at aT = 0.01 and 0.1, CVODE at rtol 1e-10. Each benchmark also
// reports how far its samples deviate from the exact path (max |dx| over the run, x(0) = 1),
// so that speed is never bought with accuracy unnoticed.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/emulator/emulator.hpp"

using namespace hybridsim;

namespace {

constexpr int kFrames = 20000;

LoopSpec spec_for(double aT, SolverSpec::Integrator integ, bool update, double rtol) {
  LoopSpec s = make_builtin_loop({});
  s.timing.frame_s = aT / s.a;
  s.timing.duration_s = kFrames * s.timing.frame_s;
  s.update.enabled = update;
  s.solver.integrator = integ;
  s.solver.rtol = rtol;
  return s;
}

// The same loop with its analog side as a loop file's equations (muparser), x' = xdot,
// xdot' = -F + f: what a user's nonlinear loop costs against the linear patch.
LoopSpec as_equations(LoopSpec s) {
  auto eq = std::make_shared<EquationModel>();
  eq->origin = "bench";
  eq->states = {"x", "xdot"};
  eq->dacs = {"F"};
  eq->rhs = {"xdot", "-F + f"};
  eq->rhs_where = {"equations.x", "equations.xdot"};
  eq->channels = {"", ""};
  s.patch.equations = eq;
  return s;
}

struct Xs final : FrameSink {
  std::vector<double> x;
  void on_frame(const FrameRecord& r) override { x.push_back(r.state[0]); }
};

double deviation_from_exact(const LoopSpec& s) {
  LoopSpec e = s;
  e.solver.integrator = SolverSpec::Integrator::Exact;
  e.patch.equations = nullptr;  // the equations' reference: the same loop as a linear patch
  Xs a, b;
  Emulator(s).run(&a);
  Emulator(e).run(&b);
  double w = 0;
  for (std::size_t i = 0; i < a.x.size(); ++i) w = std::max(w, std::abs(a.x[i] - b.x[i]));
  return w;
}

void BM_Loop(benchmark::State& st, SolverSpec::Integrator integ, double aT, bool update, double rtol = 1e-10,
             SolverSpec::Method method = SolverSpec::Method::Adams, bool equations = false) {
  LoopSpec s = spec_for(aT, integ, update, rtol);
  s.solver.method = method;
  if (equations) s = as_equations(s);
  std::int64_t frames = 0;
  for (auto _ : st) {
    Emulator em(s);
    const RunStats r = em.run(nullptr);
    benchmark::DoNotOptimize(r.frames);
    frames += r.frames;
  }
  st.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  st.counters["max_dev_vs_exact"] = deviation_from_exact(s);
}

}  // namespace

BENCHMARK_CAPTURE(BM_Loop, cvode_aT0 .01, SolverSpec::Integrator::Cvode, 0.01, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Loop, exact_aT0 .01, SolverSpec::Integrator::Exact, 0.01, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Loop, cvode_aT0 .1, SolverSpec::Integrator::Cvode, 0.1, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Loop, exact_aT0 .1, SolverSpec::Integrator::Exact, 0.1, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Loop, cvode_update_aT0 .01, SolverSpec::Integrator::Cvode, 0.01, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Loop, exact_update_aT0 .01, SolverSpec::Integrator::Exact, 0.01, true)
    ->Unit(benchmark::kMillisecond);

// The paper loop written as equations, beside cvode_aT0.01 and cvode_update_aT0.01.
BENCHMARK_CAPTURE(BM_Loop, equations_aT0 .01, SolverSpec::Integrator::Cvode, 0.01, false, 1e-10,
                  SolverSpec::Method::Adams, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Loop, equations_update_aT0 .01, SolverSpec::Integrator::Cvode, 0.01, true, 1e-10,
                  SolverSpec::Method::Adams, true)
    ->Unit(benchmark::kMillisecond);

// A tighter tolerance for comparison.
BENCHMARK_CAPTURE(BM_Loop, cvode_rtol1e - 12_aT0.01, SolverSpec::Integrator::Cvode, 0.01, false, 1e-12)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Loop, cvode_bdf_aT0 .01, SolverSpec::Integrator::Cvode, 0.01, false, 1e-10,
                  SolverSpec::Method::Bdf)
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
