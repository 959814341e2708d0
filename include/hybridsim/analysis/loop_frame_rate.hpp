#pragma once
// "What frame rate does my loop need", for any loop: per mode of the continuous loop and
// per updating mechanism, the largest frame time that keeps the mode's frequency and
// damping errors (its hybrid root against its continuous root, the paper's convention)
// within a bound, and the frame at which the loop loses its stability. For the paper's
// loop it gives required_frame_rate()'s answers (tested).
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/analysis/loop_modes.hpp"
#include "hybridsim/spec/frame_bounds.hpp"
#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// A frame-rate requirement on a loop.
struct LoopFrameRateQuery {
  double max_error = 0.01;  ///< the bound on both errors (fraction)
  DampingErrorKind damping = DampingErrorKind::Relative;
  double tf_ratio = 0.5;
  std::vector<Mechanism> mechanisms = all_mechanisms();
  std::vector<int> modes;  ///< mode numbers (1-based); empty: every mode
  /// The scan: T from aT_min / (fastest |s|) to aT_max / (slowest |s|), log grid; each
  /// mode is judged from the frame where its own |s| T reaches aT_min (the frames before
  /// only carry its continuation). aT_min: as short a frame as the theory resolves.
  double aT_min = kMinAT;
  double aT_max = 20.0;
  int points_per_decade = 48;
  TheoryOptions theory;  ///< the operating point the tables are linearised at
};

/// The answer for one mode and one mechanism.
struct LoopModeAnswer {
  int mode = 0;  ///< number
  Mechanism mechanism = Mechanism::None;
  /// false: the bound means nothing for this mode (neutral, or a relative damping bound
  /// on an undamped pair); `note` says why.
  bool applicable = true;
  bool found = false;      ///< the smallest frame scanned meets the bound
  bool unbounded = false;  ///< the bound holds over the whole scan
  double max_frame_s = std::numeric_limits<double>::quiet_NaN();
  double max_aT = std::numeric_limits<double>::quiet_NaN();  ///< |s| max_frame_s
  double frames_per_s = std::numeric_limits<double>::quiet_NaN();
  double frames_per_radian = std::numeric_limits<double>::quiet_NaN();  ///< 1 / (|s| T)
  double frames_per_cycle = std::numeric_limits<double>::quiet_NaN();   ///< 2 pi / (|s| T)
  std::string limited_by;  ///< "frequency", "damping", "stability", "no oscillatory pair"
  double freq_error = std::numeric_limits<double>::quiet_NaN();     ///< at max_frame_s
  double damping_error = std::numeric_limits<double>::quiet_NaN();  ///< at max_frame_s
  /// The loop's (not the mode's): the first frame where it loses its stability.
  double stability_limit_frame_s = std::numeric_limits<double>::quiet_NaN();
  std::string stability_note;
  std::string note;
};

/// Every mode of the loop and the answers (requested modes x mechanisms, mode-major).
struct LoopFrameRate {
  std::string loop;
  std::vector<LoopMode> modes;
  std::vector<LoopModeAnswer> answers;
};

/// Searches `spec` (its patch, channels, tables and converters; frame and updating set by
/// apply_mechanism). Throws InputError for a bad query ("--max-error: ...", "--mode: ...").
LoopFrameRate required_frame_rate(const LoopSpec& spec, const LoopFrameRateQuery& q);

/// Parses "--mode": "all" (empty list) or a mode number 1..n; throws InputError naming
/// the flag and the range.
std::vector<int> parse_mode_choice(const std::string& text, std::size_t n_modes, const std::string& flag);

/// {"loop", "bound": {...}, "modes": [{number, name, kind, s: {re, im}, freq_hz, zeta,
///  mechanisms: [{name, applicable, found, unbounded, max_frame_s, frames_per_s, max_aT,
///  frames_per_radian, frames_per_cycle, limited_by, freq_error, damping_error,
///  stability_limit_frame_s, stability_note, note}]}]} (only the modes asked for).
nlohmann::json loop_frame_rate_json(const LoopFrameRateQuery& q, const LoopFrameRate& r);

}  // namespace hybridsim
