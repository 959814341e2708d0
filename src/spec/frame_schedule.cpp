#include "hybridsim/spec/frame_schedule.hpp"

#include <algorithm>
#include <cmath>

namespace hybridsim {

FrameSchedule::FrameSchedule(const LoopSpec& spec) : T_(spec.frame()) {
  const double D = spec.dac_delay();
  // A DAC delay of one frame (to rounding) is the next frame clock: put it at offset 0 of
  // the next frame so that it coincides exactly with that frame's first sample.
  const bool whole_frame = std::abs(D - T_) <= 1e-12 * T_;
  lag_ = whole_frame ? 1 : 0;
  const double dac_offset = whole_frame ? 0.0 : D;

  struct Raw {
    double offset;
    int order;  // samples before the DAC at the same instant
    FrameEvent ev;
  };
  std::vector<Raw> raw;
  for (std::size_t k = 0; k < spec.channels.size(); ++k)
    raw.push_back({spec.sample_offset(k), 0, {FrameEvent::Kind::Sample, k}});
  raw.push_back({dac_offset, 1, {FrameEvent::Kind::Dac, 0}});
  std::stable_sort(raw.begin(), raw.end(), [](const Raw& a, const Raw& b) {
    return a.offset != b.offset ? a.offset < b.offset : a.order < b.order;
  });

  for (const auto& r : raw) {
    if (instants_.empty() || instants_.back().offset != r.offset) instants_.push_back({r.offset, {}, false});
    instants_.back().events.push_back(r.ev);
  }
  // The computation follows the frame's last sample.
  for (std::size_t i = instants_.size(); i-- > 0;) {
    const auto& evs = instants_[i].events;
    if (std::any_of(evs.begin(), evs.end(),
                    [](const FrameEvent& e) { return e.kind == FrameEvent::Kind::Sample; })) {
      instants_[i].compute_after = true;
      break;
    }
  }
}

double FrameSchedule::segment(std::size_t i) const {
  const double end = i + 1 < instants_.size() ? instants_[i + 1].offset : T_;
  return end - instants_[i].offset;
}

}  // namespace hybridsim
