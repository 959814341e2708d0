#include "hybridsim/realtime/realtime_runner.hpp"

#include <linux/futex.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <set>
#include <thread>
#include <vector>

#include "hybridsim/spec/errors.hpp"

#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
#define HYBRIDSIM_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer) || __has_feature(address_sanitizer)
#define HYBRIDSIM_SANITIZED 1
#endif
#endif

namespace hybridsim {
namespace {

constexpr std::memory_order relaxed = std::memory_order_relaxed;
constexpr std::memory_order acquire = std::memory_order_acquire;
constexpr std::memory_order release = std::memory_order_release;

std::int64_t mono_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

std::int64_t realtime_ns() {
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

timespec to_timespec(std::int64_t ns) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(ns / 1000000000);
  ts.tv_nsec = static_cast<long>(ns % 1000000000);
  return ts;
}

/// Sleeps until CLOCK_MONOTONIC reaches abs_ns (TIMER_ABSTIME: no drift, EINTR resumed).
void sleep_until(std::int64_t abs_ns) {
  const timespec ts = to_timespec(abs_ns);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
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
    syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAKE | FUTEX_PRIVATE_FLAG, INT_MAX, nullptr,
            nullptr, 0);
  }
  /// Waits while the counter still reads `seen`, at most until abs_ns (CLOCK_MONOTONIC).
  void wait(std::uint32_t seen, std::int64_t abs_ns) {
    const timespec ts = to_timespec(abs_ns);
    waiters.fetch_add(1, std::memory_order_seq_cst);
    if (word.load(std::memory_order_seq_cst) == seen)
      syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAIT_BITSET | FUTEX_PRIVATE_FLAG, seen, &ts,
              nullptr, FUTEX_BITSET_MATCH_ANY);
    waiters.fetch_sub(1, relaxed);
  }
};

using AtomicArray = std::unique_ptr<std::atomic<double>[]>;
AtomicArray atomic_array(std::size_t n) {
  AtomicArray a(new std::atomic<double>[n == 0 ? 1 : n]);
  for (std::size_t i = 0; i < n; ++i) a[i].store(0.0, relaxed);
  return a;
}

constexpr std::size_t kRing = 256;  // frames of slack between the threads
constexpr std::int64_t kWriting = -2;

/// Sample-hold latch of one frame (analog -> digital), a seqlock over atomics.
struct LatchSlot {
  std::atomic<std::int64_t> frame{-1};
  AtomicArray raw, feed, x, u;
  std::atomic<bool> sampled{true};
  std::atomic<std::int64_t> sample_ns{0};  // wall time the samples stand for
  std::atomic<std::int64_t> wall_ns{0};    // when the analog latched them
};

/// DAC register of one result (digital -> analog): state 4n + {1 in time, 2 closed, 3 late}.
struct ResultSlot {
  std::atomic<std::int64_t> state{-1};
  std::atomic<std::int64_t> ready_ns{0};  // when the digital thread finished it
  AtomicArray u;
};
constexpr std::int64_t kInTime = 1, kClosed = 2, kLate = 3;

/// The DAC value applied at one DAC event (analog -> digital).
struct AppliedSlot {
  std::atomic<std::int64_t> event{-1};
  std::atomic<std::int64_t> result{-1};
  AtomicArray u;
};

struct Shared {
  const RealtimeOptions& opt;
  Emulator& em;
  const FrameSchedule& sched;
  std::size_t N, M, S;  // states, DACs, sample events per frame
  std::vector<std::size_t> sample_channel;  // channel of the j-th sample event of a frame
  std::int64_t frames_total;
  std::int64_t t0 = 0;  // CLOCK_MONOTONIC ns of t = 0
  int lag;
  std::size_t dac_instant = 0, compute_instant = 0;
  bool wake_mode;

  std::vector<LatchSlot> latch{kRing};
  std::vector<ResultSlot> result{kRing};
  std::vector<AppliedSlot> applied{kRing};
  Futex latch_futex, result_futex, applied_futex, request_futex, start_futex, done_futex;
  // Wake mode: 2m (the digital's next frame is m), 2m + 1 (it woke for m at request_ns).
  std::atomic<std::int64_t> request{0};
  std::atomic<std::int64_t> request_ns{0};

