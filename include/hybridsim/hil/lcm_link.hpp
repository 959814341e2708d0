#pragma once
// The hardware-in-the-loop link over LCM (docs/hil.md): adc_t on <PREFIX>_ADC (plant ->
// digital), dac_t on <PREFIX>_DAC (digital -> plant), hil_run_t on <PREFIX>_HIL (the
// hand-shake with the loop digest, and the plant's end of run). Any LCM provider works;
// udpm:// crosses machines (tests use it only inside private network namespaces).
#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>

#include "hybridsim/realtime/plant_runner.hpp"
#include "hybridsim/spec/loop_spec.hpp"

namespace lcm {
class LCM;
}

namespace hybridsim {

class hil_run_t;

/// The three channels of one split loop.
struct HilChannels {
  std::string adc, dac, hil;
  static HilChannels of(const std::string& prefix) {
    return {prefix + "_ADC", prefix + "_DAC", prefix + "_HIL"};
  }
};

/// What one side heard of the other in the hand-shake or at the end.
struct HilPeer {
  std::string role, status, digest, loop, message;
  std::int64_t frames_total = 0, frames_done = 0;
  bool completed = false;
  double frame_s = 0;
};

/// A received run message as a HilPeer.
HilPeer peer_of(const hil_run_t& m);

/// InputError "--channel: ..." for a prefix LCM cannot take: longer than 50 characters
/// (LCM's channel names are at most 63, with _ADC, _DAC, _HIL after it), empty, or with a
/// space or control character. A 300-character prefix printed 10 lines of LCM's own text
/// and then waited for the connect timeout (issue 26, item 12).
void check_hil_prefix(const std::string& prefix);

/// Opens `url` for a hil side (InputError "--lcm: URL: ..." on a bad or unopenable URL).
std::shared_ptr<lcm::LCM> open_hil_lcm(const std::string& url);

/// Waits, blocked in poll(2) on LCM's socket, until a message is handled or
/// CLOCK_MONOTONIC reaches until_ns; true when one was handled.
bool handle_until(lcm::LCM& lcm, std::int64_t until_ns);

/// The mismatch message both sides print: "loop digest mismatch: ...".
std::string digest_mismatch(const std::string& mine, const std::string& my_loop, const HilPeer& other);

/// The plant's DigitalLink over LCM, and its hand-shake.
class LcmPlantLink final : public DigitalLink {
 public:
  LcmPlantLink(const std::string& url, const std::string& prefix, const LoopSpec& spec);
  ~LcmPlantLink() override;

  /// Says hello until the digital computer's hello arrives, then "start". InputError on a
  /// digest mismatch (after saying "refuse"); RunError when no digital computer answers
  /// within timeout_s. false: `stop` (may be null) was set first, looked at every 50 ms at most.
  bool connect(double timeout_s, const std::atomic<bool>* stop = nullptr);
  /// The plant's end of run: the digital side ends on it.
  void send_end(std::int64_t frames_done, bool completed, const std::string& message);

  void send(const AdcMessage& m) override;
  bool receive(std::int64_t until_ns, DacMessage& out) override;

 private:
  void say(const std::string& status, const std::string& message = "", std::int64_t done = 0,
           bool completed = false);
  struct Handlers;
  std::shared_ptr<lcm::LCM> lcm_;
  std::unique_ptr<Handlers> h_;
  HilChannels ch_;
  const LoopSpec& spec_;
  std::string digest_;
};

/// Settings of `hybridsim digital`.
struct DigitalSideOptions {
  std::string url, prefix = "HYBRIDSIM";
  /// No message from the plant for this long once it has been heard: the plant is lost,
  /// the digital side ends (exit 1).
  double silence_timeout_s = 2;
  /// No plant heard at all within this long from the start: the digital side ends (exit 1).
  double connect_timeout_s = 60;
  /// Stop request polled between messages (set from a signal handler); may be null.
  const std::atomic<bool>* stop = nullptr;
};

/// What the digital side did.
struct DigitalSideReport {
  std::int64_t frames_computed = 0;
  std::int64_t slips = 0;        ///< ADC messages never received (sequence gaps)
  std::int64_t last_frame = -1;  ///< the last frame computed
  bool plant_ended = false;      ///< the plant's "end" message arrived
  bool plant_completed = false;  ///< ... and it said it did all its frames
  bool stopped_by_signal = false;
  std::string error;          ///< the plant went silent, a computation failed
  LatencySummary compute_us;  ///< words in to DAC message out
};

/// The digital computer as its own process: hand-shake (InputError on a digest
/// mismatch), then for every adc_t the DigitalComputer's frame (the tables, updating, DAC
/// quantization) and a dac_t back, until the plant's end, a stop request or a silence.
DigitalSideReport run_digital_side(const LoopSpec& spec, const DigitalSideOptions& o);

}  // namespace hybridsim
