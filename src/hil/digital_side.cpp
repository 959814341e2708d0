// `hybridsim digital`: the DigitalComputer of a split loop as its own process, answering
// each adc_t with a dac_t (docs/hil.md).
#include <time.h>

#include <deque>

#include <lcm/lcm-cpp.hpp>

#include "hybridsim/adc_t.hpp"
#include "hybridsim/dac_t.hpp"
#include "hybridsim/digital/digital_computer.hpp"
#include "hybridsim/hil/lcm_link.hpp"
#include "hybridsim/hil_run_t.hpp"
#include "hybridsim/realtime/clock_ns.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/realtime/timing_stats.hpp"
#include "hybridsim/spec/loop_digest.hpp"

namespace hybridsim {

namespace {

using rt::deadline_after;
using rt::mono_ns;
using rt::timeout_ns;

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g s", s);
  return buf;
}

/// Receives the plant's messages; the computation happens in the loop, not here, so that
/// a handler never throws through LCM's C code. Static handlers for subscribeFunction (not
/// LCM's pointer-to-member subscribe, which GCC 12's -fsanitize=vptr miscompiles).
struct Inbox {
  std::deque<adc_t> adcs;
  std::deque<HilPeer> peers;
  static void on_adc(const lcm::ReceiveBuffer*, const std::string&, const adc_t* m, Inbox* in) {
    in->adcs.push_back(*m);
  }
  static void on_hil(const lcm::ReceiveBuffer*, const std::string&, const hil_run_t* m, Inbox* in) {
    if (m->role == "plant") in->peers.push_back(peer_of(*m));
  }
};

}  // namespace

DigitalSideReport run_digital_side(const LoopSpec& spec, const DigitalSideOptions& o) {
  validate(spec);
  if (!(o.silence_timeout_s > 0)) throw InputError("--link-timeout: must be > 0");
  if (!(o.connect_timeout_s > 0)) throw InputError("--connect-timeout: must be > 0");
  check_hil_prefix(o.prefix);
  auto lcm = open_hil_lcm(o.url);
  const HilChannels ch = HilChannels::of(o.prefix);
  const std::string digest = loop_digest_hex(spec);
  Inbox in;
  lcm->subscribeFunction(ch.adc, &Inbox::on_adc, &in);
  lcm->subscribeFunction(ch.hil, &Inbox::on_hil, &in);
  DigitalComputer dig(spec);
  const std::size_t nch = spec.channels.size(), m = spec.functions.size();

  auto say = [&](const std::string& status, const std::string& message) {
    hil_run_t h;
    timespec wall;
    clock_gettime(CLOCK_REALTIME, &wall);
    h.wall_time_ns = static_cast<std::int64_t>(wall.tv_sec) * 1000000000 + wall.tv_nsec;
    h.role = "digital";
    h.status = status;
    h.digest = digest;
    h.loop = spec.name;
    h.frame_s = spec.frame();
    h.frames_total = spec.frames();
    h.message = message;
    lcm->publish(ch.hil, &h);
  };

  DigitalSideReport r;
  LatencyHistogram compute;
  // Saturated: a timeout of ~292 years or more never fires (docs/robustness.md).
  const std::int64_t silence = timeout_ns(o.silence_timeout_s);
  const std::int64_t connect = timeout_ns(o.connect_timeout_s);
  std::int64_t last_heard = mono_ns();
  bool heard = false;  // any message of the plant: from then on the silence timeout applies
  std::int64_t next_hello = 0;
  bool started = false;  // an adc_t or "start" arrived: hello no longer needed
  std::int64_t expected_seq = 0, sequence = 0;
  dac_t out;
  out.nvalues = static_cast<std::int16_t>(m);
  out.nupdated = static_cast<std::int16_t>(nch);
  out.nfunctions = static_cast<std::int16_t>(m);
  out.values.resize(m);
  out.updated.resize(nch);
  out.function_value.resize(m);

  for (;;) {
    if (o.stop && o.stop->load(std::memory_order_relaxed)) {
      r.stopped_by_signal = true;
      break;
    }
    const std::int64_t now = mono_ns();
    const std::int64_t limit = heard ? silence : connect;
    if (now - last_heard >= limit) {
      r.error = heard ? "plant lost after frame " + std::to_string(r.last_frame) + ": no message for " +
                            seconds(o.silence_timeout_s) + " (--link-timeout)"
                      : "no plant said hello on " + ch.hil + " within " + seconds(o.connect_timeout_s) +
                            " (--connect-timeout)";
      break;
    }
    if (!started && now >= next_hello) {
      say("hello", "");
      next_hello = now + 100000000;
    }
    // The stop flag is looked at between waits, each at most kStopPollNs.
    std::int64_t until = std::min(deadline_after(last_heard, limit), now + rt::kStopPollNs);
    if (!started) until = std::min(until, next_hello);
    handle_until(*lcm, until);

    bool ended = false;
    while (!in.peers.empty()) {
      const HilPeer p = in.peers.front();
      in.peers.pop_front();
      last_heard = mono_ns();
      heard = true;
      if (p.digest != digest) {
        say("refuse", digest_mismatch(digest, spec.name, p));
        throw InputError(digest_mismatch(digest, spec.name, p));
      }
      if (p.status == "start") started = true;
      if (p.status == "end" && started) {
        r.plant_ended = true;
        r.plant_completed = p.completed;
        ended = true;
      }
    }
    while (!in.adcs.empty()) {
      const adc_t a = std::move(in.adcs.front());
      in.adcs.pop_front();
      const std::int64_t got = mono_ns();
      last_heard = got;
      heard = started = true;
      if (a.nchannels != static_cast<std::int16_t>(nch))
        throw RunError("adc_t frame " + std::to_string(a.frame) + ": " + std::to_string(a.nchannels) +
                       " channels, the loop has " + std::to_string(nch));
      if (a.sequence < expected_seq) continue;  // a duplicate or an older run's message
      r.slips += a.sequence - expected_seq;
      expected_seq = a.sequence + 1;
      for (std::size_t k = 0; k < nch; ++k) dig.latch_word(k, a.raw[k], a.words[k]);
      dig.compute(a.frame);
      const double* u = dig.outputs(a.frame);
      for (std::size_t j = 0; j < m; ++j) {
        out.values[j] = u[j];
        out.function_value[j] = dig.function_value(j);
      }
      for (std::size_t k = 0; k < nch; ++k) out.updated[k] = dig.updated(k);
      out.sequence = sequence++;
      out.frame = a.frame;
      out.sample_ns = a.sample_ns;
      out.slips = r.slips;
      out.compute_ns = mono_ns() - got;
      lcm->publish(ch.dac, &out);
      compute.add(static_cast<double>(out.compute_ns) * 1e-3);
      ++r.frames_computed;
      r.last_frame = a.frame;
    }
    if (ended) break;
  }
  r.compute_us = compute.summary();
  return r;
}

}  // namespace hybridsim