  std::atomic<int> ready{0};
  std::atomic<bool> go{false};
  std::atomic<bool> digital_done{false};
  std::atomic<std::int64_t> end_frame{std::numeric_limits<std::int64_t>::max()};
  std::atomic<bool> analog_failed{false};
  std::atomic<bool> stop_overrun{false};  // --overrun stop: set by the analog at a missed deadline
  std::string analog_error, digital_error;  // each written by its thread, read after join
  std::vector<std::string> analog_warnings, digital_warnings;

  // Live counters (digital thread writes; the status line reads).
  std::atomic<std::int64_t> frames_done{0}, overruns{0}, slips{0};
  LatencyHistogram wake, compute, s2d, lag_hist;
  std::atomic<std::int64_t> dac_holds{0};  // analog thread
  std::int64_t grace_overruns = 0, grace_slips = 0, computed = 0;  // digital thread
  double max_overrun_us = 0;                                       // digital thread
  bool stopped_by_signal = false, stopped_by_overrun = false;      // digital thread
  std::vector<FrameTimingLog> log;                                 // digital thread

  Shared(const RealtimeOptions& o, Emulator& e) : opt(o), em(e), sched(e.schedule()) {}

  std::int64_t wall_of(double t) const { return t0 + static_cast<std::int64_t>(std::llround(t * 1e9)); }
  bool analog_should_end(std::int64_t m) const {
    return analog_failed.load(relaxed) || (digital_done.load(acquire) && m >= end_frame.load(relaxed));
  }
};

/// Per-thread real-time set-up; problems become warnings (reported once by the caller).
void setup_thread(const RealtimeOptions& o, bool digital, std::vector<std::string>& warnings, bool* fifo_ok,
                  bool* slack_ok, bool* cpu_ok) {
  const int cpu = digital ? o.cpu : o.analog_cpu;
  const char* cpu_flag = digital ? "--cpu" : "--analog-cpu";
  const char* thread_name = digital ? "digital" : "analog";
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);  // signals go to the calling thread
  if (o.min_timer_slack) {
    const bool ok = prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL) == 0;
    if (!ok) warnings.push_back(std::string("timer slack: PR_SET_TIMERSLACK failed (") + std::strerror(errno) + ")");
    if (slack_ok) *slack_ok = ok;
  }
  if (o.rt_priority > 0) {
    sched_param p{};
    // The analog thread one below the digital: sharing a CPU, the digital's wake-up
    // preempts the analog (which it waits for only at the latch, where it blocks).
    const int prio = digital ? o.rt_priority : std::max(1, o.rt_priority - 1);
    p.sched_priority = std::min(prio, sched_get_priority_max(SCHED_FIFO));
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
    if (rc != 0)
      warnings.push_back("--rt-priority " + std::to_string(o.rt_priority) + ": SCHED_FIFO not permitted (" +
                         std::strerror(rc) + "); running SCHED_OTHER");
    if (fifo_ok) *fifo_ok = rc == 0;
  }
  if (cpu >= 0) {
    cpu_set_t cs;
    CPU_ZERO(&cs);
    CPU_SET(static_cast<unsigned>(cpu), &cs);
    const int rc = cpu < CPU_SETSIZE ? pthread_setaffinity_np(pthread_self(), sizeof cs, &cs) : EINVAL;
    if (rc != 0)
      warnings.push_back(std::string(cpu_flag) + " " + std::to_string(cpu) + ": cannot pin the " + thread_name +
                         " thread (" + std::strerror(rc) + "); running unpinned");
    if (cpu_ok) *cpu_ok = rc == 0;
  }
}

void wait_for_go(Shared& sh) {
  sh.ready.fetch_add(1, release);
  sh.start_futex.bump();
  while (!sh.go.load(acquire)) {
    const auto seen = sh.start_futex.read();
    if (sh.go.load(acquire)) break;
    sh.start_futex.wait(seen, mono_ns() + 1000000);
  }
}

// ---------------------------------------------------------------- analog thread

