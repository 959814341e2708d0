// LCM telemetry's cost, measured side by side in one run:
//  - BM_VirtualFrames: virtual-clock frames per second with LCM off and on (memq://, whose
//    publish encodes and then drops with no subscriber, and file://, which encodes and writes
//    a log), the runs of each iteration interleaved (off, memq, file) so that a shared
//    machine's load drifts into all of them alike; CVODE (the default) and the exact path.
//  - BM_Realtime10kHzCompute: the digital thread's computation time (wake-up to result in the
//    DAC register, which includes waiting for the analog thread's sample latch) of a real-time
//    run at 10 kHz, LCM off against on (memq://, the real-time settings: auto batch 10, never
//    blocking) and against "untuned" (the publisher thread as it was before: the loop's nice
//    value, waking every 500 us), short runs alternated off/on/untuned; the p50/p99/p99.9
//    figures are counters (median over the runs of each kind), with the differences to off.
//  - BM_PublishHandOff: what LCM costs the digital thread itself, the nanoseconds of each
//    LcmPublisher::publish() call (copy into the preallocated ring, no allocation, no lock)
//    of a 10 kHz frame stream while the publisher thread drains it, p50/p99/p99.9/max.
// No benchmark touches the network. A udpm:// variant is registered only when
// HYBRIDSIM_BENCH_UDPM_URL names one AND the process sees no network interface but
// loopback (a private namespace: /work/shared/tools/netns-run, see README).
//
// Environment: HYBRIDSIM_BENCH_RT_PAIRS  off/on/untuned rounds of the real-time benchmark (default 3)
//              HYBRIDSIM_BENCH_RT_SECONDS length of each real-time run (default 1, at most 5)
//              HYBRIDSIM_BENCH_RT_PRIORITY SCHED_FIFO priority of the loop's threads (default 0:
//                                         SCHED_OTHER, as `hybridsim` runs without --rt-priority)
//              HYBRIDSIM_BENCH_RT_VERBOSE  set: one line per real-time run on stderr
#include <benchmark/benchmark.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/telemetry/lcm_publisher.hpp"
#include "hybridsim/realtime/realtime_runner.hpp"
#include "hybridsim/telemetry/report.hpp"

using namespace hybridsim;

