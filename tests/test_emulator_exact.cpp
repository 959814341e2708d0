// The emulator against an exact discretization of the paper's loop computed here,
// independently of the library: x' = v, v' = -u + f, u the DAC, c = 2 zeta a v + a^2 x.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/emulator/emulator.hpp"

using namespace hybridsim;

namespace {

struct Collect final : FrameSink {
  std::vector<double> x, v;
  void on_frame(const FrameRecord& r) override {
    x.push_back(r.state[0]);
    v.push_back(r.state[1]);
  }
};

// Frame recurrence of the paper's timing: samples at nT just before the DAC takes c_{n-1}.
void reference(double a, double zeta, double T, bool update, int frames, std::vector<double>& xs,
               std::vector<double>& vs) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();  // [x, v, u]
  M(0, 1) = 1;
  M(1, 2) = -1;
  const Eigen::Matrix3d P = (M * T).exp();
  const double h = 1.5 * T;
  Eigen::Vector3d z(1.0, 0.0, 0.0);
  double c_prev = 0.0;
  for (int n = 0; n < frames; ++n) {
    xs.push_back(z(0));
    vs.push_back(z(1));
    double sx = z(0), sv = z(1);
    if (update) {
      sx += h * z(1);
      sv += h * (-z(2));  // v' = -u with the DAC value still held
    }
    const double c = 2 * zeta * a * sv + a * a * sx;
    z(2) = c_prev;  // DAC update at nT
    c_prev = c;
    z = P * z;
  }
}

struct ExactCase {
  SolverSpec::Integrator integrator;
  SolverSpec::Method method;
  bool update;
  double aT;
};

class EmulatorExact : public ::testing::TestWithParam<ExactCase> {};

TEST_P(EmulatorExact, MatchesIndependentDiscretization) {
  const ExactCase c = GetParam();
  BuiltinLoopParams p;
  p.a = 2 * M_PI;
  p.zeta = 0.2;
  LoopSpec s = make_builtin_loop(p);
  const int frames = 2000;
  s.timing.frame_s = c.aT / p.a;
  s.timing.duration_s = frames * s.timing.frame_s;
  s.update.enabled = c.update;
  s.solver.integrator = c.integrator;
  s.solver.method = c.method;
  Emulator em(s);
  Collect got;
  const RunStats r = em.run(&got);
  ASSERT_TRUE(r.completed) << r.error;
  ASSERT_EQ(got.x.size(), static_cast<std::size_t>(frames));
  std::vector<double> xs, vs;
  reference(p.a, p.zeta, s.timing.frame_s, c.update, frames, xs, vs);
  // Relative to the peak amplitude of the response (x, and v scaled by 1/a): the table
  // lookup has an absolute round-off floor, so a pointwise ratio is meaningless once the
  // response has decayed by many orders.
  double peak = 0, worst = 0;
  int worst_n = 0;
  for (int n = 0; n < frames; ++n) peak = std::max(peak, std::hypot(xs[n], vs[n] / p.a));
  for (int n = 0; n < frames; ++n) {
    const double e = std::max(std::abs(got.x[n] - xs[n]), std::abs(got.v[n] - vs[n]) / p.a) / peak;
    if (e > worst) worst = e, worst_n = n;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", worst);
  RecordProperty("worst_relative_deviation", buf);
  EXPECT_LE(worst, 1e-9) << "worst relative deviation " << worst << " at frame " << worst_n << " x "
                         << got.x[worst_n] << " ref " << xs[worst_n];
}

INSTANTIATE_TEST_SUITE_P(
    Paths, EmulatorExact,
    ::testing::Values(ExactCase{SolverSpec::Integrator::Exact, SolverSpec::Method::Adams, false, 0.01},
                      ExactCase{SolverSpec::Integrator::Exact, SolverSpec::Method::Adams, true, 0.01},
                      ExactCase{SolverSpec::Integrator::Exact, SolverSpec::Method::Adams, true, 0.1},
                      ExactCase{SolverSpec::Integrator::Cvode, SolverSpec::Method::Adams, false, 0.01},
                      ExactCase{SolverSpec::Integrator::Cvode, SolverSpec::Method::Adams, true, 0.01},
                      ExactCase{SolverSpec::Integrator::Cvode, SolverSpec::Method::Adams, false, 0.1},
                      ExactCase{SolverSpec::Integrator::Cvode, SolverSpec::Method::Adams, true, 0.1},
                      ExactCase{SolverSpec::Integrator::Cvode, SolverSpec::Method::Bdf, false, 0.01},
                      ExactCase{SolverSpec::Integrator::Cvode, SolverSpec::Method::Bdf, true, 0.1}),
    [](const auto& info) {
      const ExactCase& c = info.param;
      return std::string(to_string(c.integrator)) + "_" + to_string(c.method) +
             (c.update ? "_update" : "_plain") + "_aT" +
             std::to_string(static_cast<int>(std::round(c.aT * 1000)));
    });

}  // namespace
