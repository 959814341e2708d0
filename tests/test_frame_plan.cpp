// The frame plan is the one statement of a frame's order that every path (virtual step,
// exact loop, both real-time threads) executes: it must list every sample of the
// schedule in order, and walk each instant as samples, DAC event, computation, then the
// integration to the next instant.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/emulator/frame_plan.hpp"
#include "hybridsim/spec/builtin_loop.hpp"

using namespace hybridsim;

namespace {

/// Records each operation as text: "s0:1,2" (instant 0 samples channels 1 and 2), "d0", "c0", "a0".
struct Recorder {
  std::vector<std::string> ops;
  bool sample(std::size_t i, const std::size_t* ch, std::size_t n) {
    std::string s = "s" + std::to_string(i) + ":";
    for (std::size_t k = 0; k < n; ++k) s += (k ? "," : "") + std::to_string(ch[k]);
    ops.push_back(s);
    return true;
  }
  bool dac(std::size_t i) { return ops.push_back("d" + std::to_string(i)), true; }
  bool compute(std::size_t i) { return ops.push_back("c" + std::to_string(i)), true; }
  bool advance(std::size_t i) { return ops.push_back("a" + std::to_string(i)), true; }
};

/// The operations the schedule itself implies, read straight from its events.
std::vector<std::string> expected(const FrameSchedule& sched) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < sched.instants().size(); ++i) {
    const FrameInstant& in = sched.instants()[i];
    std::string s;
    bool dac = false;
    for (const FrameEvent& e : in.events) {
      if (e.kind == FrameEvent::Kind::Sample) s += (s.empty() ? "" : ",") + std::to_string(e.channel);
      if (e.kind == FrameEvent::Kind::Dac) dac = true;
    }
    if (!s.empty()) out.push_back("s" + std::to_string(i) + ":" + s);
    if (dac) out.push_back("d" + std::to_string(i));
    if (in.compute_after) out.push_back("c" + std::to_string(i));
    out.push_back("a" + std::to_string(i));
  }
  return out;
}

}  // namespace

TEST(FramePlan, SampleHoldWithTheDacAtTheFrameClock) {
  // The paper's timing: every channel latched at nT, the DAC at the next frame clock,
  // so instant 0 holds the samples and then the DAC event.
  const Emulator em(make_builtin_loop({}));
  Recorder r;
  auto plan = em.plan();
  for_each_instant(plan.view(), r);
  EXPECT_EQ(r.ops, expected(em.schedule()));
  ASSERT_FALSE(r.ops.empty());
  EXPECT_EQ(r.ops.front().substr(0, 3), "s0:");
  EXPECT_EQ(r.ops[1], "d0");
  EXPECT_TRUE(plan.samples_together());
  EXPECT_EQ(plan.samples(), em.spec().channels.size());
}

TEST(FramePlan, SkewedSamplesAndAnEarlyDacKeepTheScheduleOrder) {
  LoopSpec s = make_builtin_loop({});
  s.adc.sample_hold = false;
  s.adc.conversion_time_s = 0.1 * s.frame();  // channel k at nT + 0.1 k T
  s.timing.dac_delay_s = 0.5 * s.frame();     // the DAC inside the frame
  const Emulator em(s);
  Recorder r;
  for_each_instant(em.plan().view(), r);
  EXPECT_EQ(r.ops, expected(em.schedule()));
  EXPECT_FALSE(em.plan().samples_together());
  EXPECT_EQ(em.plan().samples(), s.channels.size());
  // The computation follows the last sample, and the DAC event its instant.
  EXPECT_EQ(em.plan().instants()[em.plan().compute_instant()].compute_after, true);
  EXPECT_TRUE(em.plan().instants()[em.plan().dac_instant()].dac);
}

TEST(FramePlan, AnOperationThatFailsEndsTheFrameThere) {
  // The real-time threads stop mid-frame when the run ends: nothing after the failing
  // operation may run.
  struct StopAtDac : Recorder {
    bool dac(std::size_t i) { return Recorder::dac(i), false; }
  } r;
  const Emulator em(make_builtin_loop({}));
  EXPECT_FALSE(for_each_instant(em.plan().view(), r));
  ASSERT_FALSE(r.ops.empty());
  EXPECT_EQ(r.ops.back(), "d0");
}
