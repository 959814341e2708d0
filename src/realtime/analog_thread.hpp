#pragma once
// The analog thread of a real-time run: integrates the plant in step with the wall clock,
// latches the ADC samples for the digital thread and applies the DAC register's values
// at their deadlines, walking the frame plan (frame_plan.hpp). Internal to the realtime layer.
#include <algorithm>
#include <cstdint>
#include <exception>
#include <vector>

#include "handoff.hpp"
#include "hybridsim/realtime/rt_thread_mark.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/emulator/frame_plan.hpp"

namespace hybridsim::rt {

class AnalogThread {
 public:
  explicit AnalogThread(Shared& sh)
      : sh_(sh), integ_(sh.em.integrator()), raw_(sh.S), feed_(sh.S), x_(sh.N), u_(sh.M) {}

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
    bool dac(std::size_t) { return a.sh_.arrival_mode ? a.report_dac(m) : a.dac_event(m); }
    bool compute(std::size_t) {
      a.publish_latch(m, true, sample_ns);
      return true;
    }
    bool advance(std::size_t i) {
      if (a.sh_.arrival_mode) return a.advance_arrival(m, i);
      a.integ_.advance(a.sh_.sched.time(m, i + 1), i);
      return true;
    }
  };

  void loop() {
    const RealtimeFramesMark mark;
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

  /// --dac-apply arrival: the DAC changes when a result arrives, not at the frame clock;
  /// the frame's DAC event only reports the value held.
  bool report_dac(std::int64_t m) {
    AppliedSlot& A = sh_.applied[static_cast<std::size_t>(m) % kRing];
    A.event.store(kWriting, relaxed);  // seqlock writer, as publish_latch
    for (std::size_t j = 0; j < sh_.M; ++j) A.u[j].store(dac_[j], release);
    A.result.store(last_applied_, release);
    A.event.store(m, release);
    sh_.applied_futex.bump();
    return true;
  }

  /// --dac-apply arrival: integrates instant i's segment of frame m in step with the
  /// wall clock, applying every result at its arrival time (or as soon as the analog
  /// sees it, when it lags). A segment without an arrival is integrated as in frame mode.
  /// false: the run ends.
  bool advance_arrival(std::int64_t m, std::size_t i) {
    const double t_end = sh_.sched.time(m, i + 1);
    const std::int64_t end_ns = sh_.wall_of(t_end);
    double t = sh_.sched.time(m, i);
    bool split = false;
    for (;;) {
      const auto seen = sh_.result_futex.read();
      const std::int64_t r = sh_.newest_result.load(acquire);
      if (r > last_applied_) {
        const ResultSlot& R = sh_.result[static_cast<std::size_t>(r) % kRing];
        const double s = std::clamp(static_cast<double>(R.ready_ns.load(relaxed) - sh_.t0) * 1e-9, t, t_end);
        if (s > t) {
          integ_.advance(s, kAnySegment);
          t = s;
          split = true;
        }
        for (std::size_t j = 0; j < sh_.M; ++j) dac_[j] = R.u[j].load(relaxed);
        integ_.set_dac(dac_.data());
        last_applied_ = r;
        continue;
      }
      if (sh_.analog_should_end(m)) return false;
      if (mono_ns() >= end_ns) break;
      sh_.result_futex.wait(seen, end_ns);
    }
    integ_.advance(t_end, split ? kAnySegment : i);
    return true;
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
        if (sh_.lockstep) {
          // Bounded so that the end of the run (analog_should_end) is seen.
          sh_.result_futex.wait(seen, now + 10000000);
          continue;
        }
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
          if (sh_.opt.overrun == RealtimeOptions::Overrun::Stop) {
            if (sh_.overrun_frame.load(relaxed) < 0) {  // the first (this thread alone writes it)
              sh_.overrun_deadline_ns.store(deadline, relaxed);
              sh_.overrun_frame.store(n, release);
            }
            sh_.stop_overrun.store(true, release);
          }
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
    if (n >= sh_.opt.startup_grace && !sh_.lockstep)
      sh_.lag_hist.add(static_cast<double>(now - deadline) * 1e-3);
    AppliedSlot& A = sh_.applied[static_cast<std::size_t>(m) % kRing];
    A.event.store(kWriting, relaxed);  // seqlock writer, as publish_latch
    for (std::size_t j = 0; j < sh_.M; ++j) A.u[j].store(dac_[j], release);
    A.result.store(which, release);
    A.event.store(m, release);
    sh_.applied_futex.bump();
    return true;
  }

  Shared& sh_;
  AnalogIntegrator& integ_;
  std::vector<double> raw_, feed_, x_, u_;
  std::vector<double> dac_;
  std::int64_t last_applied_ = -1;

 public:
  /// The DACs hold their initial outputs (DacSpec::initial: a loop started at its operating
  /// point holds the tables' values there) until the first result is applied, as in the
  /// virtual run.
  void init_dac() {
    const std::vector<double>& initial = sh_.em.spec().dac.initial;
    if (initial.empty())
      dac_.assign(sh_.M, 0.0);
    else
      dac_.assign(initial.begin(), initial.end());
  }
};

}  // namespace hybridsim::rt
