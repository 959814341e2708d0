#pragma once
// The status line of a run, for a person watching it or a log collecting it. On a terminal
// one line rewritten with `\r`; to a pipe or a file a plain line every few seconds, so a log
// gets readable lines and no carriage returns. It goes to stderr, so `--json -` and `--csv -`
// on stdout stay clean; `--quiet` leaves it out (the CLI does not add the sink).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>

#include "hybridsim/emulator/emulator.hpp"

namespace hybridsim::cli {

/// Shows frames done, percent and time left (when the run has an end) of a virtual or a
/// real-time run. A virtual run prints from its own thread; a real-time run's frames arrive
/// on the digital thread, which must never wait on a full pipe, so there the sink only
/// counts and a thread of its own prints.
class ProgressSink final : public FrameSink {
 public:
  /// frames <= 0: the run has no end (`--duration inf`), so no percent or time left.
  ProgressSink(std::int64_t frames, double frame_s, Clock clock, std::FILE* out);
  ~ProgressSink() override;
  ProgressSink(const ProgressSink&) = delete;
  ProgressSink& operator=(const ProgressSink&) = delete;

  void on_frame(const FrameRecord& r) override;

  /// Stops the printer and clears a terminal's line, so that the summary starts on a clean one.
  void finish();

  /// The status text for `done` frames after `elapsed_s` of wall time (no `\r`, no newline).
  std::string text(std::int64_t done, double elapsed_s) const;

 private:
  using SteadyClock = std::chrono::steady_clock;
  void show(std::int64_t done);
  void printer();

  std::int64_t frames_;
  double frame_s_;
  Clock clock_;
  std::FILE* out_;
  bool terminal_;
  SteadyClock::time_point start_, next_;
  std::chrono::milliseconds every_;
  bool shown_ = false;
  // Real time: written by the digital thread, read by the printer.
  std::atomic<std::int64_t> done_{0}, overruns_{0}, slips_{0};
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
};

}  // namespace hybridsim::cli
