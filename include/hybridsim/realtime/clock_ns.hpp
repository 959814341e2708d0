#pragma once
// CLOCK_MONOTONIC and CLOCK_REALTIME in nanoseconds: the one reading of the clocks that the
// real-time threads (deadlines, latencies) and the HIL link (timeouts, wall-time stamps) share.
#include <time.h>

#include <cstdint>
#include <limits>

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

/// The longest a waiting thread is blocked between two looks at its stop flag: a signal
/// may land on any thread (no EINTR where the wait is), and every wait of every command
/// stops within 100 ms of one (docs/robustness.md).
inline constexpr std::int64_t kStopPollNs = 50000000;

/// "Never": a deadline or timeout past the end of int64 nanoseconds (~292 years).
inline constexpr std::int64_t kNeverNs = std::numeric_limits<std::int64_t>::max();

/// A timeout in seconds as nanoseconds, saturated: one of 9.2e9 s (~292 years) or more, or
/// inf, is kNeverNs (a plain cast overflowed and fired at once); <= 0 is 0.
inline std::int64_t timeout_ns(double s) {
  if (!(s < 9.2e9)) return kNeverNs;  // also NaN: never, not at once
  if (!(s > 0)) return 0;
  return static_cast<std::int64_t>(s * 1e9);
}

/// t + d for d >= 0 without overflow: a deadline past the end of the clock is kNeverNs.
inline std::int64_t deadline_after(std::int64_t t, std::int64_t d) {
  return d > kNeverNs - t ? kNeverNs : t + d;
}

}  // namespace hybridsim::rt
