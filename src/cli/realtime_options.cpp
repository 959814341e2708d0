#include "realtime_options.hpp"

#include <signal.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <iterator>

#include "choice.hpp"
#include "value_types.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/realtime/realtime_runner.hpp"
#include "hybridsim/spec/units.hpp"

namespace hybridsim::cli {

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void on_stop_signal(int sig) {
  int none = 0;
  g_signal.compare_exchange_strong(none, sig, std::memory_order_relaxed);  // the first one names the stop
  g_stop.store(true, std::memory_order_relaxed);
}

constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};

}  // namespace

/// Installs the SIGINT/SIGTERM/SIGHUP handlers for its lifetime (the previous ones come back).
class StopOnSignal::Impl {
 public:
  Impl() {
    g_stop.store(false);
    g_signal.store(0);
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    for (std::size_t k = 0; k < std::size(kStopSignals); ++k) sigaction(kStopSignals[k], &sa, &old_[k]);
  }
  ~Impl() {
    for (std::size_t k = 0; k < std::size(kStopSignals); ++k) sigaction(kStopSignals[k], &old_[k], nullptr);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

 private:
  struct sigaction old_[std::size(kStopSignals)]{};
};

void add_realtime_options(CLI::App& app, RealtimeCliOptions& o) {
  const char* rt = "Real time";
  using SampleAt = RealtimeOptions::SampleAt;
  using Overrun = RealtimeOptions::Overrun;
  add_choice<SampleAt>(
      app, "--sample-at", o.sample_at, {{"frame", SampleAt::Frame}, {"wake", SampleAt::Wake}},
      "frame: latch the analog state at the frame instant (a run without overruns equals --clock virtual "
      "bit for bit) | wake: at the measured wake-up time (default frame)")
      ->group(rt);
  add_choice<Overrun>(
      app, "--overrun", o.overrun, {{"hold", Overrun::Hold}, {"stop", Overrun::Stop}},
      "hold: a late result is a frame slip, the DAC keeps its value and takes the late one at the next "
      "frame clock | stop: end the run at the first overrun (default hold)")
      ->group(rt);
  // CLI11 clamps a number past the range of long long to its largest value, silently.
  app.add_option("--startup-grace", o.startup_grace,
                 "First N frames whose overruns are not counted (default 0)")
      ->group(rt)
      ->type_name("N")
      ->check(CLI::Validator(
          [](std::string& v) {
            errno = 0;
            char* end = nullptr;
            (void)std::strtoll(v.c_str(), &end, 10);
            if (errno == ERANGE)
              return "must be a whole number of frames from 0 to 2^63 - 1 = 9223372036854775807, got " + v;
            return std::string();
          },
          ""));
  app.add_option("--rt-priority", o.rt_priority,
                 "SCHED_FIFO priority 1-99 of the digital thread, the analog thread one below (default 0: "
                 "SCHED_OTHER)")
      ->group(rt);
  app.add_option("--cpu", o.cpu, "Pin the digital thread to CPU K (default: not pinned)")->group(rt);
  app.add_option(
         "--analog-cpu", o.analog_cpu,
         "Pin the analog thread to CPU K (default: not pinned); the same K as --cpu keeps the hand-offs on "
         "one CPU, which on a virtual machine saves the cross-CPU wake-ups")
      ->group(rt);
  app.add_flag("--no-mlock", o.no_mlock, "Do not lock memory (mlockall)")->group(rt);
  app.add_option("--compute-load", o.compute_load,
                 "Busy work added to every frame, with unit: 500us (default 0)")
      ->group(rt)
      ->type_name(kDuration);
}

bool take_duration_inf(LoopOptions& loop, Clock clock) {
  if (loop.duration != "inf") return false;
  if (clock != Clock::Realtime) throw InputError("--duration: inf needs --clock realtime");
  loop.duration = "10s";  // the LoopSpec's nominal duration; the run goes on until stopped
  return true;
}

RealtimeOptions make_realtime_options(const Emulator& em, const RealtimeCliOptions& rt, bool quiet,
                                      bool forever) {
  RealtimeOptions o;
  o.sample_at = rt.sample_at;
  o.overrun = rt.overrun;
  if (rt.startup_grace < 0) throw InputError("--startup-grace: must be >= 0");
  if (rt.rt_priority < 0 || rt.rt_priority > 99) throw InputError("--rt-priority: must be 0-99");
  if (rt.cpu < -1) throw InputError("--cpu: must be >= 0");
  if (rt.analog_cpu < -1) throw InputError("--analog-cpu: must be >= 0");
  o.startup_grace = rt.startup_grace;
  o.rt_priority = rt.rt_priority;
  o.cpu = rt.cpu;
  o.analog_cpu = rt.analog_cpu;
  o.lock_memory = !rt.no_mlock;
  o.compute_load_s = rt.compute_load == "0" ? 0.0 : parse_duration(rt.compute_load, "--compute-load");
  if (forever) o.frames = RealtimeOptions::kForever;
  o.status_line = !quiet && (forever || em.spec().timing.duration_s >= 5.0);
  return o;
}

bool realtime_defaults(const RealtimeCliOptions& rt) {
  return rt.sample_at == RealtimeOptions::SampleAt::Frame && rt.overrun == RealtimeOptions::Overrun::Hold &&
         rt.compute_load == "0" && rt.startup_grace == 0 && rt.rt_priority == 0 && rt.cpu == -1 &&
         rt.analog_cpu == -1 && !rt.no_mlock;
}

StopOnSignal::StopOnSignal() : impl_(std::make_unique<Impl>()) {}
StopOnSignal::~StopOnSignal() = default;
const std::atomic<bool>* StopOnSignal::flag() const { return &g_stop; }
int StopOnSignal::signal() const { return g_signal.load(std::memory_order_relaxed); }

std::string signal_name(int sig) {
  switch (sig) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    default:
      return "signal " + std::to_string(sig);
  }
}

RunStats run_with_clock(LoopRun& run, FrameSink* sink, Clock clock, const RealtimeCliOptions& rt, bool quiet,
                        bool forever, const StopOnSignal& signals) {
  if (clock == Clock::Virtual) {
    if (!realtime_defaults(rt))
      throw InputError(
          "--clock: --sample-at, --overrun, --startup-grace, --rt-priority, --cpu, --analog-cpu, --no-mlock "
          "and "
          "--compute-load need --clock realtime");
    return run.run(sink, RunClock{nullptr, signals.flag()});
  }
  const RealtimeOptions o = make_realtime_options(run.emulator(), rt, quiet, forever);
  return run.run(sink, RunClock{&o, signals.flag()});
}

}  // namespace hybridsim::cli
