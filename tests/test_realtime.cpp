// Real-time runs: identical numbers to a virtual run when no frame overran, counted
// overruns and slips (never a catch-up burst) under an injected load, stop requests at a
// frame boundary. Every test is short (< 2 s of wall time) and asserts on counts and
// invariants only, never on the machine's speed: on a loaded machine the identity test
// compares the frames before the first overrun and says so.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/analysis/measurement.hpp"
#include "hybridsim/realtime/realtime_runner.hpp"
#include "hybridsim/theory/theory.hpp"

using namespace hybridsim;

namespace {

/// Every number a frame record carries.
struct Recorder final : FrameSink {
  std::vector<std::vector<double>> rows;
  std::vector<bool> computed;
  std::size_t states;
  explicit Recorder(std::size_t n) : states(n) {}
  void on_frame(const FrameRecord& r) override {
    std::vector<double> row{static_cast<double>(r.frame), r.t};
    for (std::size_t i = 0; i < states; ++i) row.push_back(r.state[i]);
    const auto& d = *r.digital;
    for (std::size_t k = 0; k < d.channels(); ++k) {
      row.push_back(d.raw(k));
      row.push_back(d.adc(k));
      row.push_back(d.updated(k));
    }
    for (std::size_t j = 0; j < d.functions(); ++j) row.push_back(d.function_value(j));
    for (std::size_t j = 0; j < d.functions(); ++j) row.push_back(r.dac[j]);
    rows.push_back(std::move(row));
    computed.push_back(r.computed());
  }
};

LoopSpec paper_loop(double T, double duration, bool update, SolverSpec::Integrator integ) {
  LoopSpec s = make_builtin_loop({});
  s.timing.frame_s = T;
  s.timing.duration_s = duration;
  s.update.enabled = update;
  s.solver.integrator = integ;
  validate(s);
  return s;
}

RealtimeOptions test_options() {
  RealtimeOptions o;
  o.lock_memory = false;  // a test process stays unlocked
  o.keep_log = true;
  o.warn = [](const std::string&) {};
  return o;
}

/// Frames before this one are unaffected by overruns and slips: a slipped frame's own
/// record has stale digital values; an overrun of frame n shows in the DAC value held
/// at its DAC event (frame n + dac_lag) at the earliest.
std::int64_t first_disturbed(const TimingReport& t, int dac_lag) {
  std::int64_t first = t.frames;
  for (const auto& f : t.log) {
    if (!f.computed) first = std::min(first, f.frame);
    if (f.overrun) first = std::min(first, f.frame + dac_lag);
  }
  return first;
}

void expect_identical_to_virtual(const LoopSpec& spec, const char* name) {
  Emulator virt(spec);
  Recorder v(virt.model().states());
  const RunStats vs = virt.run(&v);
  ASSERT_TRUE(vs.completed) << vs.error;

  // A loaded machine may disturb a run early; a second try (the runs are short) gives
  // the identity check more frames to compare. The better of the two is reported.
  std::unique_ptr<Emulator> best_em;
  std::unique_ptr<Recorder> best_rec;
  RunStats rs;
  std::int64_t best_clean = -1;
  for (int attempt = 0; attempt < 2 && best_clean < vs.frames; ++attempt) {
    auto em = std::make_unique<Emulator>(spec);
    auto rec = std::make_unique<Recorder>(em->model().states());
    RunStats s = run_realtime(*em, rec.get(), test_options());
    ASSERT_TRUE(s.completed) << s.error;
    ASSERT_TRUE(s.timing);
    const std::int64_t clean = first_disturbed(*s.timing, em->schedule().dac_lag());
    if (clean > best_clean) {
      best_clean = clean;
      best_em = std::move(em);
      best_rec = std::move(rec);
      rs = s;
    }
  }
  Emulator& rt = *best_em;
  Recorder& r = *best_rec;
  const TimingReport& t = *rs.timing;
  EXPECT_EQ(rs.clock, Clock::Realtime);
  ASSERT_EQ(rs.frames, vs.frames);
  ASSERT_EQ(r.rows.size(), v.rows.size());  // every frame, computed or slipped, in order
  EXPECT_EQ(t.frames_computed + t.slips + t.grace_slips, t.frames);

  const std::size_t compare = static_cast<std::size_t>(
      std::min<std::int64_t>(first_disturbed(t, rt.schedule().dac_lag()), rs.frames));
  for (std::size_t n = 0; n < compare; ++n)
    for (std::size_t c = 0; c < v.rows[n].size(); ++c)
      ASSERT_EQ(r.rows[n][c], v.rows[n][c]) << name << ": frame " << n << " column " << c;
  if (t.overruns == 0 && t.slips == 0 && t.grace_overruns == 0 && t.grace_slips == 0) {
    EXPECT_EQ(compare, v.rows.size());
    std::printf(
        "[realtime] %s: case met: no overruns; all %zu frames identical to the virtual run, bit for bit "
        "(wake p99 %.1f us, max %.1f us)\n",
        name, compare, t.wake_latency_us.p99, t.wake_latency_us.max);
  } else {
    std::printf(
        "[realtime] %s: case met: the machine could not keep time (%lld overruns, %lld slips); the %zu "
        "frames "
        "before the first overrun are identical to the virtual run, bit for bit\n",
        name, static_cast<long long>(t.overruns + t.grace_overruns),
        static_cast<long long>(t.slips + t.grace_slips), compare);
  }
}

TEST(Realtime, NoOverrunRunIsBitIdenticalToVirtualCvodeWithUpdating) {
  expect_identical_to_virtual(paper_loop(1.6e-3, 0.8, true, SolverSpec::Integrator::Cvode),
                              "cvode, updating, T 1.6 ms");
}

TEST(Realtime, NoOverrunRunIsBitIdenticalToVirtualExact) {
  expect_identical_to_virtual(paper_loop(1e-3, 0.5, false, SolverSpec::Integrator::Exact), "exact, T 1 ms");
}

TEST(Realtime, NoOverrunRunIsBitIdenticalToVirtualWithDacDelayNoise) {
  LoopSpec s = paper_loop(2e-3, 0.5, true, SolverSpec::Integrator::Exact);
  s.timing.dac_delay_s = 0.8e-3;  // the DAC inside the frame: result n is due at nT + D
  s.adc.bits = 12;
  s.adc.noise_rms = 1e-3;
  validate(s);
  expect_identical_to_virtual(s, "exact, D = 0.8 ms, noisy 12-bit ADC");
}

TEST(Realtime, InjectedLoadCausesCountedOverrunsAndSlipsNoCatchUpAndATheoryMismatch) {
  // 5 Hz loop, T = 2 ms, 3 ms of busy work per frame: every computed frame misses its
  // deadline, whatever the machine (the work alone is longer than the frame).
  BuiltinLoopParams p;
  p.a = 2 * M_PI * 5;
  LoopSpec s = make_builtin_loop(p);
  s.timing.frame_s = 2e-3;
  s.timing.duration_s = 1.0;
  s.solver.integrator = SolverSpec::Integrator::Exact;
  validate(s);
  const TheoryResult theory = analyze(s);

  Emulator virt(s);
  ResponseRecorder vresp(s);
  ASSERT_TRUE(virt.run(&vresp).completed);
  const Measurement vm = measure(vresp.samples(), s.frame(), theory.a, theory.zeta);

  Emulator rt(s);
  ResponseRecorder rresp(s);
  RealtimeOptions o = test_options();
  o.compute_load_s = 3e-3;
  o.startup_grace = 5;
  const RunStats rs = run_realtime(rt, &rresp, o);
  ASSERT_TRUE(rs.completed) << rs.error;
  const TimingReport& t = *rs.timing;
  ASSERT_EQ(t.frames, s.frames());
  EXPECT_EQ(rresp.samples().size(), static_cast<std::size_t>(s.frames()));
  // Counted: every computed frame overran; each overrun slipped at least the next frame.
  EXPECT_EQ(t.overruns + t.grace_overruns, t.frames_computed);
  EXPECT_GT(t.overruns, 0);
  EXPECT_GE(t.slips + t.grace_slips, t.frames_computed - 1);
  EXPECT_EQ(t.frames_computed + t.slips + t.grace_slips, t.frames);
  EXPECT_GT(t.dac_holds, 0);
  EXPECT_GE(t.compute_us.min, 3000.0);
  // No catch-up burst: a frame never starts before its own wake-up time, and never
  // after a later frame's wake-up time had already passed when the previous one ended.
  const FrameTimingLog* prev = nullptr;
  std::int64_t computed = 0;
  for (const auto& f : t.log) {
    if (!f.computed) continue;
    ++computed;
    EXPECT_GE(f.wake_ns, f.wake_target_ns) << f.frame;
    if (prev) EXPECT_GE(f.wake_target_ns, prev->ready_ns) << "frame " << f.frame << " was a catch-up frame";
    prev = &f;
  }
  EXPECT_EQ(computed, t.frames_computed);
  EXPECT_LE(computed, static_cast<std::int64_t>(t.frames / 2) + 1);  // at most every other frame

  // The reported mismatch against the theory.
  const Measurement rm = measure(rresp.samples(), s.frame(), theory.a, theory.zeta);
  ASSERT_TRUE(vm.ok) << vm.message;
  std::printf(
      "[realtime] injected 3 ms load at T = 2 ms: %lld overruns, %lld slips, %lld DAC holds of %lld frames\n",
      static_cast<long long>(t.overruns), static_cast<long long>(t.slips),
      static_cast<long long>(t.dac_holds), static_cast<long long>(t.frames));
  std::printf(
      "[realtime]   theory zeta_hat %.5f freq ratio %.5f; virtual measured %.5f %.5f; loaded real time "
      "measured "
      "%s %.5f %.5f\n",
      theory.figures.zeta_hat, theory.figures.freq_ratio, vm.figures.zeta_hat, vm.figures.freq_ratio,
      rm.ok ? "" : "(fit failed)", rm.figures.zeta_hat, rm.figures.freq_ratio);
  EXPECT_NEAR(vm.figures.zeta_hat, theory.figures.zeta_hat, 1e-3);
  if (rm.ok) {
    const double mismatch = std::abs(rm.figures.zeta_hat - theory.figures.zeta_hat) +
                            std::abs(rm.figures.freq_ratio - theory.figures.freq_ratio);
    EXPECT_GT(mismatch, 0.01) << "the slips should have delayed the loop measurably";
  } else {
    EXPECT_TRUE(rm.divergent || !rm.message.empty());
  }
}

TEST(Realtime, OverrunStopEndsTheRunAtTheFirstOverrun) {
  LoopSpec s = paper_loop(2e-3, 0.4, false, SolverSpec::Integrator::Exact);
  Emulator rt(s);
  Recorder r(rt.model().states());
  RealtimeOptions o = test_options();
  o.compute_load_s = 3e-3;
  o.overrun = RealtimeOptions::Overrun::Stop;
  const RunStats rs = run_realtime(rt, &r, o);
  EXPECT_FALSE(rs.completed);
  EXPECT_NE(rs.error.find("--overrun stop"), std::string::npos) << rs.error;
  EXPECT_TRUE(rs.timing->stopped_by_overrun);
  EXPECT_LT(rs.frames, s.frames());
  EXPECT_EQ(static_cast<std::int64_t>(r.rows.size()), rs.frames);
}

TEST(Realtime, StartupGraceFramesAreNotCounted) {
  LoopSpec s = paper_loop(2e-3, 0.1, false, SolverSpec::Integrator::Exact);
  Emulator rt(s);
  RealtimeOptions o = test_options();
  o.compute_load_s = 3e-3;
  o.startup_grace = s.frames();
  const RunStats rs = run_realtime(rt, nullptr, o);
  ASSERT_TRUE(rs.completed) << rs.error;
  EXPECT_EQ(rs.timing->overruns, 0);
  EXPECT_EQ(rs.timing->slips, 0);
  EXPECT_EQ(rs.timing->dac_holds, 0);
  EXPECT_GT(rs.timing->grace_overruns, 0);
  EXPECT_EQ(rs.timing->wake_latency_us.count, 0u);
}

TEST(Realtime, StopRequestEndsAnEndlessRunAtAFrameBoundary) {
  LoopSpec s = paper_loop(1e-3, 1.0, true, SolverSpec::Integrator::Cvode);
  Emulator rt(s);
  Recorder r(rt.model().states());
  std::atomic<bool> stop{false};
  RealtimeOptions o = test_options();
  o.frames = RealtimeOptions::kForever;
  o.stop = &stop;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    stop.store(true);
  });
  const RunStats rs = run_realtime(rt, &r, o);
  stopper.join();
  // Stopped, not completed (issue 15): the run says why it ended, and that no failure did it.
  EXPECT_FALSE(rs.completed);
  EXPECT_TRUE(rs.stopped_by_signal) << rs.error;
  EXPECT_EQ(rs.error, "stopped by a signal at frame " + std::to_string(rs.frames));
  EXPECT_TRUE(rs.timing->stopped_by_signal);
  EXPECT_GT(rs.frames, 0);
  ASSERT_EQ(static_cast<std::int64_t>(r.rows.size()), rs.frames);
  for (std::size_t n = 0; n < r.rows.size(); ++n) ASSERT_EQ(r.rows[n][0], static_cast<double>(n));
}

