#pragma once
// `sweep --loop`: each mode's hybrid errors over a grid of frame times, per updating
// mechanism, for any loop. The modes' hybrid roots are followed by continuation in T from
// a tiny frame through the grid (ModeTracker), the same way require --loop follows them.
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/analysis/loop_modes.hpp"
#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// What to sweep on a loop.
struct LoopSweepOptions {
  std::vector<double> frames_s;  ///< frame times, s (any order; computed in increasing order)
  std::vector<Mechanism> mechanisms = all_mechanisms();
  double tf_ratio = 0.5;
  std::vector<int> modes;  ///< 1-based; empty: every mode
  TheoryOptions theory;
};

/// One mode of the loop at one frame and mechanism. Errors are signed, in the paper's
/// convention against the mode's continuous root s: freq_err_pct = 100 (omega^/Im s - 1)
/// (pairs whose hybrid root is complex), zeta_err = -sigma^/|s| - zeta.
struct LoopSweepPoint {
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  double frame_s = 0;
  Mechanism mechanism = Mechanism::None;
  int mode = 0;
  double aT = nan;  ///< |s| T of the mode
  bool stable = false;
  bool marginal = false;
  double max_abs_root = nan;
  bool has_root = false;            ///< continuation found a root for the mode
  bool oscillatory = false;         ///< the mode's hybrid root is complex
  double sigma = nan, omega = nan;  ///< of the mode's hybrid root, 1/s, rad/s
  double freq_ratio = nan, zeta_hat = nan;
  double freq_err_pct = nan, zeta_err = nan;
};

/// Validates (frames > 0 and finite, distinct; mechanisms non-empty; tf_ratio > 0; mode
/// numbers in range) and computes mode-major within each frame: points ordered by frame
/// (increasing), mechanism (the options' order), then mode. Throws InputError naming
/// --frame, --mechanisms, --tf-ratio or --mode.
std::vector<LoopSweepPoint> run_loop_sweep(const LoopSpec& spec, const std::vector<LoopMode>& modes,
                                           const LoopSweepOptions& o);

/// CSV: frame_s, mechanism, mode, aT, stable, max_abs_root, oscillatory, sigma, omega,
/// freq_ratio, zeta_hat, freq_err_pct, zeta_err (empty cells where not defined).
void write_loop_sweep_csv(std::ostream& os, const std::vector<LoopSweepPoint>& pts);

/// {"loop", "sweep": {frames_s[], mechanisms[], tf_ratio}, "conventions": {...}, "modes":
///  [{number, name, kind, s: {re, im}, freq_hz, zeta}], "points": [{frame_s, mechanism, mode,
///  aT, stable, stability, max_abs_root, root: null | {sigma, omega, oscillatory}, freq_ratio,
///  zeta_hat, freq_err_pct, zeta_err}]}
nlohmann::json loop_sweep_json(const std::string& loop, const std::vector<LoopMode>& modes,
                               const LoopSweepOptions& o, const std::vector<LoopSweepPoint>& pts);

}  // namespace hybridsim
