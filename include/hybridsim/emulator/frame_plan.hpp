#pragma once
// The order of one frame's operations, written once. A FramePlan flattens the schedule's
// instants (built once per run from the LoopSpec's FrameSchedule); for_each_instant()
// walks them in the one order every path uses: at each instant the samples, then the DAC
// event, then the computation (when the frame's last sample is there), then the
// integration to the next instant. The virtual step, the fixed-size exact loop and the
// real-time analog thread each supply the operations (a struct with sample / dac /
// compute / advance); the digital thread reads the plan's channels and instants. The
// walk is a template inlined into each caller: no virtual call on the frame's path.
#include <cstddef>
#include <vector>

#include "hybridsim/spec/frame_schedule.hpp"

namespace hybridsim {

/// The schedule's instants as the frame loop needs them.
class FramePlan {
 public:
  /// What happens at one instant of a frame.
  struct Instant {
    std::size_t first = 0, count = 0;  ///< channels latched here: channels()[first, first + count)
    bool dac = false;                  ///< the DACs change here (after the samples)
    bool compute_after = false;        ///< the frame's last sample is here: compute then
  };
  /// The plan's arrays by pointer, for a loop that keeps them in registers.
  struct View {
    const Instant* instants;
    std::size_t size;
    const std::size_t* channels;
  };

  explicit FramePlan(const FrameSchedule& schedule) {
    for (std::size_t i = 0; i < schedule.instants().size(); ++i) {
      const FrameInstant& in = schedule.instants()[i];
      Instant p;
      p.first = channels_.size();
      for (const FrameEvent& ev : in.events) {
        if (ev.kind == FrameEvent::Kind::Sample) channels_.push_back(ev.channel);
        if (ev.kind == FrameEvent::Kind::Dac) {
          p.dac = true;
          dac_instant_ = i;
        }
      }
      p.count = channels_.size() - p.first;
      p.compute_after = in.compute_after;
      if (p.compute_after) compute_instant_ = i;
      if (p.count > widest_) widest_ = p.count;
      instants_.push_back(p);
    }
  }

  const std::vector<Instant>& instants() const { return instants_; }
  /// Every sample event's channel, in the frame's order.
  const std::vector<std::size_t>& channels() const { return channels_; }
  std::size_t samples() const { return channels_.size(); }
  /// Most channels latched at one instant.
  std::size_t widest() const { return widest_; }
  std::size_t dac_instant() const { return dac_instant_; }
  std::size_t compute_instant() const { return compute_instant_; }
  /// Every sample at instant 0 (a sample-hold latching all channels together).
  bool samples_together() const { return instants_.empty() || instants_[0].count == channels_.size(); }
  View view() const { return {instants_.data(), instants_.size(), channels_.data()}; }

 private:
  std::vector<Instant> instants_;
  std::vector<std::size_t> channels_;
  std::size_t widest_ = 0, dac_instant_ = 0, compute_instant_ = 0;
};

/// One frame in the plan's order. `ops` supplies, each returning false to end the frame
/// there (the real-time threads when the run stops; the virtual paths always continue):
///   sample(i, channels, count)  the ADC latches `count` channels at instant i
///   dac(i)                      the DAC event at instant i
///   compute(i)                  the digital computer's computation, after instant i
///   advance(i)                  the analog plant integrates from instant i to the next
template <class Ops>
[[gnu::always_inline]] inline bool for_each_instant(const FramePlan::View& plan, Ops& ops) {
  for (std::size_t i = 0; i < plan.size; ++i) {
    const FramePlan::Instant& p = plan.instants[i];
    // Samples come before the DAC event at the same instant (FrameSchedule's order).
    if (p.count && !ops.sample(i, plan.channels + p.first, p.count)) return false;
    if (p.dac && !ops.dac(i)) return false;
    if (p.compute_after && !ops.compute(i)) return false;
    if (!ops.advance(i)) return false;
  }
  return true;
}

}  // namespace hybridsim
