#pragma once
// Where the paper's own results apply to a loop: its series (3.3/3.4, 4.1/4.2, as
// corrected in shared/paper/NOTES.md) and the numbers its text quotes.
#include <optional>
#include <string>

#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// A prediction in the paper's convention.
struct PaperFigures {
  std::string source;                                            ///< "series 3.3/3.4", "paper's text", ...
  double freq_ratio = std::numeric_limits<double>::quiet_NaN();  ///< NaN: not given
  double zeta_hat = std::numeric_limits<double>::quiet_NaN();
  std::string note;
};

/// The series for `spec` when the paper's analysis covers it: the built-in loop, sample-
/// hold, a DAC delay of one frame, no quantization or noise, and either no updating
/// (3.3/3.4) or updating with analog derivatives and h = 1.5T (4.1/4.2).
std::optional<PaperFigures> paper_series(const LoopSpec& spec);

/// The number the paper's text quotes for this very case (zeta = 0.2 and aT = 0.1 with
/// and without updating; aT = 0.01 without), if any.
std::optional<PaperFigures> paper_quote(const LoopSpec& spec);

}  // namespace hybridsim
