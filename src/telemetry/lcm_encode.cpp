// The publisher's frame messages: queued frames into frame_t (one) or frame_batch_t
// (several), their values in the frame layout's order.
#include "hybridsim/telemetry/lcm_publisher.hpp"

#include "hybridsim/frame_batch_t.hpp"
#include "hybridsim/frame_t.hpp"

namespace hybridsim {

void LcmPublisher::encode(frame_t& one) const {
  const QueuedFrame& s = queue_.frame(0);
  one.seq = s.seq;
  one.frame = s.frame;
  one.t = s.t;
  one.wall_time_ns = s.timing.wall_time_ns;
  one.wake_latency_us = s.timing.wake_latency_us;
  one.compute_us = s.timing.compute_us;
  one.overrun = s.timing.overrun;
  one.computed = s.timing.computed;
  one.nstates = static_cast<int16_t>(layout_.nstates);
  one.nchannels = static_cast<int16_t>(layout_.nchannels);
  one.nfunctions = static_cast<int16_t>(layout_.nfunctions);
  layout_.unpack(queue_.values(0),
                 {&one.state, &one.raw, &one.adc, &one.updated, &one.function_value, &one.dac});
}

void LcmPublisher::encode(frame_batch_t& many, std::size_t k) const {
  many.batch_seq = batch_seq_;
  many.count = static_cast<int32_t>(k);
  many.nstates = static_cast<int16_t>(layout_.nstates);
  many.nchannels = static_cast<int16_t>(layout_.nchannels);
  many.nfunctions = static_cast<int16_t>(layout_.nfunctions);
  for (auto* a : {&many.seq, &many.frame, &many.wall_time_ns}) a->resize(k);
  for (auto* a : {&many.t, &many.wake_latency_us, &many.compute_us}) a->resize(k);
  many.overrun.resize(k);
  many.computed.resize(k);
  for (auto* a : {&many.state, &many.raw, &many.adc, &many.updated, &many.function_value, &many.dac})
    a->resize(k);
  for (std::size_t m = 0; m < k; ++m) {
    const QueuedFrame& s = queue_.frame(m);
    many.seq[m] = s.seq;
    many.frame[m] = s.frame;
    many.t[m] = s.t;
    many.wall_time_ns[m] = s.timing.wall_time_ns;
    many.wake_latency_us[m] = s.timing.wake_latency_us;
    many.compute_us[m] = s.timing.compute_us;
    many.overrun[m] = s.timing.overrun;
    many.computed[m] = s.timing.computed;
    layout_.unpack(queue_.values(m), {&many.state[m], &many.raw[m], &many.adc[m], &many.updated[m],
                                      &many.function_value[m], &many.dac[m]});
  }
}

}  // namespace hybridsim
