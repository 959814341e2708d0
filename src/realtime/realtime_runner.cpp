#include "hybridsim/realtime/realtime_runner.hpp"

#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <set>
#include <thread>
#include <vector>

#include "analog_thread.hpp"
#include "digital_thread.hpp"
#include "handoff.hpp"
#include "hybridsim/realtime/rt_thread_mark.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/units.hpp"
#include "rt_clock.hpp"
#include "thread_runner.hpp"
#include "thread_setup.hpp"

#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
#define HYBRIDSIM_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer) || __has_feature(address_sanitizer)
#define HYBRIDSIM_SANITIZED 1
#endif
#endif

namespace hybridsim {

bool& realtime_frames_on_this_thread() {
  thread_local bool on = false;
  return on;
}

using namespace rt;

namespace {

[[maybe_unused]] std::string errno_text() { return std::strerror(errno); }

}  // namespace

void rt::prepare_shared(Shared& sh) {
  Emulator& em = sh.em;
  const RealtimeOptions& opt = sh.opt;
  const auto& spec = em.spec();
  const auto& sched = em.schedule();
  if (!(opt.compute_load_s >= 0)) throw InputError("--compute-load: must be >= 0");
  if (opt.compute_load_s > kMaxComputeLoadS)
    throw InputError("--compute-load: " + format_short(opt.compute_load_s) + " s is over the limit of " +
                     format_short(kMaxComputeLoadS) + " s of busy work per frame");
  if (!sh.lockstep && spec.frame() < kMinRealtimeFrameS)
    throw InputError("--frame: " + format_short(spec.frame() * 1e6) + " us is below the real-time floor of " +
                     format_short(kMinRealtimeFrameS * 1e6) +
                     " us: a wake-up of the digital thread takes longer than that, so nearly every frame "
                     "would slip (--clock virtual has no floor)");
  if (opt.startup_grace < 0) throw InputError("--startup-grace: must be >= 0");

  sh.frames_total = opt.frames < 0 ? spec.frames() : opt.frames;
  sh.lag = sched.dac_lag();
  sh.wake_mode = opt.sample_at == RealtimeOptions::SampleAt::Wake;
  const FramePlan& plan = em.plan();
  sh.sample_channel = plan.channels();
  sh.dac_instant = plan.dac_instant();
  sh.compute_instant = plan.compute_instant();
  if (sh.wake_mode && !plan.samples_together())
    throw InputError("--sample-at: wake needs every channel latched together (sample-hold)");
  em.start();
  sh.N = em.model().states();
  sh.M = em.model().dacs();
  sh.S = sh.sample_channel.size();
  for (auto& L : sh.latch) {
    L.raw = atomic_array(sh.S);
    L.feed = atomic_array(sh.S);
    L.x = atomic_array(sh.N);
    L.u = atomic_array(sh.M);
  }
  for (auto& R : sh.result) R.u = atomic_array(sh.M);
  for (auto& A : sh.applied) A.u = atomic_array(sh.M);
}

RunStats rt::run_threads(Shared& sh, const std::function<void()>& digital_run) {
  Emulator& em = sh.em;
  const RealtimeOptions& opt = sh.opt;
  const auto& spec = em.spec();
  auto report = std::make_shared<TimingReport>();
  report->sample_at = sh.wake_mode ? "wake" : "frame";
  report->overrun_policy = opt.overrun == RealtimeOptions::Overrun::Stop ? "stop" : "hold";
  report->frame_s = spec.frame();
  report->startup_grace = opt.startup_grace;
  report->cpu = opt.cpu;

  std::vector<std::string> warnings;
  bool locked = false;
  if (opt.lock_memory) {
#ifdef HYBRIDSIM_SANITIZED
    warnings.push_back("mlockall: skipped in a sanitizer build");
#else
    rlimit rl{};
    getrlimit(RLIMIT_MEMLOCK, &rl);
    if (geteuid() != 0 && rl.rlim_cur != RLIM_INFINITY)
      warnings.push_back("mlockall: not permitted (RLIMIT_MEMLOCK " + std::to_string(rl.rlim_cur) +
                         " bytes); memory not locked");
    else if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
      locked = true;
    else
      warnings.push_back("mlockall: " + errno_text() + "; memory not locked");
#endif
  }

  bool fifo_d = false, fifo_a = false, slack_d = false, slack_a = false, cpu_ok = false, acpu_ok = false;
  AnalogThread analog(sh);
  analog.init_dac();
  const auto wall0 = mono_ns();
  std::thread ta([&] {
    setup_thread(opt, false, sh.analog_warnings, &fifo_a, &slack_a, &acpu_ok);
    wait_for_go(sh);
    analog.run();
  });
  std::thread td([&] {
    setup_thread(opt, true, sh.digital_warnings, &fifo_d, &slack_d, &cpu_ok);
    wait_for_go(sh);
    digital_run();
  });
  while (sh.ready.load(acquire) < 2) {
    const auto seen = sh.start_futex.read();
    if (sh.ready.load(acquire) >= 2) break;
    sh.start_futex.wait(seen, mono_ns() + 1000000);
  }
  // Both threads are set up (their warnings are final): report each problem once.
  for (const auto* v : {&sh.digital_warnings, &sh.analog_warnings})
    warnings.insert(warnings.end(), v->begin(), v->end());
  {
    std::set<std::string> seen;
    std::vector<std::string> unique;
    for (const auto& w : warnings)
      if (seen.insert(w).second) unique.push_back(w);
    warnings = unique;
  }
  for (const auto& w : warnings) {
    if (opt.warn)
      opt.warn(w);
    else
      std::fprintf(stderr, "hybridsim: warning: %s\n", w.c_str());
  }
  sh.t0 = mono_ns() + static_cast<std::int64_t>(opt.lead_s * 1e9);
  sh.go.store(true, release);
  sh.start_futex.bump();

  // The calling thread: the live status line; rewritten in place (\r) on a terminal, a
  // plain line every 5 s at least to a pipe or file (a log must not fill with \r).
  const bool tty = isatty(fileno(stderr)) == 1;
  const double status_every_s = tty ? opt.status_interval_s : std::max(opt.status_interval_s, 5.0);
  std::int64_t next_status = sh.t0 + static_cast<std::int64_t>(status_every_s * 1e9);
  bool printed_status = false;
  while (!sh.digital_done.load(acquire)) {
    const auto seen = sh.done_futex.read();
    if (sh.digital_done.load(acquire)) break;
    sh.done_futex.wait(seen, mono_ns() + 100000000);
    if (opt.status_line && mono_ns() >= next_status) {
      next_status += static_cast<std::int64_t>(status_every_s * 1e9);
      const auto f = sh.frames_done.load(relaxed);
      std::fprintf(stderr,
                   "%shybridsim: frame %lld  t = %.3f s  wake p99 %.1f us  overruns %lld  slips %lld%s",
                   tty ? "\r" : "", static_cast<long long>(f), static_cast<double>(f) * spec.frame(),
                   sh.wake.percentile(0.99), static_cast<long long>(sh.overruns.load(relaxed)),
                   static_cast<long long>(sh.slips.load(relaxed)), tty ? "   " : "\n");
      std::fflush(stderr);
      printed_status = true;
    }
  }
  td.join();
  ta.join();
  if (printed_status && tty) std::fputc('\n', stderr);
  if (locked) munlockall();

  RunStats s = em.stats();
  s.clock = Clock::Realtime;
  s.frames = sh.end_frame.load(relaxed);
  s.error = !sh.analog_error.empty() ? sh.analog_error : sh.digital_error;
  s.stopped_by_signal = sh.stopped_by_signal;
  if (s.error.empty() && s.stopped_by_signal)
    s.error = "stopped by a signal at frame " + std::to_string(s.frames);
  s.completed = s.error.empty();
  s.wall_s = static_cast<double>(mono_ns() - wall0) * 1e-9;
  s.frames_per_s = s.wall_s > 0 ? static_cast<double>(s.frames) / s.wall_s : 0;

  report->frames = s.frames;
  report->frames_computed = sh.computed;
  report->overruns = sh.overruns.load(relaxed);
  report->slips = sh.slips.load(relaxed);
  report->dac_holds = sh.dac_holds.load(relaxed);
  report->grace_overruns = sh.grace_overruns;
  report->grace_slips = sh.grace_slips;
  report->max_overrun_us = sh.max_overrun_us;
  report->wake_latency_us = sh.wake.summary();
  report->compute_us = sh.compute.summary();
  report->sample_to_dac_us = sh.s2d.summary();
  report->analog_lag_us = sh.lag_hist.summary();
  report->wall_s = s.wall_s;
  report->stopped_by_signal = sh.stopped_by_signal;
  report->stopped_by_overrun = sh.stopped_by_overrun;
  report->policy = opt.rt_priority > 0 && fifo_d ? "SCHED_FIFO" : "SCHED_OTHER";
  report->rt_priority = opt.rt_priority > 0 && fifo_d ? opt.rt_priority : 0;
  report->cpu = opt.cpu >= 0 && cpu_ok ? opt.cpu : -1;
  report->analog_cpu = opt.analog_cpu >= 0 && acpu_ok ? opt.analog_cpu : -1;
  report->memory_locked = locked;
  report->timer_slack_min = opt.min_timer_slack && slack_d && slack_a;
  report->warnings = warnings;
  report->log = std::move(sh.log);
  (void)fifo_a;
  s.timing = report;
  return s;
}

RunStats run_realtime(Emulator& em, FrameSink* sink, const RealtimeOptions& opt) {
  Shared sh(opt, em);
  prepare_shared(sh);
  DigitalThread digital(sh, sink);
  return run_threads(sh, [&digital] { digital.run(); });
}

}  // namespace hybridsim