class AnalogThread {
 public:
  explicit AnalogThread(Shared& sh)
      : sh_(sh), em_(sh.em), integ_(sh.em.integrator()), raw_(sh.S), feed_(sh.S), x_(sh.N), u_(sh.M) {}

  void run() {
    try {
      loop();
    } catch (const std::exception& e) {
      sh_.analog_error = e.what();
      sh_.analog_failed.store(true, release);
      wake_everyone();
    }
  }

 private:
  void wake_everyone() {
    sh_.latch_futex.bump();
    sh_.applied_futex.bump();
  }

  /// The analog half of frame m in the frame plan's order (--sample-at frame): what a
  /// virtual step does, the DAC event waiting for its value and the computation handed
  /// to the digital thread through the latch.
  struct FrameOps {
    AnalogThread& a;
    const std::int64_t m;
    const std::int64_t sample_ns;
    std::size_t off = 0;
    bool sample(std::size_t, const std::size_t* ch, std::size_t count) {
      a.integ_.read_channels(ch, count, a.raw_.data() + off, a.feed_.data() + off);
      off += count;
      return true;
    }
    bool dac(std::size_t) { return a.dac_event(m); }
    bool compute(std::size_t) {
      a.publish_latch(m, true, sample_ns);
      return true;
    }
    bool advance(std::size_t i) {
      a.integ_.advance(a.sh_.sched.time(m, i + 1), i);
      return true;
    }
  };

  void loop() {
    const FramePlan::View plan = sh_.em.plan().view();
    for (std::int64_t m = 0; m < sh_.frames_total; ++m) {
      if (sh_.analog_should_end(m)) return;
      std::copy(integ_.state(), integ_.state() + sh_.N, x_.begin());
      std::copy(integ_.dac(), integ_.dac() + sh_.M, u_.begin());
      const std::int64_t sample_ns = sh_.wall_of(sh_.sched.time(m, sh_.compute_instant));
      if (!sh_.wake_mode) {
        FrameOps ops{*this, m, sample_ns};
        if (!for_each_instant(plan, ops)) return;
      } else if (!wake_frame(plan, m, sample_ns)) {
        return;
      }
    }
  }

  /// Wake mode (all samples at instant 0, FramePlan::samples_together): the DAC event at
  /// the frame clock first, then the samples when the digital thread actually woke.
  /// false: the run ends.
  bool wake_frame(const FramePlan::View& plan, std::int64_t m, std::int64_t sample_ns) {
    for (std::size_t i = 0; i < plan.size; ++i) {
      const FramePlan::Instant& p = plan.instants[i];
      const double t = sh_.sched.time(m, i);
      if (p.dac && !dac_event(m)) return false;
      if (p.count == 0) {
        integ_.advance(sh_.sched.time(m, i + 1), i);
        continue;
      }
      std::int64_t req;
      for (;;) {
        const auto seen = sh_.request_futex.read();
        req = sh_.request.load(acquire);
        if (req >= 2 * m + 1) break;
        if (sh_.analog_should_end(m)) return false;
        sh_.request_futex.wait(seen, mono_ns() + 2000000);
      }
      const double t_end = sh_.sched.time(m, i + 1);
      if (req == 2 * m + 1) {
        sample_ns = sh_.request_ns.load(relaxed);
        const double s = std::clamp(static_cast<double>(sample_ns - sh_.t0) * 1e-9, t, t_end);
        integ_.advance(s, kAnySegment);
        integ_.read_channels(plan.channels + p.first, p.count, raw_.data(), feed_.data());
        publish_latch(m, true, sample_ns);
        integ_.advance(t_end, kAnySegment);
      } else {
        publish_latch(m, false, sample_ns);  // the digital computer skipped frame m
        integ_.advance(t_end, i);
      }
    }
    return true;
  }

