// The exact instants of every sample, DAC change and integrator restart (NOTES.md timing),
// and the values the DAC holds.
#include <gtest/gtest.h>

#include <vector>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/emulator/emulator.hpp"

using namespace hybridsim;
using K = TraceEvent::Kind;

namespace {

LoopSpec loop(double T, int frames) {
  LoopSpec s = make_builtin_loop({});
  s.timing.frame_s = T;
  s.timing.duration_s = frames * T;
  return s;
}

struct Expected {
  K kind;
  double t;
  std::size_t channel;
};

std::vector<TraceEvent> trace_of(const LoopSpec& s) {
  std::vector<TraceEvent> evs;
  Emulator em(s);
  const auto r = em.run(nullptr, [&](const TraceEvent& e) { evs.push_back(e); });
  EXPECT_TRUE(r.completed) << r.error;
  return evs;
}

void expect_trace(const std::vector<TraceEvent>& got, const std::vector<Expected>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(got[i].kind, want[i].kind) << "event " << i;
    // Exact: every instant is n*T + offset from the integer frame count.
    EXPECT_EQ(got[i].t, want[i].t) << "event " << i;
    if (want[i].kind == K::Sample) EXPECT_EQ(got[i].channel, want[i].channel) << "event " << i;
  }
}

TEST(Trace, PaperTimingSamplesJustBeforeTheDacUpdateAtEachFrameClock) {
  const double T = 1e-3;
  std::vector<Expected> want;
  for (int n = 0; n < 4; ++n) {
    const double t = n * T;
    want.push_back({K::Sample, t, 0});
    want.push_back({K::Sample, t, 1});
    want.push_back({K::Dac, t, 0});
    want.push_back({K::Restart, t, 0});
  }
  expect_trace(trace_of(loop(T, 4)), want);
}

TEST(Trace, DacDelayMovesTheUpdateAndTheRestartInsideTheFrame) {
  const double T = 1e-3, D = 0.4e-3;
  LoopSpec s = loop(T, 3);
  s.timing.dac_delay_s = D;
  std::vector<Expected> want;
  for (int n = 0; n < 3; ++n) {
    want.push_back({K::Sample, n * T, 0});
    want.push_back({K::Sample, n * T, 1});
    want.push_back({K::Dac, n * T + D, 0});
    want.push_back({K::Restart, n * T + D, 0});
  }
  expect_trace(trace_of(s), want);
}

TEST(Trace, NoSampleHoldSkewsChannelsByTheConversionTime) {
  const double T = 1e-3, tc = 0.1e-3;
  LoopSpec s = loop(T, 3);
  s.adc.sample_hold = false;
  s.adc.conversion_time_s = tc;
  std::vector<Expected> want;
  for (int n = 0; n < 3; ++n) {
    want.push_back({K::Sample, n * T, 0});
    want.push_back({K::Dac, n * T, 0});
    want.push_back({K::Restart, n * T, 0});
    want.push_back({K::Sample, n * T + tc, 1});  // x' read after the DAC took its new value
  }
  expect_trace(trace_of(s), want);
}

TEST(Trace, SampleHoldWithConversionTimeStillLatchesAllChannelsTogether) {
  const double T = 1e-3;
  LoopSpec s = loop(T, 2);
  s.adc.conversion_time_s = 0.2e-3;
  const auto evs = trace_of(s);
  for (const auto& e : evs)
    if (e.kind == K::Sample) EXPECT_EQ(e.t, e.frame * T);
}

TEST(Trace, FrameInstantsComeFromTheFrameCountNotAnAccumulatedSum) {
  // 0.1 ms is not representable; after 10^5 frames an accumulated t += T drifts by ulps.
  const double T = 1e-4;
  LoopSpec s = loop(T, 100000);
  s.solver.integrator = SolverSpec::Integrator::Exact;
  std::int64_t checked = 0;
  Emulator em(s);
  em.run(nullptr, [&](const TraceEvent& e) {
    if (e.kind == K::Sample && e.channel == 0) {
      ASSERT_EQ(e.t, static_cast<double>(e.frame) * T);
      ++checked;
    }
  });
  EXPECT_EQ(checked, 100000);
}

struct Frames final : FrameSink {
  std::vector<double> dac, fn, x, xdot_upd, x_upd;
  void on_frame(const FrameRecord& r) override {
    dac.push_back(r.dac[0]);
    fn.push_back(r.digital->function_value(0));
    x.push_back(r.state[0]);
    x_upd.push_back(r.digital->updated(0));
    xdot_upd.push_back(r.digital->updated(1));
  }
};

