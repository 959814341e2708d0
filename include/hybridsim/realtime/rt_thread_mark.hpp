#pragma once
// Marks the real-time threads while they run frames, for a test that counts allocations.

namespace hybridsim {

/// True on this thread while it runs a real-time run's frames (the digital and the analog
/// thread, from before frame 0 to the end of the run). The real-time path must not
/// allocate after start: a test binary's replaced operator new counts the allocations
/// made while this is set (tests/test_rt_no_alloc.cpp); everywhere else it is inert.
bool& realtime_frames_on_this_thread();

/// Sets the mark for its lifetime.
class RealtimeFramesMark {
 public:
  RealtimeFramesMark() { realtime_frames_on_this_thread() = true; }
  ~RealtimeFramesMark() { realtime_frames_on_this_thread() = false; }
  RealtimeFramesMark(const RealtimeFramesMark&) = delete;
  RealtimeFramesMark& operator=(const RealtimeFramesMark&) = delete;
};

}  // namespace hybridsim
