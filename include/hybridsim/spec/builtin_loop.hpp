#pragma once
// The paper's loop x'' = -(2 zeta a x' + a^2 x) + f(t) as a LoopSpec: two integrators
// (x, xdot), ADC channels x then xdot, one function F(x, xdot) driving one DAC into xdot'.
#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// Parameters of the built-in loop.
struct BuiltinLoopParams {
  double a = 2 * 3.14159265358979323846;  ///< undamped natural frequency, rad/s
  double zeta = 0.2;
  double x0 = 1.0;     ///< x(0)
  double xdot0 = 0.0;  ///< x'(0)
  InputSpec input;     ///< sizes the table range
};

/// The analog patch, channels and the tabulated F(x, xdot) = 2 zeta a xdot + a^2 x on a
/// uniform grid wide enough for the run (bilinear interpolation is exact on it anyway;
/// the extrapolation is linear). Timing, converters, update, solver keep their defaults.
LoopSpec make_builtin_loop(const BuiltinLoopParams& p);

/// Replaces the built-in loop's function by a user table whose axes are named after
/// channels ("x", "xdot"); throws InputError naming the table otherwise.
void use_table(LoopSpec& spec, FunctionTable table);

}  // namespace hybridsim
