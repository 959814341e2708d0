#pragma once
// Progress of a long virtual run, for a person watching a terminal. Real-time runs have
// their own status line (realtime_runner); a pipe or a file gets nothing, so logs and
// `--json -` output stay clean.
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "hybridsim/emulator/emulator.hpp"

namespace hybridsim::cli {

/// Rewrites one `\r` line on a terminal about twice a second: frames done, percent, time left.
class ProgressSink final : public FrameSink {
 public:
  /// Only a terminal gets a `\r` line.
  static bool wanted(std::FILE* out) { return isatty(fileno(out)) == 1; }

  ProgressSink(std::int64_t frames, std::FILE* out)
      : frames_(frames), out_(out), start_(Clock::now()), next_(start_ + first_delay()) {}

  void on_frame(const FrameRecord& r) override {
    // The clock is read once every kCheckEvery frames: the exact path runs a frame in ~15 ns.
    if ((r.frame & (kCheckEvery - 1)) != 0) return;
    const auto now = Clock::now();
    if (now < next_) return;
    next_ = now + kEvery;
    shown_ = true;
    const double done = static_cast<double>(r.frame + 1);
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double left = frames_ > 0 ? elapsed * (static_cast<double>(frames_) - done) / done : 0.0;
    std::fprintf(out_, "\r  virtual run: frame %lld of %lld (%.1f%%), %.0f s left   ",
                 static_cast<long long>(r.frame + 1), static_cast<long long>(frames_),
                 frames_ > 0 ? 100.0 * done / static_cast<double>(frames_) : 0.0, left);
    std::fflush(out_);
  }

  /// Clears the line, so that the summary starts on a clean one.
  void finish() {
    if (shown_) std::fprintf(out_, "\r%70s\r", "");
    shown_ = false;
  }

 private:
  using Clock = std::chrono::steady_clock;
  // HYBRIDSIM_PROGRESS_FIRST_MS overrides the 1 s before the first line: a test cannot
  // rely on a run lasting longer than that on a machine it does not know.
  static std::chrono::milliseconds first_delay() {
    const char* v = std::getenv("HYBRIDSIM_PROGRESS_FIRST_MS");
    if (v == nullptr || *v == '\0') return kFirst;
    char* end = nullptr;
    const long ms = std::strtol(v, &end, 10);
    return (*end == '\0' && ms >= 0) ? std::chrono::milliseconds(ms) : kFirst;
  }
  static constexpr std::int64_t kCheckEvery = 1 << 16;
  static constexpr std::chrono::milliseconds kFirst{1000}, kEvery{500};
  std::int64_t frames_;
  std::FILE* out_;
  Clock::time_point start_, next_;
  bool shown_ = false;
};

}  // namespace hybridsim::cli