  void publish_latch(std::int64_t m, bool sampled, std::int64_t sample_ns) {
    // Never overwrite a latch the digital thread has not handed on yet (it fell more than
    // the ring behind): wait, and let the analog lag show it.
    while (m >= sh_.frames_done.load(acquire) + static_cast<std::int64_t>(kRing) - 2) {
      if (sh_.analog_should_end(m)) return;
      const timespec ts{0, 50000};
      nanosleep(&ts, nullptr);
    }
    LatchSlot& L = sh_.latch[static_cast<std::size_t>(m) % kRing];
    // Seqlock writer: the mark, then release stores of the data (a reader that sees any
    // new word then sees the mark on its re-check), then the frame number.
    L.frame.store(kWriting, relaxed);
    for (std::size_t j = 0; j < sh_.S; ++j) {
      L.raw[j].store(raw_[j], release);
      L.feed[j].store(feed_[j], release);
    }
    for (std::size_t j = 0; j < sh_.N; ++j) L.x[j].store(x_[j], release);
    for (std::size_t j = 0; j < sh_.M; ++j) L.u[j].store(u_[j], release);
    L.sampled.store(sampled, release);
    L.sample_ns.store(sample_ns, release);
    L.wall_ns.store(mono_ns(), release);
    L.frame.store(m, release);
    sh_.latch_futex.bump();
  }

  /// The DAC event of frame m: waits until its value is decided, applies it, reports it.
  /// false: the run ends.
  bool dac_event(std::int64_t m) {
    const std::int64_t n = m - sh_.lag;
    std::int64_t which = last_applied_;
    bool missed = false;
    const std::int64_t deadline = sh_.wall_of(sh_.sched.time(m, sh_.dac_instant));
    std::int64_t now = 0;
    if (n >= 0) {
      ResultSlot& R = sh_.result[static_cast<std::size_t>(n) % kRing];
      for (;;) {
        const auto seen = sh_.result_futex.read();
        std::int64_t s = R.state.load(acquire);
        if (s == 4 * n + kInTime) {
          which = n;
          break;
        }
        if (sh_.analog_should_end(m)) return false;
        now = mono_ns();
        if (now >= deadline) {
          if (s == 4 * n + kLate || s == 4 * n + kClosed) {  // finished past the deadline
            missed = true;
            break;
          }
          if (R.state.compare_exchange_strong(s, 4 * n + kClosed, std::memory_order_acq_rel)) {
            missed = true;
            break;
          }
          continue;  // the digital thread published just now: re-read
        }
        sh_.result_futex.wait(seen, deadline);
      }
      if (missed) {
        // The DAC holds; it takes the newest late result it has not applied yet.
        // Judged by the result's own completion time, so that a lagging analog thread
        // decides as a punctual one would.
        for (std::int64_t k = n - 1; k > last_applied_ && k > n - static_cast<std::int64_t>(kRing) / 2; --k) {
          const ResultSlot& K = sh_.result[static_cast<std::size_t>(k) % kRing];
          if (K.state.load(acquire) == 4 * k + kLate && K.ready_ns.load(relaxed) <= deadline) {
            which = k;
            break;
          }
        }
        if (n >= sh_.opt.startup_grace) {
          sh_.dac_holds.fetch_add(1, relaxed);
          if (sh_.opt.overrun == RealtimeOptions::Overrun::Stop) sh_.stop_overrun.store(true, release);
        }
      }
    }
    // In time: result n. Missed: the newest late result, else the DAC keeps its value.
    if (which >= 0 && which != last_applied_) {
      const ResultSlot& R = sh_.result[static_cast<std::size_t>(which) % kRing];
      for (std::size_t j = 0; j < sh_.M; ++j) dac_[j] = R.u[j].load(relaxed);
    }
    last_applied_ = std::max(last_applied_, which);
    integ_.set_dac(dac_.data());
    now = mono_ns();
    if (n >= sh_.opt.startup_grace) sh_.lag_hist.add(static_cast<double>(now - deadline) * 1e-3);
    AppliedSlot& A = sh_.applied[static_cast<std::size_t>(m) % kRing];
    A.event.store(kWriting, relaxed);  // seqlock writer, as publish_latch
    for (std::size_t j = 0; j < sh_.M; ++j) A.u[j].store(dac_[j], release);
    A.result.store(which, release);
    A.event.store(m, release);
    sh_.applied_futex.bump();
    return true;
  }

  Shared& sh_;
  Emulator& em_;
  AnalogIntegrator& integ_;
  std::vector<double> raw_, feed_, x_, u_;
  std::vector<double> dac_;
  std::int64_t last_applied_ = -1;

