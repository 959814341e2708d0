#pragma once
// The digital computer's timing within one frame, shared by the emulator and the theory.
// Every frame repeats the same events at the same offsets; absolute times are always
// n*T + offset from the integer frame count, never an accumulated sum.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// One instant inside a frame at which the emulator stops the integrator.
struct FrameEvent {
  enum class Kind { Sample, Dac };
  Kind kind;
  std::size_t channel = 0;  ///< Sample: which ADC channel is latched
};

/// The events sharing one offset, in the order they happen (samples just before the DAC).
struct FrameInstant {
  double offset = 0;  ///< seconds after nT
  std::vector<FrameEvent> events;
  bool compute_after = false;  ///< the last sample of the frame is here: compute then
};

/// The per-frame template: instants in increasing offset (the first at offset 0), and
/// which frame's result a DAC event applies.
class FrameSchedule {
 public:
  explicit FrameSchedule(const LoopSpec& spec);

  double frame() const { return T_; }
  const std::vector<FrameInstant>& instants() const { return instants_; }
  /// The DAC event of frame m applies the value computed from frame m - dac_lag()'s
  /// samples: 1 when the DAC delay is a whole frame (the paper's timing), else 0.
  int dac_lag() const { return lag_; }
  /// Length of the interval after instant i (up to the next instant or the next frame).
  double segment(std::size_t i) const;
  /// Absolute time of instant i of frame n (n*T + offset, or (n+1)*T for the frame end).
  double time(std::int64_t n, std::size_t i) const {
    if (i >= instants_.size()) return static_cast<double>(n + 1) * T_;
    return static_cast<double>(n) * T_ + instants_[i].offset;
  }
  double frame_start(std::int64_t n) const { return static_cast<double>(n) * T_; }

 private:
  double T_;
  int lag_;
  std::vector<FrameInstant> instants_;
};

}  // namespace hybridsim
