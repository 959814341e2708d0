#include "hybridsim/spec/loop_spec.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/frame_bounds.hpp"

namespace hybridsim {

const char* to_string(Derivative d) {
  switch (d) {
    case Derivative::Analog:
      return "analog";
    case Derivative::Filtered:
      return "filtered";
    case Derivative::Digital:
      return "digital";
  }
  return "?";
}

const char* to_string(InputSpec::Kind k) {
  switch (k) {
    case InputSpec::Kind::Initial:
      return "initial";
    case InputSpec::Kind::Step:
      return "step";
    case InputSpec::Kind::Impulse:
      return "impulse";
    case InputSpec::Kind::Sine:
      return "sine";
  }
  return "?";
}

const char* to_string(SolverSpec::Integrator i) {
  return i == SolverSpec::Integrator::Cvode ? "cvode" : "exact";
}

const char* to_string(SolverSpec::Method m) { return m == SolverSpec::Method::Adams ? "adams" : "bdf"; }

double LoopSpec::horizon() const {
  if (!update.enabled) return 0.0;
  if (!std::isnan(update.horizon_s)) return update.horizon_s;
  double h = 0.5 * timing.frame_s + dac_delay();
  if (update.derivative == Derivative::Filtered) h += update.tf_s;
  return h;
}

std::int64_t LoopSpec::frames() const {
  // The relative slack keeps duration = N*T (e.g. 10 s at 1.6 ms) from losing a frame
  // to the rounding of the division.
  const double n = std::floor(timing.duration_s / timing.frame_s * (1 + 1e-12));
  // A count past int64 (--duration 1e300s) saturates instead of wrapping negative: the
  // check in validate() must see it as too many.
  if (!(n < 9.2e18)) return std::numeric_limits<std::int64_t>::max();
  return static_cast<std::int64_t>(n);
}

namespace {

[[noreturn]] void fail(const std::string& what) { throw InputError(what); }

std::string num(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

void positive_finite(double v, const char* flag) {
  if (!std::isfinite(v) || v <= 0) fail(std::string(flag) + ": must be a positive duration, got " + num(v));
}

}  // namespace

void validate(const LoopSpec& s) {
  const auto& p = s.patch;
  const std::size_t n = p.n();
  if (n == 0) fail("loop: the analog patch has no states");
  if (p.A.rows() != static_cast<long>(n) || p.A.cols() != static_cast<long>(n))
    fail("loop: A must be " + std::to_string(n) + "x" + std::to_string(n));
  if (p.B.rows() != static_cast<long>(n)) fail("loop: B must have " + std::to_string(n) + " rows");
  if (p.E.size() != static_cast<long>(n))
    fail("loop: input_gain must have " + std::to_string(n) + " entries");
  if (!p.A.allFinite() || !p.B.allFinite() || !p.E.allFinite())
    fail("loop: A, B and input_gain must be finite");
  for (const auto& st : p.states)
    if (!std::isfinite(st.initial)) fail("loop: state '" + st.name + "' has a non-finite initial value");
  if (s.channels.empty()) fail("loop: no ADC channels");
  for (const auto& c : s.channels) {
    if (c.row.size() != static_cast<long>(n))
      fail("loop: channel '" + c.name + "' must read " + std::to_string(n) + " states");
    if (!c.row.allFinite()) fail("loop: channel '" + c.name + "' has non-finite weights");
  }
  if (s.functions.size() != p.m())
    fail("loop: " + std::to_string(s.functions.size()) + " functions but B has " + std::to_string(p.m()) +
         " DAC columns (one function drives one DAC)");
  for (const auto& f : s.functions) {
    if (f.inputs.size() != f.table.inputs())
      fail("loop: function '" + f.table.name() + "' has " + std::to_string(f.inputs.size()) +
           " inputs but its table has " + std::to_string(f.table.inputs()));
    for (auto k : f.inputs)
      if (k >= s.channels.size())
        fail("loop: function '" + f.table.name() + "' reads a channel that does not exist");
  }

  const double T = s.timing.frame_s;
  positive_finite(T, "--frame");
  positive_finite(s.timing.duration_s, "--duration");
  if (T > s.timing.duration_s)
    fail("--frame: the frame (" + num(T) + " s) is longer than the run (--duration " +
         num(s.timing.duration_s) + " s)");
  if (s.frames() > kMaxFrames)
    fail("--duration: too many frames (" + num(s.timing.duration_s / T) + " frames of " + num(T) +
         " s; at most 2^40 = " + std::to_string(kMaxFrames) + ")");
  // kMaxAT (frame_bounds.hpp): the theory's precision, and no sampled-data loop past it.
  if (std::isfinite(s.a) && s.a * T > kMaxAT)
    fail("--frame: aT = " + num(s.a * T) + " is beyond " + num(kMaxAT) + " (the frame spans " +
         num(s.a * T / (2 * M_PI)) + " cycles of the loop)");
  if (std::isfinite(s.a) && s.a > 0 && s.a * T < kMinAT)
    fail("--frame: aT = " + num(s.a * T) + " is below " + num(kMinAT) + " (" + kMinATWhy + ")");
  const double D = s.dac_delay();
  if (!std::isnan(s.timing.dac_delay_s)) positive_finite(s.timing.dac_delay_s, "--dac-delay");
  if (D > T * (1 + 1e-12)) fail("--dac-delay: " + num(D) + " s is longer than the frame (" + num(T) + " s)");
  if (!std::isfinite(s.adc.conversion_time_s) || s.adc.conversion_time_s < 0)
    fail("--conversion-time: must be >= 0, got " + num(s.adc.conversion_time_s));
  const double conv_all = s.adc.conversion_time_s * static_cast<double>(s.channels.size());
  if (conv_all > D * (1 + 1e-12))
    fail("--conversion-time: converting " + std::to_string(s.channels.size()) + " channels takes " +
         num(conv_all) + " s, more than the DAC delay (" + num(D) + " s)");
  if (s.update.enabled && !std::isnan(s.update.horizon_s) &&
      (!std::isfinite(s.update.horizon_s) || s.update.horizon_s < 0))
    fail("--horizon: must be >= 0, got " + num(s.update.horizon_s));
  if (!std::isfinite(s.update.tf_s) || s.update.tf_s < 0)
    fail("--tf: must be >= 0, got " + num(s.update.tf_s));
  if (s.update.enabled && s.update.derivative == Derivative::Filtered && s.update.tf_s <= 0)
    fail("--tf: the filtered derivative needs a positive T_f");
  if (s.adc.bits < 0 || s.adc.bits > 32)
    fail("--adc-bits: must be 1..32 (0 = off), got " + std::to_string(s.adc.bits));
  if (s.dac.bits < 0 || s.dac.bits > 32)
    fail("--dac-bits: must be 1..32 (0 = off), got " + std::to_string(s.dac.bits));
  if (!std::isfinite(s.adc.range) || s.adc.range <= 0)
    fail("--adc-range: must be positive, got " + num(s.adc.range));
  if (!std::isfinite(s.dac.range) || s.dac.range <= 0)
    fail("--dac-range: must be positive, got " + num(s.dac.range));
  if (!std::isfinite(s.adc.noise_rms) || s.adc.noise_rms < 0)
    fail("--noise: must be >= 0, got " + num(s.adc.noise_rms));
  if (!std::isfinite(s.input.amplitude)) fail("--amplitude: must be finite");
  if (s.input.kind == InputSpec::Kind::Sine &&
      (!std::isfinite(s.input.freq_rad_s) || s.input.freq_rad_s <= 0))
    fail("--input-freq: a sine input needs a positive frequency");
  const double rtol = s.solver.effective_rtol(), atol = s.solver.effective_atol();
  if (!(rtol > 0 && rtol < 1)) fail("--rtol: must be in (0, 1), got " + num(rtol));
  if (!(atol > 0 && std::isfinite(atol))) fail("--atol: must be positive, got " + num(atol));
  if (s.solver.integrator == SolverSpec::Integrator::Exact && p.rhs)
    fail("--integrator: exact needs a linear patch; this loop has a nonlinear right-hand side");
  if (!s.dac.initial.empty() && s.dac.initial.size() != s.functions.size())
    fail("dac.initial: " + std::to_string(s.dac.initial.size()) + " values for " +
         std::to_string(s.functions.size()) + " DACs");
  for (double v : s.dac.initial)
    if (!std::isfinite(v)) fail("dac.initial: not a finite number");
  if (s.solver.integrator == SolverSpec::Integrator::Exact && p.equations)
    fail(std::string("--integrator: exact needs a linear patch; this loop's analog side is ") +
         (p.equations->fmu ? "an FMU" : "\"equations\"") + " (use cvode, the default)");
  if (p.equations && s.input.kind == InputSpec::Kind::Impulse)
    fail(
        "--input: an impulse is a jump of the states along a linear input column; this loop's input "
        "enters through its equations (use step, sine or the states' initial values)");
}

}  // namespace hybridsim
