#pragma once
// CLOCK_MONOTONIC and CLOCK_REALTIME in nanoseconds: the one reading of the clocks that the
// real-time threads (deadlines, latencies) and the HIL link (timeouts, wall-time stamps) share.
#include <time.h>

#include <cstdint>

namespace hybridsim::rt {

inline std::int64_t mono_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

inline std::int64_t realtime_ns() {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

}  // namespace hybridsim::rt
