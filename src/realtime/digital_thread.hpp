#pragma once
// The digital thread of a real-time run: wakes at t0 + n T, takes the frame's latched
// samples, computes, publishes the result to the DAC register, counts overruns and slips
// and hands every frame to the sink. Internal to the realtime layer.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <exception>
#include <string>
#include <vector>

#include "handoff.hpp"
#include "hybridsim/realtime/rt_thread_mark.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/spec/errors.hpp"

namespace hybridsim::rt {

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
  void loop() {
    const RealtimeFramesMark mark;
    const std::int64_t T_total = sh_.frames_total;
    const auto load_ns = static_cast<std::int64_t>(std::llround(sh_.opt.compute_load_s * 1e9));
    std::int64_t n = 0;
    while (n < T_total) {
      if (sh_.digital_should_stop()) return;
      const std::int64_t target = sh_.wall_of(sh_.sched.frame_start(n));
      sleep_until_or_stop(target, sh_.opt.stop);
      if (sh_.digital_should_stop()) return;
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
        // Polls the stop request: a signal must end the run within a frame boundary's
        // reach even when the load is long (seconds).
        while (mono_ns() < until && !(sh_.opt.stop && sh_.opt.stop->load(relaxed))) {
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
      sh_.judged_through = n;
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
          sh_.log.push_back(
              {k, tk, 0, 0, sh_.wall_of(sh_.sched.time(k + sh_.lag, sh_.dac_instant)), false, false});
        }
        if (!read_latch(k)) return;
        // The sample-hold and the ADC are clocked by the frame clock: a slipped frame is
        // still converted (frame mode); the software-triggered ADC of wake mode is not.
        if (sampled_)
          for (std::size_t j = 0; j < sh_.S; ++j)
            dig_.sample_uncomputed(sh_.sample_channel[j], raw_[j], feed_[j]);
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
      if (f1 > m)
        throw RunError("real time: the sample latch of frame " + std::to_string(m) + " was overwritten");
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
      if (e1 > k)
        throw RunError("real time: the DAC report of frame " + std::to_string(k) + " was overwritten");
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

}  // namespace hybridsim::rt
