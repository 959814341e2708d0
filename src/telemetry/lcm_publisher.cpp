// The publisher: the lock-free queue from the loop's thread (on_frame) to the publisher
// thread, which drains it into frame messages and sends the run messages.
#include "hybridsim/telemetry/lcm_publisher.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/telemetry/pending_file.hpp"
#include "hybridsim/frame_batch_t.hpp"
#include "hybridsim/frame_t.hpp"

namespace hybridsim {

std::int64_t wall_time_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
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
  if (settings_.channel_prefix.size() > 50)
    throw InputError("--lcm-channel: the channel prefix is longer than 50 characters");
  batch_ = settings_.batch > 0
               ? settings_.batch
               : lcm_auto_batch(
                     settings_.clock == Clock::Realtime ? 1.0 / (frame_s_ * settings_.publish_every) : 0.0);
  if (!lcm_) {
    check_lcm_url(settings_.url);
    std::string open_url = url_;
    log_path_ = lcm_log_path(settings_.url);
    struct stat st {};
    if (!log_path_.empty() && ::stat(log_path_.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
      throw InputError("--lcm-url: " + log_path_ + ": is a directory, not a log file to write");
    if (!log_path_.empty()) {
      // The log appears under its name only whole, and PATH.partial is a file of our own,
      // never a stale name written through (pending_file.hpp). LCM takes only a path: it
      // opens the file created here again through /proc/self/fd, so no name in between.
      log_file_ = std::make_unique<PendingFile>(log_path_ == "-" ? "./-" : log_path_, "--lcm-url");
      log_partial_ = log_file_->writing_path();
      const std::string via_fd = "/proc/self/fd/" + std::to_string(log_file_->fd());
      const std::string opened = ::access(via_fd.c_str(), W_OK) == 0 ? via_fd : log_partial_;
      open_url = "file://" + opened + url_.substr(url_.find('?'));
    }
    lcm_ = std::make_shared<lcm::LCM>(open_url);
    if (!lcm_->good())
      throw InputError("--lcm-url: '" + url_ +
                       "': LCM could not open it (see LCM's message above; --no-lcm runs without LCM)");
  }
  queue_.reset(std::max<std::size_t>(settings_.queue_frames, static_cast<std::size_t>(2 * batch_)),
               layout_.width());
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
  std::size_t h = queue_.reserve();
  if (h == FrameQueue::kFull) {
    if (!settings_.block_when_full) {
      dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
      frames_done_.store(r.frame + 1, std::memory_order_relaxed);
      return;
    }
    while ((h = queue_.reserve()) == FrameQueue::kFull)
      std::this_thread::sleep_for(std::chrono::microseconds(20));
  }
  QueuedFrame& s = queue_.slot(h);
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
  layout_.pack(r, queue_.values(h));
  queue_.push(h);
  frames_done_.store(r.frame + 1, std::memory_order_relaxed);
}

std::size_t LcmPublisher::drain(std::size_t max_frames, bool partial) {
  std::size_t total = 0;
  static thread_local frame_t one;
  static thread_local frame_batch_t many;
  while (total < max_frames) {
    const std::size_t avail = queue_.waiting();
    high_water_ = std::max(high_water_, avail);
    if (avail == 0) break;
    const std::size_t b = static_cast<std::size_t>(batch_);
    if (b > 1 && avail < b && !partial) break;
    const std::size_t k = std::min(avail, b);
    int rc = 0;
    if (b == 1) {
      encode(one);
      rc = lcm_->publish(channels_.frame, &one);
    } else {
      encode(many, k);
      ++batch_seq_;
      rc = lcm_->publish(channels_.frames, &many);
    }
    for (std::size_t m = 0; m < k; ++m) {
      const QueuedFrame& s = queue_.frame(m);
      overruns_ += s.timing.overrun ? 1 : 0;
      if (!s.realtime || !s.timing.computed) continue;
      if (std::isfinite(s.timing.wake_latency_us)) wake_hist_->add(s.timing.wake_latency_us);
      if (std::isfinite(s.timing.compute_us)) compute_hist_->add(s.timing.compute_us);
    }
    queue_.pop(k);
    if (rc < 0) {
      ++errors_;
    } else {
      if (!log_path_.empty())
        count_logged(b == 1 ? channels_.frame : channels_.frames,
                     static_cast<unsigned>(b == 1 ? one.getEncodedSize() : many.getEncodedSize()));
      ++messages_;
      published_ += static_cast<std::int64_t>(k);
    }
    total += k;
  }
  return total;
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
  const auto idle =
      std::chrono::nanoseconds(static_cast<long>(lcm_publisher_period_s(settings_, frame_s_, batch_) * 1e9));
  for (;;) {
    const bool stopping = stop_.load(std::memory_order_acquire);
    const std::size_t n = drain(static_cast<std::size_t>(batch_) * 64, stopping);
    if (clock::now() - last_run >= std::chrono::seconds(1)) {
      publish_run("running", nullptr, nullptr);
      last_run = clock::now();
    }
    if (stopping && queue_.waiting() == 0) break;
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
  close_log();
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
  s.log_bytes_sent = log_bytes_;
  s.log_bytes_in_file = log_in_file_;
  return s;
}

void LcmPublisher::count_logged(const std::string& channel, unsigned encoded_size) {
  // An LCM log event: sync word, event number, timestamp, two lengths, channel, data.
  log_bytes_ += 28 + static_cast<std::int64_t>(channel.size()) + encoded_size;
}

void LcmPublisher::close_log() {
  if (log_path_.empty()) return;
  lcm_.reset();  // closes (and flushes) LCM's handle of the file
  if (!log_file_) return;
  struct stat st {};
  log_in_file_ = log_file_->fd() >= 0 && ::fstat(log_file_->fd(), &st) == 0 && S_ISREG(st.st_mode)
                     ? static_cast<std::int64_t>(st.st_size)
                     : (log_file_->writing_path() == log_file_->path() ? log_bytes_ : 0);  // a device
  if (log_in_file_ < log_bytes_ || errors_ > 0) {
    log_error_ = "--lcm-url: " + log_path_ + ": " + std::to_string(log_in_file_) + " of " +
                 std::to_string(log_bytes_) + " bytes reached the file, " + std::to_string(errors_) +
                 " messages failed; what was written is in " + log_partial_;
    log_file_->keep_partial();
  } else if (!log_file_->commit()) {
    log_error_ = "--lcm-url: " + log_path_ + ": " + log_file_->error();
  }
  log_file_.reset();
}

}  // namespace hybridsim
