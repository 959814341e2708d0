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
  if (prepared_.mode) fit.s_ideal = prepared_.mode->s;  // the fit picks the fitted mode nearest it
  RunVerdict v;
  v.measured = measure(response_, T, theory.a, theory.zeta, fit);
  Measurement& m = v.measured;
  if (m.diverged_frame < 0 && (m.divergent || !r.completed)) m.diverged_frame = response_.left_adc_range_at();
  v.failed = !r.completed && !r.stopped_by_signal;
  if (v.failed) m.divergent = true;
  // A response that grows without reaching the divergence bound is diverging too (README:
  // divergence exits 1): the fitted mode is outside the unit circle.
  if (r.completed && m.divergent) {
    if (response_.diverged_at() >= 0) {
      v.diverged = "diverged at frame " + std::to_string(m.diverged_frame) + ": " + m.message;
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
