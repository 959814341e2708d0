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
#include "hybridsim/analysis/measurement.hpp"
#include "hybridsim/telemetry/report.hpp"
#include "hybridsim/theory/theory.hpp"
#include "analysis_report.hpp"
#include "progress_sink.hpp"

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

int run_command(const RunOptions& o) {
  LoopOptions loop = o.loop;
  const bool forever = take_duration_inf(loop, o.clock);  // --duration inf (realtime_options.hpp)
  if (o.csv == "-" && o.json == "-")
    throw InputError("--csv: --csv - and --json - cannot both write to stdout");
  check_distinct_files({{"--csv", o.csv}, {"--json", o.json}},
                       {{"--loop", o.loop.loop_file}, {"--table", o.loop.table_file}});
  // Opened before the run, so that a bad path fails before the work, not after it.
  std::optional<OutputFile> json_out;
  if (!o.json.empty()) json_out.emplace(o.json, "--json");
  Emulator em(make_spec(loop));
  const TheoryResult theory = analyse(em.spec());
  TeeSink sinks;
  ResponseRecorder response(em.spec());
  std::unique_ptr<CsvFrameWriter> csv;
  if (!o.csv.empty()) sinks.add((csv = std::make_unique<CsvFrameWriter>(o.csv, em)).get());
  std::unique_ptr<LcmPublisher> lcm;  // LCM telemetry (lcm_options.hpp decides when)
  if (lcm_enabled(o.lcm, o.clock)) {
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
  // A long virtual run on a terminal shows how far it is (real-time runs have a status line).
  std::unique_ptr<ProgressSink> progress;
  if (!o.quiet && o.clock == Clock::Virtual && ProgressSink::wanted(stderr))
    sinks.add((progress = std::make_unique<ProgressSink>(em.spec().frames(), stderr)).get());
  // Last: it stops a diverging run by throwing, after the CSV and LCM got that frame.
  sinks.add(&response);
  const RunStats r = run_with_clock(em, &sinks, o.clock, o.rt, o.quiet, forever);
  if (progress) progress->finish();
  if (csv) csv->close();
  Measurement measured = measure(response, em.spec().frame(), theory.a, theory.zeta);
  if (measured.diverged_frame < 0 && (measured.divergent || !r.completed))
    measured.diverged_frame = response.left_adc_range_at();
  if (!r.completed) measured.divergent = true;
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
  if (measured.ok && !measured.oscillatory && measured.real_roots.size() == 1 && theory.split &&
      theory.real_roots.size() == 2)
    summary["measured"]["note"] = "second real root not resolved by the fit (the theory has two)";
  summary["theory"] = theory_json(em.spec(), theory);
  if (forever) summary["config"]["duration_s"] = nullptr;  // --duration inf: until stopped
  summary["lcm"] =
      lcm ? lcm->finish(summary, RunOutcome::of(r, measured, theory)) : nlohmann::json{{"enabled", false}};
  if (json_out) {
    json_out->stream() << summary.dump(2) << '\n';
    json_out->finish();
  }
  if (!o.quiet) {
    std::FILE* out = o.json == "-" || o.csv == "-" ? stderr : stdout;
    print_summary(out, em.spec(), r);
    if (r.timing) std::fputs(timing_text(*r.timing).c_str(), out);
    print_analysis(out, em.spec(), theory, &measured);
    print_lcm_summary(out, summary["lcm"]);
  }
  if (!r.completed) {
    std::fprintf(stderr, "hybridsim: error: %s\n", r.error.c_str());
    return 1;
  }
  if (!diverged.empty()) {
    std::fprintf(stderr, "hybridsim: error: %s\n", diverged.c_str());
    return 1;
  }
  return 0;
}

}  // namespace hybridsim::cli
