// `hybridsim plant`: the analog plant of a loop split over LCM, against a digital
// computer in another process (docs/hil.md).
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "analysis_report.hpp"
#include "choice.hpp"
#include "hil_options.hpp"
#include "hybridsim/study/loop_run.hpp"
#include "hybridsim/study/study_report.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/hil/lcm_link.hpp"
#include "hybridsim/realtime/plant_runner.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_digest.hpp"
#include "hybridsim/spec/units.hpp"
#include "hybridsim/telemetry/csv_writer.hpp"
#include "hybridsim/telemetry/report.hpp"
#include "hybridsim/theory/theory.hpp"
#include "output_file.hpp"
#include "run_outcome.hpp"
#include "value_types.hpp"

namespace hybridsim::cli {

namespace {

void add_link_options(CLI::App& app, HilLinkOptions& o) {
  const char* g = "Link";
  app.add_option(
         "--lcm,--lcm-url", o.url,
         "LCM URL of the link (default LCM's, udpm://239.255.76.67:7667?ttl=0); both sides give the same")
      ->group(g)
      ->type_name("URL");
  app.add_option("--channel,--lcm-channel", o.channel,
                 "Channel prefix: PREFIX_ADC, PREFIX_DAC, PREFIX_HIL (default HYBRIDSIM)")
      ->group(g)
      ->type_name("PREFIX");
  app.add_option("--connect-timeout", o.connect_timeout,
                 "Give up when the other side has not answered the hand-shake by then (default 60s)")
      ->group(g)
      ->type_name(kDuration);
}

nlohmann::json link_json(const LinkReport& l) {
  return {{"dac_apply", l.dac_apply},
          {"adc_sent", l.adc_sent},
          {"dac_received", l.dac_received},
          {"dac_late", l.dac_late},
          {"dac_missing", l.dac_missing},
          {"adc_lost", l.adc_lost},
          {"dac_ignored", l.dac_ignored},
          {"sample_to_dac_us", latency_json(l.sample_to_dac_us)},
          {"digital_compute_us", latency_json(l.digital_compute_us)},
          {"frames_missing", l.frames_missing},
          {"frames_late", l.frames_late},
          {"digital_lost", l.digital_lost},
          {"lost_at_frame", l.lost_at_frame},
          {"plant_stalls", l.plant_stalls},
          {"plant_stall_max_ms", l.plant_stall_max_ms}};
}

void print_link(std::FILE* out, const LinkReport& l, bool lockstep) {
  std::fprintf(out,
               "  link: dac-apply %s%s: %lld ADC messages sent, %lld DAC messages received (%lld late, %lld "
               "frames without one), %lld ADC messages lost (slips at the digital side), %lld ignored\n",
               l.dac_apply.c_str(), lockstep ? ", lock-step (virtual clock)" : "",
               static_cast<long long>(l.adc_sent), static_cast<long long>(l.dac_received),
               static_cast<long long>(l.dac_late), static_cast<long long>(l.dac_missing),
               static_cast<long long>(l.adc_lost), static_cast<long long>(l.dac_ignored));
  const auto& d = l.sample_to_dac_us;
  std::fprintf(out, "    %s  p50 %9.1f  p99 %9.1f  max %9.1f  mean %9.1f us  (%llu)\n",
               lockstep ? "ADC sent to DAC in" : "sample to DAC in  ", d.p50, d.p99, d.max, d.mean,
               static_cast<unsigned long long>(d.count));
  // The frames themselves, the first few of each (all of them, to 1000, in the JSON).
  auto list = [out](const char* what, const std::vector<std::int64_t>& v, std::int64_t total) {
    if (v.empty()) return;
    std::string s;
    for (std::size_t i = 0; i < v.size() && i < 12; ++i) s += (i ? ", " : "") + std::to_string(v[i]);
    if (total > 12) s += ", ...";
    // The count first, then the frame numbers named as such ("1 frame ...: frame 450"),
    // so that a lone frame number does not read as a count.
    const bool one = total == 1;
    std::fprintf(out, "    %lld frame%s %s: frame%s %s\n", static_cast<long long>(total), one ? "" : "s",
                 what, v.size() == 1 ? "" : "s", s.c_str());
  };
  list("without a DAC message", l.frames_missing, l.dac_missing);
  list("with a late DAC message", l.frames_late, l.dac_late);
  if (l.plant_stalls > 0)
    std::fprintf(out,
                 "    the plant itself stalled %lld time%s (longest %.0f ms; not counted as the digital "
                 "computer's silence)\n",
                 static_cast<long long>(l.plant_stalls), l.plant_stalls == 1 ? "" : "s",
                 l.plant_stall_max_ms);
  const auto& c = l.digital_compute_us;
  std::fprintf(out, "    digital compute     p50 %9.1f  p99 %9.1f  max %9.1f  mean %9.1f us  (%llu)\n", c.p50,
               c.p99, c.max, c.mean, static_cast<unsigned long long>(c.count));
}

/// --dac-apply arrival: the loop's DAC delay is the link's, so the theory is evaluated at
/// the measured mean sample-to-DAC delay beside the nominal one.
nlohmann::json print_arrival_theory(std::FILE* out, const LoopSpec& spec, const TheoryResult& nominal,
                                    const LinkReport& l) {
  if (l.sample_to_dac_us.count == 0) return nullptr;
  LoopSpec at = spec;
  const double d = l.sample_to_dac_us.mean * 1e-6;
  at.timing.dac_delay_s = d;
  if (at.update.enabled && std::isnan(at.update.horizon_s)) at.update.horizon_s = spec.horizon();
  const TheoryResult t = analyze(at);
  LoopSpec comp = at;
  comp.update.horizon_s = std::numeric_limits<double>::quiet_NaN();  // h = T/2 + delay (+ tf)
  const double h_comp = comp.horizon();
  if (out) {
    std::fprintf(out, "  link theory (--dac-apply arrival): DAC delay nominal %.6g s, measured mean %.6g s\n",
                 spec.dac_delay(), d);
    std::fprintf(out, "                       freq_ratio       zeta_hat\n");
    std::fprintf(out, "  theory (nominal)   %.10f   %.10f\n", nominal.figures.freq_ratio,
                 nominal.figures.zeta_hat);
    std::fprintf(out, "  theory (measured)  %.10f   %.10f   (max|z| = %.9g, %s)\n", t.figures.freq_ratio,
                 t.figures.zeta_hat, t.max_abs_root, stability_verdict(t));
    if (spec.update.enabled)
      std::fprintf(out,
                   "  updating horizon that compensates the measured delay: h = %.6g s (this run: %.6g s)\n",
                   h_comp, spec.horizon());
  }
  nlohmann::json j = {{"dac_delay_nominal_s", spec.dac_delay()},
                      {"dac_delay_measured_s", d},
                      {"freq_ratio", t.figures.freq_ratio},
                      {"zeta_hat", t.figures.zeta_hat},
                      {"max_abs_root", t.max_abs_root}};
  if (spec.update.enabled) j["compensating_horizon_s"] = h_comp;
  return j;
}

}  // namespace

CLI::App* add_plant_command(CLI::App& app, PlantCommandOptions& o) {
  CLI::App* c = app.add_subcommand(
      "plant", "Run the analog plant in real time against a digital computer in another process (LCM)");
  add_loop_options(*c, o.loop);
  const char* g = "Link";
  c->add_option_function<std::string>(
       "--clock",
       [&o](const std::string& v) {
         const auto k = parse_clock(v);
         if (!k)
           throw CLI::ValidationError("--clock", "unknown value '" + v + "' (choose realtime, virtual)");
         o.clock = *k;
       },
       "realtime: frames at the wall-clock rate, a late DAC message is an overrun | virtual: lock-step, the "
       "plant waits for every DAC message (deterministic) (default realtime)")
      ->type_name("CLOCK")
      ->group(g);
  add_choice<PlantOptions::DacApply>(
      *c, "--dac-apply", o.dac_apply,
      {{"frame", PlantOptions::DacApply::Frame}, {"arrival", PlantOptions::DacApply::Arrival}},
      "frame: a DAC value is applied at its frame clock, as in-process (late = overrun, the DAC holds) | "
      "arrival: the moment it arrives, as an asynchronous DAC (default frame)")
      ->group(g);
  c->add_option(
       "--link-timeout", o.link_timeout,
       "No DAC message for this long: the digital computer is lost, the run ends, exit 1 (default 0.5s)")
      ->group(g)
      ->type_name(kDuration);
  add_link_options(*c, o.link);
  add_realtime_options(*c, o.rt);
  c->add_option("--csv", o.csv, "Write one row per frame to FILE")->group("Output")->type_name(kFile);
  c->add_option("--json", o.json, "Write the summary JSON to FILE ('-' for stdout)")
      ->group("Output")
      ->type_name(kFile);
  c->add_flag("--quiet,-q", o.quiet, "No human-readable summary")->group("Output");
  c->footer(
      "Start `hybridsim digital` (or your own digital computer, examples/digital-computer/) with the same\n"
      "loop flags and --lcm on the other side. Examples:\n"
      "  hybridsim plant --frame 10ms --duration 5s &  hybridsim digital --frame 10ms --duration 5s\n"
      "  hybridsim plant --clock virtual --csv frames.csv      lock-step: equals `run --clock virtual`\n"
      "  hybridsim plant --frame 2ms --update --dac-apply arrival\n"
      "Exit codes: 0 ok, 1 the run failed (digital computer lost, diverged), 2 bad input or loop mismatch.");
  return c;
}

int plant_command(const PlantCommandOptions& o) {
  if (o.clock == Clock::Virtual && !realtime_defaults(o.rt))
    throw InputError(
        "--clock: --sample-at, --overrun, --startup-grace, --rt-priority, --cpu, --analog-cpu, --no-mlock "
        "and "
        "--compute-load need --clock realtime");
  if (o.loop.duration == "inf") throw InputError("--duration: a plant runs a finite duration");
  check_hil_prefix(o.link.channel);
  check_distinct_files({{"--csv", o.csv}, {"--json", o.json}},
                       loop_inputs(o.loop.loop_file, o.loop.table_file));
  PlantOptions po;
  po.dac_apply = o.dac_apply;
  po.lockstep = o.clock == Clock::Virtual;
  po.link_timeout_s = parse_duration(o.link_timeout, "--link-timeout");
  if (!(po.link_timeout_s > 0)) throw InputError("--link-timeout: must be > 0");
  const double connect_s = parse_duration(o.link.connect_timeout, "--connect-timeout");
  if (!(connect_s > 0)) throw InputError("--connect-timeout: must be > 0");
  // What run_plant would refuse, refused before the hand-shake waits for a peer.
  if (po.lockstep && po.dac_apply == PlantOptions::DacApply::Arrival)
    throw InputError(
        "--dac-apply: arrival needs the real-time clock (a lock-step plant has no arrival times)");
  if (o.rt.sample_at != RealtimeOptions::SampleAt::Frame)
    throw InputError("--sample-at: the plant samples at the frame clock (wake is not offered)");
  // From here on a signal stops the command at its next look at the flag: the set-up, the
  // hand-shake's wait and the run (every wait at most rt::kStopPollNs).
  StopOnSignal signals;
  std::optional<OutputFile> json_out;
  if (!o.json.empty()) json_out.emplace(o.json, "--json");
  // The first step of every run (study/prepared_loop.hpp): a loop with equations starts at
  // its operating point and is compared with the theory of its linearisation there, as in
  // `run --loop`.
  PrepareOptions popt;
  popt.loop_origin = loop_origin(o.loop);
  const PreparedLoop prepared = prepare(make_spec(o.loop), popt);
  LoopRun run(prepared);
  Emulator& em = run.emulator();
  const LoopSpec& spec = em.spec();
  const TheoryResult& theory = prepared.theory;
  TeeSink sinks;
  std::unique_ptr<CsvFrameWriter> csv;
  if (!o.csv.empty()) sinks.add((csv = std::make_unique<CsvFrameWriter>(o.csv, em)).get());
  sinks.add(&run.response());  // last: it stops a diverging run by throwing

  LcmPlantLink link(o.link.url, o.link.channel, spec);
  RealtimeOptions rt = make_realtime_options(em, o.rt, o.quiet, false);
  rt.stop = signals.flag();
  if (!link.connect(connect_s, signals.flag())) {
    // No frame ran: no summary, no output left behind (the partial files are removed).
    std::fprintf(stderr, "hybridsim: stopped by %s while waiting for the digital computer; no frame ran\n",
                 signal_name(signals.signal()).c_str());
    return 128 + signals.signal();
  }
  PlantResult pr;
  try {
    pr = run_plant(em, &sinks, link, rt, po);
  } catch (...) {
    link.send_end(0, false, "the plant failed to start");
    throw;
  }
  const RunStats& r = pr.stats;
  link.send_end(r.frames, r.completed && r.frames == spec.frames(), r.error);
  const CsvOutcome csv_outcome = csv ? csv->close() : CsvOutcome{};

  const RunVerdict verdict = run.judge(r);
  const Measurement& measured = verdict.measured;
  nlohmann::json summary = run_document(run, r, verdict);
  summary["link"] = link_json(pr.link);
  summary["link"]["lockstep"] = po.lockstep;
  mark_stop(summary, r, signals.signal(), false);
  RunLosses losses;
  summary["outputs"] = outputs_json(csv ? &csv_outcome : nullptr, losses);
  std::FILE* out = o.json == "-" ? stderr : stdout;
  const bool arrival = o.dac_apply == PlantOptions::DacApply::Arrival;
  if (!o.quiet) {
    std::fprintf(out, "hybridsim plant: loop %s, digest %s, frame T = %.6g s, DAC delay %.6g s\n",
                 spec.name.c_str(), loop_digest_hex(spec).c_str(), spec.frame(), spec.dac_delay());
    std::fprintf(out, "  %lld frames in %.3f s wall (%.4g frames/s)\n", static_cast<long long>(r.frames),
                 r.wall_s, r.frames_per_s);
    if (r.timing && !po.lockstep) std::fputs(timing_text(*r.timing).c_str(), out);
    print_link(out, pr.link, po.lockstep);
    print_analysis(out, prepared.linear, theory, &measured);
  }
  if (arrival)
    summary["link"]["theory_at_measured_delay"] =
        print_arrival_theory(o.quiet ? nullptr : out, prepared.linear, theory, pr.link);
  if (json_out) {
    json_out->stream() << summary.dump(2) << '\n';
    const std::string e = json_out->try_finish();
    if (!e.empty()) losses.lines.push_back(e);
  }
  if (!r.completed && !r.stopped_by_signal) {
    std::fprintf(stderr, "hybridsim: error: %s; %lld frames written\n", r.error.c_str(),
                 static_cast<long long>(r.frames));
    run_exit_code(losses, r, 0, false, 1);
    return 1;
  }
  if (!verdict.diverged.empty()) {  // as `run`: divergence is exit 1 (README)
    std::fprintf(stderr, "hybridsim: error: %s\n", verdict.diverged.c_str());
    run_exit_code(losses, r, 0, false, 1);
    return 1;
  }
  return run_exit_code(losses, r, signals.signal(), false, 0);
}

}  // namespace hybridsim::cli
