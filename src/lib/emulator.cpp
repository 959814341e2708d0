#include "hybridsim/emulator.hpp"

#include <chrono>
#include <cstring>

#include "hybridsim/errors.hpp"

namespace hybridsim {

namespace {
const LoopSpec& validated(const LoopSpec& s) {
  validate(s);
  return s;
}
}  // namespace

Emulator::Emulator(LoopSpec spec) : spec_(std::move(spec)), model_(validated(spec_)), schedule_(spec_) {
  xdot_.assign(model_.states(), 0.0);
  x_frame_.assign(model_.states(), 0.0);
}

Emulator::~Emulator() = default;

void Emulator::start() {
  digital_ = std::make_unique<DigitalComputer>(spec_);
  integrator_ = spec_.solver.integrator == SolverSpec::Integrator::Exact
                    ? make_exact_integrator(model_, spec_, schedule_)
                    : make_cvode_integrator(model_, spec_.solver, schedule_);
  integrator_->start(0.0, model_.initial_state().data(), digital_->outputs(-1));
  frame_ = 0;
}

void Emulator::analog_sample(double t, const std::vector<FrameEvent>& events, double* raw, double* feed) {
  const double* x = integrator_->state();
  const bool need_derivative = model_.analog_horizon() != 0.0;
  bool have_derivative = false;
  std::size_t i = 0;
  for (const FrameEvent& ev : events) {
    if (ev.kind != FrameEvent::Kind::Sample) continue;
    // Sampled just before any DAC change at this instant: the derivative sees the DAC
    // value still held.
    if (need_derivative && !have_derivative) {
      model_.derivative(t, x, integrator_->dac(), xdot_.data());
      have_derivative = true;
    }
    raw[i] = model_.channel_value(ev.channel, x);
    feed[i] = need_derivative ? model_.adc_feed(ev.channel, x, xdot_.data()) : raw[i];
    ++i;
  }
}

void Emulator::step(FrameSink* sink, const TraceFn& trace) {
  const std::int64_t n = frame_;
  const auto& instants = schedule_.instants();
  const std::size_t N = model_.states();
  double raw[64], feed[64];
  for (std::size_t i = 0; i < instants.size(); ++i) {
    const double t = schedule_.time(n, i);
    if (i == 0 && sink) std::memcpy(x_frame_.data(), integrator_->state(), N * sizeof(double));
    const auto& events = instants[i].events;
    // Samples come before the DAC event at the same instant (FrameSchedule's order).
    std::size_t nsamples = 0;
    for (const FrameEvent& ev : events) nsamples += ev.kind == FrameEvent::Kind::Sample;
    if (nsamples) {
      std::vector<double> big_raw, big_feed;
      double* r = raw;
      double* f = feed;
      if (nsamples > 64) {
        big_raw.resize(nsamples);
        big_feed.resize(nsamples);
        r = big_raw.data();
        f = big_feed.data();
      }
      analog_sample(t, events, r, f);
      std::size_t k = 0;
      for (const FrameEvent& ev : events) {
        if (ev.kind != FrameEvent::Kind::Sample) continue;
        digital_->sample(ev.channel, r[k], f[k]);
        if (trace) trace({TraceEvent::Kind::Sample, t, n, ev.channel, f[k]});
        ++k;
      }
    }
    for (const FrameEvent& ev : events) {
      if (ev.kind != FrameEvent::Kind::Dac) continue;
      const double* u = digital_->outputs(n - schedule_.dac_lag());
      integrator_->set_dac(u);
      if (trace) {
        trace({TraceEvent::Kind::Dac, t, n, 0, u[0]});
        trace({TraceEvent::Kind::Restart, integrator_->stats().last_restart_t, n, 0, 0});
      }
    }
    if (instants[i].compute_after) digital_->compute(n);
    integrator_->advance(schedule_.time(n, i + 1), i);
  }
  frame_ = n + 1;
  if (sink) {
    FrameRecord r;
    r.frame = n;
    r.t = schedule_.frame_start(n);
    r.state = x_frame_.data();
    r.digital = digital_.get();
    r.dac = digital_->outputs(n - schedule_.dac_lag());
    sink->on_frame(r);
  }
}

RunStats Emulator::stats() const {
  RunStats s;
  s.frames = frame_;
  if (integrator_) s.integrator = integrator_->stats();
  if (digital_) {
    s.adc_saturations = digital_->adc_saturations();
    s.dac_saturations = digital_->dac_saturations();
    s.table_out_of_range = digital_->table_out_of_range();
  }
  return s;
}

RunStats Emulator::run(FrameSink* sink, const TraceFn& trace) {
  const auto t0 = std::chrono::steady_clock::now();
  start();
  const std::int64_t frames = spec_.frames();
  std::string error;
  try {
    while (frame_ < frames) step(sink, trace);
  } catch (const RunError& e) {
    error = e.what();
  }
  RunStats s = stats();
  s.completed = error.empty();
  s.error = error;
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.frames_per_s = s.wall_s > 0 ? static_cast<double>(s.frames) / s.wall_s : 0;
  return s;
}

}  // namespace hybridsim
