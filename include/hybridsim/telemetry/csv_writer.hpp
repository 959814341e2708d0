#pragma once
// Per-frame CSV output (format in README): one header row, one row per frame.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/telemetry/frame_layout.hpp"
#include "hybridsim/telemetry/pending_file.hpp"

namespace hybridsim {

/// What became of a CSV output (the summary JSON's "outputs.csv").
struct CsvOutcome {
  std::string path;            ///< where the rows are: the file, or PATH.partial after a failure
  std::int64_t rows = 0;       ///< complete rows in it (every one whole: a cut row is removed)
  std::int64_t rows_lost = 0;  ///< frames that could not be written
  std::string error;           ///< "": every frame written and the file in place
  bool ok() const { return error.empty(); }
};

/// Writes every frame as a CSV row: frame, t, the analog states at the sample instant
/// (before quantization), per channel <ch>_raw, <ch>_adc, <ch>_upd, per function <F>
/// (table output), and the DAC outputs (`dac`, or dac_<F> with several). Doubles are
/// written in shortest round-trip form, so the file reproduces the run exactly.
/// The rows go to PATH.partial, renamed PATH by close() (pending_file.hpp): a PATH.partial
/// left behind is a run that was killed or lost rows. Rows are written whole, 64 KiB at a
/// time; after a failed write (disk full) the file is cut back to its last whole row and
/// the rest of the run's frames are counted as lost, not written.
class CsvFrameWriter final : public FrameSink {
 public:
  /// Opens `path` ("-" for stdout); throws InputError "--csv: PATH: ..." when it cannot.
  CsvFrameWriter(const std::string& path, const Emulator& emulator);
  ~CsvFrameWriter() override;
  CsvFrameWriter(const CsvFrameWriter&) = delete;
  CsvFrameWriter& operator=(const CsvFrameWriter&) = delete;

  void on_frame(const FrameRecord& r) override;
  /// Flushes and renames the file into place; never throws: the outcome says what was lost.
  /// Destroyed without close(), the rows so far stay in PATH.partial.
  CsvOutcome close();

  /// Column names, in order.
  static std::vector<std::string> columns(const Emulator& emulator);

 private:
  void flush();

  std::unique_ptr<PendingFile> file_;
  bool closed_ = false;
  FrameLayout layout_;
  std::vector<double> row_;  ///< the frame packed in the layout's order
  std::vector<char> line_;
  std::vector<char> buf_;  ///< whole rows not yet written
  std::size_t used_ = 0;
  bool header_pending_ = true;  ///< the buffer starts with the header row
  std::int64_t rows_buffered_ = 0, rows_written_ = 0, rows_lost_ = 0;
  CsvOutcome outcome_;
};

}  // namespace hybridsim