 public:
  void init_dac() { dac_.assign(sh_.M, 0.0); }
};

// ---------------------------------------------------------------- digital thread

class DigitalThread {
 public:
  DigitalThread(Shared& sh, FrameSink* sink)
      : sh_(sh), dig_(sh.em.digital_computer()), sink_(sink), raw_(sh.S), feed_(sh.S), x_(sh.N), u_(sh.M) {}

  void run() {
    try {
      loop();
    } catch (const std::exception& e) {
      sh_.digital_error = e.what();
    }
    sh_.end_frame.store(next_emit_, relaxed);
    sh_.digital_done.store(true, release);
    sh_.result_futex.bump();
    sh_.request_futex.bump();
    sh_.done_futex.bump();
  }

 private:
  bool stop_requested() {
    if (sh_.opt.stop && sh_.opt.stop->load(relaxed)) {
      sh_.stopped_by_signal = true;
      return true;
    }
    if (sh_.stop_overrun.load(acquire)) {
      if (!sh_.stopped_by_overrun) {
        sh_.stopped_by_overrun = true;
        if (sh_.digital_error.empty())
          sh_.digital_error = "a frame missed its DAC deadline (--overrun stop)";
      }
      return true;
    }
    return false;
  }

  void loop() {
    const std::int64_t T_total = sh_.frames_total;
    const auto load_ns = static_cast<std::int64_t>(std::llround(sh_.opt.compute_load_s * 1e9));
    std::int64_t n = 0;
    while (n < T_total) {
      if (stop_requested()) return;
      const std::int64_t target = sh_.wall_of(sh_.sched.frame_start(n));
      sleep_until(target);
      const std::int64_t woke = mono_ns();
      if (sh_.wake_mode) {
        sh_.request_ns.store(woke, relaxed);
        sh_.request.store(2 * n + 1, release);
        sh_.request_futex.bump();
      }
      if (!read_latch(n)) return;
      dig_.sample(sh_.sample_channel.data(), sh_.S, raw_.data(), feed_.data());
      dig_.compute(n);
      if (load_ns > 0) {
        const std::int64_t until = mono_ns() + load_ns;
        while (mono_ns() < until) {
        }
      }
      const std::int64_t ready = mono_ns();
      const std::int64_t deadline = sh_.wall_of(sh_.sched.time(n + sh_.lag, sh_.dac_instant));
      const bool in_time = publish(n, dig_.outputs(n), ready, deadline);
      const bool counted = n >= sh_.opt.startup_grace;
      const double wake_us = static_cast<double>(woke - target) * 1e-3;
      const double compute_us = static_cast<double>(ready - woke) * 1e-3;
      const double s2d_us = static_cast<double>(ready - sample_ns_) * 1e-3;
      ++sh_.computed;
      if (counted) {
        sh_.wake.add(wake_us);
        sh_.compute.add(compute_us);
        sh_.s2d.add(s2d_us);
      }
      if (!in_time) {
        if (counted) {
          sh_.overruns.store(sh_.overruns.load(relaxed) + 1, relaxed);
          sh_.max_overrun_us = std::max(sh_.max_overrun_us, static_cast<double>(ready - deadline) * 1e-3);
        } else {
          ++sh_.grace_overruns;
        }
      }
      if (sh_.opt.keep_log) sh_.log.push_back({n, target, woke, ready, deadline, true, !in_time});
      last_timing_ = {};
      last_timing_.wake_latency_us = wake_us;
      last_timing_.compute_us = compute_us;
      last_timing_.sample_to_dac_us = s2d_us;
      last_timing_.overrun = !in_time;
      if (!emit(n, true)) return;

      // The next frame whose wake-up time is still ahead: never a burst of catch-up frames.
      std::int64_t next = n + 1;
      const std::int64_t now = mono_ns();
      while (next < T_total && sh_.wall_of(sh_.sched.frame_start(next)) < now) ++next;
      if (sh_.wake_mode) {
        sh_.request.store(2 * std::min(next, T_total), release);
        sh_.request_futex.bump();
      }
      for (std::int64_t k = n + 1; k < next; ++k) {
        if (k >= sh_.opt.startup_grace)
          sh_.slips.store(sh_.slips.load(relaxed) + 1, relaxed);
        else
          ++sh_.grace_slips;
        if (sh_.opt.keep_log) {
          const std::int64_t tk = sh_.wall_of(sh_.sched.frame_start(k));
          sh_.log.push_back({k, tk, 0, 0, sh_.wall_of(sh_.sched.time(k + sh_.lag, sh_.dac_instant)), false, false});
        }
        if (!read_latch(k)) return;
        // The sample-hold and the ADC are clocked by the frame clock: a slipped frame is
        // still converted (frame mode); the software-triggered ADC of wake mode is not.
        if (sampled_)
          for (std::size_t j = 0; j < sh_.S; ++j) dig_.sample_uncomputed(sh_.sample_channel[j], raw_[j], feed_[j]);
        last_timing_ = {};
        if (!emit(k, false)) return;
      }
      n = next;
    }
  }

