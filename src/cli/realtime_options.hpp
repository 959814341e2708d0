#pragma once
// The real-time flags of `hybridsim run` and the runner that honours --clock.
#include <atomic>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/study/loop_run.hpp"
#include "hybridsim/realtime/realtime_runner.hpp"
#include "loop_options.hpp"

namespace hybridsim::cli {

/// Real-time flag values.
struct RealtimeCliOptions {
  RealtimeOptions::SampleAt sample_at = RealtimeOptions::SampleAt::Frame;
  RealtimeOptions::Overrun overrun = RealtimeOptions::Overrun::Hold;
  std::string compute_load = "0";
  long long startup_grace = 0;
  int rt_priority = 0;
  int cpu = -1;
  int analog_cpu = -1;
  bool no_mlock = false;
};

/// Registers --sample-at, --overrun, --startup-grace, --rt-priority, --cpu, --analog-cpu, --no-mlock and
/// --compute-load (group "Real time").
void add_realtime_options(CLI::App& app, RealtimeCliOptions& o);

/// `--duration inf`: true, and loop.duration replaced by a finite placeholder for the
/// LoopSpec (the real-time run then lasts until SIGINT/SIGTERM). Call before make_spec.
bool take_duration_inf(LoopOptions& loop, Clock clock);

/// The RealtimeOptions of the flags (InputError naming a bad one); no stop flag set.
RealtimeOptions make_realtime_options(const Emulator& em, const RealtimeCliOptions& rt, bool quiet,
                                      bool forever);
/// true: no real-time flag was given (the virtual clock accepts only that).
bool realtime_defaults(const RealtimeCliOptions& rt);

/// While it lives, SIGINT, SIGTERM and SIGHUP set flag() (the previous handlers come back
/// after); signal() is the first one caught (0: none). One at a time.
class StopOnSignal {
 public:
  StopOnSignal();
  ~StopOnSignal();
  StopOnSignal(const StopOnSignal&) = delete;
  StopOnSignal& operator=(const StopOnSignal&) = delete;
  const std::atomic<bool>* flag() const;
  int signal() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// "SIGINT", "SIGTERM", "SIGHUP" (else "signal N").
std::string signal_name(int sig);

/// Runs `run` with the given clock: checks the flags (InputError naming the flag), stops at
/// a frame boundary once `signals` caught one (either clock), shows the live status line
/// on stderr for long runs unless quiet.
RunStats run_with_clock(LoopRun& run, FrameSink* sink, Clock clock, const RealtimeCliOptions& rt, bool quiet,
                        bool forever, const StopOnSignal& signals);

}  // namespace hybridsim::cli
