#include "progress_sink.hpp"

#include <unistd.h>

#include <cstdlib>

namespace hybridsim::cli {

namespace {

// A terminal's line is cheap to rewrite; a log wants few lines.
constexpr std::chrono::milliseconds kTerminalFirst{1000}, kTerminalEvery{500};
constexpr std::chrono::milliseconds kPipeFirst{5000}, kPipeEvery{5000};
// The virtual path reads the clock once in this many frames: the exact path runs a frame
// in ~15 ns, a clock read costs about as much.
constexpr std::int64_t kCheckEvery = 1 << 12;

// HYBRIDSIM_PROGRESS_FIRST_MS / _EVERY_MS override the delays: a test cannot rely on a run
// lasting longer than them on a machine it does not know.
std::chrono::milliseconds from_env(const char* name, std::chrono::milliseconds fallback) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return fallback;
  char* end = nullptr;
  const long ms = std::strtol(v, &end, 10);
  return (*end == '\0' && ms >= 0) ? std::chrono::milliseconds(ms) : fallback;
}

std::string duration_text(double s) {
  char buf[48];
  if (s < 10)
    std::snprintf(buf, sizeof buf, "%.1f s", s);
  else if (s < 100)
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 6000)
    std::snprintf(buf, sizeof buf, "%.0f min", s / 60);
  else
    std::snprintf(buf, sizeof buf, "%.1f h", s / 3600);
  return buf;
}

}  // namespace

ProgressSink::ProgressSink(std::int64_t frames, double frame_s, Clock clock, std::FILE* out)
    : frames_(frames),
      frame_s_(frame_s),
      clock_(clock),
      out_(out),
      terminal_(isatty(fileno(out)) == 1),
      start_(SteadyClock::now()),
      every_(from_env("HYBRIDSIM_PROGRESS_EVERY_MS", terminal_ ? kTerminalEvery : kPipeEvery)) {
  next_ = start_ + from_env("HYBRIDSIM_PROGRESS_FIRST_MS", terminal_ ? kTerminalFirst : kPipeFirst);
  if (clock_ == Clock::Realtime) thread_ = std::thread([this] { printer(); });
}

ProgressSink::~ProgressSink() { finish(); }

void ProgressSink::on_frame(const FrameRecord& r) {
  if (clock_ == Clock::Realtime) {
    if (r.timing != nullptr) {
      if (r.timing->overrun) overruns_.fetch_add(1, std::memory_order_relaxed);
      if (!r.timing->computed) slips_.fetch_add(1, std::memory_order_relaxed);
    }
    done_.store(r.frame + 1, std::memory_order_relaxed);
    return;
  }
  if ((r.frame & (kCheckEvery - 1)) != 0) return;
  if (SteadyClock::now() < next_) return;
  show(r.frame + 1);
}

std::string ProgressSink::text(std::int64_t done, double elapsed_s) const {
  char buf[256];
  int n = 0;
  const char* what = clock_ == Clock::Realtime ? "real time" : "virtual run";
  if (frames_ > 0) {
    const double f = static_cast<double>(done), total = static_cast<double>(frames_);
    // Real time runs at one frame per T; a virtual run at the rate it has had so far.
    const double left = clock_ == Clock::Realtime ? (total - f) * frame_s_
                        : f > 0                   ? elapsed_s * (total - f) / f
                                                  : 0.0;
    // A virtual run's rate is not known from its first few frames (start-up, caches).
    const bool known = clock_ == Clock::Realtime || elapsed_s >= 0.2;
    const std::string eta = known ? duration_text(left) + " left" : "estimating the time left";
    n = std::snprintf(buf, sizeof buf, "  %s: frame %lld of %lld (%.1f%%), %s", what,
                      static_cast<long long>(done), static_cast<long long>(frames_), 100.0 * f / total,
                      eta.c_str());
  } else {
    n = std::snprintf(buf, sizeof buf, "  %s: frame %lld, t = %.3f s, until stopped", what,
                      static_cast<long long>(done), static_cast<double>(done) * frame_s_);
  }
  std::string s(buf, static_cast<std::size_t>(n > 0 ? n : 0));
  if (clock_ == Clock::Realtime)
    s += ", " + std::to_string(overruns_.load(std::memory_order_relaxed)) + " overruns, " +
         std::to_string(slips_.load(std::memory_order_relaxed)) + " slips";
  return s;
}

void ProgressSink::show(std::int64_t done) {
  const auto now = SteadyClock::now();
  next_ = now + every_;
  const std::string line = text(done, std::chrono::duration<double>(now - start_).count());
  if (terminal_)
    std::fprintf(out_, "\r%s   ", line.c_str());
  else
    std::fprintf(out_, "%s\n", line.c_str());
  std::fflush(out_);
  shown_ = true;
}

void ProgressSink::printer() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    wake_.wait_for(lock, std::chrono::milliseconds(100));
    if (stop_) break;
    if (SteadyClock::now() >= next_) show(done_.load(std::memory_order_relaxed));
  }
}

void ProgressSink::finish() {
  if (thread_.joinable()) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_one();
    thread_.join();
  }
  if (shown_ && terminal_) std::fprintf(out_, "\r%90s\r", "");
  shown_ = false;
}

}  // namespace hybridsim::cli
