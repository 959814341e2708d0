#pragma once
// What the real-time threads share: the seqlock rings of the sample-hold latch (analog ->
// digital), the DAC register (digital -> analog) and the applied DAC values (analog ->
// digital), their futexes, and the run's live counters. Internal to the realtime layer.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "hybridsim/realtime/realtime_runner.hpp"
#include "hybridsim/realtime/timing_stats.hpp"
#include "rt_clock.hpp"

namespace hybridsim::rt {

using AtomicArray = std::unique_ptr<std::atomic<double>[]>;
inline AtomicArray atomic_array(std::size_t n) {
  AtomicArray a(new std::atomic<double>[n == 0 ? 1 : n]);
  for (std::size_t i = 0; i < n; ++i) a[i].store(0.0, relaxed);
  return a;
}

constexpr std::size_t kRing = 256;  // frames of slack between the threads
constexpr std::int64_t kWriting = -2;

/// Sample-hold latch of one frame (analog -> digital), a seqlock over atomics.
struct LatchSlot {
  std::atomic<std::int64_t> frame{-1};
  AtomicArray raw, feed, x, u;
  std::atomic<bool> sampled{true};
  std::atomic<std::int64_t> sample_ns{0};  // wall time the samples stand for
  std::atomic<std::int64_t> wall_ns{0};    // when the analog latched them
};

/// DAC register of one result (digital -> analog): state 4n + {1 in time, 2 closed, 3 late}.
struct ResultSlot {
  std::atomic<std::int64_t> state{-1};
  std::atomic<std::int64_t> ready_ns{0};  // when the digital thread finished it
  AtomicArray u;
};
constexpr std::int64_t kInTime = 1, kClosed = 2, kLate = 3;

/// The DAC value applied at one DAC event (analog -> digital).
struct AppliedSlot {
  std::atomic<std::int64_t> event{-1};
  std::atomic<std::int64_t> result{-1};
  AtomicArray u;
};

struct Shared {
  const RealtimeOptions& opt;
  Emulator& em;
  const FrameSchedule& sched;
  std::size_t N, M, S;                      // states, DACs, sample events per frame
  std::vector<std::size_t> sample_channel;  // channel of the j-th sample event of a frame
  std::int64_t frames_total;
  std::int64_t t0 = 0;  // CLOCK_MONOTONIC ns of t = 0
  int lag;
  std::size_t dac_instant = 0, compute_instant = 0;
  bool wake_mode;
  // A plant run with --dac-apply arrival (plant_runner.hpp): the analog thread applies
  // each result the moment it arrived (newest_result: the newest result in the register).
  bool arrival_mode = false;
  // A plant run on the virtual clock (PlantOptions::lockstep): no wall-clock deadline, the
  // analog thread waits at each DAC event until its result is in (or the run ends).
  bool lockstep = false;
  std::atomic<std::int64_t> newest_result{-1};

  std::vector<LatchSlot> latch{kRing};
  std::vector<ResultSlot> result{kRing};
  std::vector<AppliedSlot> applied{kRing};
  Futex latch_futex, result_futex, applied_futex, request_futex, start_futex, done_futex;
  // Wake mode: 2m (the digital's next frame is m), 2m + 1 (it woke for m at request_ns).
  std::atomic<std::int64_t> request{0};
  std::atomic<std::int64_t> request_ns{0};

  std::atomic<int> ready{0};
  std::atomic<bool> go{false};
  std::atomic<bool> digital_done{false};
  std::atomic<std::int64_t> end_frame{std::numeric_limits<std::int64_t>::max()};
  std::atomic<bool> analog_failed{false};
  std::atomic<bool> stop_overrun{false};  // --overrun stop: set by the analog at a missed deadline
  // ... of this frame (the first), whose result was due at overrun_deadline_ns; the digital
  // side counts it when it stops before judging that frame itself.
  std::atomic<std::int64_t> overrun_frame{-1};
  std::atomic<std::int64_t> overrun_deadline_ns{0};
  std::int64_t judged_through = -1;         // digital side: the last frame whose overrun it has counted
  std::string analog_error, digital_error;  // each written by its thread, read after join
  std::vector<std::string> analog_warnings, digital_warnings;

  // Live counters (digital thread writes; the status line reads).
  std::atomic<std::int64_t> frames_done{0}, overruns{0}, slips{0};
  LatencyHistogram wake, compute, s2d, lag_hist;
  std::atomic<std::int64_t> dac_holds{0};                          // analog thread
  std::int64_t grace_overruns = 0, grace_slips = 0, computed = 0;  // digital thread
  double max_overrun_us = 0;                                       // digital thread
  bool stopped_by_signal = false, stopped_by_overrun = false;      // digital thread
  std::vector<FrameTimingLog> log;                                 // digital thread

  Shared(const RealtimeOptions& o, Emulator& e) : opt(o), em(e), sched(e.schedule()) {}

  std::int64_t wall_of(double t) const { return t0 + static_cast<std::int64_t>(std::llround(t * 1e9)); }
  bool analog_should_end(std::int64_t m) const {
    return analog_failed.load(relaxed) || (digital_done.load(acquire) && m >= end_frame.load(relaxed));
  }
  /// The digital side's check between frames (the in-process digital thread, or the HIL
  /// link standing in for it): a signal or --overrun stop ends the run; records which.
  bool digital_should_stop() {
    if (opt.stop && opt.stop->load(relaxed)) {
      stopped_by_signal = true;
      return true;
    }
    if (stop_overrun.load(acquire)) {
      if (!stopped_by_overrun) {
        stopped_by_overrun = true;
        if (digital_error.empty()) digital_error = "a frame missed its DAC deadline (--overrun stop)";
        // The frame that stopped the run is an overrun even when its result never came:
        // "stopped_by_overrun" beside "overruns 0" said otherwise (issue 26, item 11).
        const std::int64_t f = overrun_frame.load(acquire);
        if (f > judged_through && f >= opt.startup_grace) {
          overruns.store(overruns.load(relaxed) + 1, relaxed);
          const double late_us = static_cast<double>(mono_ns() - overrun_deadline_ns.load(relaxed)) * 1e-3;
          max_overrun_us = std::max(max_overrun_us, late_us);
        }
      }
      return true;
    }
    return false;
  }
};

}  // namespace hybridsim::rt
