// run() drives the exact integrator through a loop compiled for the size of its state;
// step() (the frame-by-frame use of the real-time runner and of tracing) calls it through
// the integrator interface. Both must give bit-identical frames, for every shape of loop:
// the fast path is only worth having if no user can tell it from the other.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/emulator/emulator.hpp"

using namespace hybridsim;

namespace {

struct Frames final : FrameSink {
  std::vector<double> v;  // per frame: states, raw/adc/updated per channel, functions, dacs
  std::size_t states;
  explicit Frames(std::size_t n) : states(n) {}
  void on_frame(const FrameRecord& r) override {
    for (std::size_t i = 0; i < states; ++i) v.push_back(r.state[i]);
    for (std::size_t k = 0; k < r.digital->channels(); ++k) {
      v.push_back(r.digital->raw(k));
      v.push_back(r.digital->adc(k));
      v.push_back(r.digital->updated(k));
    }
    for (std::size_t j = 0; j < r.digital->functions(); ++j) {
      v.push_back(r.digital->function_value(j));
      v.push_back(r.dac[j]);
    }
  }
};

struct FramePathCase {
  std::string name;
  void (*adjust)(LoopSpec&);
};
void PrintTo(const FramePathCase& c, std::ostream* os) { *os << c.name; }

LoopSpec base() {
  LoopSpec s = make_builtin_loop({});
  s.solver.integrator = SolverSpec::Integrator::Exact;
  s.timing.frame_s = 0.05 / s.a;  // aT = 0.05
  s.timing.duration_s = 400 * s.timing.frame_s;
  return s;
}

class FramePaths : public ::testing::TestWithParam<FramePathCase> {};

TEST_P(FramePaths, RunIsBitIdenticalToStepByStep) {
  LoopSpec s = base();
  GetParam().adjust(s);

  Emulator fast(s);
  Frames a(fast.model().states());
  const RunStats ra = fast.run(&a);
  ASSERT_TRUE(ra.completed) << ra.error;

  Emulator slow(s);
  Frames b(slow.model().states());
  slow.start();
  while (slow.next_frame() < s.frames()) slow.step(&b);
  const RunStats rb = slow.stats();

  ASSERT_EQ(a.v.size(), b.v.size());
  ASSERT_GT(a.v.size(), 0u);
  std::size_t differ = 0, first = 0;
  for (std::size_t i = 0; i < a.v.size(); ++i) {
    // Bitwise, NaN-safe: memcmp-like equality of the doubles.
    if (!(a.v[i] == b.v[i]) && !(std::isnan(a.v[i]) && std::isnan(b.v[i]))) {
      if (differ++ == 0) first = i;
    }
  }
  EXPECT_EQ(differ, 0u) << "first difference at value " << first << ": " << a.v[first] << " vs "
                        << b.v[first];
  EXPECT_EQ(ra.frames, rb.frames);
  EXPECT_EQ(ra.integrator.restarts, rb.integrator.restarts);
  EXPECT_EQ(ra.adc_saturations, rb.adc_saturations);
  EXPECT_EQ(ra.dac_saturations, rb.dac_saturations);
  EXPECT_EQ(ra.table_out_of_range, rb.table_out_of_range);
}

// F split into two 1-D tables, one per DAC: F1(x) = a^2 x (clamped at its range) and
// F2(x') = 2 zeta a x', both entering x'' with the built-in sign.
void two_dacs(LoopSpec& s) {
  const double a = s.a, z = s.zeta;
  auto line = [](const char* name, const char* axis, double lo, double hi, double slope, Extrapolation e) {
    std::vector<double> bp, v;
    for (int i = 0; i <= 16; ++i) bp.push_back(lo + (hi - lo) * i / 16.0);
    for (double x : bp) v.push_back(slope * x);
    return FunctionTable(name, {{axis, bp, false}}, v, e);
  };
  s.functions = {FunctionSpec{line("F1", "x", -0.8, 0.8, a * a, Extrapolation::Clamp), {0}},
                 FunctionSpec{line("F2", "xdot", -20, 20, 2 * z * a, Extrapolation::Linear), {1}}};
  s.patch.B = Eigen::MatrixXd::Zero(2, 2);
  s.patch.B(1, 0) = s.patch.B(1, 1) = -1.0;
}

// Each case changes the size of z = [x ; generator ; u], the digital computer's shape or
// the schedule's.
const FramePathCase kCases[] = {
    {"paper_no_update", [](LoopSpec&) {}},
    {"analog_update", [](LoopSpec& s) { s.update.enabled = true; }},
    {"filtered_update",
     [](LoopSpec& s) {
       s.update.enabled = true;
       s.update.derivative = Derivative::Filtered;
       s.update.tf_s = 0.5 * s.timing.frame_s;
     }},
    {"digital_update",
     [](LoopSpec& s) {
       s.update.enabled = true;
       s.update.derivative = Derivative::Digital;
     }},
    {"skewed_channels",
     [](LoopSpec& s) {
       s.adc.sample_hold = false;
       s.adc.conversion_time_s = 0.2 * s.timing.frame_s;
     }},
    {"dac_delay_inside_frame", [](LoopSpec& s) { s.timing.dac_delay_s = 0.3 * s.timing.frame_s; }},
    {"quantized_noisy_converters",
     [](LoopSpec& s) {
       s.adc.bits = 10;
       s.adc.range = 1.0;  // x(0) = 1 saturates at first
       s.adc.noise_rms = 1e-3;
       s.dac.bits = 12;
     }},
    {"step_input", [](LoopSpec& s) { s.input.kind = InputSpec::Kind::Step; }},
    {"two_dacs_1d_tables_clamped", two_dacs},
    {"two_dacs_step_input_analog_update",
     [](LoopSpec& s) {
       two_dacs(s);
       s.input.kind = InputSpec::Kind::Step;
       s.update.enabled = true;
     }},
    {"sine_input_filtered_skewed",
     [](LoopSpec& s) {
       s.input.kind = InputSpec::Kind::Sine;
       s.input.freq_rad_s = 3.0;
       s.update.enabled = true;
       s.update.derivative = Derivative::Filtered;
       s.update.tf_s = 0.25 * s.timing.frame_s;
       s.adc.sample_hold = false;
       s.adc.conversion_time_s = 0.1 * s.timing.frame_s;
     }},
};

INSTANTIATE_TEST_SUITE_P(Shapes, FramePaths, ::testing::ValuesIn(kCases),
                         [](const auto& info) { return info.param.name; });

}  // namespace
