// The plant's side of a split loop against a scripted digital side in the same process (a
// DigitalLink of the test's own, no LCM): a DAC value no DAC holds is a fault named as such
// (issue 26, item 4: NaN or 1e300 were applied and surfaced as a CVODE failure), and a
// lock-step plant waiting for a DAC message that never comes stops at its stop flag at once,
// whatever --link-timeout says (issue 26, item 3).
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <thread>

#include <gtest/gtest.h>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/realtime/plant_runner.hpp"
#include "hybridsim/spec/builtin_loop.hpp"

namespace {

using namespace hybridsim;

/// Answers frame n's ADC words with value(n) on every DAC (nullopt: no answer at all).
class ScriptedDigital final : public DigitalLink {
 public:
  explicit ScriptedDigital(std::function<std::optional<double>(std::int64_t)> value)
      : value_(std::move(value)) {}
  void send(const AdcMessage& a) override {
    const auto v = value_(a.frame);
    if (!v) return;
    DacMessage d;
    d.frame = a.frame;
    d.sample_ns = a.sample_ns;
    d.values.assign(1, *v);
    queue_.push_back(std::move(d));
  }
  bool receive(std::int64_t until_ns, DacMessage& out) override {
    if (!queue_.empty()) {
      out = std::move(queue_.front());
      queue_.pop_front();
      return true;
    }
    timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    const std::int64_t left = until_ns - (std::int64_t{now.tv_sec} * 1000000000 + now.tv_nsec);
    if (left > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(left));
    return false;
  }

 private:
  std::function<std::optional<double>(std::int64_t)> value_;
  std::deque<DacMessage> queue_;
};

RealtimeOptions quiet_options(const std::atomic<bool>* stop = nullptr) {
  RealtimeOptions o;
  o.lock_memory = false;
  o.warn = [](const std::string&) {};
  o.stop = stop;
  return o;
}

TEST(PlantLinkFaults, ADacValueNoDacHoldsEndsTheRunNamingFrameAndValue) {
  for (const double bad : {std::nan(""), 1e300, -std::numeric_limits<double>::infinity()}) {
    SCOPED_TRACE(bad);
    LoopSpec spec = make_builtin_loop({});
    spec.timing.duration_s = 1.0;
    Emulator em(spec);
    ScriptedDigital digital([bad](std::int64_t n) -> std::optional<double> { return n == 5 ? bad : 0.0; });
    PlantOptions po;
    po.lockstep = true;
    const PlantResult r = run_plant(em, nullptr, digital, quiet_options(), po);
    EXPECT_FALSE(r.stats.completed);
    char v[32];
    std::snprintf(v, sizeof v, "%.6g", bad);
    EXPECT_NE(r.stats.error.find("DAC message of frame 5: DAC 0 = " + std::string(v) + " is not a DAC value"),
              std::string::npos)
        << r.stats.error;
    EXPECT_LE(r.stats.frames, 6);
  }
}

TEST(PlantLinkFaults, ALockStepPlantWaitingForADacMessageStopsAtItsStopFlag) {
  LoopSpec spec = make_builtin_loop({});
  spec.timing.duration_s = 100.0;
  Emulator em(spec);
  // Answers the first 20 frames, then never again.
  ScriptedDigital digital([](std::int64_t n) -> std::optional<double> {
    if (n < 20) return 0.0;
    return std::nullopt;
  });
  PlantOptions po;
  po.lockstep = true;
  po.link_timeout_s = 9.2e9;  // never
  std::atomic<bool> stop{false};
  std::chrono::steady_clock::time_point set_at;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    set_at = std::chrono::steady_clock::now();
    stop = true;
  });
  const PlantResult r = run_plant(em, nullptr, digital, quiet_options(&stop), po);
  const auto returned = std::chrono::steady_clock::now();
  stopper.join();
  const double ms = std::chrono::duration<double, std::milli>(returned - set_at).count();
  EXPECT_TRUE(r.stats.stopped_by_signal) << r.stats.error;
  EXPECT_FALSE(r.link.digital_lost);
  EXPECT_EQ(r.stats.frames, 20);
  EXPECT_LT(ms, 2000);
  std::printf("  lock-step plant waiting for a DAC message: %.1f ms from the stop flag to the return\n", ms);
}

}  // namespace
