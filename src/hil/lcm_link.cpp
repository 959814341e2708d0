#include "hybridsim/hil/lcm_link.hpp"

#include <poll.h>
#include <time.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include <lcm/lcm-cpp.hpp>

#include "hybridsim/adc_t.hpp"
#include "hybridsim/dac_t.hpp"
#include "hybridsim/hil_run_t.hpp"
#include "hybridsim/realtime/clock_ns.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_digest.hpp"
#include "hybridsim/telemetry/lcm_url.hpp"

namespace hybridsim {

namespace {

using rt::deadline_after;
using rt::kStopPollNs;
using rt::mono_ns;
using rt::realtime_ns;
using rt::timeout_ns;

}  // namespace

HilPeer peer_of(const hil_run_t& m) {
  HilPeer p;
  p.role = m.role;
  p.status = m.status;
  p.digest = m.digest;
  p.loop = m.loop;
  p.message = m.message;
  p.frames_total = m.frames_total;
  p.frames_done = m.frames_done;
  p.completed = m.completed;
  p.frame_s = m.frame_s;
  return p;
}

void check_hil_prefix(const std::string& prefix) {
  if (prefix.empty()) throw InputError("--channel: the channel prefix is empty");
  if (prefix.size() > 50)
    throw InputError("--channel: the channel prefix is " + std::to_string(prefix.size()) +
                     " characters, longer than 50 (LCM's channel names are at most 63)");
  for (char c : prefix)
    if (static_cast<unsigned char>(c) <= ' ' || c == 127)
      throw InputError("--channel: the channel prefix contains a space or control character");
}

std::shared_ptr<lcm::LCM> open_hil_lcm(const std::string& url) {
  try {
    check_lcm_url(url);
  } catch (const InputError& e) {
    std::string what = e.what();
    if (what.rfind("--lcm-url", 0) == 0) what.replace(0, 9, "--lcm");
    // A split loop cannot run without its link: the run's hint does not apply.
    const std::string hint = "; --no-lcm runs without LCM";
    if (const auto at = what.find(hint); at != std::string::npos) what.erase(at, hint.size());
    throw InputError(what);
  }
  auto l = std::make_shared<lcm::LCM>(effective_lcm_url(url));
  if (!l->good()) throw InputError("--lcm: " + url + ": LCM could not open it");
  return l;
}

bool handle_until(lcm::LCM& lcm, std::int64_t until_ns) {
  for (;;) {
    const std::int64_t left = until_ns - mono_ns();
    if (left <= 0) return false;
    pollfd p{lcm.getFileno(), POLLIN, 0};
    const timespec ts{static_cast<time_t>(left / 1000000000), static_cast<long>(left % 1000000000)};
    const int r = ppoll(&p, 1, &ts, nullptr);
    if (r < 0 && errno == EINTR) return false;  // a signal: let the caller look at its stop flag
    if (r < 0) throw RunError(std::string("LCM: poll: ") + std::strerror(errno));
    if (r == 0) return false;
    if (lcm.handle() != 0) throw RunError("LCM: receiving a message failed");
    return true;
  }
}

std::string digest_mismatch(const std::string& mine, const std::string& my_loop, const HilPeer& other) {
  const std::string me = other.role == "plant" ? "digital computer" : "plant";
  const std::string them = other.role == "plant" ? "plant" : "digital computer";
  // The built-in loop's table spans a range that follows the initial state and the
  // forcing (builtin_loop.cpp), so there those are not the plant's alone: say so, not just
  // "a mismatch" (`plant --input step --x0 1` against a default `digital`, issue 26, item 11).
  const bool builtin = my_loop == "builtin" && other.loop == "builtin";
  return "loop digest mismatch: this " + me + " runs loop '" + my_loop + "' (digest " + mine + "), the " +
         them + " runs loop '" + other.loop + "' (digest " + other.digest + "); " +
         (builtin ? "the built-in loop's table range follows --x0, --xdot0, --input and --amplitude, so give "
                    "both sides the same ones (or a loop file, whose tables are its own)"
                  : "give both the same loop flags or loop file");
}

struct LcmPlantLink::Handlers {
  std::deque<DacMessage> dacs;
  std::deque<HilPeer> peers;
  // Static, for subscribeFunction: LCM's subscribe(channel, &Class::method, object) calls
  // through a pointer to member function, which GCC 12's -fsanitize=vptr miscompiles
  // (a crash in lcm-cpp-impl.hpp's cb_func; tests/test_lcm_publisher.cpp has the story).
  static void on_dac(const lcm::ReceiveBuffer*, const std::string&, const dac_t* m, Handlers* h) {
    DacMessage d;
    d.frame = m->frame;
    d.sample_ns = m->sample_ns;
    d.compute_ns = m->compute_ns;
    d.slips = m->slips;
    d.values = m->values;
    d.updated = m->updated;
    d.function = m->function_value;
    h->dacs.push_back(std::move(d));
  }
  static void on_hil(const lcm::ReceiveBuffer*, const std::string&, const hil_run_t* m, Handlers* h) {
    if (m->role != "plant") h->peers.push_back(peer_of(*m));
  }
};

LcmPlantLink::LcmPlantLink(const std::string& url, const std::string& prefix, const LoopSpec& spec)
    : lcm_((check_hil_prefix(prefix), open_hil_lcm(url))),
      h_(std::make_unique<Handlers>()),
      ch_(HilChannels::of(prefix)),
      spec_(spec),
      digest_(loop_digest_hex(spec)) {
  lcm_->subscribeFunction(ch_.dac, &Handlers::on_dac, h_.get());
  lcm_->subscribeFunction(ch_.hil, &Handlers::on_hil, h_.get());
}

LcmPlantLink::~LcmPlantLink() = default;

void LcmPlantLink::say(const std::string& status, const std::string& message, std::int64_t done,
                       bool completed) {
  hil_run_t m;
  m.wall_time_ns = realtime_ns();
  m.role = "plant";
  m.status = status;
  m.digest = digest_;
  m.loop = spec_.name;
  m.frame_s = spec_.frame();
  m.frames_total = spec_.frames();
  m.frames_done = done;
  m.completed = completed;
  m.message = message;
  lcm_->publish(ch_.hil, &m);
}

bool LcmPlantLink::connect(double timeout_s, const std::atomic<bool>* stop) {
  const std::int64_t give_up = deadline_after(mono_ns(), timeout_ns(timeout_s));  // saturated: never
  std::int64_t next_hello = 0;
  for (;;) {
    if (stop && stop->load(std::memory_order_relaxed)) return false;
    const std::int64_t now = mono_ns();
    if (now >= give_up) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.3g", timeout_s);
      throw RunError(std::string("no digital computer answered on ") + ch_.hil + " within " + buf +
                     " s (--connect-timeout): start `hybridsim digital` with the same loop and --lcm");
    }
    if (now >= next_hello) {
      say("hello");
      next_hello = now + 100000000;
    }
    handle_until(*lcm_, std::min({next_hello, give_up, now + kStopPollNs}));
    while (!h_->peers.empty()) {
      const HilPeer p = h_->peers.front();
      h_->peers.pop_front();
      if (p.digest != digest_) {
        say("refuse", digest_mismatch(digest_, spec_.name, p));
        throw InputError(digest_mismatch(digest_, spec_.name, p));
      }
      if (p.status == "hello") {
        h_->dacs.clear();  // anything from an earlier run
        say("start");
        return true;
      }
    }
  }
}

void LcmPlantLink::send_end(std::int64_t frames_done, bool completed, const std::string& message) {
  // Said three times: on udpm a single datagram may be lost, and the digital side would
  // then wait for its silence timeout.
  for (int i = 0; i < 3; ++i) say("end", message, frames_done, completed);
}

void LcmPlantLink::send(const AdcMessage& a) {
  adc_t m;
  m.sequence = a.sequence;
  m.frame = a.frame;
  m.t = a.t;
  m.sample_ns = a.sample_ns;
  m.nchannels = static_cast<std::int16_t>(a.channels);
  m.raw.assign(a.raw, a.raw + a.channels);
  m.words.assign(a.words, a.words + a.channels);
  lcm_->publish(ch_.adc, &m);
}

bool LcmPlantLink::receive(std::int64_t until_ns, DacMessage& out) {
  for (;;) {
    if (!h_->dacs.empty()) {
      out = std::move(h_->dacs.front());
      h_->dacs.pop_front();
      return true;
    }
    if (!handle_until(*lcm_, until_ns) && mono_ns() >= until_ns) return false;
  }
}

}  // namespace hybridsim
