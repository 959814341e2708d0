// Virtual-clock loop throughput: the CVODE path and the exact (matrix-exponential) path
// side by side in one run, at aT = 0.01 and 0.1, CVODE at rtol 1e-10. Each benchmark also
// reports how far its samples deviate from the exact path (max |dx| over the run, x(0) = 1),
// so that speed is never bought with accuracy unnoticed.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/fmi/fmu_instance.hpp"
#include "hybridsim/spec/builtin_loop.hpp"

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

#ifdef HYBRIDSIM_BENCH_FMU_DIR
// The same loop with its analog side the project's paper-plant FMU (tests/fmi, FMI 2 or 3):
// what an FMU plant costs against the equations path, side by side.
LoopSpec as_fmu(LoopSpec s, bool v3) {
  auto setup = std::make_shared<fmi::FmuSetup>();
  setup->model =
      fmi::FmuModel::load(std::string(HYBRIDSIM_BENCH_FMU_DIR) + (v3 ? "/paper3.fmu" : "/paper2.fmu"), true);
  setup->inputs = {std::optional<fmi::FmuElement>(setup->model->element("u"))};
  setup->forcing = setup->model->element("f");
  setup->channels = {setup->model->element(v3 ? "x[1]" : "x"), setup->model->element(v3 ? "x[2]" : "xdot")};
  auto eq = std::make_shared<EquationModel>();
  eq->origin = "bench";
  eq->states = {"x", "xdot"};
  eq->dacs = {"u"};
  eq->channels = {"x", "xdot"};
  eq->fmu = setup;
  s.patch.equations = eq;
  return s;
}
#endif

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
             SolverSpec::Method method = SolverSpec::Method::Adams, bool equations = false, int fmi = 0) {
  LoopSpec s = spec_for(aT, integ, update, rtol);
  s.solver.method = method;
  if (equations) s = as_equations(s);
#ifdef HYBRIDSIM_BENCH_FMU_DIR
  if (fmi) s = as_fmu(s, fmi == 3);
#else
  if (fmi) return st.SkipWithError("built without the test FMUs (tests/fmi)");
#endif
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

// The paper loop's plant as an FMU (FMI 2 and 3), beside equations_aT0.01 and
// equations_update_aT0.01 (issue 23: at least half their frames per second).
BENCHMARK_CAPTURE(BM_Loop, fmu2_aT0 .01, SolverSpec::Integrator::Cvode, 0.01, false, 1e-10,
                  SolverSpec::Method::Adams, false, 2)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Loop, fmu3_aT0 .01, SolverSpec::Integrator::Cvode, 0.01, false, 1e-10,
                  SolverSpec::Method::Adams, false, 3)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Loop, fmu2_update_aT0 .01, SolverSpec::Integrator::Cvode, 0.01, true, 1e-10,
                  SolverSpec::Method::Adams, false, 2)
    ->Unit(benchmark::kMillisecond);

// A tighter tolerance for comparison.
BENCHMARK_CAPTURE(BM_Loop, cvode_rtol1e - 12_aT0.01, SolverSpec::Integrator::Cvode, 0.01, false, 1e-12)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Loop, cvode_bdf_aT0 .01, SolverSpec::Integrator::Cvode, 0.01, false, 1e-10,
                  SolverSpec::Method::Bdf)
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
