#pragma once
// The documents of a study, as `--json` writes them and the Python results' to_dict()
// return them: one builder for the CLI and the library, so the two cannot disagree.
#include <complex>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hybridsim/study/loop_run.hpp"
#include "hybridsim/study/prepared_loop.hpp"

namespace hybridsim {

/// A continuous mode (T -> 0) beside its hybrid root, followed by continuation in T from
/// the continuous loop (sigma + i omega of its z-root; NaN when no root is left for it),
/// as theory --loop lists them.
struct ModePair {
  std::complex<double> s;      ///< continuous
  std::complex<double> s_hat;  ///< hybrid
  double z_abs = 0;
};

/// One ModePair per continuous pair (Im s >= 0) of p.full_theory, in its order, each
/// mode's hybrid root from p.tracked.
std::vector<ModePair> pair_modes(const PreparedLoop& p);

/// -Re s / |s| (1 at s = 0).
double mode_zeta(std::complex<double> s);

/// theory.{exact, series, paper} (series / paper null where the paper has nothing): the
/// exact theory with its verdict and root conditions, the paper's series and quoted numbers.
nlohmann::json theory_json(const LoopSpec& spec, const TheoryResult& t);

/// `theory --json`: {"config", "theory"}, and for a loop with equations "operating_point",
/// "linearisation" (A, B, E, channels, max_relative_error, warnings) and "modes" too.
/// `spec`: the loop as given (before its operating point).
nlohmann::json theory_document(const LoopSpec& spec, const PreparedLoop& p);

/// `run --json` without its outputs and LCM parts: the summary (config, run), "measured",
/// "measured_from" (channel, mode), "theory", and the run's error when it diverged.
nlohmann::json run_document(const LoopRun& run, const RunStats& r, const RunVerdict& v);

}  // namespace hybridsim
