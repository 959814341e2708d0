#pragma once
// Per-frame CSV output (format in README): one header row, one row per frame.
#include <cstdio>
#include <string>
#include <vector>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/telemetry/frame_layout.hpp"

namespace hybridsim {

/// Writes every frame as a CSV row: frame, t, the analog states at the sample instant
/// (before quantization), per channel <ch>_raw, <ch>_adc, <ch>_upd, per function <F>
/// (table output), and the DAC outputs (`dac`, or dac_<F> with several). Doubles are
/// written in shortest round-trip form, so the file reproduces the run exactly.
class CsvFrameWriter final : public FrameSink {
 public:
  /// Opens `path` ("-" for stdout); throws InputError "--csv: PATH: ..." when it cannot.
  CsvFrameWriter(const std::string& path, const Emulator& emulator);
  ~CsvFrameWriter() override;
  CsvFrameWriter(const CsvFrameWriter&) = delete;
  CsvFrameWriter& operator=(const CsvFrameWriter&) = delete;

  void on_frame(const FrameRecord& r) override;
  /// Flushes; throws RunError when the data could not be written (disk full...).
  void close();

  /// Column names, in order.
  static std::vector<std::string> columns(const Emulator& emulator);

 private:
  std::FILE* f_ = nullptr;
  bool owned_ = false;
  std::string path_;
  FrameLayout layout_;
  std::vector<double> row_;  ///< the frame packed in the layout's order
  std::vector<char> line_;
};

}  // namespace hybridsim