TEST(Realtime, SampleAtWakeLatchesAfterTheFrameInstant) {
  LoopSpec s = paper_loop(2e-3, 0.3, true, SolverSpec::Integrator::Exact);
  Emulator virt(s);
  Recorder v(virt.model().states());
  virt.run(&v);
  Emulator rt(s);
  Recorder r(rt.model().states());
  RealtimeOptions o = test_options();
  o.sample_at = RealtimeOptions::SampleAt::Wake;
  const RunStats rs = run_realtime(rt, &r, o);
  ASSERT_TRUE(rs.completed) << rs.error;
  ASSERT_EQ(r.rows.size(), v.rows.size());
  EXPECT_EQ(rs.timing->sample_at, "wake");
  // Frame 0 starts from the same state; the wake-up jitter then enters the samples.
  EXPECT_EQ(r.rows[0][2], v.rows[0][2]);
  std::size_t differ = 0;
  for (std::size_t n = 1; n < r.rows.size(); ++n) differ += r.rows[n][4] != v.rows[n][4];  // x_raw
  EXPECT_GT(differ, 0u);
}

TEST(Realtime, BothThreadsPinnedToOneCpu) {
  // --cpu K --analog-cpu K: the hand-offs stay on one CPU. The run is still a real-time
  // run of every frame; each pin is reported as obtained or warned about.
  LoopSpec s = paper_loop(1e-3, 0.2, true, SolverSpec::Integrator::Exact);
  Emulator rt(s);
  Recorder r(rt.model().states());
  RealtimeOptions o = test_options();
  o.cpu = 0;
  o.analog_cpu = 0;
  std::vector<std::string> warnings;
  o.warn = [&](const std::string& w) { warnings.push_back(w); };
  const RunStats rs = run_realtime(rt, &r, o);
  ASSERT_TRUE(rs.completed) << rs.error;
  EXPECT_EQ(static_cast<std::int64_t>(r.rows.size()), s.frames());
  const bool warned_cpu = std::any_of(warnings.begin(), warnings.end(),
                                      [](const std::string& w) { return w.rfind("--cpu ", 0) == 0; });
  const bool warned_analog = std::any_of(warnings.begin(), warnings.end(), [](const std::string& w) {
    return w.rfind("--analog-cpu ", 0) == 0;
  });
  EXPECT_EQ(rs.timing->cpu, warned_cpu ? -1 : 0);
  EXPECT_EQ(rs.timing->analog_cpu, warned_analog ? -1 : 0);
  std::printf("[realtime] pinned to cpu 0: digital %s, analog %s\n", warned_cpu ? "not permitted" : "pinned",
              warned_analog ? "not permitted" : "pinned");
}

