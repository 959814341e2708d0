#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/analog/integrator.hpp"

namespace hybridsim {
namespace {

// Debian 12's SUNDIALS 6.4 is built without optimisation (-O0): its serial vector kernels
// cost 60-140 instructions a call on a two-state loop, and CVODE makes about 20 calls a
// step. These do the same arithmetic in the same order as those kernels (the trajectories
// are bit-identical), compiled with this project's flags; with the weight function below
// they cut a frame from 34k to 21k instructions (callgrind, aT = 0.01). CVODE's and the
// nonlinear solver's vectors are clones of y_, and a clone copies the ops table.
namespace kernels {

inline double* data(N_Vector v) { return NV_DATA_S(v); }
inline sunindextype length(N_Vector v) { return NV_LENGTH_S(v); }

void linear_sum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z) {
  const double *xd = data(x), *yd = data(y);
  double* zd = data(z);
  const sunindextype n = length(z);
  // The serial kernel factors these two cases, which rounds differently from a*x + b*y;
  // every other special case it has rounds the same as the general formula.
  if (a == b) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * (xd[i] + yd[i]);
  } else if (a == -b) {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * (xd[i] - yd[i]);
  } else {
    for (sunindextype i = 0; i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
  }
}

void scale(sunrealtype c, N_Vector x, N_Vector z) {
  const double* xd = data(x);
  double* zd = data(z);
  for (sunindextype i = 0, n = length(z); i < n; ++i) zd[i] = c * xd[i];
}

void constant(sunrealtype c, N_Vector z) {
  double* zd = data(z);
  for (sunindextype i = 0, n = length(z); i < n; ++i) zd[i] = c;
}

sunrealtype wrms_norm(N_Vector x, N_Vector w) {
  const double *xd = data(x), *wd = data(w);
  const sunindextype n = length(x);
  double sum = 0;
  for (sunindextype i = 0; i < n; ++i) {
    const double p = xd[i] * wd[i];
    sum += p * p;
  }
  return std::sqrt(sum / static_cast<double>(n));
}

int linear_combination(int nvec, sunrealtype* c, N_Vector* X, N_Vector z) {
  if (nvec == 1) return scale(c[0], X[0], z), 0;
  if (nvec == 2) return linear_sum(c[0], X[0], c[1], X[1], z), 0;
  double* zd = data(z);
  for (sunindextype j = 0, n = length(z); j < n; ++j) {
    double s = c[0] * data(X[0])[j];
    for (int i = 1; i < nvec; ++i) s += c[i] * data(X[i])[j];
    zd[j] = s;
  }
  return 0;
}

int scale_add_multi(int nvec, sunrealtype* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  const double* xd = data(x);
  const sunindextype n = length(x);
  for (int i = 0; i < nvec; ++i) {
    const double* yd = data(Y[i]);
    double* zd = data(Z[i]);
    for (sunindextype j = 0; j < n; ++j) zd[j] = a[i] * xd[j] + yd[j];
  }
  return 0;
}

int scale_vector_array(int nvec, sunrealtype* c, N_Vector* X, N_Vector* Z) {
  for (int i = 0; i < nvec; ++i) scale(c[i], X[i], Z[i]);
  return 0;
}

void install(N_Vector v) {
  v->ops->nvlinearsum = linear_sum;
  v->ops->nvscale = scale;
  v->ops->nvconst = constant;
  v->ops->nvwrmsnorm = wrms_norm;
  v->ops->nvlinearcombination = linear_combination;
  v->ops->nvscaleaddmulti = scale_add_multi;
  v->ops->nvscalevectorarray = scale_vector_array;
}

}  // namespace kernels

// CVODE's return flag as its name ("CV_TOO_MUCH_WORK"); the library mallocs the string.
std::string flag_name(int flag) {
  char* name = CVodeGetReturnFlagName(flag);
  if (!name) return std::to_string(flag);
  std::string s(name);
  std::free(name);
  return s;
}

void check(int flag, const char* what) {
  if (flag < 0) throw RunError(std::string("cvode: ") + what + " failed (" + flag_name(flag) + ")");
}

// A SUNDIALS constructor's result: null means it could not allocate.
template <class T>
T checked(T handle, const char* what) {
  if (!handle) throw RunError(std::string("cvode: ") + what + " failed (out of memory)");
  return handle;
}

// Owners of the SUNDIALS handles, so that a throw part-way through the constructor
// frees what was already made.
struct ContextFree {
  void operator()(SUNContext c) const { SUNContext_Free(&c); }
};
struct VectorFree {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct CvodeMemFree {
  void operator()(void* m) const { CVodeFree(&m); }
};
struct MatrixFree {
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
};
struct LinSolFree {
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
struct NonlinSolFree {
  void operator()(SUNNonlinearSolver s) const { SUNNonlinSolFree(s); }
};
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextFree>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorFree>;
using CvodeMemPtr = std::unique_ptr<void, CvodeMemFree>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixFree>;
using LinSolPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinSolFree>;
using NonlinSolPtr = std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NonlinSolFree>;

class CvodeIntegrator final : public AnalogIntegrator {
 public:
  CvodeIntegrator(const AnalogModel& model, const SolverSpec& solver, double shortest_interval)
      : model_(model),
        solver_(solver),
        h0_(1e-7 * shortest_interval),
        rtol_(solver.effective_rtol()),
        atol_(solver.effective_atol()),
        n_(model.states()) {
    SUNContext ctx = nullptr;
    check(SUNContext_Create(nullptr, &ctx), "SUNContext_Create");
    ctx_.reset(checked(ctx, "SUNContext_Create"));
    y_.reset(checked(N_VNew_Serial(static_cast<sunindextype>(n_), ctx_.get()), "N_VNew_Serial"));
    u_.assign(model.dacs(), 0.0);
    xdot_.assign(n_, 0.0);
    const bool adams = solver.method == SolverSpec::Method::Adams;
    mem_.reset(checked(CVodeCreate(adams ? CV_ADAMS : CV_BDF, ctx_.get()), "CVodeCreate"));
    void* mem = mem_.get();
    // Every vector CVODE and the nonlinear solver use is cloned from y_ (a clone copies
    // the ops table), so installing the kernels here reaches all of them.
    if (!solver.sundials_vector_ops) kernels::install(y_.get());
    N_VConst(0.0, y_.get());
    check(CVodeInit(mem, &CvodeIntegrator::rhs, 0.0, y_.get()), "CVodeInit");
    // A failure reaches the user once, as the RunError naming the flag, not also as
    // CVODE's own multi-line report on stderr.
    check(CVodeSetErrFile(mem, nullptr), "CVodeSetErrFile");
    check(CVodeSetUserData(mem, this), "CVodeSetUserData");
    // The scalar tolerances, weighted here: CVODE's own weight function is five unoptimised
    // vector calls at every step (see kernels).
    check(CVodeWFtolerances(mem, &CvodeIntegrator::ewt), "CVodeWFtolerances");
    check(CVodeSetMaxNumSteps(mem, 1000000), "CVodeSetMaxNumSteps");
    // Each restart climbs from h0 to the end of the interval. With the DAC held, a linear
    // patch's solution there is close to a quadratic, so from the second order-2 step on
    // the error estimate is at rounding level and only the growth cap bounds the step:
    // CVODE's cap of 10 a step made most of a frame's steps (6.3 a frame at aT = 0.01; 4.6
    // with 1e3). A jump by eta scales the rounding in the history array by up to eta^2;
    // at 1e3 that stays under rtol 1e-10 (error-test failures in 12 of 20000 frames, 833
    // at 3e3). The first growth stays at 10: the second step is still order 1, and its
    // error, h^2 |x''| / 2, is most of the frame's.
    check(CVodeSetEtaMaxFirstStep(mem, 10.0), "CVodeSetEtaMaxFirstStep");
    check(CVodeSetEtaMaxEarlyStep(mem, 1e3), "CVodeSetEtaMaxEarlyStep");
    if (adams) {
      // Non-stiff loops: functional iteration needs no Jacobian and no linear solve.
      nls_.reset(checked(SUNNonlinSol_FixedPoint(y_.get(), 0, ctx_.get()), "SUNNonlinSol_FixedPoint"));
      check(CVodeSetNonlinearSolver(mem, nls_.get()), "CVodeSetNonlinearSolver");
    } else {
      const auto n = static_cast<sunindextype>(n_);
      A_.reset(checked(SUNDenseMatrix(n, n, ctx_.get()), "SUNDenseMatrix"));
      ls_.reset(checked(SUNLinSol_Dense(y_.get(), A_.get(), ctx_.get()), "SUNLinSol_Dense"));
      check(CVodeSetLinearSolver(mem, ls_.get(), A_.get()), "CVodeSetLinearSolver");
      if (model.linear()) check(CVodeSetJacFn(mem, &CvodeIntegrator::jac), "CVodeSetJacFn");
    }
  }

  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  void start(double t0, const double* x0, const double* u) override {
    for (std::size_t i = 0; i < n_; ++i) NV_Ith_S(y_.get(), i) = x0[i];
    for (std::size_t j = 0; j < u_.size(); ++j) u_[j] = u[j];
    t_ = t0;
    reinit();
  }