namespace {

/// Does nothing with a frame: the "LCM off" sink, so that the real-time runner hands every
/// frame over (waiting for its DAC event) exactly as it does with LCM on.
struct NullSink final : FrameSink {
  std::int64_t frames = 0;
  void on_frame(const FrameRecord&) override { ++frames; }
};

/// True when the only network interfaces this process sees are loopback ones.
bool loopback_only() {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return false;
  bool only_lo = true;
  for (ifaddrs* i = list; i; i = i->ifa_next)
    if (!(i->ifa_flags & IFF_LOOPBACK)) only_lo = false;
  freeifaddrs(list);
  return only_lo;
}

std::string udpm_url() {
  const char* u = std::getenv("HYBRIDSIM_BENCH_UDPM_URL");
  return u && *u ? u : "";
}

double env_number(const char* name, double dflt, double lo, double hi) {
  const char* v = std::getenv(name);
  if (!v || !*v) return dflt;
  return std::clamp(std::atof(v), lo, hi);
}

std::string temp_log_path() { return "/tmp/hybridsim-bench-lcm-" + std::to_string(getpid()) + ".lcmlog"; }

// ---- virtual clock: frames per second, LCM off and on ---------------------------------

LoopSpec virtual_loop(SolverSpec::Integrator integ) {
  LoopSpec s = make_builtin_loop({});  // the paper's loop: 1 Hz, zeta 0.2
  s.timing.frame_s = 1.6e-3;           // the main job: 1.6 ms frames, rate updating
  s.timing.duration_s = 10.0;          // 6250 frames
  s.update.enabled = true;
  s.solver.integrator = integ;
  return s;
}

/// Seconds of one virtual run with the given provider ("" off), publisher set-up excluded,
/// draining (finish) included.
double timed_virtual_run(const LoopSpec& spec, const std::string& url, LcmStats* st) {
  Emulator em(spec);
  NullSink null;
  if (url.empty()) {
    const auto t0 = std::chrono::steady_clock::now();
    em.run(&null);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  LcmSettings ls;  // what `hybridsim run --clock virtual --lcm-url URL` uses
  ls.url = url;
  ls.clock = Clock::Virtual;
  ls.block_when_full = true;
  auto bus = std::make_shared<lcm::LCM>(effective_lcm_url(url));
  if (!bus->good()) throw std::runtime_error("LCM cannot open " + url);
  LcmPublisher pub(ls, em, config_json(spec), bus);
  const auto t0 = std::chrono::steady_clock::now();
  em.run(&pub);
  pub.finish(nlohmann::json());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (st) *st = pub.stats();
  return s;
}

void BM_VirtualFrames(benchmark::State& state, SolverSpec::Integrator integ, bool with_udpm) {
  const LoopSpec spec = virtual_loop(integ);
  const std::string log = temp_log_path();
  std::vector<std::pair<std::string, std::string>> modes = {
      {"off", ""}, {"memq", "memq://"}, {"file", "file://" + log}};
  if (with_udpm) modes.push_back({"udpm", udpm_url()});
  std::vector<double> secs(modes.size(), 0.0);
  std::int64_t frames = 0, dropped = 0, errors = 0;
  for (auto _ : state) {
    double total = 0;
    for (std::size_t m = 0; m < modes.size(); ++m) {
      LcmStats st;
      const double s = timed_virtual_run(spec, modes[m].second, &st);
      secs[m] += s;
      total += s;
      dropped += st.frames_dropped;
      errors += st.publish_errors;
    }
    frames += spec.frames();
    state.SetIterationTime(total);
  }
  std::remove(log.c_str());
  for (std::size_t m = 0; m < modes.size(); ++m) {
    const double fps = static_cast<double>(frames) / secs[m];
    state.counters["fps_" + modes[m].first] = fps;
    if (m > 0) state.counters[modes[m].first + "_vs_off"] = fps / (static_cast<double>(frames) / secs[0]);
  }
  state.counters["lcm_dropped"] = static_cast<double>(dropped);
  state.counters["lcm_errors"] = static_cast<double>(errors);
}

// ---- real time at 10 kHz: the digital thread's computation time, LCM off and on -------

LoopSpec realtime_loop(double seconds) {
  LoopSpec s = make_builtin_loop({});
  s.timing.frame_s = 100e-6;  // 10 kHz
  s.timing.duration_s = seconds;
  s.update.enabled = true;
  s.solver.integrator = SolverSpec::Integrator::Exact;  // as the 10 kHz udpm test runs it
  return s;
}

struct RtFigures {
  double p50 = 0, p99 = 0, p999 = 0, max = 0, wake_p99 = 0;
  std::int64_t overruns = 0, slips = 0, dropped = 0, frames = 0;
};

/// How a real-time run publishes: off, on with the defaults, or on as before the hand-off
/// was tuned (publisher thread at the loop's nice value, waking every 500 us at 10 kHz).
enum class RtLcm { Off, On, Untuned };

RtFigures realtime_run(const LoopSpec& spec, const std::string& url, RtLcm mode) {
  Emulator em(spec);
  RealtimeOptions opt;
  opt.rt_priority = static_cast<int>(env_number("HYBRIDSIM_BENCH_RT_PRIORITY", 0, 0, 99));
  std::vector<std::string> warnings;
  opt.warn = [&](const std::string& w) { warnings.push_back(w); };
  NullSink null;
  RtFigures f;
  RunStats r;
  if (mode == RtLcm::Off) {
    r = run_realtime(em, &null, opt);
  } else {
    LcmSettings ls;  // what `hybridsim run --clock realtime --lcm-url URL` uses
    ls.url = url;
    ls.clock = Clock::Realtime;
    ls.block_when_full = false;
    if (mode == RtLcm::Untuned) {
      ls.publisher_nice = 0;
      ls.publisher_period_s = 500e-6;
    }
    auto bus = std::make_shared<lcm::LCM>(effective_lcm_url(url));
    if (!bus->good()) throw std::runtime_error("LCM cannot open " + url);
    LcmPublisher pub(ls, em, config_json(spec), bus);
    TeeSink tee;
    tee.add(&null);
    tee.add(&pub);
    r = run_realtime(em, &tee, opt);
    pub.finish(nlohmann::json());
    f.dropped = pub.stats().frames_dropped;
  }
  if (!r.completed || !r.timing) throw std::runtime_error("real-time run failed: " + r.error);
  const TimingReport& t = *r.timing;
  f.p50 = t.compute_us.p50;
  f.p99 = t.compute_us.p99;
  f.p999 = t.compute_us.p999;
  f.max = t.compute_us.max;
  f.wake_p99 = t.wake_latency_us.p99;
  f.overruns = t.overruns;
  f.slips = t.slips;
  f.frames = t.frames;
  if (std::getenv("HYBRIDSIM_BENCH_RT_VERBOSE")) {
    for (const auto& w : warnings) std::fprintf(stderr, "  warning: %s\n", w.c_str());
    std::fprintf(stderr,
                 "  %-7s compute p50 %7.3f p99 %8.3f p99.9 %9.3f max %9.1f us, wake p99 %8.1f us, %lld "
                 "overruns, %lld slips, %lld dropped\n",
                 mode == RtLcm::Off  ? "off"
                 : mode == RtLcm::On ? "on"
                                     : "untuned",
                 f.p50, f.p99, f.p999, f.max, f.wake_p99, static_cast<long long>(f.overruns),
                 static_cast<long long>(f.slips), static_cast<long long>(f.dropped));
  }
  return f;
}

/// The q-quantile of v, linearly interpolated (q = 0.5: the median).
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double x = q * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(x);
  return i + 1 < v.size() ? v[i] + (x - static_cast<double>(i)) * (v[i + 1] - v[i]) : v[i];
}

void BM_Realtime10kHzCompute(benchmark::State& state, bool udpm) {
  const int pairs = static_cast<int>(env_number("HYBRIDSIM_BENCH_RT_PAIRS", 3, 1, 20));
  const double seconds = env_number("HYBRIDSIM_BENCH_RT_SECONDS", 1, 0.2, 5);
  const LoopSpec spec = realtime_loop(seconds);
  const std::string on_url = udpm ? udpm_url() : "memq://";
  std::vector<RtFigures> off, on, untuned;
  for (auto _ : state) {
    for (int k = 0; k < pairs; ++k) {
      off.push_back(realtime_run(spec, "", RtLcm::Off));
      on.push_back(realtime_run(spec, on_url, RtLcm::On));
      untuned.push_back(realtime_run(spec, on_url, RtLcm::Untuned));
    }
  }
  auto med = [](const std::vector<RtFigures>& v, double RtFigures::*field, double q = 0.5) {
    std::vector<double> x;
    for (const auto& f : v) x.push_back(f.*field);
    return quantile(x, q);
  };
  auto sum = [](const std::vector<RtFigures>& v, std::int64_t RtFigures::*field) {
    double s = 0;
    for (const auto& f : v) s += static_cast<double>(f.*field);
    return s;
  };
  for (auto [name, v] : {std::pair{"off", &off}, std::pair{"on", &on}, std::pair{"untuned", &untuned}}) {
    const std::string n = name;
    state.counters["p50_" + n + "_us"] = med(*v, &RtFigures::p50);
    state.counters["p99_" + n + "_us"] = med(*v, &RtFigures::p99);
    // The spread of the runs' p99 (their quartiles): how much of a difference is noise.
    state.counters["p99_" + n + "_q1_us"] = med(*v, &RtFigures::p99, 0.25);
    state.counters["p99_" + n + "_q3_us"] = med(*v, &RtFigures::p99, 0.75);
    state.counters["p999_" + n + "_us"] = med(*v, &RtFigures::p999);
    state.counters["wake_p99_" + n + "_us"] = med(*v, &RtFigures::wake_p99);
    state.counters["overruns_" + n] = sum(*v, &RtFigures::overruns);
    state.counters["slips_" + n] = sum(*v, &RtFigures::slips);
  }
  state.counters["p99_on_minus_off_us"] = med(on, &RtFigures::p99) - med(off, &RtFigures::p99);
  state.counters["p99_untuned_minus_off_us"] = med(untuned, &RtFigures::p99) - med(off, &RtFigures::p99);
  state.counters["lcm_dropped"] = sum(on, &RtFigures::dropped) + sum(untuned, &RtFigures::dropped);
  state.counters["runs"] = static_cast<double>(off.size() + on.size() + untuned.size());
}

// ---- the digital thread's own cost of LCM: one LcmPublisher::publish() call ----------

/// Nanoseconds of each on_frame() call of a 10 kHz frame stream (10 frames, then 1 ms of
/// sleep, so that the publisher thread runs alongside as in a real-time run), LCM with the
/// real-time settings (tuned, or untuned as before).
void BM_PublishHandOff(benchmark::State& state, bool untuned) {
  const LoopSpec spec = realtime_loop(1.0);
  std::vector<double> ns;
  std::int64_t dropped = 0;
  for (auto _ : state) {
    Emulator em(spec);
    LcmSettings ls;
    ls.url = "memq://";
    ls.clock = Clock::Realtime;
    if (untuned) ls.publisher_nice = 0, ls.publisher_period_s = 500e-6;
    auto bus = std::make_shared<lcm::LCM>("memq://");
    LcmPublisher pub(ls, em, config_json(spec), bus);
    struct Timed final : FrameSink {
      LcmPublisher* pub = nullptr;
      std::vector<double>* ns = nullptr;
      void on_frame(const FrameRecord& r) override {
        FrameTiming t;
        t.wall_time_ns = wall_time_now_ns();
        t.wake_latency_us = 1;
        t.compute_us = 1;
        FrameRecord timed = r;
        timed.timing = &t;
        const auto t0 = std::chrono::steady_clock::now();
        pub->on_frame(timed);
        ns->push_back(
            std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count());
      }
    } timed;
    timed.pub = &pub;
    timed.ns = &ns;
    ns.reserve(ns.size() + static_cast<std::size_t>(spec.frames()));
    em.start();
    for (std::int64_t n = 0; n < spec.frames(); ++n) {
      em.step(&timed);
      if (n % 10 == 9) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    pub.finish(nlohmann::json());
    dropped += pub.stats().frames_dropped;
  }
  std::sort(ns.begin(), ns.end());
  auto q = [&](double p) {
    return ns.empty() ? 0.0 : ns[std::min(ns.size() - 1, static_cast<std::size_t>(p * ns.size()))];
  };
  state.counters["publish_p50_ns"] = q(0.5);
  state.counters["publish_p99_ns"] = q(0.99);
  state.counters["publish_p999_ns"] = q(0.999);
  state.counters["publish_max_ns"] = ns.empty() ? 0.0 : ns.back();
  state.counters["lcm_dropped"] = static_cast<double>(dropped);
}

const int kRegistered = [] {
  using I = SolverSpec::Integrator;
  const bool udpm = !udpm_url().empty();
  if (udpm && !loopback_only()) {
    std::fprintf(
        stderr,
        "bench_lcm: HYBRIDSIM_BENCH_UDPM_URL is set but this process sees a network interface other than "
        "loopback: udpm benchmarks are skipped (run inside /work/shared/tools/netns-run)\n");
  }
  const bool with_udpm = udpm && loopback_only();
  benchmark::RegisterBenchmark("BM_VirtualFrames/cvode", BM_VirtualFrames, I::Cvode, with_udpm)
      ->UseManualTime()
      ->Unit(benchmark::kMillisecond)
      ->MinTime(2.0);
  benchmark::RegisterBenchmark("BM_VirtualFrames/exact", BM_VirtualFrames, I::Exact, with_udpm)
      ->UseManualTime()
      ->Unit(benchmark::kMillisecond)
      ->MinTime(2.0);
  benchmark::RegisterBenchmark("BM_Realtime10kHzCompute/memq", BM_Realtime10kHzCompute, false)
      ->Iterations(1)
      ->UseRealTime()
      ->Unit(benchmark::kSecond);
  benchmark::RegisterBenchmark("BM_PublishHandOff/tuned", BM_PublishHandOff, false)
      ->Iterations(2)
      ->UseRealTime()
      ->Unit(benchmark::kSecond);
  benchmark::RegisterBenchmark("BM_PublishHandOff/untuned", BM_PublishHandOff, true)
      ->Iterations(2)
      ->UseRealTime()
      ->Unit(benchmark::kSecond);
  if (with_udpm)
    benchmark::RegisterBenchmark("BM_Realtime10kHzCompute/udpm", BM_Realtime10kHzCompute, true)
        ->Iterations(1)
        ->UseRealTime()
        ->Unit(benchmark::kSecond);
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
