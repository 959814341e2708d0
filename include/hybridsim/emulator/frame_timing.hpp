#pragma once
// The real-time figures of one frame. Defined in the core, beside FrameRecord, because
// every sink that reports a frame (CSV, LCM, the log reader) carries them; only the
// real-time runner measures them, and a virtual run has none.
#include <cstdint>
#include <limits>

namespace hybridsim {

/// How one frame of a real-time run went: what the digital thread measured for it.
struct FrameTiming {
  std::int64_t wall_time_ns = 0;  ///< CLOCK_REALTIME when the frame's result was ready; 0: not measured
  double wake_latency_us = std::numeric_limits<double>::quiet_NaN();  ///< how late the digital thread woke
  double compute_us = std::numeric_limits<double>::quiet_NaN();  ///< wake-up to result in the DAC register
  double sample_to_dac_us = std::numeric_limits<double>::quiet_NaN();  ///< sample instant to the DAC register
  bool overrun = false;  ///< computed, but its result missed its DAC deadline
  bool computed = true;  ///< false: the frame slipped (the digital computer skipped it)
};

}  // namespace hybridsim