  void advance(double t, std::size_t /*segment*/) override {
    if (t <= t_) return;
    check(CVodeSetStopTime(mem_.get(), t), "CVodeSetStopTime");
    double tret = t_;
    const int flag = CVode(mem_.get(), t, y_.get(), &tret, CV_NORMAL);
    if (flag < 0 && model_.failed()) throw RunError(model_.failure());
    if (flag < 0)
      throw RunError("cvode: integration failed at t = " + std::to_string(tret) + " s (" + flag_name(flag) +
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
    if (model_.failed()) throw RunError(model_.failure());
  }

  const double* state() const override { return NV_DATA_S(y_.get()); }
  const double* dac() const override { return u_.data(); }
  double time() const override { return t_; }

  IntegratorStats stats() const override {
    IntegratorStats s;
    s.steps = steps_done_;
    s.rhs_evals = rhs_done_;
    long steps = 0, rhs = 0;
    CVodeGetNumSteps(mem_.get(), &steps);
    CVodeGetNumRhsEvals(mem_.get(), &rhs);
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
    CVodeGetNumSteps(mem_.get(), &steps);
    CVodeGetNumRhsEvals(mem_.get(), &rhs);
    steps_done_ += static_cast<std::uint64_t>(steps);
    rhs_done_ += static_cast<std::uint64_t>(rhs);
    check(CVodeReInit(mem_.get(), t_, y_.get()), "CVodeReInit");
    // CVODE restarts at order 1. Its own first-step estimate costs right-hand-side
    // evaluations at every restart, and the order-1 steps carry most of the per-frame
    // error; a fixed tiny first step (1e-7 of the shortest interval between events, grown
    // at most tenfold for the second order-1 step) is cheaper and more accurate
    // (measured: bench_emulator; README, "How it works").
    check(CVodeSetInitStep(mem_.get(), h0_), "CVodeSetInitStep");
    ++restarts_;
    last_restart_t_ = t_;
  }

  // NV_DATA_S rather than N_VGetArrayPointer: two unoptimised library calls fewer each.
  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* data) {
    auto* self = static_cast<CvodeIntegrator*>(data);
    self->model_.derivative(t, NV_DATA_S(y), self->u_.data(), NV_DATA_S(ydot));
    // Unrecoverable: CVODE stops and advance() reports the equations' own message.
    return self->model_.failed() ? -1 : 0;
  }

  static int ewt(N_Vector y, N_Vector w, void* data) {
    const auto* self = static_cast<const CvodeIntegrator*>(data);
    const double* yd = NV_DATA_S(y);
    double* wd = NV_DATA_S(w);
    for (std::size_t i = 0; i < self->n_; ++i) wd[i] = 1.0 / (self->rtol_ * std::abs(yd[i]) + self->atol_);
    return 0;
  }

  static int jac(sunrealtype, N_Vector, N_Vector, SUNMatrix J, void* data, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<CvodeIntegrator*>(data);
    const auto& A = self->model_.A();
    for (long i = 0; i < A.rows(); ++i)
      for (long j = 0; j < A.cols(); ++j) SM_ELEMENT_D(J, i, j) = A(i, j);
    return 0;
  }

  const AnalogModel& model_;
  SolverSpec solver_;
  double h0_;
  double rtol_, atol_;
  std::size_t n_;
  // Declared in the order of creation: destroyed in reverse, CVODE's memory first and the
  // context last.
  ContextPtr ctx_;
  VectorPtr y_;
  MatrixPtr A_;
  LinSolPtr ls_;
  NonlinSolPtr nls_;
  CvodeMemPtr mem_;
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
