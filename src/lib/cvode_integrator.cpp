#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "hybridsim/errors.hpp"
#include "hybridsim/integrator.hpp"

namespace hybridsim {
namespace {

class CvodeIntegrator final : public AnalogIntegrator {
 public:
  CvodeIntegrator(const AnalogModel& model, const SolverSpec& solver, double shortest_interval)
      : model_(model), solver_(solver), h0_(1e-8 * shortest_interval) {
    check(SUNContext_Create(nullptr, &ctx_), "SUNContext_Create");
    n_ = model.states();
    y_ = N_VNew_Serial(static_cast<sunindextype>(n_), ctx_);
    u_.assign(model.dacs(), 0.0);
    xdot_.assign(n_, 0.0);
    const bool adams = solver.method == SolverSpec::Method::Adams;
    mem_ = CVodeCreate(adams ? CV_ADAMS : CV_BDF, ctx_);
    if (!mem_ || !y_) throw RunError("cvode: out of memory");
    N_VConst(0.0, y_);
    check(CVodeInit(mem_, &CvodeIntegrator::rhs, 0.0, y_), "CVodeInit");
    check(CVodeSetUserData(mem_, this), "CVodeSetUserData");
    check(CVodeSStolerances(mem_, solver.effective_rtol(), solver.effective_atol()), "CVodeSStolerances");
    check(CVodeSetMaxNumSteps(mem_, 1000000), "CVodeSetMaxNumSteps");
    if (adams) {
      // Non-stiff loops: functional iteration needs no Jacobian and no linear solve.
      nls_ = SUNNonlinSol_FixedPoint(y_, 0, ctx_);
      check(CVodeSetNonlinearSolver(mem_, nls_), "CVodeSetNonlinearSolver");
    } else {
      A_ = SUNDenseMatrix(static_cast<sunindextype>(n_), static_cast<sunindextype>(n_), ctx_);
      ls_ = SUNLinSol_Dense(y_, A_, ctx_);
      check(CVodeSetLinearSolver(mem_, ls_, A_), "CVodeSetLinearSolver");
      if (model.linear()) check(CVodeSetJacFn(mem_, &CvodeIntegrator::jac), "CVodeSetJacFn");
    }
  }

  ~CvodeIntegrator() override {
    CVodeFree(&mem_);
    if (nls_) SUNNonlinSolFree(nls_);
    if (ls_) SUNLinSolFree(ls_);
    if (A_) SUNMatDestroy(A_);
    N_VDestroy(y_);
    SUNContext_Free(&ctx_);
  }

  void start(double t0, const double* x0, const double* u) override {
    for (std::size_t i = 0; i < n_; ++i) NV_Ith_S(y_, i) = x0[i];
    for (std::size_t j = 0; j < u_.size(); ++j) u_[j] = u[j];
    t_ = t0;
    reinit();
  }

  void advance(double t, std::size_t /*segment*/) override {
    if (t <= t_) return;
    check(CVodeSetStopTime(mem_, t), "CVodeSetStopTime");
    double tret = t_;
    const int flag = CVode(mem_, t, y_, &tret, CV_NORMAL);
    if (flag < 0)
      throw RunError("cvode: integration failed at t = " + std::to_string(tret) + " s (" + CVodeGetReturnFlagName(flag) +
                     "); try --solver bdf or looser --rtol/--atol");
    t_ = t;
  }

  void set_dac(const double* u) override {
    for (std::size_t j = 0; j < u_.size(); ++j) u_[j] = u[j];
    reinit();
  }

  void read_channels(const std::size_t* channels, std::size_t count, double* raw, double* feed) override {
    const double* x = state();
    // One derivative serves every channel latched at this instant; it sees the DAC value
    // still held (samples come before a DAC change at the same instant).
    const bool updating = model_.analog_horizon() != 0.0;
    if (updating && count) model_.derivative(t_, x, u_.data(), xdot_.data());
    for (std::size_t i = 0; i < count; ++i) {
      raw[i] = model_.channel_value(channels[i], x);
      feed[i] = updating ? model_.adc_feed(channels[i], x, xdot_.data()) : raw[i];
    }
  }

  const double* state() const override { return N_VGetArrayPointer(y_); }
  const double* dac() const override { return u_.data(); }
  double time() const override { return t_; }

  IntegratorStats stats() const override {
    IntegratorStats s;
    s.steps = steps_done_;
    s.rhs_evals = rhs_done_;
    long steps = 0, rhs = 0;
    CVodeGetNumSteps(mem_, &steps);
    CVodeGetNumRhsEvals(mem_, &rhs);
    s.steps += static_cast<std::uint64_t>(steps);
    s.rhs_evals += static_cast<std::uint64_t>(rhs);
    s.restarts = restarts_;
    s.last_restart_t = last_restart_t_;
    return s;
  }

 private:
  // Counters are reset by CVodeReInit, so they are banked first.
  void reinit() {
    long steps = 0, rhs = 0;
    CVodeGetNumSteps(mem_, &steps);
    CVodeGetNumRhsEvals(mem_, &rhs);
    steps_done_ += static_cast<std::uint64_t>(steps);
    rhs_done_ += static_cast<std::uint64_t>(rhs);
    check(CVodeReInit(mem_, t_, y_), "CVodeReInit");
    // CVODE restarts at order 1. Its own first-step estimate costs right-hand-side
    // evaluations at every restart, and the order-1 steps carry most of the per-frame
    // error; a fixed tiny first step (1e-8 of the shortest interval between
    // events) is cheaper and more accurate (measured: bench_emulator, NOTES in README).
    check(CVodeSetInitStep(mem_, h0_), "CVodeSetInitStep");
    ++restarts_;
    last_restart_t_ = t_;
  }

  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* data) {
    auto* self = static_cast<CvodeIntegrator*>(data);
    self->model_.derivative(t, N_VGetArrayPointer(y), self->u_.data(), N_VGetArrayPointer(ydot));
    return 0;
  }

  static int jac(sunrealtype, N_Vector, N_Vector, SUNMatrix J, void* data, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<CvodeIntegrator*>(data);
    const auto& A = self->model_.A();
    for (long i = 0; i < A.rows(); ++i)
      for (long j = 0; j < A.cols(); ++j) SM_ELEMENT_D(J, i, j) = A(i, j);
    return 0;
  }

  static void check(int flag, const char* what) {
    if (flag < 0) throw RunError(std::string("cvode: ") + what + " failed (" + std::to_string(flag) + ")");
  }

  const AnalogModel& model_;
  SolverSpec solver_;
  double h0_;
  SUNContext ctx_ = nullptr;
  void* mem_ = nullptr;
  N_Vector y_ = nullptr;
  SUNNonlinearSolver nls_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  SUNMatrix A_ = nullptr;
  std::size_t n_ = 0;
  std::vector<double> u_, xdot_;
  double t_ = 0;
  std::uint64_t steps_done_ = 0, rhs_done_ = 0, restarts_ = 0;
  double last_restart_t_ = -1;
};

}  // namespace

std::unique_ptr<AnalogIntegrator> make_cvode_integrator(const AnalogModel& model, const SolverSpec& solver,
                                                        const FrameSchedule& schedule) {
  double shortest = schedule.frame();
  for (std::size_t i = 0; i < schedule.instants().size(); ++i)
    if (schedule.segment(i) > 0) shortest = std::min(shortest, schedule.segment(i));
  return std::make_unique<CvodeIntegrator>(model, solver, shortest);
}

}  // namespace hybridsim
