#include "hybridsim/telemetry/lcm_publisher.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cerrno>
#include <cstdlib>
#include <ctime>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/frame_batch_t.hpp"
#include "hybridsim/frame_t.hpp"
#include "hybridsim/telemetry/lcm_log.hpp"
#include "hybridsim/run_t.hpp"

namespace hybridsim {

namespace {

constexpr const char* kLcmBuiltinDefault = "udpm://239.255.76.67:7667?ttl=0";
const double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

RunOutcome RunOutcome::of(const RunStats& stats, const Measurement& m, const TheoryResult& t) {
  // The same figures, and the same NaN where the summary JSON has null (measured_json,
  // theory_exact_json).
  auto finite = [](double v) { return std::isfinite(v) ? v : kNaN; };
  RunOutcome o;
  o.completed = stats.completed;
  o.frames = stats.frames;
  o.measured_ok = m.ok;
  if (m.ok) o.zeta_hat = finite(m.figures.zeta_hat);
  if (m.ok && m.oscillatory) o.freq_ratio = finite(m.figures.freq_ratio);
  if (t.principal >= 0) o.theory_zeta_hat = finite(t.figures.zeta_hat);
  if (t.principal >= 0 && t.oscillatory) o.theory_freq_ratio = finite(t.figures.freq_ratio);
  return o;
}

std::int64_t wall_time_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

std::string effective_lcm_url(const std::string& given) {
  std::string url = given;
  if (url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    url = env && *env ? env : kLcmBuiltinDefault;
  }
  // LCM opens file:// logs for reading unless told otherwise; a run writes.
  if (url.rfind("file://", 0) == 0 && url.find("mode=") == std::string::npos)
    url += url.find('?') == std::string::npos ? "?mode=w" : "&mode=w";
  return url;
}

void check_lcm_url(const std::string& given) {
  const bool from_env = given.empty();
  const std::string url = effective_lcm_url(given);
  const std::string who = from_env && std::getenv("LCM_DEFAULT_URL") ? "LCM_DEFAULT_URL" : "--lcm-url";
  auto bad = [&](const std::string& why) {
    return InputError(who + ": '" + url + "': " + why +
                      " (expected udpm://GROUP:PORT?ttl=N, file://PATH, memq:// or tcpq://HOST:PORT; --no-lcm runs without LCM)");
  };
  const auto sep = url.find("://");
  if (sep == std::string::npos || sep == 0) throw bad("not an LCM URL");
  const std::string provider = url.substr(0, sep);
  std::string rest = url.substr(sep + 3), network = rest, args;
  if (const auto q = rest.find('?'); q != std::string::npos) network = rest.substr(0, q), args = rest.substr(q + 1);
  if (provider == "udpm" || provider == "mpudpm") {
    if (network.empty()) return;  // LCM's default group and port
    const auto colon = network.rfind(':');
    const std::string host = network.substr(0, colon);
    unsigned b[4];
    char tail = 0;
    if (std::sscanf(host.c_str(), "%u.%u.%u.%u%c", &b[0], &b[1], &b[2], &b[3], &tail) != 4 || b[0] > 255 || b[1] > 255 ||
        b[2] > 255 || b[3] > 255)
      throw bad("'" + host + "' is not an IPv4 multicast address");
    if (b[0] < 224 || b[0] > 239) throw bad("'" + host + "' is not a multicast address (224.0.0.0 to 239.255.255.255)");
    if (colon != std::string::npos) {
      const std::string port = network.substr(colon + 1);
      char* end = nullptr;
      const long p = std::strtol(port.c_str(), &end, 10);
      if (port.empty() || *end || p < 1 || p > 65535) throw bad("port '" + port + "' is not 1 to 65535");
    }
    for (std::size_t i = 0; i < args.size();) {
      auto amp = args.find('&', i);
      if (amp == std::string::npos) amp = args.size();
      const std::string kv = args.substr(i, amp - i);
      i = amp + 1;
      const auto eq = kv.find('=');
      const std::string k = kv.substr(0, eq);
      if (k != "ttl" && k != "recv_buf_size" && k != "transmit_only") throw bad("unknown udpm option '" + k + "'");
      if (eq == std::string::npos) throw bad("option '" + k + "' needs a value");
      const std::string v = kv.substr(eq + 1);
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end || n < 0 || (k == "ttl" && n > 255)) throw bad("bad value '" + v + "' for " + k);
    }
  } else if (provider == "file") {
    if (network.empty()) throw bad("file:// needs a path");
    if (!args.empty() && args.find("mode=r") != std::string::npos && args.find("mode=r") + 6 == args.size())
      throw bad("a run cannot publish to a file opened for reading (mode=r)");
  } else if (provider == "memq" || provider == "tcpq") {
    // LCM checks these itself.
  } else {
    throw bad("unknown LCM provider '" + provider + "'");
  }
}

int lcm_auto_batch(double frames_per_s) {
  if (!(frames_per_s > 0) || !std::isfinite(frames_per_s)) return 100;
  if (frames_per_s <= 1000) return 1;
  return static_cast<int>(std::min(1000.0, std::ceil(frames_per_s / 1000.0)));
}

LcmPublisher::LcmPublisher(const LcmSettings& settings, const Emulator& em, const nlohmann::json& config,
                           std::shared_ptr<lcm::LCM> lcm)
    : settings_(settings),
      url_(lcm ? settings.url : effective_lcm_url(settings.url)),
      channels_(settings.channel_prefix),
      lcm_(std::move(lcm)),
      config_(config),
      config_text_(config.dump()),
      frame_s_(em.spec().frame()),
      a_(std::isnan(settings.ref_a) ? em.spec().a : settings.ref_a),
      zeta_(std::isnan(settings.ref_zeta) ? em.spec().zeta : settings.ref_zeta),
      frames_total_(em.spec().frames()),
      loop_name_(em.spec().name),
      layout_(FrameLayout::of(em)) {
  if (settings_.publish_every < 1) throw InputError("--publish-every: must be at least 1");
  if (settings_.batch < 0) throw InputError("--lcm-batch: must be 0 (automatic) or more");
  if (settings_.channel_prefix.empty()) throw InputError("--lcm-channel: the channel prefix cannot be empty");
  if (settings_.channel_prefix.size() > 50) throw InputError("--lcm-channel: the channel prefix is longer than 50 characters");
  width_ = layout_.width();
  batch_ = settings_.batch > 0 ? settings_.batch
                               : lcm_auto_batch(settings_.clock == Clock::Realtime ? 1.0 / (frame_s_ * settings_.publish_every) : 0.0);
  if (!lcm_) {
    check_lcm_url(settings_.url);
    lcm_ = std::make_shared<lcm::LCM>(url_);
    if (!lcm_->good())
      throw InputError("--lcm-url: '" + url_ + "': LCM could not open it (see LCM's message above; --no-lcm runs without LCM)");
  }
  capacity_ = std::max<std::size_t>(settings_.queue_frames, static_cast<std::size_t>(2 * batch_));
  slots_.resize(capacity_);
  values_.resize(capacity_ * width_);
  wake_hist_ = std::make_unique<LatencyHistogram>();
  compute_hist_ = std::make_unique<LatencyHistogram>();
  thread_ = std::thread([this] { thread_main(); });
}

LcmPublisher::~LcmPublisher() {
  try {
    finish(nlohmann::json());
  } catch (...) {
  }
}

void LcmPublisher::on_frame(const FrameRecord& r) {
  if (settings_.publish_every > 1 && r.frame % settings_.publish_every != 0) {
    frames_done_.store(r.frame + 1, std::memory_order_relaxed);
    return;
  }
  const std::int64_t seq = next_seq_++;
  offered_.store(offered_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  const std::size_t h = head_.load(std::memory_order_relaxed);
  if (h - tail_.load(std::memory_order_acquire) >= capacity_) {
    if (!settings_.block_when_full) {
      dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
      frames_done_.store(r.frame + 1, std::memory_order_relaxed);
      return;
    }
    while (h - tail_.load(std::memory_order_acquire) >= capacity_) std::this_thread::sleep_for(std::chrono::microseconds(20));
  }
  const std::size_t i = h % capacity_;
  Slot& s = slots_[i];
  s.seq = seq;
  s.frame = r.frame;
  s.t = r.t;
  s.realtime = r.timing != nullptr;
  if (r.timing) {
    s.timing = *r.timing;
  } else {
    // Virtual runs publish zero latencies (docs/messages.md), not "not measured".
    s.timing = FrameTiming{};
    s.timing.wake_latency_us = s.timing.compute_us = 0;
  }
  if (s.timing.wall_time_ns == 0) s.timing.wall_time_ns = wall_time_now_ns();
  layout_.pack(r, values_.data() + i * width_);
  head_.store(h + 1, std::memory_order_release);
  frames_done_.store(r.frame + 1, std::memory_order_relaxed);
}

std::size_t LcmPublisher::drain(std::size_t max_frames, bool partial) {
  std::size_t total = 0;
  static thread_local frame_t one;
  static thread_local frame_batch_t many;
  while (total < max_frames) {
    const std::size_t t = tail_.load(std::memory_order_relaxed);
    const std::size_t avail = head_.load(std::memory_order_acquire) - t;
    high_water_ = std::max(high_water_, avail);
    if (avail == 0) break;
    const std::size_t b = static_cast<std::size_t>(batch_);
    if (b > 1 && avail < b && !partial) break;
    const std::size_t k = std::min(avail, b);
    int rc = 0;
    if (b == 1) {
      const std::size_t i = t % capacity_;
      const Slot& s = slots_[i];
      one.seq = s.seq;
      one.frame = s.frame;
      one.t = s.t;
      one.wall_time_ns = s.timing.wall_time_ns;
      one.wake_latency_us = s.timing.wake_latency_us;
      one.compute_us = s.timing.compute_us;
      one.overrun = s.timing.overrun;
      one.computed = s.timing.computed;
      one.nstates = static_cast<int16_t>(layout_.nstates);
      one.nchannels = static_cast<int16_t>(layout_.nchannels);
      one.nfunctions = static_cast<int16_t>(layout_.nfunctions);
      layout_.unpack(values_.data() + i * width_,
                     {&one.state, &one.raw, &one.adc, &one.updated, &one.function_value, &one.dac});
      rc = lcm_->publish(channels_.frame, &one);
    } else {
      many.batch_seq = batch_seq_;
      many.count = static_cast<int32_t>(k);
      many.nstates = static_cast<int16_t>(layout_.nstates);
      many.nchannels = static_cast<int16_t>(layout_.nchannels);
      many.nfunctions = static_cast<int16_t>(layout_.nfunctions);
      for (auto* a : {&many.seq, &many.frame, &many.wall_time_ns}) a->resize(k);
      for (auto* a : {&many.t, &many.wake_latency_us, &many.compute_us}) a->resize(k);
      many.overrun.resize(k);
      many.computed.resize(k);
      for (auto* a : {&many.state, &many.raw, &many.adc, &many.updated, &many.function_value, &many.dac}) a->resize(k);
      for (std::size_t m = 0; m < k; ++m) {
        const std::size_t i = (t + m) % capacity_;
        const Slot& s = slots_[i];
        many.seq[m] = s.seq;
        many.frame[m] = s.frame;
        many.t[m] = s.t;
        many.wall_time_ns[m] = s.timing.wall_time_ns;
        many.wake_latency_us[m] = s.timing.wake_latency_us;
        many.compute_us[m] = s.timing.compute_us;
        many.overrun[m] = s.timing.overrun;
        many.computed[m] = s.timing.computed;
        layout_.unpack(values_.data() + i * width_, {&many.state[m], &many.raw[m], &many.adc[m], &many.updated[m],
                                                    &many.function_value[m], &many.dac[m]});
      }
      ++batch_seq_;
      rc = lcm_->publish(channels_.frames, &many);
    }
    for (std::size_t m = 0; m < k; ++m) {
      const Slot& s = slots_[(t + m) % capacity_];
      overruns_ += s.timing.overrun ? 1 : 0;
      if (!s.realtime || !s.timing.computed) continue;
      if (std::isfinite(s.timing.wake_latency_us)) wake_hist_->add(s.timing.wake_latency_us);
      if (std::isfinite(s.timing.compute_us)) compute_hist_->add(s.timing.compute_us);
    }
    tail_.store(t + k, std::memory_order_release);
    if (rc < 0) {
      ++errors_;
    } else {
      ++messages_;
      published_ += static_cast<std::int64_t>(k);
    }
    total += k;
  }
  return total;
}

void LcmPublisher::publish_run(const char* status, const nlohmann::json* summary, const RunOutcome* outcome) {
  run_t m;
  m.seq = run_messages_;
  m.wall_time_ns = wall_time_now_ns();
  m.status = status;
  m.loop = loop_name_;
  m.clock = clock_name(settings_.clock);
  m.frame_s = frame_s_;
  m.a = a_;
  m.zeta = zeta_;
  m.frames_total = frames_total_;
  m.frames_done = frames_done_.load(std::memory_order_relaxed);
  m.completed = false;
  m.publish_every = settings_.publish_every;
  m.batch = batch_;
  m.frames_published = published_;
  m.frames_dropped = dropped_.load(std::memory_order_relaxed);
  m.messages = messages_;
  m.publish_errors = errors_;
  m.measured_ok = false;
  m.zeta_hat = m.freq_ratio = m.theory_zeta_hat = m.theory_freq_ratio = kNaN;
  auto fig = [](const LatencyHistogram& h, double q) { return h.count() ? (q >= 1 ? h.max() : h.percentile(q)) : kNaN; };
  m.wake_latency_p50_us = fig(*wake_hist_, 0.5);
  m.wake_latency_p99_us = fig(*wake_hist_, 0.99);
  m.wake_latency_max_us = fig(*wake_hist_, 1);
  m.compute_p50_us = fig(*compute_hist_, 0.5);
  m.compute_p99_us = fig(*compute_hist_, 0.99);
  m.compute_max_us = fig(*compute_hist_, 1);
  m.overruns = overruns_;
  m.config_json = config_text_;
  if (outcome) {
    m.completed = outcome->completed;
    m.frames_done = outcome->frames;
    m.measured_ok = outcome->measured_ok;
    m.zeta_hat = outcome->zeta_hat;
    m.freq_ratio = outcome->freq_ratio;
    m.theory_zeta_hat = outcome->theory_zeta_hat;
    m.theory_freq_ratio = outcome->theory_freq_ratio;
  }
  if (summary && summary->is_object()) {
    nlohmann::json s = *summary;
    s["lcm"] = lcm_json_now();
    m.summary_json = s.dump();
  }
  if (lcm_->publish(channels_.run, &m) < 0) ++errors_;
  ++run_messages_;
}

nlohmann::json LcmPublisher::lcm_json_now() const {
  return {{"enabled", true},
          {"url", url_},
          {"channels", {{"frame", batch_ == 1 ? channels_.frame : channels_.frames}, {"run", channels_.run}}},
          {"publish_every", settings_.publish_every},
          {"batch", batch_},
          {"queue_frames", capacity_},
          {"blocking", settings_.block_when_full},
          {"publisher_period_s", lcm_publisher_period_s(settings_, frame_s_, batch_)},
          {"publisher_nice", settings_.clock == Clock::Realtime ? settings_.publisher_nice : 0},
          {"frames_offered", offered_.load(std::memory_order_relaxed)},
          {"frames_published", published_},
          {"frames_dropped", dropped_.load(std::memory_order_relaxed)},
          {"messages", messages_},
          {"run_messages", run_messages_},
          {"publish_errors", errors_},
          {"queue_high_water", high_water_}};
}

double lcm_publisher_period_s(const LcmSettings& s, double frame_s, int batch) {
  if (s.publisher_period_s > 0) return s.publisher_period_s;
  if (s.clock != Clock::Realtime) return 100e-6;
  // About 5 messages' worth of frames per wake-up, 0.5 to 5 ms: few wake-ups of a thread that
  // competes with the loop's on a small machine, and bursts of a few messages only (a stock
  // lcm-logger's subscription queue holds 30).
  return std::clamp(5.0 * frame_s * s.publish_every * batch, 0.5e-3, 5e-3);
}

void LcmPublisher::thread_main() {
  using clock = std::chrono::steady_clock;
  if (settings_.publisher_nice != 0 && settings_.clock == Clock::Realtime) {
    // Linux: a thread id names one thread of the process; failure (a lower nice without
    // CAP_SYS_NICE) leaves the thread as it was.
    const auto tid = static_cast<id_t>(syscall(SYS_gettid));
    errno = 0;
    const int now = getpriority(PRIO_PROCESS, tid);
    if (errno == 0) (void)setpriority(PRIO_PROCESS, tid, std::clamp(now + settings_.publisher_nice, -20, 19));
  }
  publish_run("start", nullptr, nullptr);
  auto last_run = clock::now();
  const auto idle = std::chrono::nanoseconds(static_cast<long>(lcm_publisher_period_s(settings_, frame_s_, batch_) * 1e9));
  for (;;) {
    const bool stopping = stop_.load(std::memory_order_acquire);
    const std::size_t n = drain(static_cast<std::size_t>(batch_) * 64, stopping);
    if (clock::now() - last_run >= std::chrono::seconds(1)) {
      publish_run("running", nullptr, nullptr);
      last_run = clock::now();
    }
    if (stopping && head_.load(std::memory_order_acquire) == tail_.load(std::memory_order_relaxed)) break;
    if (n == 0) std::this_thread::sleep_for(idle);
  }
  publish_run("end", have_summary_ ? &final_summary_ : nullptr, final_outcome_ ? &*final_outcome_ : nullptr);
}

nlohmann::json LcmPublisher::finish(const nlohmann::json& summary, const std::optional<RunOutcome>& outcome) {
  if (finished_) return lcm_json_;
  finished_ = true;
  final_summary_ = summary;
  final_outcome_ = outcome;
  have_summary_ = summary.is_object();
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  lcm_json_ = lcm_json_now();
  return lcm_json_;
}

nlohmann::json LcmPublisher::lcm_json() const { return finished_ ? lcm_json_ : lcm_json_now(); }

LcmStats LcmPublisher::stats() const {
  LcmStats s;
  s.frames_offered = offered_.load(std::memory_order_relaxed);
  s.frames_dropped = dropped_.load(std::memory_order_relaxed);
  s.frames_published = published_;
  s.messages = messages_;
  s.run_messages = run_messages_;
  s.publish_errors = errors_;
  s.queue_high_water = high_water_;
  return s;
}

}  // namespace hybridsim