  /// Waits for and copies the latch of frame m. false: the run ends.
  bool read_latch(std::int64_t m) {
    LatchSlot& L = sh_.latch[static_cast<std::size_t>(m) % kRing];
    for (;;) {
      const auto seen = sh_.latch_futex.read();
      const std::int64_t f1 = L.frame.load(acquire);
      if (f1 == m) {
        // Seqlock reader: acquire loads of the data, so that a word from a newer write
        // makes the re-check see that write's mark. (No fences: ThreadSanitizer does not
        // model std::atomic_thread_fence; on x86 both forms are plain moves.)
        for (std::size_t j = 0; j < sh_.S; ++j) {
          raw_[j] = L.raw[j].load(acquire);
          feed_[j] = L.feed[j].load(acquire);
        }
        for (std::size_t j = 0; j < sh_.N; ++j) x_[j] = L.x[j].load(acquire);
        sampled_ = L.sampled.load(acquire);
        sample_ns_ = L.sample_ns.load(acquire);
        if (L.frame.load(relaxed) == m) return true;
      }
      if (f1 > m) throw RunError("real time: the sample latch of frame " + std::to_string(m) + " was overwritten");
      if (sh_.analog_failed.load(acquire)) return false;
      sh_.latch_futex.wait(seen, mono_ns() + 2000000);
    }
  }

  /// Writes result n to the DAC register; true when it made its deadline.
  /// A result finished after its deadline is late even when the analog thread (lagging)
  /// has not closed the slot yet.
  bool publish(std::int64_t n, const double* u, std::int64_t ready, std::int64_t deadline) {
    ResultSlot& R = sh_.result[static_cast<std::size_t>(n) % kRing];
    for (std::size_t j = 0; j < sh_.M; ++j) R.u[j].store(u[j], relaxed);
    R.ready_ns.store(ready, relaxed);
    bool in_time = false;
    std::int64_t s = R.state.load(acquire);
    for (;;) {
      if (s == 4 * n + kClosed || ready > deadline) {  // closed at the deadline, or past it
        R.state.store(4 * n + kLate, release);
        break;
      }
      if (R.state.compare_exchange_weak(s, 4 * n + kInTime, std::memory_order_acq_rel)) {
        in_time = true;
        break;
      }
    }
    sh_.result_futex.bump();
    return in_time;
  }

  /// Hands frame k to the sink once the analog has applied its DAC event.
  bool emit(std::int64_t k, bool computed) {
    sh_.frames_done.store(k + 1, release);
    next_emit_ = k + 1;
    if (!sink_) return true;
    AppliedSlot& A = sh_.applied[static_cast<std::size_t>(k) % kRing];
    for (;;) {
      const auto seen = sh_.applied_futex.read();
      const std::int64_t e1 = A.event.load(acquire);
      if (e1 == k) {
        for (std::size_t j = 0; j < sh_.M; ++j) u_[j] = A.u[j].load(acquire);  // seqlock reader
        if (A.event.load(relaxed) == k) break;
      }
      if (e1 > k) throw RunError("real time: the DAC report of frame " + std::to_string(k) + " was overwritten");
      if (sh_.analog_failed.load(acquire)) return false;
      sh_.applied_futex.wait(seen, mono_ns() + 2000000);
    }
    FrameRecord r;
    r.frame = k;
    r.t = sh_.sched.frame_start(k);
    r.state = x_.data();
    r.digital = &dig_;
    r.dac = u_.data();
    FrameTiming timing = last_timing_;
    timing.computed = computed;
    timing.wall_time_ns = realtime_ns();
    r.timing = &timing;
    sink_->on_frame(r);
    return true;
  }

