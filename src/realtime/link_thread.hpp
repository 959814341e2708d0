#pragma once
// The plant's stand-in for the digital thread (plant_runner.hpp): at each frame's sample
// instant it takes the latched samples, converts them (the plant's ADC, in the frame
// plan's order, as the virtual step does), sends the words over the DigitalLink, and
// puts every DAC message that comes back into the DAC register the analog thread reads
// (the same compare-and-swap on the slot's state as the digital thread's publish). It
// hands each frame to the sink once the frame's DAC event is applied and its result is
// in (or its deadline passed). Internal to the realtime layer.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include "handoff.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/realtime/plant_runner.hpp"
#include "hybridsim/spec/errors.hpp"

namespace hybridsim::rt {

class LinkThread {
 public:
  LinkThread(Shared& sh, FrameSink* sink, DigitalLink& link, const PlantOptions& po)
      : sh_(sh),
        dig_(sh.em.digital_computer()),
        sink_(sink),
        link_(link),
        po_(po),
        nch_(sh.em.spec().channels.size()),
        raw_(sh.S),
        feed_(sh.S),
        x_(sh.N),
        u_(sh.M),
        raws_(nch_),
        words_(nch_),
        pending_(kRing),
        sent_ns_(kRing, 0) {}

  void run() {
    try {
      loop();
    } catch (const std::exception& e) {
      if (sh_.digital_error.empty()) sh_.digital_error = e.what();
    }
    sh_.end_frame.store(next_emit_, relaxed);
    sh_.digital_done.store(true, release);
    sh_.result_futex.bump();
    sh_.request_futex.bump();
    sh_.done_futex.bump();
  }

  LinkReport report() const {
    LinkReport r = counts_;
    r.dac_apply = po_.dac_apply == PlantOptions::DacApply::Arrival ? "arrival" : "frame";
    r.sample_to_dac_us = s2d_.summary();
    r.digital_compute_us = remote_compute_.summary();
    return r;
  }

 private:
  /// A DAC message of one frame, kept until the frame's record.
  struct Pending {
    std::int64_t frame = -1;
    bool in_time = false;
    std::int64_t arrival_ns = 0;
    DacMessage msg;
  };

  std::int64_t sample_wall(std::int64_t n) const {
    return sh_.wall_of(sh_.sched.time(n, sh_.compute_instant));
  }
  std::int64_t deadline(std::int64_t n) const {
    return sh_.lockstep ? kNever : sh_.wall_of(sh_.sched.time(n + sh_.lag, sh_.dac_instant));
  }
  /// Where a frame's sample-to-DAC delay starts: the sample instant on the wall clock; in
  /// lock-step (no wall clock) the moment its words went to the link (before the send).
  std::int64_t delay_origin(std::int64_t n) const {
    return sh_.lockstep ? sent_ns_[static_cast<std::size_t>(n) % kRing] : sample_wall(n);
  }
  static constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();
  static constexpr std::int64_t kStallNs = 4 * kStopPollNs;
  static constexpr double kMaxDacValue = 1e150;

  void loop() {
    last_heard_ = sh_.t0;
    const std::int64_t total = sh_.frames_total;
    for (std::int64_t n = 0; n < total; ++n) {
      if (sh_.digital_should_stop()) return;
      if (!pump(sh_.lockstep ? 0 : sample_wall(n))) return;
      if (n > 0 && !finalize(n - 1)) return;
      if (!read_latch(n)) return;
      // The plant's ADC: the conversions of the virtual step, in the plan's order.
      dig_.sample(sh_.sample_channel.data(), sh_.S, raw_.data(), feed_.data());
      for (std::size_t k = 0; k < nch_; ++k) raws_[k] = dig_.raw(k), words_[k] = dig_.adc(k);
      AdcMessage m;
      m.sequence = n;
      m.frame = n;
      m.t = sh_.sched.frame_start(n);
      m.sample_ns = sh_.lockstep ? mono_ns() : sample_wall(n);
      m.raw = raws_.data();
      m.words = words_.data();
      m.channels = nch_;
      link_.send(m);
      const std::int64_t sent = mono_ns();
      // The lock-step round trip starts at the message's own stamp, before the send (encoding
      // and publishing count, as in a bare ping-pong; delay_origin reads it only in
      // lock-step); the loss timeout from when the words are out.
      sent_ns_[static_cast<std::size_t>(n) % kRing] = m.sample_ns;
      if (n == 0) last_heard_ = std::max(last_heard_, sent);  // the loss timeout runs from here
      ++counts_.adc_sent;
      published_ = n;
      if (n >= sh_.opt.startup_grace && !sh_.lockstep)
        sh_.wake.add(static_cast<double>(sent - m.sample_ns) * 1e-3);
    }
    if (total > 0 && total != RealtimeOptions::kForever && !sh_.digital_should_stop()) {
      if (!sh_.lockstep && !pump(deadline(total - 1))) return;
      finalize(total - 1);
    }
  }

