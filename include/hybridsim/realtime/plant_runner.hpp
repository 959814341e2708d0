#pragma once
// Hardware in the loop: the analog plant in real time, its digital computer in another
// process (or on another machine) behind a DigitalLink (LCM in the hil layer). The plant
// walks the same frame plan on the same analog thread as run_realtime; where the
// in-process run has its digital thread, the plant has a link thread that publishes each
// frame's ADC words at the frame's sample instant and puts each DAC message that comes
// back into the same DAC register. A result there by its DAC deadline is applied at the
// frame clock exactly as in-process (so a run without overruns is bit-identical to the
// virtual run); one that is not is an overrun and the DAC holds. docs/hil.md.
#include <cstdint>
#include <string>
#include <vector>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/realtime/realtime_runner.hpp"
#include "hybridsim/realtime/timing_stats.hpp"

namespace hybridsim {

/// One frame's ADC words, from the plant to the digital computer.
struct AdcMessage {
  std::int64_t sequence = 0;      ///< +1 per message
  std::int64_t frame = 0;         ///< frame index n
  double t = 0;                   ///< n T
  std::int64_t sample_ns = 0;     ///< the plant's CLOCK_MONOTONIC at the sample instant
  const double* raw = nullptr;    ///< [channels]
  const double* words = nullptr;  ///< [channels]: the converted words
  std::size_t channels = 0;
};

/// One frame's result, from the digital computer to the plant.
struct DacMessage {
  std::int64_t frame = -1;       ///< the frame whose words it was computed from
  std::int64_t sample_ns = 0;    ///< AdcMessage::sample_ns, echoed
  std::int64_t compute_ns = 0;   ///< the digital side's time from the words to this message
  std::int64_t slips = 0;        ///< ADC messages the digital side never received, so far
  std::vector<double> values;    ///< the DAC words, one per DAC
  std::vector<double> updated;   ///< optional: the table inputs (empty: not sent)
  std::vector<double> function;  ///< optional: the function values before DAC quantization
};

/// The plant's end of the link to its digital computer.
class DigitalLink {
 public:
  virtual ~DigitalLink() = default;
  /// Sends one frame's words (never blocks for long: a full link drops, as UDP does).
  virtual void send(const AdcMessage& m) = 0;
  /// Waits (blocked, never spinning) until a DAC message arrives or CLOCK_MONOTONIC
  /// reaches until_ns. true: `out` holds the message.
  virtual bool receive(std::int64_t until_ns, DacMessage& out) = 0;
};

/// Settings of a plant run.
struct PlantOptions {
  /// frame: a result is applied at its frame clock (as in-process); arrival: the moment
  /// it arrives, as an asynchronous DAC (the link's delay and jitter enter the loop).
  enum class DacApply { Frame, Arrival };
  DacApply dac_apply = DacApply::Frame;
  /// No DAC message for this long (after the first frame's deadline): the digital
  /// computer is lost, the run ends (completed = false, "digital computer lost at frame N").
  double link_timeout_s = 0.5;
  /// The virtual clock: no wall-clock deadlines; the plant waits for every frame's DAC
  /// message (a lock-step run, deterministic whatever the load: the identity test's mode).
  /// A message that never comes ends the run after link_timeout_s as a lost computer.
  bool lockstep = false;
};

/// What the link did over a plant run.
struct LinkReport {
  std::string dac_apply = "frame";
  std::int64_t adc_sent = 0;          ///< ADC messages published
  std::int64_t dac_received = 0;      ///< DAC messages accepted (one per frame at most)
  std::int64_t dac_late = 0;          ///< of those, arrived after their DAC deadline (overruns)
  std::int64_t dac_missing = 0;       ///< frames whose result never came by the frame's record (overruns)
  std::int64_t adc_lost = 0;          ///< ADC messages the digital computer reported never receiving (slips)
  std::int64_t dac_ignored = 0;       ///< duplicate, stale or unknown-frame DAC messages
  LatencySummary sample_to_dac_us;    ///< plant clock: sample instant to the result's arrival
  LatencySummary digital_compute_us;  ///< the digital side's own compute times
  bool digital_lost = false;
  std::int64_t lost_at_frame = -1;
  /// Times the plant's link thread itself did not run for 200 ms or more (SIGSTOP, a
  /// descheduled machine), and the longest: left out of the digital computer's silence.
  std::int64_t plant_stalls = 0;
  double plant_stall_max_ms = 0;
  /// The frames without a DAC message by their record, and those whose message came after
  /// its deadline: the first kListed of each.
  std::vector<std::int64_t> frames_missing, frames_late;
  static constexpr std::size_t kListed = 1000;
};

/// A plant run's totals (the timing report as run_realtime's: overruns, slips, latencies)
/// and its link report.
struct PlantResult {
  RunStats stats;
  LinkReport link;
};

/// Runs `em`'s analog plant in real time against the digital computer behind `link`,
/// handing every frame (in order) to `sink` from the link thread. The DAC messages'
/// sizes are checked (RunError: the run ends, completed = false). InputError for settings
/// the loop cannot honour (--sample-at wake is not offered: the plant samples at the
/// frame clock).
PlantResult run_plant(Emulator& em, FrameSink* sink, DigitalLink& link, const RealtimeOptions& rt,
                      const PlantOptions& po);

}  // namespace hybridsim
