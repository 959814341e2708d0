#pragma once
// LCM telemetry of a run (docs/messages.md): every N-th frame goes through a bounded,
// lock-free single-producer queue to a publisher thread that encodes and publishes it
// (one hybridsim.frame_t per message, or hybridsim.frame_batch_t batches at high rates),
// and a hybridsim.run_t is published at the start, about once a second and at the end.
// The digital thread never blocks on LCM unless asked to (virtual runs, where a
// complete log matters more than pacing): a full queue drops the frame and counts it.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "hybridsim/analysis/measurement.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/emulator/frame_timing.hpp"
#include "hybridsim/telemetry/frame_layout.hpp"
#include "hybridsim/telemetry/frame_queue.hpp"
#include "hybridsim/telemetry/lcm_url.hpp"
#include "hybridsim/realtime/timing_stats.hpp"

namespace lcm {
class LCM;
}

namespace hybridsim {

class PendingFile;

class frame_t;  // the generated LCM types (lcm/*.lcm)
class frame_batch_t;

/// CLOCK_REALTIME now, ns since the epoch.
std::int64_t wall_time_now_ns();

/// How a run publishes.
struct LcmSettings {
  std::string url;  ///< "": LCM's default (LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0)
  std::string channel_prefix = "HYBRIDSIM";  ///< channels PREFIX_FRAME, PREFIX_FRAMES, PREFIX_RUN
  int publish_every = 1;                     ///< publish every N-th frame (frame % N == 0)
  int batch = 0;                             ///< frames per message; 0: automatic (lcm_auto_batch)
  std::size_t queue_frames = 16384;          ///< capacity of the queue to the publisher thread
  bool block_when_full = false;              ///< wait for room instead of dropping (virtual runs)
  /// How often the publisher thread wakes to drain the queue, s; 0: automatic (real time:
  /// about 5 messages' worth of frames, 0.5 to 5 ms; virtual: 100 us).
  double publisher_period_s = 0;
  /// Real-time runs: added to the nice value of the publisher thread alone (setpriority on
  /// its thread id), so that on a busy machine the telemetry yields the CPU to the loop's
  /// threads (which keep theirs, or run SCHED_FIFO with --rt-priority); 0: the same as the
  /// loop's. Virtual runs wait for the publisher, so it keeps their priority.
  int publisher_nice = 10;
  Clock clock = Clock::Virtual;  ///< reported in run_t
  /// The ideal a and zeta the measurement is expressed against (TheoryResult::a, ::zeta),
  /// carried in run_t so that `hybridsim analyze` measures the same way; NaN: spec.a, spec.zeta.
  double ref_a = std::numeric_limits<double>::quiet_NaN();
  double ref_zeta = std::numeric_limits<double>::quiet_NaN();
};

/// Frames per message for a published rate of `frames_per_s`: 1 up to 1000 messages/s
/// (which a stock lcm-logger records completely), else enough to stay at or below
/// ~1000 messages/s. Virtual runs (frames_per_s <= 0: as fast as possible) use 100.
int lcm_auto_batch(double frames_per_s);

/// How often a publisher with these settings wakes to drain its queue, s
/// (LcmSettings::publisher_period_s, or its automatic value for this frame and batch).
double lcm_publisher_period_s(const LcmSettings& settings, double frame_s, int batch);

/// Channel names for a prefix.
struct LcmChannels {
  std::string frame, frames, run;
  explicit LcmChannels(const std::string& prefix)
      : frame(prefix + "_FRAME"), frames(prefix + "_FRAMES"), run(prefix + "_RUN") {}
};

/// Counters of a publisher.
struct LcmStats {
  std::int64_t frames_offered = 0;    ///< frames selected by publish_every
  std::int64_t frames_published = 0;  ///< frames encoded into sent messages
  std::int64_t frames_dropped = 0;    ///< queue full
  std::int64_t messages = 0;          ///< frame messages sent
  std::int64_t run_messages = 0;
  std::int64_t publish_errors = 0;  ///< messages LCM failed to send
  /// file:// logs: bytes of the events sent, and bytes the closed file holds (less: the
  /// rest was lost, a full disk say; LCM's file writer does not report a failed flush).
  std::int64_t log_bytes_sent = 0, log_bytes_in_file = 0;
  std::size_t queue_high_water = 0;  ///< most frames ever waiting
};

/// What the "end" run message reports of a run, taken from its typed results.
struct RunOutcome {
  bool completed = false;
  std::int64_t frames = 0;  ///< frames run
  bool measured_ok = false;
  /// Measured and predicted (theory, exact) figures; NaN where they mean nothing (no
  /// mode identified; the frequency of a real root), as null in the summary JSON.
  double zeta_hat = std::numeric_limits<double>::quiet_NaN();
  double freq_ratio = std::numeric_limits<double>::quiet_NaN();
  double theory_zeta_hat = std::numeric_limits<double>::quiet_NaN();
  double theory_freq_ratio = std::numeric_limits<double>::quiet_NaN();

