#pragma once
// The built-in loop under each way of updating, for the measured-vs-theory tests: one
// definition, so the grids of the tests cannot describe a mechanism differently.
#include "hybridsim/spec/builtin_loop.hpp"

namespace mechtest {

enum class Mech { None, Analog, Filtered, Digital };

inline const char* name(Mech m) {
  switch (m) {
    case Mech::None:
      return "none";
    case Mech::Analog:
      return "analog";
    case Mech::Filtered:
      return "filtered";
    case Mech::Digital:
      return "digital";
  }
  return "?";
}

/// The built-in loop at (a, zeta, aT) with mechanism `mech` (filtered: T_f = T/2), on the
/// exact integrator.
inline hybridsim::LoopSpec make_loop(double a, double zeta, double aT, Mech mech) {
  using namespace hybridsim;
  BuiltinLoopParams p;
  p.a = a;
  p.zeta = zeta;
  LoopSpec s = make_builtin_loop(p);
  s.timing.frame_s = aT / s.a;
  s.update.enabled = mech != Mech::None;
  if (mech == Mech::Filtered) {
    s.update.derivative = Derivative::Filtered;
    s.update.tf_s = 0.5 * s.timing.frame_s;
  }
  if (mech == Mech::Digital) s.update.derivative = Derivative::Digital;
  s.solver.integrator = SolverSpec::Integrator::Exact;
  return s;
}

}  // namespace mechtest
