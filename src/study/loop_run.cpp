#include "hybridsim/study/loop_run.hpp"

#include <cmath>
#include <sstream>

namespace hybridsim {

LoopRun::LoopRun(const PreparedLoop& prepared)
    : prepared_(prepared), emulator_(prepared.run), response_(emulator_.spec(), prepared.channel) {
  response_.set_offset(prepared.channel_offset);
}

RunStats LoopRun::run(FrameSink* sinks, const RunClock& clock) {
  TeeSink tee;
  tee.add(sinks);
  tee.add(&response_);  // last: it throws at the divergence bound, after the others got the frame
  if (!clock.realtime) {
    emulator_.set_stop(clock.stop);
    RunStats r = emulator_.run(&tee);
    emulator_.set_stop(nullptr);
    return r;
  }
  RealtimeOptions o = *clock.realtime;
  if (clock.stop) o.stop = clock.stop;
  return run_realtime(emulator_, &tee, o);
}

RunVerdict LoopRun::judge(const RunStats& r) const {
  const TheoryResult& theory = prepared_.theory;
  const double T = emulator_.spec().frame();
  ModeFitOptions fit;
  if (prepared_.mode) {
    fit.s_ideal = prepared_.mode->s;  // the fit picks the fitted mode nearest it
    // ... and reports it as this mode only when it is nearer this mode than any other.
    for (const LoopMode& o : prepared_.modes)
      if (o.number != prepared_.mode->number) fit.other_modes.push_back(o.s);
  }
  RunVerdict v;
  v.measured = measure(response_, T, theory.a, theory.zeta, fit);
  Measurement& m = v.measured;
  // The frame a diverging response first left the ADC range, as the CSV shows it (the fit's
  // own divergence sample is where it passed 1e6, many frames later).
  if (m.divergent || response_.diverged_at() >= 0) m.diverged_frame = response_.left_adc_range_at();
  if (prepared_.mode && !m.ok && m.message.find("is not seen in this record") != std::string::npos)
    m.message += "; measure it on a channel it shows in (--measure-channel)";
  if (prepared_.at_rest && !m.divergent && response_.diverged_at() < 0) {
    // Nothing moved the loop off its operating point: what the fit saw is rounding.
    m.ok = false;
    m.message =
        "nothing to measure: the run starts at its operating point and has no input (give the states' "
        "\"initial\" values off it, \"trim\": {\"perturb\": ...}, or --input)";
  }
  v.failed = !r.completed && !r.stopped_by_signal;
  if (v.failed && response_.diverged_at() < 0 && !m.divergent) {
    // Stopped by something else than a growing response (a NaN in an equation, a solver
    // failure): nothing measured, and the reason is the run's, not "diverged".
    m.ok = false;
    m.message = "not measured: the run stopped at frame " + std::to_string(r.frames) + " (" + r.error + ")";
  } else if (v.failed) {
    m.divergent = true;
  }
  // A response that grows without reaching the divergence bound is diverging too (README:
  // divergence exits 1): the fitted mode is outside the unit circle.
  if (r.completed && m.divergent) {
    if (response_.diverged_at() >= 0) {
      v.diverged = "diverged at frame " + std::to_string(response_.diverged_at()) + ": " + m.message;
    } else {
      // No bound stopped the run: it went on to its end, and the verdict comes from the
      // fitted growing mode, so say that and where the response first left the range.
      std::ostringstream os;
      os << "diverging: the fitted mode grows (sigma " << m.sigma << " 1/s, |z| " << std::exp(m.sigma * T)
         << ")";
      if (response_.left_adc_range_at() >= 0)
        os << "; the response first left the ADC range at frame " << response_.left_adc_range_at();
      os << "; all " << r.frames << " frames written";
      v.diverged = os.str();
    }
  }
  if (m.ok && !m.oscillatory && m.real_roots.size() == 1 && theory.split && theory.real_roots.size() == 2)
    v.note = "second real root not resolved by the fit (the theory has two)";
  return v;
}

}  // namespace hybridsim
