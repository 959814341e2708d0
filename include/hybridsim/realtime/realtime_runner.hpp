#pragma once
// Real-time runs: the digital computer on its own fixed-frame thread, woken at absolute
// deadlines t0 + n T (clock_nanosleep CLOCK_MONOTONIC TIMER_ABSTIME, from the integer
// frame count), and the analog plant on another thread, integrating in step with the wall
// clock. The analog thread runs ahead only over intervals whose DAC input is already
// fixed: it may integrate past a DAC event only once that event's value is decided (the
// result arrived, or the deadline passed and the DAC held).
//
// Hand-offs, all lock-free (atomics) with bounded futex waits:
//  - sample-hold latch (analog -> digital): a ring of per-frame slots holding the ADC
//    feeds, the frame-start state and the DAC value seen; published with a release store
//    of the frame number;
//  - DAC register (digital -> analog): a ring of per-result slots. Whether a result made
//    its deadline is decided by one compare-and-swap on the slot's state, which either
//    the digital thread wins (published in time) or the analog thread wins at the deadline
//    (missed: the DAC holds). A late result is taken at the next frame clock (a frame
//    slip, as a frame-synchronised DAC does);
//  - the DAC value applied at each event (analog -> digital), for the frame records.
// With the default --sample-at frame the latch holds the state at the frame instant in
// simulated time, so a run with no overruns performs exactly the operations of a virtual
// run, in the same order: its numbers are identical, bit for bit.
#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/realtime/timing_stats.hpp"

namespace hybridsim {

/// The shortest frame a wall-clock run accepts, s. Below it one wake-up of the digital
/// thread (tens of microseconds on a stock Linux kernel, more on a virtual machine) takes
/// longer than the frame, so nearly every frame would slip: 100 ns frames ran 1,999,997
/// slips in 2,000,000 frames. Virtual runs have no floor.
constexpr double kMinRealtimeFrameS = 20e-6;
/// The longest --compute-load, s: busy work on the digital thread, polled for a stop request.
constexpr double kMaxComputeLoadS = 10.0;

/// Settings of a real-time run.
struct RealtimeOptions {
  enum class SampleAt { Frame, Wake };
  enum class Overrun { Hold, Stop };
  SampleAt sample_at = SampleAt::Frame;  ///< Wake: latch at the measured wake-up time (sample-hold only)
  Overrun overrun = Overrun::Hold;
  std::int64_t startup_grace = 0;  ///< first frames whose overruns and slips are not counted
  int rt_priority = 0;             ///< > 0: SCHED_FIFO, the digital thread at this priority, the
                                   ///< analog one below (it preempts the analog on a shared CPU)
  int cpu = -1;                    ///< >= 0: pin the digital thread to this CPU
  int analog_cpu = -1;             ///< >= 0: pin the analog thread to this CPU
  bool lock_memory = true;         ///< mlockall (skipped with a warning where not permitted)
  bool min_timer_slack = true;     ///< PR_SET_TIMERSLACK 1 ns on both threads
  double compute_load_s = 0;       ///< busy work added to every frame's computation
  /// Frames to run; < 0: spec.frames(); kForever: until stopped.
  std::int64_t frames = -1;
  static constexpr std::int64_t kForever = std::numeric_limits<std::int64_t>::max();
  /// Stop request polled at every frame boundary (set from a signal handler); may be null.
  const std::atomic<bool>* stop = nullptr;
  /// Live one-line status on stderr every status_interval_s (the calling thread prints it).
  bool status_line = false;
  double status_interval_s = 1.0;
  /// Lead time from the start of the threads to frame 0.
  double lead_s = 2e-3;
  /// Keep a per-frame FrameTimingLog (tests).
  bool keep_log = false;
  /// Where warnings go (each is reported once); default: "hybridsim: warning: ..." on stderr.
  std::function<void(const std::string&)> warn;
};

/// Runs `em` in real time, handing every frame (computed or slipped, in order) to `sink`
/// from the digital thread once its DAC value is known. Returns the run's totals with
/// Clock::Realtime and the timing report. RunError inside the loop ends the run with
/// completed = false; InputError for settings the loop cannot honour.
RunStats run_realtime(Emulator& em, FrameSink* sink, const RealtimeOptions& opt = {});

}  // namespace hybridsim
