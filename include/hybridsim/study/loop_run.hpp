#pragma once
// The second and third steps of a study: run a prepared loop (either clock, any sinks),
// recording the measured channel, and judge the run against the prepared theory (the
// measurement, divergence, a run that failed). The CLI's run and plant, the Python module
// and the C++ examples all judge a run here, so they agree on what "diverged" means.
#include <atomic>
#include <string>

#include "hybridsim/analysis/measurement.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/realtime/realtime_runner.hpp"
#include "hybridsim/study/prepared_loop.hpp"

namespace hybridsim {

/// Which clock runs the frames.
struct RunClock {
  /// Null: the virtual clock (frames as fast as they compute, deterministic); else the
  /// real-time runner with these options.
  const RealtimeOptions* realtime = nullptr;
  /// Polled at every frame boundary (a signal handler sets it); may be null.
  const std::atomic<bool>* stop = nullptr;
};

/// What a finished run says against its theory.
struct RunVerdict {
  Measurement measured;
  /// The run ended early, not by a stop request: a solver failure or the divergence bound.
  bool failed = false;
  /// The run diverged: "diverged at frame N: ..." (the bound stopped it) or "diverging: the
  /// fitted mode grows ..." (it ran to its end); empty when it did not.
  std::string diverged;
  /// "second real root not resolved by the fit (the theory has two)", or empty.
  std::string note;
  /// Neither failed nor diverged.
  bool ok() const { return !failed && diverged.empty(); }
};

/// One run of a prepared loop: the emulator (at the operating point) and the recorder of
/// the measured channel. `prepared` must outlive it.
class LoopRun {
 public:
  explicit LoopRun(const PreparedLoop& prepared);
  LoopRun(const LoopRun&) = delete;
  LoopRun& operator=(const LoopRun&) = delete;

  Emulator& emulator() { return emulator_; }
  const Emulator& emulator() const { return emulator_; }
  /// The measured channel's record. A caller that drives the emulator itself (the HIL
  /// plant) hands it every frame, last: it stops a diverging run by throwing.
  ResponseRecorder& response() { return response_; }
  const ResponseRecorder& response() const { return response_; }
  const PreparedLoop& prepared() const { return prepared_; }

  /// Runs every frame: to `sinks` (may be null) first, then to the response.
  RunStats run(FrameSink* sinks, const RunClock& clock = {});
  /// The run measured and judged against prepared().theory.
  RunVerdict judge(const RunStats& r) const;

 private:
  const PreparedLoop& prepared_;
  Emulator emulator_;
  ResponseRecorder response_;
};

}  // namespace hybridsim
