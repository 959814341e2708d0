#pragma once
// The publisher's queue: a bounded, lock-free single-producer single-consumer ring of
// frames (the loop's thread in, the publisher thread out), each a QueuedFrame and its
// values in the frame layout's order. Inline: the producer side is on the digital
// thread's path, between its result and its next frame.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "hybridsim/emulator/frame_timing.hpp"

namespace hybridsim {

/// One frame waiting to be published.
struct QueuedFrame {
  std::int64_t seq = 0, frame = 0;
  double t = 0;
  FrameTiming timing;
  bool realtime = false;  ///< timing was measured (else a virtual run's zeros)
};

/// Bounded SPSC ring of frames. The producer reserve()s a position, fills its slot()
/// and values() and push()es it; the consumer reads waiting() frames by position from
/// the oldest and pop()s them. Sized once, by reset(), before either thread uses it.
class FrameQueue {
 public:
  static constexpr std::size_t kFull = static_cast<std::size_t>(-1);

  void reset(std::size_t capacity, std::size_t width) {
    capacity_ = capacity;
    width_ = width;
    frames_.assign(capacity, QueuedFrame{});
    values_.assign(capacity * width, 0.0);
  }
  std::size_t capacity() const { return capacity_; }

  // --- Producer (one thread). One load of each index per frame: this is on the
  // digital thread's path.
  /// The position of the next frame, or kFull.
  std::size_t reserve() const {
    const std::size_t h = head_.load(std::memory_order_relaxed);
    return h - tail_.load(std::memory_order_acquire) >= capacity_ ? kFull : h;
  }
  QueuedFrame& slot(std::size_t h) { return frames_[h % capacity_]; }
  double* values(std::size_t h) { return values_.data() + (h % capacity_) * width_; }
  /// Publishes the frame at position h (the one reserve() gave).
  void push(std::size_t h) { head_.store(h + 1, std::memory_order_release); }

  // --- Consumer (one thread).
  /// Frames pushed and not yet popped (a consistent lower bound while the producer runs).
  std::size_t waiting() const {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_relaxed);
  }
  /// The k-th waiting frame from the oldest, and its values.
  const QueuedFrame& frame(std::size_t k) const {
    return frames_[(tail_.load(std::memory_order_relaxed) + k) % capacity_];
  }
  const double* values(std::size_t k) const {
    return values_.data() + ((tail_.load(std::memory_order_relaxed) + k) % capacity_) * width_;
  }
  /// Frees the k oldest frames for the producer.
  void pop(std::size_t k) {
    tail_.store(tail_.load(std::memory_order_relaxed) + k, std::memory_order_release);
  }

 private:
  std::size_t capacity_ = 0, width_ = 0;
  std::vector<QueuedFrame> frames_;
  std::vector<double> values_;
  // One cache line per index: each is written by one thread only.
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
};

}  // namespace hybridsim
