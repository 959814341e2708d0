#pragma once
// The HIL link's clocks in nanoseconds: CLOCK_MONOTONIC for timeouts and delays,
// CLOCK_REALTIME for the wall-time stamps a log reader lines up. Internal to the hil layer.
#include <time.h>

#include <cstdint>

namespace hybridsim::hil_clock {

inline std::int64_t mono_now() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

inline std::int64_t wall_now() {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace hybridsim::hil_clock
