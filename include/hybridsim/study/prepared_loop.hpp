#pragma once
// The first step of every study of a loop (run, theory, require, sweep, the HIL plant and
// its digital side, the Python module): a loop with equations brought to its operating
// point and linearised there, the theory of that linear loop, and the mode and channel a
// run is measured on. One function does it, so that `plant --loop` starts where `run
// --loop` starts and both are compared with the same theory.
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hybridsim/analysis/loop_modes.hpp"
#include "hybridsim/spec/linearise.hpp"
#include "hybridsim/spec/loop_spec.hpp"
#include "hybridsim/theory/theory.hpp"

namespace hybridsim {

/// What prepare() needs beyond the loop.
struct PrepareOptions {
  /// The operating point: named states and parameters of a loop with equations, or channel
  /// values (the tables' linearisation point) of a linear loop. Empty: the loop file's
  /// trim (or its trim solve) for equations, the origin for a linear loop.
  std::vector<std::pair<std::string, double>> op;
  std::string op_origin = "--op";  ///< names `op` in messages
  /// The mode a run is measured and compared on: its number, 1-based (theory --loop lists
  /// them); empty: the dominant one.
  std::string mode;
  std::string mode_origin = "--mode";
  /// The channel a run is measured on: its name or index; empty: channel 0.
  std::string channel;
  std::string channel_origin = "--measure-channel";
  /// Where the loop came from ("--loop F", "--table G"), for the message of a theory that
  /// the loop's values defeat (a table entry of 1e308).
  std::string loop_origin;
};

/// A loop ready to run and to compare with its theory.
struct PreparedLoop {
  /// The loop that runs: a loop with equations with its parameters and DACs at the
  /// operating point (at_operating_point), started at the trim plus the file's
  /// trim.perturb when it has one, else at the states' "initial" values; any other loop
  /// as given.
  LoopSpec run;
  /// For a loop with equations, where `run` starts, in words: "the states' initial values:
  /// th = 0.9, w = 0" or "the operating point plus trim.perturb: ..."; else empty.
  std::string start;
  /// The run starts exactly at its operating point and has no input: nothing moves, and
  /// there is nothing to measure (judge() says so rather than fit rounding noise).
  bool at_rest = false;
  /// When the start lies close to a large operating point, `run`'s CVODE tolerances are
  /// scaled down to the deviation (the error a run measures); this says by how much.
  std::string tolerance_note;
  /// The loop the theory analyses: the linearisation at the operating point, or `run`.
  LoopSpec linear;
  std::optional<OperatingPoint> op;   ///< for a loop with equations
  LinearisationReport linearisation;  ///< for a loop with equations
  /// Of `linear`, its dominant mode's root (by the continuation, `tracked`) as principal.
  TheoryResult full_theory;
  /// The modes of the continuous loop (slowest first).
  std::vector<LoopMode> modes;
  /// Every mode's hybrid root at the loop's frame by continuation in T (track_modes): the
  /// one rule, in theory, sweep, require and run --mode, for which root is a mode's. For a
  /// loop file or when a mode was asked for; empty (T = 0) for the built-in loop, whose
  /// single mode is full_theory's principal root.
  TrackedPoint tracked;
  /// PrepareOptions::mode's mode, when one was asked for.
  std::optional<LoopMode> mode;
  /// The theory the run is judged against: full_theory, or re-expressed for `mode` (its
  /// hybrid root found by continuation in T).
  TheoryResult theory;
  std::size_t channel = 0;  ///< the measured channel's index
  /// The measured channel's value at the operating point (a trimmed loop rests there):
  /// samples are recorded as deviations from it.
  double channel_offset = 0;
};

/// Brings `spec` to its operating point, linearises it, analyses the result and picks the
/// mode and channel. Throws InputError naming the option (op_origin, mode_origin,
/// channel_origin) or the loop's own key, RunError for a theory the loop defeats.
PreparedLoop prepare(const LoopSpec& spec, const PrepareOptions& opt = {});

/// The linear loop of `spec` at its operating point (as prepare() finds it), for the
/// studies that need only that (require, sweep): `spec` itself when it has no equations
/// (then `op`, channel values, may only be empty). `op_report`, when given, receives the
/// operating point and the linearisation's report.
LoopSpec linear_loop(const LoopSpec& spec, const std::vector<std::pair<std::string, double>>& op = {},
                     const std::string& op_origin = "--op",
                     std::pair<OperatingPoint, LinearisationReport>* op_report = nullptr);

/// The continuous modes of a linear loop as the frame-rate searches number them (the loop
/// without updating: the modes do not depend on the frame), for their --mode range.
std::vector<LoopMode> continuous_modes_of(const LoopSpec& linear, double tf_ratio,
                                          const TheoryOptions& opt = {});

/// A channel by name, or by index when `text` is a number; throws InputError naming
/// `origin` and the loop's channels.
std::size_t channel_index(const std::string& text, const LoopSpec& spec, const std::string& origin);

}  // namespace hybridsim