  Shared& sh_;
  DigitalComputer& dig_;
  FrameSink* sink_;
  std::vector<double> raw_, feed_, x_, u_;
  bool sampled_ = true;
  std::int64_t sample_ns_ = 0;
  std::int64_t next_emit_ = 0;
  FrameTiming last_timing_;
};

[[maybe_unused]] std::string errno_text() { return std::strerror(errno); }

}  // namespace

RunStats run_realtime(Emulator& em, FrameSink* sink, const RealtimeOptions& opt) {
  const auto& spec = em.spec();
  const auto& sched = em.schedule();
  if (opt.compute_load_s < 0) throw InputError("--compute-load: must be >= 0");
  if (opt.startup_grace < 0) throw InputError("--startup-grace: must be >= 0");

  Shared sh(opt, em);
  sh.frames_total = opt.frames < 0 ? spec.frames() : opt.frames;
  sh.lag = sched.dac_lag();
  sh.wake_mode = opt.sample_at == RealtimeOptions::SampleAt::Wake;
  const FramePlan& plan = em.plan();
  sh.sample_channel = plan.channels();
  sh.dac_instant = plan.dac_instant();
  sh.compute_instant = plan.compute_instant();
  if (sh.wake_mode && !plan.samples_together())
    throw InputError("--sample-at: wake needs every channel latched together (sample-hold)");
  em.start();
  sh.N = em.model().states();
  sh.M = em.model().dacs();
  sh.S = sh.sample_channel.size();
  for (auto& L : sh.latch) {
    L.raw = atomic_array(sh.S);
    L.feed = atomic_array(sh.S);
    L.x = atomic_array(sh.N);
    L.u = atomic_array(sh.M);
  }
  for (auto& R : sh.result) R.u = atomic_array(sh.M);
  for (auto& A : sh.applied) A.u = atomic_array(sh.M);

  auto report = std::make_shared<TimingReport>();
  report->sample_at = sh.wake_mode ? "wake" : "frame";
  report->overrun_policy = opt.overrun == RealtimeOptions::Overrun::Stop ? "stop" : "hold";
  report->frame_s = spec.frame();
  report->startup_grace = opt.startup_grace;
  report->cpu = opt.cpu;

  std::vector<std::string> warnings;
  bool locked = false;
  if (opt.lock_memory) {
#ifdef HYBRIDSIM_SANITIZED
    warnings.push_back("mlockall: skipped in a sanitizer build");
#else
    rlimit rl{};
    getrlimit(RLIMIT_MEMLOCK, &rl);
    if (geteuid() != 0 && rl.rlim_cur != RLIM_INFINITY)
      warnings.push_back("mlockall: not permitted (RLIMIT_MEMLOCK " + std::to_string(rl.rlim_cur) +
                         " bytes); memory not locked");
    else if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
      locked = true;
    else
      warnings.push_back("mlockall: " + errno_text() + "; memory not locked");
#endif
  }

  bool fifo_d = false, fifo_a = false, slack_d = false, slack_a = false, cpu_ok = false, acpu_ok = false;
  AnalogThread analog(sh);
  analog.init_dac();
  DigitalThread digital(sh, sink);
  const auto wall0 = mono_ns();
  std::thread ta([&] {
    setup_thread(opt, false, sh.analog_warnings, &fifo_a, &slack_a, &acpu_ok);
    wait_for_go(sh);
    analog.run();
  });
  std::thread td([&] {
    setup_thread(opt, true, sh.digital_warnings, &fifo_d, &slack_d, &cpu_ok);
    wait_for_go(sh);
    digital.run();
  });
  while (sh.ready.load(acquire) < 2) {
    const auto seen = sh.start_futex.read();
    if (sh.ready.load(acquire) >= 2) break;
    sh.start_futex.wait(seen, mono_ns() + 1000000);
  }
  // Both threads are set up (their warnings are final): report each problem once.
  for (const auto* v : {&sh.digital_warnings, &sh.analog_warnings})
    warnings.insert(warnings.end(), v->begin(), v->end());
  {
    std::set<std::string> seen;
    std::vector<std::string> unique;
    for (const auto& w : warnings)
      if (seen.insert(w).second) unique.push_back(w);
    warnings = unique;
  }
  for (const auto& w : warnings) {
    if (opt.warn)
      opt.warn(w);
    else
      std::fprintf(stderr, "hybridsim: warning: %s\n", w.c_str());
  }
  sh.t0 = mono_ns() + static_cast<std::int64_t>(opt.lead_s * 1e9);
  sh.go.store(true, release);
  sh.start_futex.bump();

  // The calling thread: the live status line.
  std::int64_t next_status = sh.t0 + static_cast<std::int64_t>(opt.status_interval_s * 1e9);
  bool printed_status = false;
  while (!sh.digital_done.load(acquire)) {
    const auto seen = sh.done_futex.read();
    if (sh.digital_done.load(acquire)) break;
    sh.done_futex.wait(seen, mono_ns() + 100000000);
    if (opt.status_line && mono_ns() >= next_status) {
      next_status += static_cast<std::int64_t>(opt.status_interval_s * 1e9);
      const auto f = sh.frames_done.load(relaxed);
      std::fprintf(stderr, "\rhybridsim: frame %lld  t = %.3f s  wake p99 %.1f us  overruns %lld  slips %lld   ",
                   static_cast<long long>(f), static_cast<double>(f) * spec.frame(), sh.wake.percentile(0.99),
                   static_cast<long long>(sh.overruns.load(relaxed)), static_cast<long long>(sh.slips.load(relaxed)));
      std::fflush(stderr);
      printed_status = true;
    }
  }
  td.join();
  ta.join();
  if (printed_status) std::fputc('\n', stderr);
  if (locked) munlockall();

  RunStats s = em.stats();
  s.clock = Clock::Realtime;
  s.frames = sh.end_frame.load(relaxed);
  s.error = !sh.analog_error.empty() ? sh.analog_error : sh.digital_error;
  s.completed = s.error.empty();
  s.wall_s = static_cast<double>(mono_ns() - wall0) * 1e-9;
  s.frames_per_s = s.wall_s > 0 ? static_cast<double>(s.frames) / s.wall_s : 0;

  report->frames = s.frames;
  report->frames_computed = sh.computed;
  report->overruns = sh.overruns.load(relaxed);
  report->slips = sh.slips.load(relaxed);
  report->dac_holds = sh.dac_holds.load(relaxed);
  report->grace_overruns = sh.grace_overruns;
  report->grace_slips = sh.grace_slips;
  report->max_overrun_us = sh.max_overrun_us;
  report->wake_latency_us = sh.wake.summary();
  report->compute_us = sh.compute.summary();
  report->sample_to_dac_us = sh.s2d.summary();
  report->analog_lag_us = sh.lag_hist.summary();
  report->wall_s = s.wall_s;
  report->stopped_by_signal = sh.stopped_by_signal;
  report->stopped_by_overrun = sh.stopped_by_overrun;
  report->policy = opt.rt_priority > 0 && fifo_d ? "SCHED_FIFO" : "SCHED_OTHER";
  report->rt_priority = opt.rt_priority > 0 && fifo_d ? opt.rt_priority : 0;
  report->cpu = opt.cpu >= 0 && cpu_ok ? opt.cpu : -1;
  report->analog_cpu = opt.analog_cpu >= 0 && acpu_ok ? opt.analog_cpu : -1;
  report->memory_locked = locked;
  report->timer_slack_min = opt.min_timer_slack && slack_d && slack_a;
  report->warnings = warnings;
  report->log = std::move(sh.log);
  (void)fifo_a;
  s.timing = report;
  return s;
}

}  // namespace hybridsim
