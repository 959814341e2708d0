#pragma once
// Every frame of a run in memory, in the columns of `run --csv` (the same names and the
// same values): for programs that want the frames without a file, e.g. the Python
// module's Run.frames.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/telemetry/frame_layout.hpp"

namespace hybridsim {

/// A FrameSink that keeps each frame's values. Room for `capacity` frames is taken at
/// construction, so that on_frame does not allocate on a real-time thread; frames past it
/// are counted in dropped(), not kept.
class FrameTable final : public FrameSink {
 public:
  FrameTable(const Emulator& emulator, std::int64_t capacity);
  void on_frame(const FrameRecord& r) override;

  /// csv_columns(): "frame", "t", the states, <ch>_raw/_adc/_upd per channel, the functions
  /// and the DAC outputs.
  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t rows() const { return frame_.size(); }
  std::int64_t dropped() const { return dropped_; }
  const std::vector<std::int64_t>& frame() const { return frame_; }
  const std::vector<double>& t() const { return t_; }
  /// Column c >= 2 (a value column) into out[0..rows()).
  void copy_column(std::size_t c, double* out) const;

  /// Bytes a table of `frames` frames of `emulator` takes.
  static double bytes_for(const Emulator& emulator, std::int64_t frames);

 private:
  FrameLayout layout_;
  std::vector<std::string> columns_;
  std::vector<std::size_t> order_;  // the packed-row index of each value column
  std::vector<std::int64_t> frame_;
  std::vector<double> t_, values_;
  std::int64_t capacity_ = 0, dropped_ = 0;
};

}  // namespace hybridsim