  static RunOutcome of(const RunStats& stats, const Measurement& measured, const TheoryResult& theory);
};

/// Publishes a run's frames and run messages. Construction opens LCM (InputError when
/// the URL is malformed or LCM cannot open it) and starts the publisher thread, which
/// sends the "start" run message first.
class LcmPublisher final : public FrameSink {
 public:
  /// `config` is the loop's config_json. `lcm` (optional) is used instead of opening
  /// settings.url (tests: memq:// shared with a subscriber).
  LcmPublisher(const LcmSettings& settings, const Emulator& emulator, const nlohmann::json& config,
               std::shared_ptr<lcm::LCM> lcm = nullptr);
  ~LcmPublisher() override;  ///< finish()es with an empty summary if not done
  LcmPublisher(const LcmPublisher&) = delete;
  LcmPublisher& operator=(const LcmPublisher&) = delete;

  /// Queues the frame with its timing (real-time runs; a virtual run's frames go out with
  /// zero latencies and the wall time now). Wait-free unless block_when_full.
  void on_frame(const FrameRecord& r) override;

  /// Drains the queue, publishes the "end" run message with `summary` (the run's summary
  /// JSON, carried as text) and `outcome`'s figures (none: not completed, figures NaN),
  /// and stops the thread. A file:// log is then closed, its size checked against the
  /// events sent, and renamed from PATH.partial into place when whole (lcm_json()'s
  /// "log_error" says what was lost otherwise). Returns lcm_json(). Idempotent.
  nlohmann::json finish(const nlohmann::json& summary,
                        const std::optional<RunOutcome>& outcome = std::nullopt);

  /// The summary's "lcm" part: url, channels, publish_every, batch, queue_frames, and the
  /// counters of LcmStats. Both are exact after finish() (before it, publisher-thread
  /// counters are read unsynchronised).
  nlohmann::json lcm_json() const;
  LcmStats stats() const;
  int batch() const { return batch_; }
  const std::string& url() const { return url_; }
  /// "" or what a file:// log lost ("--lcm-url: PATH: N of M bytes written ...").
  const std::string& log_error() const { return log_error_; }

 private:
  void thread_main();
  std::size_t drain(std::size_t max_frames, bool partial);
  /// The oldest queued frame; the k oldest (lcm_encode.cpp).
  void encode(frame_t& one) const;
  void encode(frame_batch_t& many, std::size_t k) const;
  void publish_run(const char* status, const nlohmann::json* summary, const RunOutcome* outcome);
  nlohmann::json lcm_json_now() const;

  LcmSettings settings_;
  std::string url_;
  LcmChannels channels_;
  std::shared_ptr<lcm::LCM> lcm_;
  nlohmann::json config_;
  std::string config_text_;
  double frame_s_, a_, zeta_;
  std::int64_t frames_total_;
  std::string loop_name_;
  FrameLayout layout_;
  int batch_ = 1;

  // One cache line per writer: the producer's counters, the queue (which keeps its two
  // indices apart the same way), and the stop flag (which the publisher polls at every
  // wake-up), so that neither thread invalidates a line the other writes.
  alignas(64) std::int64_t next_seq_ = 0;  // producer only
  std::atomic<std::int64_t> offered_{0}, dropped_{0}, frames_done_{0};
  FrameQueue queue_;
  alignas(64) std::atomic<bool> stop_{false};

  // Publisher thread only (read after join).
  std::int64_t published_ = 0, messages_ = 0, run_messages_ = 0, errors_ = 0, batch_seq_ = 0;
  std::size_t high_water_ = 0;
  std::unique_ptr<LatencyHistogram> wake_hist_, compute_hist_;
  std::int64_t overruns_ = 0;
  nlohmann::json final_summary_;
  bool have_summary_ = false;
  std::optional<RunOutcome> final_outcome_;

  // file:// logs: written to log_partial_, renamed log_path_ by finish() once whole.
  std::string log_path_, log_partial_, log_error_;
  std::unique_ptr<PendingFile> log_file_;         // the file LCM writes (through /proc/self/fd)
  std::int64_t log_bytes_ = 0, log_in_file_ = 0;  // publisher thread; then finish()
  void count_logged(const std::string& channel, unsigned encoded_size);
  void close_log();

  std::thread thread_;
  bool finished_ = false;
  nlohmann::json lcm_json_;
};

}  // namespace hybridsim