TEST(Realtime, WakeModeNeedsTheSampleHold) {
  LoopSpec s = paper_loop(2e-3, 0.1, false, SolverSpec::Integrator::Exact);
  s.adc.sample_hold = false;
  s.adc.conversion_time_s = 0.1e-3;
  Emulator rt(s);
  RealtimeOptions o = test_options();
  o.sample_at = RealtimeOptions::SampleAt::Wake;
  EXPECT_THROW(run_realtime(rt, nullptr, o), InputError);
}

// --- the command line

TEST(RealtimeCli, JsonHasTheTimingKeys) {
  const auto r = run_cli("--clock realtime --frame 1ms --duration 0.3s --no-lcm --json - -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["config"]["clock"], "realtime");
  for (const char* k : {"wake_latency_us", "compute_us", "sample_to_dac_us", "analog_lag_us"})
    for (const char* q : {"p50", "p99", "p999", "max"})
      EXPECT_TRUE(j["timing"][k].contains(q)) << k << "." << q;
  for (const char* k : {"overruns", "slips"}) EXPECT_TRUE(j["timing"][k].is_number_integer()) << k;
  EXPECT_EQ(j["run"]["frames"], 300);
}

TEST(RealtimeCli, BadRealtimeFlagsExitTwo) {
  for (const char* args : {"--clock virtual --duration inf", "--sample-at later --duration 0.1s",
                           "--overrun retry --duration 0.1s", "--clock virtual --compute-load 1ms",
                           "--clock virtual --analog-cpu 0", "--analog-cpu -2 --duration 0.1s",
                           "--compute-load 1parsec --duration 0.1s"}) {
    const auto r = run_cli(std::string(args) + " --no-lcm");
    EXPECT_EQ(r.code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find("error"), std::string::npos) << args;
  }
}

TEST(RealtimeCli, SigintStopsAnEndlessRunAtAFrameBoundaryAndFlushesTheOutputs) {
  // Per-process names: several builds' suites may run at once on one machine.
  const std::string dir = ::testing::TempDir() + "/rt-inf-" + std::to_string(::getpid());
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  const std::string csv = dir + "/rt-inf.csv", json = dir + "/rt-inf.json", code = dir + "/rt-inf.code";
  // The signal goes only once frames are being written (the run has started and its
  // handlers are in place), however slowly a loaded machine starts the process.
  const std::string cmd =
      "sh -c '" + std::string(HYBRIDSIM_CLI) + " --frame 1ms --duration inf --no-lcm -q --csv " + csv +
      " --json " + json + " >/dev/null 2>&1 & pid=$!; i=0; " + "while [ \"$(cat " + csv +
      ".partial 2>/dev/null | wc -l)\" -lt 50 ] && [ $i -lt 600 ]; do sleep 0.05; i=$((i+1)); done; " +
      "kill -INT $pid; wait $pid; echo $? >" + code + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_EQ(std::stoi(slurp(code)), 0);
  const auto j = nlohmann::json::parse(slurp(json));
  EXPECT_TRUE(j["timing"]["stopped_by_signal"].get<bool>());
  const std::int64_t frames = j["run"]["frames"];
  EXPECT_GT(frames, 0);
  const std::string rows = slurp(csv);
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 1 + frames);  // every frame flushed
}

}  // namespace
