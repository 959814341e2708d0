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
#include "hybridsim/spec/linearise.hpp"
#include "hybridsim/telemetry/lcm_publisher.hpp"
#include "hybridsim/analysis/loop_frame_rate.hpp"
#include "hybridsim/analysis/loop_modes.hpp"
#include "hybridsim/analysis/measurement.hpp"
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

// --measure-channel: a channel's name, else its index.
std::size_t measured_channel(const std::string& text, const LoopSpec& s) {
  if (text.empty()) return 0;
  for (std::size_t k = 0; k < s.channels.size(); ++k)
    if (s.channels[k].name == text) return k;
  std::string names;
  for (std::size_t k = 0; k < s.channels.size(); ++k)
    names += (k ? ", " : "") + std::to_string(k) + " " + s.channels[k].name;
  const bool digits = text.find_first_not_of("0123456789") == std::string::npos;
  if (!digits || text.size() > 9)
    throw InputError("--measure-channel: '" + text + "' is not a channel of loop " + s.name +
                     " (its channels: " + names + ")");
  const std::size_t k = std::stoul(text);
  if (k >= s.channels.size())
    throw InputError("--measure-channel: " + text + " is out of range: loop " + s.name + " has " +
                     std::to_string(s.channels.size()) + " channels (" + names + ")");
  return k;
}

// The mode --mode names, its hybrid root continued from the continuous loop up to the run's
// frame, and the theory re-expressed for it (the figures against that mode's root).
struct ChosenMode {
  LoopMode mode;
  TheoryResult theory;
};
std::optional<ChosenMode> chosen_mode(const std::string& text, const LoopSpec& spec, const TheoryResult& t) {
  if (text.empty()) return std::nullopt;
  const std::vector<LoopMode> modes = continuous_modes(t);
  if (text == "all")
    throw InputError("--mode: run measures one mode: give its number (1.." + std::to_string(modes.size()) +
                     ")");
  const std::vector<int> k = parse_mode_choice(text, modes.size(), "--mode");
  const LoopMode& m = modes[static_cast<std::size_t>(k.at(0) - 1)];
  if (m.kind == LoopMode::Kind::Neutral)
    throw InputError("--mode: " + m.name() + " has no frequency or damping to measure");
  const TrackedPoint p = track_modes(spec, modes);
  return ChosenMode{m, focus_on_mode(t, m, p.root[static_cast<std::size_t>(k[0] - 1)])};
}

