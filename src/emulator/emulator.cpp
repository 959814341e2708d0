#include "hybridsim/emulator/emulator.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <utility>

#include "hybridsim/analog/exact_integrator.hpp"
#include "hybridsim/spec/errors.hpp"

namespace hybridsim {

namespace {
const LoopSpec& validated(const LoopSpec& s) {
  validate(s);
  return s;
}

/// Any integrator, through its virtual interface.
struct AnyIntegrator {
  AnalogIntegrator& i;
  /// Reads the channels into raw/feed and latches them in the digital computer.
  void latch(const std::size_t* ch, std::size_t n, double* raw, double* feed, DigitalComputer& dig) {
    i.read_channels(ch, n, raw, feed);
    dig.sample(ch, n, raw, feed);
  }
  void set_dac(const double* u) { i.set_dac(u); }
  void advance(double t, std::size_t segment) { i.advance(t, segment); }
  const double* state() const { return i.state(); }
};

/// The exact integrator with the size of its state (Z) and of its moving part (R) known
/// at compile time: the same arithmetic as through AnyIntegrator, inlined and unrolled.
template <std::size_t Z, std::size_t R>
struct FixedExact {
  ExactIntegrator& e;
  /// The same, each channel's values going to the digital computer without a round trip
  /// through memory (they are on the loop's feedback path).
  void latch(const std::size_t* ch, std::size_t n, double* raw, double* feed, DigitalComputer& dig) {
    e.read_channels_fixed<Z>(ch, n, raw, feed,
                             [&](std::size_t i, double r, double f) { dig.sample(ch[i], r, f); });
  }
  void set_dac(const double* u) { e.set_dac_fixed<Z, R>(u); }
  void advance(double t, std::size_t segment) { e.advance_fixed<Z, R>(t, segment); }
  const double* state() const { return e.state(); }
};
}  // namespace

Emulator::Emulator(LoopSpec spec)
    : spec_(std::move(spec)), model_(validated(spec_)), schedule_(spec_), plan_(schedule_) {
  x_frame_.assign(model_.states(), 0.0);
  raw_.assign(plan_.widest(), 0.0);
  feed_.assign(plan_.widest(), 0.0);
}

Emulator::~Emulator() = default;

void Emulator::start() {
  digital_ = std::make_unique<DigitalComputer>(spec_);
  exact_ = nullptr;
  if (spec_.solver.integrator == SolverSpec::Integrator::Exact) {
    auto e = std::make_unique<ExactIntegrator>(model_, spec_, schedule_);
    exact_ = e.get();
    integrator_ = std::move(e);
  } else {
    integrator_ = make_cvode_integrator(model_, spec_.solver, schedule_);
  }
  integrator_->start(0.0, model_.initial_state().data(), digital_->outputs(-1));
  frame_ = 0;
}

/// What the frame body touches, taken once per run into locals: the compiler can keep
/// them in registers across the digital computer's calls (members would be reloaded).
struct Emulator::FrameLoop {
  FramePlan::View plan;
  bool tracing;
  DigitalComputer* digital;
  double* raw;
  double* feed;
  double* x_frame;
  std::size_t state_bytes;
  int dac_lag;
};

Emulator::FrameLoop Emulator::frame_loop(const TraceFn& trace) {
  return {plan_.view(),    static_cast<bool>(trace),         digital_.get(),     raw_.data(), feed_.data(),
          x_frame_.data(), model_.states() * sizeof(double), schedule_.dac_lag()};
}

template <class Integ>
[[gnu::always_inline]] inline void Emulator::step_with(const FrameLoop& L, Integ& integ, FrameSink* sink,
                                                       const TraceFn& trace) {
  const std::int64_t n = frame_;
  DigitalComputer& dig = *L.digital;
  if (sink) std::memcpy(L.x_frame, integ.state(), L.state_bytes);
  // The virtual run's operations of one frame, on one thread.
  struct Ops {
    Emulator& em;
    const FrameLoop& L;
    Integ& integ;
    DigitalComputer& dig;
    const TraceFn& trace;
    const std::int64_t n;
    bool sample(std::size_t i, const std::size_t* ch, std::size_t count) {
      integ.latch(ch, count, L.raw, L.feed, dig);
      if (L.tracing)
        for (std::size_t k = 0; k < count; ++k)
          trace({TraceEvent::Kind::Sample, em.schedule_.time(n, i), n, ch[k], L.feed[k]});
      return true;
    }
    bool dac(std::size_t i) {
      const double* u = dig.outputs(n - L.dac_lag);
      integ.set_dac(u);
      if (L.tracing) {
        trace({TraceEvent::Kind::Dac, em.schedule_.time(n, i), n, 0, u[0]});
        trace({TraceEvent::Kind::Restart, em.integrator_->stats().last_restart_t, n, 0, 0});
      }
      return true;
    }
    bool compute(std::size_t) {
      dig.compute(n);
      return true;
    }
    bool advance(std::size_t i) {
      integ.advance(em.schedule_.time(n, i + 1), i);
      return true;
    }
  } ops{*this, L, integ, dig, trace, n};
  for_each_instant(L.plan, ops);
  frame_ = n + 1;
  if (sink) {
    FrameRecord r;
    r.frame = n;
    r.t = schedule_.frame_start(n);
    r.state = L.x_frame;
    r.digital = &dig;
    r.dac = dig.outputs(n - L.dac_lag);
    sink->on_frame(r);
  }
}

void Emulator::step(FrameSink* sink, const TraceFn& trace) {
  AnyIntegrator integ{*integrator_};
  step_with(frame_loop(trace), integ, sink, trace);
}

template <class Integ>
void Emulator::run_frames(Integ& integ, FrameSink* sink, const TraceFn& trace) {
  const FrameLoop L = frame_loop(trace);
  const std::int64_t frames = spec_.frames();
  // The stop request is looked at every 64 frames: the inner loop stays the tight one of
  // the exact path (tens of millions of frames/s), and even a slow loop (1000 frames/s)
  // stops within ~64 ms.
  while (frame_ < frames && !stop_requested()) {
    const std::int64_t end = std::min(frames, frame_ + 64);
    while (frame_ < end) step_with(L, integ, sink, trace);
  }
}

void Emulator::run_exact_frames(FrameSink* sink, const TraceFn& trace) {
  // The common small loops at a fixed size: one or two DACs, z of up to 8 entries (the
  // paper's loop has z = [x, x', u], R = 2).
  const std::size_t size = exact_->size(), moving = exact_->moving();
  auto fixed = [&]<std::size_t Z, std::size_t R>() {
    if (size != Z || moving != R) return false;
    FixedExact<Z, R> integ{*exact_};
    run_frames(integ, sink, trace);
    return true;
  };
  const bool done = [&]<std::size_t... I>(std::index_sequence<I...>) {
    return (fixed.template operator()<I + 2, I + 1>() || ...) ||
           (fixed.template operator()<I + 3, I + 1>() || ...);
  }
  (std::make_index_sequence<6>{}) || fixed.template operator()<8, 7>();
  if (!done) {
    AnyIntegrator integ{*integrator_};
    run_frames(integ, sink, trace);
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
  std::string error;
  try {
    if (exact_) {
      run_exact_frames(sink, trace);
    } else {
      AnyIntegrator integ{*integrator_};
      run_frames(integ, sink, trace);
    }
  } catch (const RunError& e) {
    error = e.what();
  }
  RunStats s = stats();
  if (error.empty() && frame_ < spec_.frames()) {
    s.stopped_by_signal = true;
    error = "stopped by a signal at frame " + std::to_string(frame_);
  }
  s.completed = error.empty();
  s.error = error;
  s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.frames_per_s = s.wall_s > 0 ? static_cast<double>(s.frames) / s.wall_s : 0;
  return s;
}

}  // namespace hybridsim
