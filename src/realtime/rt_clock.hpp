#pragma once
// The real-time threads' primitives: the clocks in nanoseconds (clock_ns.hpp), an
// absolute-deadline sleep, and a futex-backed event counter. Internal to the realtime layer.
#include <linux/futex.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <climits>
#include <cstdint>

#include "hybridsim/realtime/clock_ns.hpp"

namespace hybridsim::rt {

constexpr std::memory_order relaxed = std::memory_order_relaxed;
constexpr std::memory_order acquire = std::memory_order_acquire;
constexpr std::memory_order release = std::memory_order_release;

inline timespec to_timespec(std::int64_t ns) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(ns / 1000000000);
  ts.tv_nsec = static_cast<long>(ns % 1000000000);
  return ts;
}

/// Sleeps until CLOCK_MONOTONIC reaches abs_ns (TIMER_ABSTIME: no drift, EINTR resumed).
inline void sleep_until(std::int64_t abs_ns) {
  const timespec ts = to_timespec(abs_ns);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

/// sleep_until, in slices of at most 10 ms while `stop` (may be null) is clear: a long
/// frame (seconds) still ends within ~10 ms of a stop request. A frame shorter than the
/// slice sleeps once, exactly as sleep_until does.
inline void sleep_until_or_stop(std::int64_t abs_ns, const std::atomic<bool>* stop) {
  constexpr std::int64_t kSlice = 10000000;
  for (;;) {
    const std::int64_t now = mono_ns();
    if (abs_ns - now <= kSlice || !stop) break;
    if (stop->load(std::memory_order_relaxed)) return;
    sleep_until(now + kSlice);
  }
  if (!(stop && stop->load(std::memory_order_relaxed))) sleep_until(abs_ns);
}

/// A 32-bit event counter: waiters sleep in the kernel until it changes or a deadline.
/// bump() makes the FUTEX_WAKE system call only when a thread is (about to be) waiting:
/// most bumps have no waiter (the other thread is ahead), and on a virtual machine each
/// needless system call costs microseconds of the frame. No lost wake-up: the waiter
/// counts itself in before its last look at the word, the bumper changes the word before
/// it looks at the count (both sequentially consistent), so either the bumper sees the
/// waiter or the waiter sees the new word (and the kernel re-checks it under its lock).
struct Futex {
  std::atomic<std::uint32_t> word{0};
  std::atomic<std::uint32_t> waiters{0};
  std::uint32_t read() const { return word.load(acquire); }
  void bump() {
    word.fetch_add(1, std::memory_order_seq_cst);
    if (waiters.load(std::memory_order_seq_cst) == 0) return;
    syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAKE | FUTEX_PRIVATE_FLAG, INT_MAX,
            nullptr, nullptr, 0);
  }
  /// Waits while the counter still reads `seen`, at most until abs_ns (CLOCK_MONOTONIC).
  void wait(std::uint32_t seen, std::int64_t abs_ns) {
    const timespec ts = to_timespec(abs_ns);
    waiters.fetch_add(1, std::memory_order_seq_cst);
    if (word.load(std::memory_order_seq_cst) == seen)
      syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAIT_BITSET | FUTEX_PRIVATE_FLAG,
              seen, &ts, nullptr, FUTEX_BITSET_MATCH_ANY);
    waiters.fetch_sub(1, relaxed);
  }
};

}  // namespace hybridsim::rt