// The theory of a loop whose values defeat the eigen-solver (a table or A entry of 1e308)
// fails with a message that names the files the loop came from.
TheoryResult analyse_naming_inputs(const LoopSpec& spec, const LoopOptions& loop) {
  try {
    return analyse(spec);
  } catch (const RunError& e) {
    std::string from;
    if (!loop.loop_file.empty()) from += " --loop " + loop.loop_file;
    if (!loop.table_file.empty()) from += " --table " + loop.table_file;
    if (from.empty()) throw;
    throw RunError(std::string(e.what()) + " for the loop of" + from +
                   " (are its values finite and of sane size?)");
  }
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
                       {{"--loop", o.loop.loop_file}, {"--table", o.loop.table_file}});
  // From here a signal stops the run at a frame boundary and every output is still written.
  StopOnSignal signals;
  // Opened before the run, so that a bad path fails before the work, not after it.
  std::optional<OutputFile> json_out;
  if (!o.json.empty()) json_out.emplace(o.json, "--json");
  std::optional<Plotter> plot;
  if (!o.plot.empty()) plot = check_run_plot(o.plot);
  // A loop with equations runs from its operating point (the file's trim, or a trim
  // solve) and is compared with the theory of its linearisation there (spec/linearise.hpp).
  LoopSpec spec = make_spec(loop);
  std::optional<OperatingPoint> op;
  std::optional<LoopSpec> linear;
  if (spec.patch.equations) {
    op = default_operating_point(spec);
    linear = linearise(spec, *op);
    spec = at_operating_point(spec, *op);
  }
  Emulator em(spec);
  const LoopSpec& theory_spec = linear ? *linear : em.spec();
  const TheoryResult full_theory = analyse_naming_inputs(theory_spec, o.loop);
  const std::size_t channel = measured_channel(o.measure_channel, em.spec());
  const std::optional<ChosenMode> chosen = chosen_mode(o.mode, theory_spec, full_theory);
  // With --mode every figure (measured and theory) is against that mode's continuous root.
  const TheoryResult& theory = chosen ? chosen->theory : full_theory;
  TeeSink sinks;
  ResponseRecorder response(em.spec(), channel);
  if (op) response.set_offset(op->channels.at(channel));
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
  // Last: it stops a diverging run by throwing, after the CSV and LCM got that frame.
  sinks.add(&response);
  const RunStats r = run_with_clock(em, &sinks, o.clock, o.rt,
                                    /*quiet: the ProgressSink is the status line*/ true, forever, signals);
  if (progress) progress->finish();
  const CsvOutcome csv_outcome = csv ? csv->close() : CsvOutcome{};
  ModeFitOptions fit;
  if (chosen) fit.s_ideal = chosen->mode.s;  // the fit picks the fitted mode nearest it
  Measurement measured = measure(response, em.spec().frame(), theory.a, theory.zeta, fit);
  if (measured.diverged_frame < 0 && (measured.divergent || !r.completed))
    measured.diverged_frame = response.left_adc_range_at();
  if (!r.completed && !r.stopped_by_signal) measured.divergent = true;
  // A response that grows without reaching the divergence bound is diverging too (README:
  // divergence exits 1): the fitted mode is outside the unit circle.
  std::string diverged;
  if (r.completed && measured.divergent) {
    if (response.diverged_at() >= 0) {
      diverged = "diverged at frame " + std::to_string(measured.diverged_frame) + ": " + measured.message;
    } else {
      // No bound stopped the run: it went on to its end, and the verdict comes from the
      // fitted growing mode, so say that and where the response first left the range.
      std::ostringstream os;
      os << "diverging: the fitted mode grows (sigma " << measured.sigma << " 1/s, |z| "
         << std::exp(measured.sigma * em.spec().frame()) << ")";
      if (response.left_adc_range_at() >= 0)
        os << "; the response first left the ADC range at frame " << response.left_adc_range_at();
      os << "; all " << r.frames << " frames written";
      diverged = os.str();
    }
  }
  auto summary = summary_json(em.spec(), r);
  if (!diverged.empty()) summary["run"]["error"] = diverged;
  summary["measured"] = measured_json(measured);
  // Beside "measured" (not in it): `analyze LOG` reproduces "measured" from the log alone.
  summary["measured_from"] = {
      {"channel", {{"index", channel}, {"name", em.spec().channels[channel].name}}},
      {"mode", chosen ? nlohmann::json{{"number", chosen->mode.number},
                                       {"name", chosen->mode.name()},
                                       {"s", {{"re", chosen->mode.s.real()}, {"im", chosen->mode.s.imag()}}}}
                      : nlohmann::json("dominant")}};
  if (measured.ok && !measured.oscillatory && measured.real_roots.size() == 1 && theory.split &&
      theory.real_roots.size() == 2)
    summary["measured"]["note"] = "second real root not resolved by the fit (the theory has two)";
  summary["theory"] = theory_json(theory_spec, theory);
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
    if (r.timing) std::fputs(timing_text(*r.timing).c_str(), out);
    if (chosen || channel != 0)
      std::fprintf(out, "  measured from channel %zu (%s), %s\n", channel,
                   em.spec().channels[channel].name.c_str(),
                   chosen ? chosen->mode.name().c_str() : "the dominant mode");
    print_analysis(out, theory_spec, theory, &measured);
    print_lcm_summary(out, summary["lcm"]);
  }
  if (plot)
    write_run_plot(*plot, em.spec(), full_theory, response, op ? op->channels.at(channel) : 0.0, measured);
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
