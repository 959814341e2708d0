#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <vector>

#include "commands.hpp"
#include "output_file.hpp"
#include "realtime_options.hpp"
#include "hybridsim/telemetry/csv_writer.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/telemetry/lcm_publisher.hpp"
#include "hybridsim/study/loop_run.hpp"
#include "hybridsim/study/study_report.hpp"
#include "hybridsim/telemetry/report.hpp"
#include "hybridsim/theory/theory.hpp"
#include "analysis_report.hpp"
#include "progress_sink.hpp"
#include "run_plot.hpp"
#include "run_outcome.hpp"
#include "hybridsim/telemetry/lcm_url.hpp"
#include "value_types.hpp"

namespace hybridsim::cli {

namespace {

void print_summary(std::FILE* out, const LoopSpec& s, const RunStats& r) {
  std::fprintf(out, "hybridsim: loop %s", s.name.c_str());
  if (std::isfinite(s.a))
    std::fprintf(out, ", a = %.6g rad/s (%.6g Hz), zeta = %.6g", s.a, s.a / (2 * M_PI), s.zeta);
  std::fprintf(out, "\n  frame T = %.6g s", s.frame());
  if (std::isfinite(s.a))
    std::fprintf(out, " (aT = %.6g, %.1f frames/radian)", s.a * s.frame(), 1 / (s.a * s.frame()));
  std::fprintf(out, ", DAC delay %.6g s, %s\n", s.dac_delay(),
               s.adc.sample_hold ? "sample-hold" : "no sample-hold (skewed)");
  if (s.update.enabled)
    std::fprintf(out, "  rate updating: %s derivative, h = %.6g s\n", to_string(s.update.derivative),
                 s.horizon());
  else
    std::fprintf(out, "  rate updating: off\n");
  std::fprintf(out, "  integrator %s", to_string(s.solver.integrator));
  if (s.solver.integrator == SolverSpec::Integrator::Cvode)
    std::fprintf(out, " (%s, rtol %.3g, atol %.3g): %llu steps, %llu rhs evaluations, %llu restarts",
                 to_string(s.solver.method), s.solver.effective_rtol(), s.solver.effective_atol(),
                 static_cast<unsigned long long>(r.integrator.steps),
                 static_cast<unsigned long long>(r.integrator.rhs_evals),
                 static_cast<unsigned long long>(r.integrator.restarts));
  std::fprintf(out, "\n  %lld frames in %.3f s wall (%.4g frames/s)\n", static_cast<long long>(r.frames),
               r.wall_s, r.frames_per_s);
  if (r.adc_saturations || r.dac_saturations || r.table_out_of_range)
    std::fprintf(out,
                 "  warning: %llu ADC saturations, %llu DAC saturations, %llu table inputs out of range\n",
                 static_cast<unsigned long long>(r.adc_saturations),
                 static_cast<unsigned long long>(r.dac_saturations),
                 static_cast<unsigned long long>(r.table_out_of_range));
  if (!r.completed) std::fprintf(out, "  stopped early: %s\n", r.error.c_str());
}

}  // namespace

void add_measure_options(CLI::App& run, RunOptions& o) {
  const char* g = "Measurement";
  run.add_option("--measure-channel", o.measure_channel,
                 "Channel whose samples are fitted: its name or index (default 0)")
      ->group(g)
      ->type_name("NAME|INDEX");
  run.add_option("--mode", o.mode,
                 "Mode of the continuous loop to measure and compare, by number (theory --loop lists "
                 "them; default the dominant one)")
      ->group(g)
      ->type_name("N");
  run.add_option("--plot", o.plot,
                 "Figure of the response against the ideal continuous loop and the theory's envelope, "
                 "FILE.svg, .png or .pdf (python3-matplotlib)")
      ->group("Output")
      ->type_name("FILE");
}

int run_command(const RunOptions& o) {
  LoopOptions loop = o.loop;
  const bool forever = take_duration_inf(loop, o.clock);  // --duration inf (realtime_options.hpp)
  if (o.csv == "-" && o.json == "-")
    throw InputError("--csv: --csv - and --json - cannot both write to stdout");
  const bool lcm_on = lcm_enabled(o.lcm, o.clock);
  check_distinct_files({{"--csv", o.csv},
                        {"--json", o.json},
                        {"--plot", o.plot},
                        {"--lcm-url", lcm_on ? lcm_log_path(o.lcm.url) : ""}},
                       loop_inputs(o.loop.loop_file, o.loop.table_file));
  // From here a signal stops the run at a frame boundary and every output is still written.
  StopOnSignal signals;
  // Opened before the run, so that a bad path fails before the work, not after it.
  std::optional<OutputFile> json_out;
  if (!o.json.empty()) json_out.emplace(o.json, "--json");
  std::optional<Plotter> plot;
  if (!o.plot.empty()) plot = check_run_plot(o.plot);
  // One pipeline (study/): a loop with equations runs from its operating point (the file's
  // trim, or a trim solve) and is compared with the theory of its linearisation there; with
  // --mode every figure (measured and theory) is against that mode's continuous root.
  PrepareOptions popt;
  popt.mode = o.mode;
  popt.channel = o.measure_channel;
  popt.loop_origin = loop_origin(o.loop);
  const PreparedLoop prepared = prepare(make_spec(loop), popt);
  LoopRun run(prepared);
  Emulator& em = run.emulator();
  const LoopSpec& theory_spec = prepared.linear;
  const TheoryResult& full_theory = prepared.full_theory;
  const TheoryResult& theory = prepared.theory;
  const std::optional<LoopMode>& chosen = prepared.mode;
  const std::size_t channel = prepared.channel;
  const ResponseRecorder& response = run.response();
  TeeSink sinks;
  std::unique_ptr<CsvFrameWriter> csv;
  if (!o.csv.empty()) sinks.add((csv = std::make_unique<CsvFrameWriter>(o.csv, em)).get());
  std::unique_ptr<LcmPublisher> lcm;  // LCM telemetry (lcm_options.hpp decides when)
  if (lcm_on) {
    LcmSettings ls = make_lcm_settings(o.lcm, o.clock);
    ls.ref_a = theory.a, ls.ref_zeta = theory.zeta;
    try {
      lcm = std::make_unique<LcmPublisher>(ls, em, config_json(em.spec()));
      sinks.add(lcm.get());
    } catch (const InputError& e) {
      // Telemetry the user did not ask for by URL must not stop the loop (a machine
      // without a multicast route, say): warn and run on. A given --lcm-url stays fatal.
      if (o.lcm.url_given) throw;
      std::fprintf(stderr, "hybridsim: warning: %s; running without LCM\n", e.what());
    }
  }
  // The status line on stderr, for both clocks (it replaces the real-time runner's own).
  std::unique_ptr<ProgressSink> progress;
  if (!o.quiet)
    sinks.add((progress = std::make_unique<ProgressSink>(forever ? 0 : em.spec().frames(), em.spec().frame(),
                                                         o.clock, stderr))
                  .get());
  const RunStats r = run_with_clock(run, &sinks, o.clock, o.rt,
                                    /*quiet: the ProgressSink is the status line*/ true, forever, signals);
  if (progress) progress->finish();
  const CsvOutcome csv_outcome = csv ? csv->close() : CsvOutcome{};
  const RunVerdict verdict = run.judge(r);
  const Measurement& measured = verdict.measured;
  const std::string& diverged = verdict.diverged;
  nlohmann::json summary = run_document(run, r, verdict);
  if (forever) summary["config"]["duration_s"] = nullptr;  // --duration inf: until stopped
  mark_stop(summary, r, signals.signal(), forever);
  RunLosses losses;
  summary["outputs"] = outputs_json(csv ? &csv_outcome : nullptr, losses);
  summary["lcm"] =
      lcm ? lcm->finish(summary, RunOutcome::of(r, measured, theory)) : nlohmann::json{{"enabled", false}};
  if (lcm && !lcm->log_error().empty()) losses.lines.push_back(lcm->log_error());
  if (json_out) {
    json_out->stream() << summary.dump(2) << '\n';
    const std::string e = json_out->try_finish();
    if (!e.empty()) losses.lines.push_back(e);
  }
  if (!o.quiet) {
    std::FILE* out = o.json == "-" || o.csv == "-" ? stderr : stdout;
    print_summary(out, em.spec(), r);
    if (!prepared.start.empty()) std::fprintf(out, "  start: %s\n", prepared.start.c_str());
    if (!prepared.tolerance_note.empty()) std::fprintf(out, "  note: %s\n", prepared.tolerance_note.c_str());
    for (const auto& w : prepared.linearisation.warnings) std::fprintf(out, "  warning: %s\n", w.c_str());
    if (r.timing) std::fputs(timing_text(*r.timing).c_str(), out);
    if (chosen || channel != 0)
      std::fprintf(out, "  measured from channel %zu (%s), %s\n", channel,
                   em.spec().channels[channel].name.c_str(),
                   chosen ? chosen->name().c_str() : "the dominant mode");
    print_analysis(out, theory_spec, theory, &measured);
    print_lcm_summary(out, summary["lcm"]);
  }
  if (plot) write_run_plot(*plot, em.spec(), full_theory, response, prepared.channel_offset, measured);
  if (!r.completed && !r.stopped_by_signal) {
    std::fprintf(stderr, "hybridsim: error: %s\n", r.error.c_str());
    run_exit_code(losses, r, 0, forever, 1);
    return 1;
  }
  if (!diverged.empty()) {
    std::fprintf(stderr, "hybridsim: error: %s\n", diverged.c_str());
    run_exit_code(losses, r, 0, forever, 1);
    return 1;
  }
  return run_exit_code(losses, r, signals.signal(), forever, 0);
}

}  // namespace hybridsim::cli