  /// Receives DAC messages until until_ns, or until the first one when first_only.
  /// false: the digital computer is lost (or the analog thread failed).
  bool pump(std::int64_t until_ns, bool first_only = false) {
    for (;;) {
      if (sh_.analog_failed.load(acquire)) return false;
      // A signal (or --overrun stop) ends the wait too, whatever the timeouts: no wait is longer
      // than kStopPollNs (a long frame, a lock-step peer that stopped answering).
      if (sh_.digital_should_stop()) return false;
      const std::int64_t now = mono_ns();
      // This thread not running (the plant SIGSTOPped, descheduled, paging) is not the
      // digital computer's silence: the time it did not listen is left out of the loss
      // timeout, and counted as the plant's own stall. A stopped plant was blamed as
      // "digital computer lost" (issue 26, item 11). No wait here is longer than
      // kStopPollNs, so a gap of kStallNs is a stall.
      if (last_look_ > 0 && now - last_look_ > kStallNs) {
        const std::int64_t gap = now - last_look_;
        last_heard_ = std::min(now, deadline_after(last_heard_, gap));
        ++counts_.plant_stalls;
        counts_.plant_stall_max_ms = std::max(counts_.plant_stall_max_ms, static_cast<double>(gap) * 1e-6);
      }
      last_look_ = now;
      const std::int64_t lost_at = deadline_after(last_heard_, timeout_ns(po_.link_timeout_s));  // saturated
      if (published_ >= 0 && now >= lost_at && (sh_.lockstep || now >= deadline(0))) {
        counts_.digital_lost = true;
        counts_.lost_at_frame = last_result_ + 1;
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.3g", po_.link_timeout_s);
        sh_.digital_error = "digital computer lost at frame " + std::to_string(counts_.lost_at_frame) +
                            " (no DAC message for " + buf + " s, --link-timeout)";
        return false;
      }
      if (now >= until_ns) return true;
      if (link_.receive(std::min({until_ns, std::max(lost_at, now + 1000), now + kStopPollNs}), msg_)) {
        on_dac(msg_, mono_ns());
        if (first_only) return true;
      }
    }
  }

  void on_dac(const DacMessage& m, std::int64_t arrival) {
    const std::int64_t f = m.frame;
    if (f < 0 || f > published_ || f <= last_result_ || f < next_emit_) {
      ++counts_.dac_ignored;  // a duplicate, a stale one (frame already recorded), or a frame not sent
      return;
    }
    if (m.values.size() != sh_.M)
      throw RunError("DAC message of frame " + std::to_string(f) + ": " + std::to_string(m.values.size()) +
                     " values, the loop has " + std::to_string(sh_.M) + " DACs");
    if (!m.updated.empty() && m.updated.size() != nch_)
      throw RunError("DAC message of frame " + std::to_string(f) + ": " + std::to_string(m.updated.size()) +
                     " updated values, the loop has " + std::to_string(nch_) + " channels");
    if (!m.function.empty() && m.function.size() != sh_.M)
      throw RunError("DAC message of frame " + std::to_string(f) + ": " + std::to_string(m.function.size()) +
                     " function values, the loop has " + std::to_string(sh_.M) + " functions");
    // A value no DAC holds is a fault named as such, not a CVODE failure frames later
    // (NaN or 1e300 from a faulty or forged digital side, issue 26, item 4).
    for (std::size_t j = 0; j < m.values.size(); ++j)
      if (!(std::abs(m.values[j]) <= kMaxDacValue)) {
        char v[32];
        std::snprintf(v, sizeof v, "%.6g", m.values[j]);
        throw RunError(
            "DAC message of frame " + std::to_string(f) + ": DAC " + std::to_string(j) + " = " + v +
            " is not a DAC value (finite, at most 1e150 in magnitude): the digital side is faulty");
      }
    last_heard_ = arrival;
    last_result_ = f;
    counts_.adc_lost = std::max(counts_.adc_lost, m.slips);
    Pending& P = pending_[static_cast<std::size_t>(f) % kRing];
    P.frame = f;
    P.arrival_ns = arrival;
    P.msg = m;
    P.in_time = publish(f, m.values.data(), arrival, deadline(f));
    if (sh_.arrival_mode) {
      sh_.newest_result.store(f, release);  // applied now by the analog thread
      sh_.result_futex.bump();
    }
    ++counts_.dac_received;
    ++sh_.computed;
    if (!P.in_time) ++counts_.dac_late;
    if (f >= sh_.opt.startup_grace) {
      s2d_.add(static_cast<double>(arrival - delay_origin(f)) * 1e-3);
      remote_compute_.add(static_cast<double>(m.compute_ns) * 1e-3);
      sh_.compute.add(static_cast<double>(m.compute_ns) * 1e-3);
      sh_.s2d.add(static_cast<double>(arrival - delay_origin(f)) * 1e-3);
    }
  }

