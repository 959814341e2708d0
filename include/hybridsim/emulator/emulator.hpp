#pragma once
// The hybrid-loop emulator: the analog integrator and the digital computer driven
// through the frame schedule, frame by frame.
#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "hybridsim/analog/analog_model.hpp"
#include "hybridsim/digital/digital_computer.hpp"
#include "hybridsim/spec/frame_schedule.hpp"
#include "hybridsim/analog/integrator.hpp"
#include "hybridsim/spec/loop_spec.hpp"
#include "hybridsim/emulator/clock.hpp"
#include "hybridsim/emulator/frame_plan.hpp"
#include "hybridsim/emulator/frame_timing.hpp"

namespace hybridsim {

class ExactIntegrator;
struct TimingReport;  // realtime/timing_stats.hpp: the core only holds it

/// What one frame did, handed to a FrameSink after the frame. Pointers are valid only
/// during the call.
struct FrameRecord {
  std::int64_t frame = 0;
  double t = 0;                              ///< n T, the frame's first sample instant
  const double* state = nullptr;             ///< augmented analog state at t (before quantization)
  const DigitalComputer* digital = nullptr;  ///< raw / adc / updated / function values
  const double* dac = nullptr;               ///< DAC outputs held after this frame's DAC event
  const FrameTiming* timing = nullptr;       ///< real-time runs only; null in a virtual run

  /// false: the frame slipped (digital's updated/function values are the last computed frame's).
  bool computed() const { return !timing || timing->computed; }
  /// The frame was computed, but its result missed its DAC deadline.
  bool overrun() const { return timing && timing->overrun; }
};

/// Receives every frame (CSV writer, measurement buffer, LCM publisher...).
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void on_frame(const FrameRecord& r) = 0;
};

/// Hands every frame to several sinks, in the order added (null ones are skipped).
class TeeSink final : public FrameSink {
 public:
  void add(FrameSink* s) {
    if (s) sinks_.push_back(s);
  }
  bool empty() const { return sinks_.empty(); }
  void on_frame(const FrameRecord& r) override {
    for (FrameSink* s : sinks_) s->on_frame(r);
  }

 private:
  std::vector<FrameSink*> sinks_;
};

/// One instant the emulator acted at, for tracing and tests.
struct TraceEvent {
  enum class Kind { Sample, Dac, Restart };
  Kind kind;
  double t;
  std::int64_t frame;
  std::size_t channel = 0;  ///< Sample only
  double value = 0;         ///< Sample: the ADC feed; Dac: DAC 0's new value
};
using TraceFn = std::function<void(const TraceEvent&)>;

/// Totals of one run.
struct RunStats {
  std::int64_t frames = 0;         ///< frames completed
  bool completed = false;          ///< false: stopped early (see error)
  bool stopped_by_signal = false;  ///< ended early by the stop request (a signal), not by a failure
  std::string error;               ///< why the run stopped early
  double wall_s = 0;
  double frames_per_s = 0;
  IntegratorStats integrator;
  std::uint64_t adc_saturations = 0;
  std::uint64_t dac_saturations = 0;
  std::uint64_t table_out_of_range = 0;
  Clock clock = Clock::Virtual;
  std::shared_ptr<const TimingReport> timing;  ///< real-time runs only
};

/// Runs a LoopSpec. Construction validates the spec (InputError on a bad one).
class Emulator {
 public:
  explicit Emulator(LoopSpec spec);
  ~Emulator();

  const LoopSpec& spec() const { return spec_; }
  const AnalogModel& model() const { return model_; }
  const FrameSchedule& schedule() const { return schedule_; }
  const DigitalComputer& digital() const { return *digital_; }
  /// The frame's operations in order (frame_plan.hpp), which every path executes.
  const FramePlan& plan() const { return plan_; }

  /// Runs all frames (spec.frames()), handing each to `sink` (may be null); a RunError
  /// mid-run ends the run with completed = false and the frames so far delivered.
  RunStats run(FrameSink* sink, const TraceFn& trace = {});

  /// A stop request (set from a signal handler) that run() polls before every frame: set,
  /// the run ends at that frame boundary with stopped_by_signal. May be null.
  void set_stop(const std::atomic<bool>* stop) { stop_ = stop; }

  /// Frame-by-frame use (real time): start() then step() once per frame.
  void start();
  /// Runs frame `next_frame()` and hands it to `sink`. Throws RunError.
  void step(FrameSink* sink, const TraceFn& trace = {});
  std::int64_t next_frame() const { return frame_; }
  RunStats stats() const;

  // --- The two halves of a frame. step() runs them in order on one thread; the real-time
  // runner (realtime_runner.hpp) runs the analog half on one thread and the digital half
  // on another, both walking plan() (for_each_instant), so both give the same numbers.
  /// Analog half: the integrator (read its channels, set its DACs, advance it).
  AnalogIntegrator& integrator() { return *integrator_; }
  /// Digital half: the digital computer (sample() the latched values, then compute()).
  DigitalComputer& digital_computer() { return *digital_; }

 private:
  LoopSpec spec_;
  AnalogModel model_;
  FrameSchedule schedule_;
  std::unique_ptr<DigitalComputer> digital_;
  std::unique_ptr<AnalogIntegrator> integrator_;
  ExactIntegrator* exact_ = nullptr;  ///< integrator_ when it is the exact one

  FramePlan plan_;
  /// One frame, generic over how the integrator is called (virtually, or the exact
  /// integrator inlined at a fixed size): one body, so every path does the same thing.
  struct FrameLoop;
  FrameLoop frame_loop(const TraceFn& trace);
  template <class Integ>
  void step_with(const FrameLoop& loop, Integ& integ, FrameSink* sink, const TraceFn& trace);
  template <class Integ>
  void run_frames(Integ& integ, FrameSink* sink, const TraceFn& trace);
  void run_exact_frames(FrameSink* sink, const TraceFn& trace);

  std::vector<double> x_frame_, raw_, feed_;
  std::int64_t frame_ = 0;
  const std::atomic<bool>* stop_ = nullptr;
  bool stop_requested() const { return stop_ && stop_->load(std::memory_order_relaxed); }
};

}  // namespace hybridsim