TEST(DacHold, TheDacHoldsZeroThenTheValueComputedOneFrameEarlier) {
  LoopSpec s = loop(1e-3, 50);
  Frames f;
  Emulator(s).run(&f);
  EXPECT_EQ(f.dac[0], 0.0);  // at t = 0 the DAC holds 0 until T
  for (std::size_t n = 1; n < f.dac.size(); ++n) EXPECT_EQ(f.dac[n], f.fn[n - 1]) << n;
}

TEST(DacHold, WithADacDelayTheDacTakesThisFramesValue) {
  LoopSpec s = loop(1e-3, 50);
  s.timing.dac_delay_s = 0.5e-3;
  Frames f;
  Emulator(s).run(&f);
  for (std::size_t n = 0; n < f.dac.size(); ++n) EXPECT_EQ(f.dac[n], f.fn[n]) << n;
}

TEST(DacHold, DacQuantizationHoldsWholeCodes) {
  LoopSpec s = loop(1e-3, 200);
  s.dac.bits = 8;
  s.dac.range = 64;
  Frames f;
  Emulator(s).run(&f);
  const double lsb = 2 * 64.0 / 256;
  for (double v : f.dac) EXPECT_DOUBLE_EQ(v, lsb * std::nearbyint(v / lsb));
  bool moved = false;
  for (std::size_t n = 1; n < f.dac.size(); ++n) moved |= f.dac[n] != f.fn[n - 1];
  EXPECT_TRUE(moved);
}

TEST(DigitalUpdate, BackwardDifferenceUsesZeroOnTheFirstFrame) {
  LoopSpec s = loop(1e-3, 20);
  s.update.enabled = true;
  s.update.derivative = Derivative::Digital;
  Frames f;
  Emulator(s).run(&f);
  const double h = 1.5e-3, T = 1e-3;
  EXPECT_EQ(f.x_upd[0], f.x[0]);
  for (std::size_t n = 1; n < f.x.size(); ++n)
    EXPECT_NEAR(f.x_upd[n], f.x[n] + h * (f.x[n] - f.x[n - 1]) / T, 1e-15) << n;
}

TEST(AnalogUpdate, FeedIsVPlusHTimesTheDerivativeSeenBeforeTheDacUpdate) {
  LoopSpec s = loop(1e-3, 20);
  s.update.enabled = true;
  s.solver.integrator = SolverSpec::Integrator::Exact;
  struct Sink final : FrameSink {
    std::vector<double> x, v, ux, uv, dac;
    void on_frame(const FrameRecord& r) override {
      x.push_back(r.state[0]);
      v.push_back(r.state[1]);
      ux.push_back(r.digital->updated(0));
      uv.push_back(r.digital->updated(1));
      dac.push_back(r.dac[0]);
    }
  } f;
  Emulator(s).run(&f);
  const double h = 1.5e-3;
  for (std::size_t n = 0; n < f.x.size(); ++n) {
    EXPECT_NEAR(f.ux[n], f.x[n] + h * f.v[n], 1e-14);
    const double held = n == 0 ? 0.0 : f.dac[n - 1];  // the DAC value before this frame's update
    EXPECT_NEAR(f.uv[n], f.v[n] - h * held, 1e-12);
  }
}

TEST(Skew, SkewedSampleIsReadExactlyAtItsInstant) {
  // The CVODE path stops at the skewed instant; the exact path evaluates the matrix
  // exponential there. They must agree to the solver tolerance.
  LoopSpec s = loop(1e-3, 200);
  s.adc.sample_hold = false;
  s.adc.conversion_time_s = 0.3e-3;
  Frames exact, cvode;
  s.solver.integrator = SolverSpec::Integrator::Exact;
  Emulator(s).run(&exact);
  s.solver.integrator = SolverSpec::Integrator::Cvode;
  Emulator(s).run(&cvode);
  for (std::size_t n = 0; n < exact.x.size(); ++n)
    EXPECT_NEAR(cvode.xdot_upd[n], exact.xdot_upd[n], 1e-9) << n;
  // and the skew is real: the x' sample differs from x' at the frame instant.
  EXPECT_NE(exact.xdot_upd[10], exact.x[10]);
}

}  // namespace