  /// Writes result n to the DAC register; true when it made its deadline (the digital
  /// thread's publish: the analog thread may have closed the slot at the deadline).
  bool publish(std::int64_t n, const double* u, std::int64_t ready, std::int64_t dl) {
    ResultSlot& R = sh_.result[static_cast<std::size_t>(n) % kRing];
    for (std::size_t j = 0; j < sh_.M; ++j) R.u[j].store(u[j], relaxed);
    R.ready_ns.store(ready, relaxed);
    bool in_time = false;
    std::int64_t s = R.state.load(acquire);
    for (;;) {
      if (s == 4 * n + kClosed || ready > dl) {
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

  /// Frame k's record: its DAC event applied, its result in or its deadline past.
  bool finalize(std::int64_t k) {
    AppliedSlot& A = sh_.applied[static_cast<std::size_t>(k) % kRing];
    for (;;) {
      const std::int64_t e1 = A.event.load(acquire);
      if (e1 == k) {
        for (std::size_t j = 0; j < sh_.M; ++j) u_[j] = A.u[j].load(acquire);  // seqlock reader
        // In lock-step the record also waits for frame k's own result (its function values).
        if (A.event.load(relaxed) == k &&
            (!sh_.lockstep || pending_[static_cast<std::size_t>(k) % kRing].frame == k))
          break;
      }
      if (e1 > k)
        throw RunError("real time: the DAC report of frame " + std::to_string(k) + " was overwritten");
      // Keeps receiving while the analog catches up; back at the first message, so that
      // lock-step sends the next frame as soon as its result is in, not at the end of a
      // fixed window (which set the lock-step frame period).
      if (!pump(mono_ns() + 100000, true)) return false;
    }
    const Pending& P = pending_[static_cast<std::size_t>(k) % kRing];
    const bool got = P.frame == k;
    const bool counted = k >= sh_.opt.startup_grace;
    if (!got) {
      ++counts_.dac_missing;
      if (counts_.frames_missing.size() < LinkReport::kListed) counts_.frames_missing.push_back(k);
    } else if (!P.in_time && counts_.frames_late.size() < LinkReport::kListed) {
      counts_.frames_late.push_back(k);
    }
    if (!got || !P.in_time) {
      if (counted) {
        sh_.overruns.store(sh_.overruns.load(relaxed) + 1, relaxed);
        if (got)
          sh_.max_overrun_us =
              std::max(sh_.max_overrun_us, static_cast<double>(P.arrival_ns - deadline(k)) * 1e-3);
      } else {
        ++sh_.grace_overruns;
      }
    }
    sh_.judged_through = k;
    FrameTiming timing;
    timing.computed = got;
    timing.overrun = !got || !P.in_time;
    if (got) {
      const DacMessage& m = P.msg;
      dig_.show_remote_result(k, m.updated.empty() ? nullptr : m.updated.data(),
                              m.function.empty() ? nullptr : m.function.data(), m.values.data());
      timing.compute_us = static_cast<double>(m.compute_ns) * 1e-3;
      timing.sample_to_dac_us = static_cast<double>(P.arrival_ns - delay_origin(k)) * 1e-3;
    }
    timing.wall_time_ns = realtime_ns();
    if (sh_.opt.keep_log)
      sh_.log.push_back(
          {k, sample_wall(k), sample_wall(k), got ? P.arrival_ns : 0, deadline(k), got, timing.overrun});
    sh_.frames_done.store(k + 1, release);
    next_emit_ = k + 1;
    if (!sink_) return true;
    FrameRecord r;
    r.frame = k;
    r.t = sh_.sched.frame_start(k);
    r.state = x_.data();
    r.digital = &dig_;
    r.dac = u_.data();
    r.timing = &timing;
    sink_->on_frame(r);
    return true;
  }

  /// Waits for and copies the latch of frame m (the digital thread's reader). false: the run ends.
  bool read_latch(std::int64_t m) {
    LatchSlot& L = sh_.latch[static_cast<std::size_t>(m) % kRing];
    for (;;) {
      const auto seen = sh_.latch_futex.read();
      const std::int64_t f1 = L.frame.load(acquire);
      if (f1 == m) {
        for (std::size_t j = 0; j < sh_.S; ++j) {
          raw_[j] = L.raw[j].load(acquire);
          feed_[j] = L.feed[j].load(acquire);
        }
        for (std::size_t j = 0; j < sh_.N; ++j) x_[j] = L.x[j].load(acquire);
        if (L.frame.load(relaxed) == m) return true;
      }
      if (f1 > m)
        throw RunError("real time: the sample latch of frame " + std::to_string(m) + " was overwritten");
      if (sh_.analog_failed.load(acquire)) return false;
      sh_.latch_futex.wait(seen, mono_ns() + 2000000);
    }
  }

  Shared& sh_;
  DigitalComputer& dig_;
  FrameSink* sink_;
  DigitalLink& link_;
  const PlantOptions& po_;
  std::size_t nch_;
  std::vector<double> raw_, feed_, x_, u_, raws_, words_;
  std::vector<Pending> pending_;
  std::vector<std::int64_t> sent_ns_;  // each frame's adc_t stamp: in lock-step, just before its send (ring)
  DacMessage msg_;
  LinkReport counts_;
  LatencyHistogram s2d_, remote_compute_;
  std::int64_t published_ = -1, last_result_ = -1, next_emit_ = 0, last_heard_ = 0;
  std::int64_t last_look_ = 0;  // when pump last looked at the clock
};

}  // namespace hybridsim::rt
