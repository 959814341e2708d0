#pragma once
// Timing statistics of a real-time run: per-frame latencies in a fixed-size histogram
// (geometric bins 2% wide, so percentiles are within 2% of the exact order statistic;
// min and max exact), written by one thread and readable at any time from another (the
// live status line), and the run's timing report with its JSON and text forms.
#include <array>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hybridsim/emulator/clock.hpp"

namespace hybridsim {

/// Summary of one latency distribution, in microseconds.
struct LatencySummary {
  std::uint64_t count = 0;
  double min = 0, mean = 0, p50 = 0, p99 = 0, p999 = 0, max = 0;
  /// Coarse histogram (1-2-5 series of bin edges): {upper edge us, count}, nonzero bins only.
  std::vector<std::pair<double, std::uint64_t>> histogram;
};

/// Single-writer latency histogram; every read is safe from any thread while it is
/// being written (relaxed atomics: a concurrent read may miss the newest sample).
class LatencyHistogram {
 public:
  static constexpr int kBins = 1400;      ///< 0.01 us .. ~10^10 us at 2% per bin
  static constexpr double kFirst = 0.01;  ///< upper edge of bin 0, us
  static constexpr double kRatio = 1.02;

  LatencyHistogram();
  void add(double us);  ///< the one writer thread only
  std::uint64_t count() const { return count_.load(std::memory_order_relaxed); }
  double max() const { return max_.load(std::memory_order_relaxed); }
  /// The q-quantile (0 < q <= 1): the upper edge of the bin holding the ceil(q n)-th
  /// smallest sample, clamped to [min, max]; 0 when empty.
  double percentile(double q) const;
  LatencySummary summary() const;

 private:
  static int bin_of(double us);
  static double upper_edge(int bin);
  std::array<std::atomic<std::uint64_t>, kBins> bins_;
  std::atomic<std::uint64_t> count_{0};
  std::atomic<double> min_, max_, sum_{0};
};

/// One frame of a real-time run, as the digital thread saw it (tests and diagnostics).
struct FrameTimingLog {
  std::int64_t frame = 0;
  std::int64_t wake_target_ns = 0;  ///< t0 + n T (CLOCK_MONOTONIC)
  std::int64_t wake_ns = 0;         ///< when the digital thread woke (0: frame slipped)
  std::int64_t ready_ns = 0;        ///< when its result was in the DAC register
  std::int64_t deadline_ns = 0;     ///< when the DAC took (or should have taken) it
  bool computed = false;            ///< false: slipped (never computed)
  bool overrun = false;             ///< computed, but missed its DAC deadline
};

/// The timing part of a real-time run's summary.
struct TimingReport {
  Clock clock = Clock::Realtime;
  std::string sample_at = "frame";  ///< frame | wake
  std::string overrun_policy = "hold";
  double frame_s = 0;
  std::int64_t startup_grace = 0;  ///< frames not counted at the start
  std::int64_t frames = 0;         ///< frames run (computed + slipped)
  std::int64_t frames_computed = 0;
  std::int64_t overruns = 0;   ///< computed frames that missed their DAC deadline (after the grace)
  std::int64_t slips = 0;      ///< frames never computed (after the grace)
  std::int64_t dac_holds = 0;  ///< DAC events that kept the old value (after the grace)
  std::int64_t grace_overruns = 0, grace_slips = 0;  ///< the same within the grace
  double max_overrun_us = 0;                         ///< latest result past its deadline
  LatencySummary wake_latency_us;                    ///< wake-up time - t0 - n T
  LatencySummary compute_us;                         ///< wake-up to result in the DAC register
  LatencySummary sample_to_dac_us;                   ///< sample instant to result in the DAC register
  LatencySummary analog_lag_us;  ///< analog plant behind the wall clock at each DAC event (ahead: < 0,
                                 ///< exact in min; percentiles of such values read as 0)
  double wall_s = 0;
  bool stopped_by_signal = false;
  bool stopped_by_overrun = false;
  // Real-time hygiene actually obtained.
  std::string policy = "SCHED_OTHER";
  int rt_priority = 0;
  int cpu = -1;         ///< the digital thread's CPU (-1: not pinned)
  int analog_cpu = -1;  ///< the analog thread's CPU (-1: not pinned)
  bool memory_locked = false;
  bool timer_slack_min = false;
  std::vector<std::string> warnings;
  std::vector<FrameTimingLog> log;  ///< per frame, only when asked for (RealtimeOptions::keep_log)
};

/// timing.{clock, sample_at, overrun_policy, wake_latency_us, compute_us, sample_to_dac_us,
/// analog_lag_us (each {count, min, mean, p50, p99, p999, max, histogram}), overruns, slips,
/// dac_holds, frames, frames_computed, startup_grace, max_overrun_us, policy, rt_priority,
/// cpu, analog_cpu, memory_locked, timer_slack_min, warnings, stopped_by_signal, stopped_by_overrun}.
nlohmann::json timing_json(const TimingReport& t);
nlohmann::json latency_json(const LatencySummary& s);

/// The human-readable timing block of the end summary (several lines, each ending in \n).
std::string timing_text(const TimingReport& t);

}  // namespace hybridsim
