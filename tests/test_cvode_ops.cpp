// The CVODE integrator replaces SUNDIALS' serial vector kernels with the project's own
// (Debian's SUNDIALS is built -O0). Those copies are only allowed because they round
// exactly like the originals: a SUNDIALS upgrade that changes its kernels must show up
// here, not as a silent drift in every CVODE run.
#include <gtest/gtest.h>

#include <bit>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/emulator/emulator.hpp"

using namespace hybridsim;

namespace {

// Every frame's analog state and DAC outputs, as bit patterns.
struct Trajectory final : FrameSink {
  std::size_t states;
  std::vector<std::uint64_t> bits;
  explicit Trajectory(std::size_t n) : states(n) {}
  void on_frame(const FrameRecord& r) override {
    for (std::size_t i = 0; i < states; ++i) bits.push_back(std::bit_cast<std::uint64_t>(r.state[i]));
    for (std::size_t j = 0; j < r.digital->functions(); ++j)
      bits.push_back(std::bit_cast<std::uint64_t>(r.dac[j]));
  }
};

struct Setting {
  std::string name;
  SolverSpec::Method method;
  double rtol;  // NaN: the method's default
  bool update;
  Derivative derivative;
  InputSpec::Kind input;
};
void PrintTo(const Setting& s, std::ostream* os) { *os << s.name; }

struct RunResult {
  std::vector<std::uint64_t> bits;
  RunStats stats;
};

RunResult run_loop(const Setting& s, bool sundials_ops) {
  BuiltinLoopParams p;
  p.input.kind = s.input;
  LoopSpec spec = make_builtin_loop(p);
  spec.timing.frame_s = 0.02 / spec.a;  // aT = 0.02
  spec.timing.duration_s = 600 * spec.timing.frame_s;
  spec.solver.integrator = SolverSpec::Integrator::Cvode;
  spec.solver.method = s.method;
  spec.solver.rtol = s.rtol;
  spec.solver.sundials_vector_ops = sundials_ops;
  spec.update.enabled = s.update;
  spec.update.derivative = s.derivative;
  if (s.derivative == Derivative::Filtered) spec.update.tf_s = 0.5 * spec.timing.frame_s;
  Emulator em(spec);
  Trajectory t(em.model().states());
  RunResult r;
  r.stats = em.run(&t);
  r.bits = std::move(t.bits);
  return r;
}

class CvodeVectorOps : public ::testing::TestWithParam<Setting> {};

TEST_P(CvodeVectorOps, ProjectKernelsGiveSundialsTrajectoryBitForBit) {
  const RunResult own = run_loop(GetParam(), false);
  const RunResult sundials = run_loop(GetParam(), true);
  ASSERT_TRUE(own.stats.completed) << own.stats.error;
  ASSERT_TRUE(sundials.stats.completed) << sundials.stats.error;
  ASSERT_EQ(own.stats.frames, 600);
  ASSERT_EQ(own.bits.size(), sundials.bits.size());
  std::size_t first_diff = own.bits.size();
  for (std::size_t i = 0; i < own.bits.size() && first_diff == own.bits.size(); ++i)
    if (own.bits[i] != sundials.bits[i]) first_diff = i;
  EXPECT_EQ(first_diff, own.bits.size())
      << "first difference at value " << first_diff << ": " << std::bit_cast<double>(own.bits[first_diff])
      << " vs " << std::bit_cast<double>(sundials.bits[first_diff]);
  // The same steps, not only the same frame values: a kernel that rounds differently
  // changes the error estimates, hence the step sequence, before it shows in a state.
  EXPECT_EQ(own.stats.integrator.steps, sundials.stats.integrator.steps);
  EXPECT_EQ(own.stats.integrator.rhs_evals, sundials.stats.integrator.rhs_evals);
}

constexpr double kDefault = std::numeric_limits<double>::quiet_NaN();
using M = SolverSpec::Method;
using K = InputSpec::Kind;

INSTANTIATE_TEST_SUITE_P(
    Settings, CvodeVectorOps,
    ::testing::Values(
        Setting{"AdamsDefaultRtol", M::Adams, kDefault, false, Derivative::Analog, K::Initial},
        Setting{"AdamsLooseRtol", M::Adams, 1e-6, false, Derivative::Analog, K::Initial},
        Setting{"AdamsAnalogUpdating", M::Adams, kDefault, true, Derivative::Analog, K::Initial},
        Setting{"AdamsFilteredUpdatingStep", M::Adams, 1e-8, true, Derivative::Filtered, K::Step},
        Setting{"BdfDefaultRtol", M::Bdf, kDefault, false, Derivative::Analog, K::Initial},
        Setting{"BdfLooseRtol", M::Bdf, 1e-6, false, Derivative::Analog, K::Step},
        Setting{"BdfAnalogUpdating", M::Bdf, kDefault, true, Derivative::Analog, K::Initial},
        Setting{"BdfFilteredUpdating", M::Bdf, 1e-9, true, Derivative::Filtered, K::Initial}),
    [](const auto& info) { return info.param.name; });

}  // namespace
