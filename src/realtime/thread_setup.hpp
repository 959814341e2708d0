#pragma once
// Each real-time thread's set-up (signals blocked, timer slack, SCHED_FIFO, CPU pinning)
// and the start barrier. Internal to the realtime layer.
#include <string>
#include <vector>

#include "handoff.hpp"

namespace hybridsim::rt {

/// Per-thread real-time set-up; problems become warnings (reported once by the caller).
void setup_thread(const RealtimeOptions& o, bool digital, std::vector<std::string>& warnings, bool* fifo_ok,
                  bool* slack_ok, bool* cpu_ok);
/// Counts the thread in as ready and waits for the runner's go.
void wait_for_go(Shared& sh);

}  // namespace hybridsim::rt
