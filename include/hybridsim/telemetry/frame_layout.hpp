#pragma once
// One frame's values in the one order every telemetry form uses: the LCM messages
// (frame_t, frame_batch_t), the publisher's queue, the log reader, both CSV writers and
// the log analysis. state[nstates], then raw, adc, updated [nchannels each], then
// function_value, dac [nfunctions each] (docs/messages.md).
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "hybridsim/emulator/emulator.hpp"

namespace hybridsim {

/// The shape of a frame's values and where each part sits in a packed row.
struct FrameLayout {
  /// The parts of a row, in order (the LCM messages' field order).
  enum Part { State, Raw, Adc, Updated, Function, Dac, kParts };

  std::size_t nstates = 0, nchannels = 0, nfunctions = 0;

  /// The layout of `emulator`'s frames.
  static FrameLayout of(const Emulator& emulator);

  std::size_t size(Part p) const { return p == State ? nstates : p <= Updated ? nchannels : nfunctions; }
  std::size_t offset(Part p) const {
    std::size_t o = 0;
    for (int q = State; q < p; ++q) o += size(static_cast<Part>(q));
    return o;
  }
  std::size_t width() const { return nstates + 3 * nchannels + 2 * nfunctions; }
  bool same_shape(const FrameLayout& o) const {
    return nstates == o.nstates && nchannels == o.nchannels && nfunctions == o.nfunctions;
  }

  /// A value of a row: part `part`, the k-th of its size(part).
  struct Field {
    Part part;
    std::size_t k;
  };
  /// The value in CSV field f (0 <= f < width(); the fields after frame and t): the
  /// states, per channel its raw, adc and updated values, then the functions and the DACs.
  /// The one definition of that order: csv_columns names the fields by it, put_csv_fields
  /// writes them by it, and a log's frames are read out by it (lcm_log.hpp FrameColumn).
  Field csv_field(std::size_t f) const {
    if (f < nstates) return {State, f};
    f -= nstates;
    if (f < 3 * nchannels) return {static_cast<Part>(Raw + f % 3), f / 3};
    f -= 3 * nchannels;
    return f < nfunctions ? Field{Function, f} : Field{Dac, f - nfunctions};
  }
  /// Where a field sits in a packed row.
  std::size_t index(Field v) const { return offset(v.part) + v.k; }

  /// Writes `r`'s values into `row` (width() doubles), in the layout's order.
  void pack(const FrameRecord& r, double* row) const;
  /// Copies each part of `row` into parts[p] (an LCM message's six arrays).
  void unpack(const double* row, const std::array<std::vector<double>*, kParts>& parts) const;
};

/// The names a frame's columns are built from: states (the patch's, then any filtered
/// differentiator's w_<channel>), channels, functions.
struct FrameNames {
  std::vector<std::string> states, channels, functions;
};
FrameNames frame_names(const Emulator& emulator);

/// The CSV columns of a frame (README): frame, t, the states, per channel <ch>_raw, <ch>_adc,
/// <ch>_upd, per function <F>, and the DAC outputs (dac, or dac_<F> with several). Missing
/// names become x<i>, ch<k>, F<k>.
std::vector<std::string> csv_columns(const FrameLayout& layout, const FrameNames& names);

/// Appends a packed row's CSV fields in csv_columns' order (after frame and t), each
/// followed by a comma, doubles in shortest round-trip form; returns the new end.
char* put_csv_fields(const FrameLayout& layout, const double* row, char* p, char* end);

}  // namespace hybridsim
