#pragma once
// What every real-time run shares, whichever digital side it has: the in-process digital
// thread (run_realtime) or the plant's link to a digital computer in another process
// (run_plant). Internal to the realtime layer.
#include <functional>

#include "handoff.hpp"
#include "hybridsim/emulator/emulator.hpp"

namespace hybridsim::rt {

/// Fills `sh` from its emulator and options (the plan's instants, the rings) and starts
/// the emulator. InputError for settings the loop cannot honour.
void prepare_shared(Shared& sh);

/// Runs the analog thread and `digital_run` (the digital side's loop, which must end by
/// setting sh.end_frame and sh.digital_done and bumping the futexes, as DigitalThread::run
/// does) on two set-up threads from a common t0, prints the status line, and returns the
/// run's totals with the timing report from sh's counters.
RunStats run_threads(Shared& sh, const std::function<void()>& digital_run);

}  // namespace hybridsim::rt
