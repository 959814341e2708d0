#pragma once
// Reading back a recorded run: an LCM log (lcm-logger, or --lcm-url file://...) scanned
// event by event with byte offsets (corrupt or truncated regions are reported and
// skipped), its hybridsim frames reconstructed and checked by sequence number, and the
// run measured again exactly as the live run measured itself.
#include <atomic>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "hybridsim/telemetry/frame_layout.hpp"
#include "hybridsim/telemetry/pending_file.hpp"
#include "hybridsim/telemetry/lcm_publisher.hpp"
#include "hybridsim/analysis/measurement.hpp"
#include "hybridsim/run_t.hpp"

namespace hybridsim {

/// Something wrong in a log, where it is.
struct LogProblem {
  std::uint64_t offset = 0;  ///< byte offset in the file
  std::int64_t event = -1;   ///< index of the event among those read (-1: between events)
  std::string what;
};

/// A gap in the published frames' sequence numbers.
struct SeqGap {
  std::int64_t after_seq = 0, missing = 0;
  std::int64_t frame_before = 0, frame_after = 0;
};

/// The frames found in a log, ordered by sequence number, duplicates removed; their
/// values packed in the frame layout (frame_layout.hpp), width() doubles per frame.
struct LoggedFrames : FrameLayout {
  std::vector<std::int64_t> seq, frame;
  std::vector<double> t;
  std::vector<FrameTiming> timing;
  std::vector<double> values;

  std::size_t size() const { return seq.size(); }
  const double* row(std::size_t i) const { return values.data() + i * width(); }
  double raw(std::size_t i, std::size_t k) const { return row(i)[offset(Raw) + k]; }
};

/// Everything read from a log.
struct LcmLog {
  std::string path;
  std::uint64_t bytes = 0;
  std::int64_t events = 0;          ///< whole events read
  std::int64_t frame_messages = 0;  ///< frame_t and frame_batch_t messages decoded
  std::int64_t other_events = 0;    ///< events on channels other than PREFIX_*
  /// At most kListedProblems, then one that counts the rest (problems_unlisted); a run of
  /// damaged bytes between two events is one problem, however many sync words it holds.
  std::vector<LogProblem> problems;
  std::int64_t problems_unlisted = 0;
  static constexpr std::size_t kListedProblems = 1000;
  std::optional<run_t> first_run, last_run;  ///< first and last run_t (last: "end" when whole)
  std::optional<Clock> clock;  ///< the last run_t's clock; nullopt: no run_t, or a clock not known here
  LoggedFrames frames;
  std::vector<SeqGap> gaps;
  std::int64_t missing = 0;  ///< frames missing by sequence number (sum of gaps)
  std::int64_t duplicates = 0;
  bool mixed_shapes = false;     ///< frames of different sizes (several runs in one log?)
  bool stopped = false;          ///< a stop request ended the reading before the end
  std::uint64_t stopped_at = 0;  ///< ... at this byte
};

/// Reads `path`. Throws InputError when it cannot be opened, is not a regular file or is
/// over InputCaps::kRecording; everything wrong inside the file is reported in problems
/// and the rest is read.
/// `stop` (may be null; set from a signal handler) ends the scan between two events: what
/// was read is kept, and a problem says where the reading stopped.
LcmLog read_lcm_log(const std::string& path, const std::string& channel_prefix = "HYBRIDSIM",
                    const std::atomic<bool>* stop = nullptr);

/// The same from the file's bytes (`path` names it). Every length in the log is bounded
/// by the bytes present: a damaged event costs no more memory than its own bytes.
LcmLog parse_lcm_log(std::string_view bytes, const std::string& path,
                     const std::string& channel_prefix = "HYBRIDSIM",
                     const std::atomic<bool>* stop = nullptr);

/// read_lcm_log, then the checks `hybridsim analyze` makes before it analyses: InputError
/// "PATH: not an LCM log (no event found: ...)" when a non-empty file holds no event, and
/// "PATH: no hybridsim messages on PREFIX_* (see --lcm-channel)" when it holds neither a
/// run message nor a frame on the prefix's channels.
LcmLog read_run_log(const std::string& path, const std::string& channel_prefix = "HYBRIDSIM",
                    const std::atomic<bool>* stop = nullptr);

/// One column of a log's frames as write_frames_csv (`hybridsim analyze --csv`) writes
/// them and the Python module's read_log returns them: its name and where its values are.
struct FrameColumn {
  enum Source { Frame, Time, Field, Seq, WallTimeNs, WakeLatencyUs, ComputeUs, Overrun };
  std::string name;
  Source source = Field;
  std::size_t index = 0;  ///< Field: the value's position in a packed row (LoggedFrames::row)

  /// Integer columns (frame, seq, wall_time_ns, overrun as 0/1): integer(); the others real().
  bool integral() const {
    return source == Frame || source == Seq || source == WallTimeNs || source == Overrun;
  }
  std::int64_t integer(const LoggedFrames& f, std::size_t i) const {
    switch (source) {
      case Frame:
        return f.frame[i];
      case Seq:
        return f.seq[i];
      case WallTimeNs:
        return f.timing[i].wall_time_ns;
      default:
        return f.timing[i].overrun ? 1 : 0;
    }
  }
  double real(const LoggedFrames& f, std::size_t i) const {
    switch (source) {
      case Time:
        return f.t[i];
      case WakeLatencyUs:
        return f.timing[i].wake_latency_us;
      case ComputeUs:
        return f.timing[i].compute_us;
      default:
        return f.row(i)[index];
    }
  }
};

/// The columns of `log`'s frames, in order: those of `hybridsim run --csv` (csv_columns,
/// named from the last run message's config), then seq, wall_time_ns, wake_latency_us,
/// compute_us, overrun.
std::vector<FrameColumn> frame_columns(const LcmLog& log);

/// The analysis of a log, the run's own numbers beside it.
struct LogAnalysis {
  /// {log, config, run, measured, measured_segment, theory, timing, live_measured,
  /// live_timing, agreement, lcm}. timing is computed like the live run's (timing_stats.hpp
  /// histograms over the computed frames after the startup grace), so with every frame
  /// logged it equals the live summary's timing figures.
  nlohmann::json json;
  Measurement measured;
  bool measured_whole = false;  ///< measured from every frame of the run (so it must match the live run)
  std::int64_t segment_first_frame = -1, segment_frames = 0;  ///< the frames measured
};

/// What was read from the log, the analysis document's "log" section: {path, bytes, events,
/// frame_messages, other_events, run_messages, end_message, frames (how many), first_frame,
/// last_frame, missing, gaps, duplicates, mixed_shapes, problems}.
nlohmann::json lcm_log_json(const LcmLog& log);

/// Measures the log's frames the way the live run did: channel 0's raw value, sampled every
/// publish_every * T, measure() against the run's ideal a and zeta (run_t a, zeta), with
/// the same handling of runs that stopped early. With gaps, the longest stretch without
/// one is measured.
LogAnalysis analyze_lcm_log(const LcmLog& log);

/// Writes the frames as CSV, the columns of frame_columns: the same columns as `hybridsim
/// run --csv` (names from the run message's config), then seq, wall_time_ns,
/// wake_latency_us, compute_us, overrun.
/// Throws InputError when it cannot open `path`, RunError when it cannot write it.
void write_frames_csv(const LcmLog& log, const std::string& path);
/// The same into an output opened beforehand, committed (renamed into place) when whole;
/// RunError "--csv: PATH: write failed (REASON)" and nothing left behind when it cannot be.
void write_frames_csv(const LcmLog& log, PendingFile& out);

}  // namespace hybridsim
