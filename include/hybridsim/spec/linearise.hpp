#pragma once
// Trim and linearisation of a loop whose analog side is written as equations: the point
// the loop rests at (given, or solved for x' = 0 with the DACs at the tables' values of
// the sampled equilibrium), and the linear patch (A, B, E, channel rows) there, which the
// Z-transform theory and the frame-rate requirements analyse. docs/loop-file.md has the
// rules (step sizes, tolerances, what is refused).
#include <string>
#include <utility>
#include <vector>

#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// A point of a loop with equations: its patch states, the DAC outputs the tables give
/// there, the channel values the tables are linearised at, and the parameters (a trim may
/// solve for some of them). f = 0 and t = 0: the loop at rest before its input.
struct OperatingPoint {
  std::vector<double> x;         ///< patch states, in the patch's order
  std::vector<double> u;         ///< DAC outputs u_j = table_j(channels)
  std::vector<double> channels;  ///< channel values v_k at x
  std::vector<double> params;    ///< parameter values, in the model's order
  std::vector<double> xdot;      ///< x' at the point (0 for the trimmed states)
  std::string how;               ///< "given", "trim" (Newton) or "initial"
  int iterations = 0;            ///< Newton iterations of a trim
};

/// What the numerical Jacobians cost and how far to trust them.
struct LinearisationReport {
  /// Largest estimated error of an entry of [A B E] (from the difference between the
  /// central differences at h and 2h), relative to the largest entry of its row.
  double max_relative_error = 0;
  std::vector<std::string> warnings;  ///< entries whose two estimates disagree beyond 1e-6
};

/// The loop's point with the named states (and parameters) at `values` and every other
/// state at its initial value; the DAC outputs follow from the tables. Throws InputError
/// naming an unknown name (`what` prefixes messages, e.g. "--op").
OperatingPoint operating_point_at(const LoopSpec& spec,
                                  const std::vector<std::pair<std::string, double>>& values,
                                  const std::string& what);

/// Solves spec.trim (x' = 0 for trim.zero by varying trim.free; defaults: every state,
/// solved for by all states) by damped Newton with a central-difference Jacobian, from the
/// initial values. Throws InputError when the Jacobian is singular or Newton does not
/// converge (naming the residual and where it stopped).
OperatingPoint trim(const LoopSpec& spec);

/// The operating point the file asks for: trim.at when given, else the trim solve when the
/// file has "trim", else the solve with the defaults.
OperatingPoint default_operating_point(const LoopSpec& spec);

/// The linear loop at `op`, in deviations from it: patch.equations removed, A = dg/dx,
/// B = dg/du, E = dg/df by central differences (parameters at op.params), expression
/// channels' rows = their gradients, each table replaced by its linearisation at
/// op.channels (FunctionTable::gradient: the slope of the cell), the states' initial
/// values = trim.perturb (0 where it names none), as at_operating_point() starts. analyze() of the result
/// needs no operating point, and the result runs like any linear loop. A linear loop (no equations) keeps its
/// patch; only its tables are linearised at op.channels.
LoopSpec linearise(const LoopSpec& spec, const OperatingPoint& op, LinearisationReport* report = nullptr);

/// The nonlinear loop started at `op`: states' initial values op.x plus trim.perturb, the
/// parameters at op.params (a trim may have solved for some), the DACs holding op.u until
/// the first result (dac.initial). For runs against the theory
/// of linearise(spec, op).
LoopSpec at_operating_point(const LoopSpec& spec, const OperatingPoint& op);

}  // namespace hybridsim
