// `hybridsim analyze LOG`: a recorded run read back from an LCM log and measured again.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/telemetry/lcm_log.hpp"
#include "json_output.hpp"
#include "lcm_options.hpp"
#include "output_file.hpp"
#include "realtime_options.hpp"
#include "value_types.hpp"

namespace hybridsim::cli {

namespace {

std::string fmt(const nlohmann::json& v, const char* f = "%.12g") {
  if (!v.is_number()) return "-";
  char b[64];
  std::snprintf(b, sizeof b, f, v.get<double>());
  return b;
}

void print_report(std::FILE* out, const LcmLog& log, const LogAnalysis& a) {
  const auto& j = a.json;
  const auto& L = j["log"];
  std::fprintf(out, "hybridsim analyze: %s: %llu bytes, %lld events, %lld frame messages\n", log.path.c_str(),
               static_cast<unsigned long long>(log.bytes), static_cast<long long>(log.events),
               static_cast<long long>(log.frame_messages));
  const std::size_t shown = 20;
  for (std::size_t i = 0; i < log.problems.size() && i < shown; ++i)
    std::fprintf(out, "  problem: %s\n", log.problems[i].what.c_str());
  if (log.problems.size() > shown)
    std::fprintf(out, "  ... and %zu more problems\n", log.problems.size() - shown);
  if (log.frames.size())
    std::fprintf(
        out,
        "  frames: %zu (frames %lld to %lld), %lld missing by sequence number in %zu gaps, %lld duplicates\n",
        log.frames.size(), static_cast<long long>(log.frames.frame.front()),
        static_cast<long long>(log.frames.frame.back()), static_cast<long long>(log.missing), log.gaps.size(),
        static_cast<long long>(log.duplicates));
  else
    std::fprintf(out, "  frames: none\n");
  for (std::size_t i = 0; i < log.gaps.size() && i < shown; ++i) {
    const auto& g = log.gaps[i];
    if (g.after_seq < 0)
      std::fprintf(out, "  gap: the first %lld published frames are missing\n",
                   static_cast<long long>(g.missing));
    else if (g.frame_after < 0)
      std::fprintf(out, "  gap: %lld frames after frame %lld (seq %lld) to the end are missing\n",
                   static_cast<long long>(g.missing), static_cast<long long>(g.frame_before),
                   static_cast<long long>(g.after_seq));
    else
      std::fprintf(out, "  gap: %lld frames missing between frame %lld and frame %lld (after seq %lld)\n",
                   static_cast<long long>(g.missing), static_cast<long long>(g.frame_before),
                   static_cast<long long>(g.frame_after), static_cast<long long>(g.after_seq));
  }
  if (log.mixed_shapes)
    std::fprintf(out, "  warning: frames of another shape (another run?) were left out\n");
  if (L.contains("note")) std::fprintf(out, "  note: %s\n", L["note"].get<std::string>().c_str());
  if (!log.last_run) {
    std::fprintf(out, "  no run message: %s\n", j.value("measured_note", std::string()).c_str());
    return;
  }
  const run_t& r = *log.last_run;
  std::fprintf(out,
               "  loop %s, %s clock, T = %.6g s, a = %.6g rad/s, zeta = %.6g; %lld of %lld frames done%s\n",
               r.loop.c_str(), r.clock.c_str(), r.frame_s, r.a, r.zeta, static_cast<long long>(r.frames_done),
               static_cast<long long>(r.frames_total),
               r.status == "end" ? (r.completed ? ", completed" : ", stopped early") : "");
  if (j["measured"].is_object()) {
    const auto& m = j["measured"];
    const auto& seg = j["measured_segment"];
    std::fprintf(out, "  measured from %lld frames from frame %lld (%s), sampled every %.6g s:\n",
                 static_cast<long long>(seg["frames"].get<std::int64_t>()),
                 static_cast<long long>(seg["first_frame"].get<std::int64_t>()),
                 seg["whole_run"].get<bool>() ? "the whole run" : "NOT the whole run",
                 seg["sample_interval_s"].get<double>());
    if (m.value("ok", false))
      std::fprintf(out, "    freq_ratio = %s, zeta_hat = %s (a_hat_ratio %s, zeta_std %s)\n",
                   fmt(m["freq_ratio"]).c_str(), fmt(m["zeta_hat"]).c_str(), fmt(m["a_hat_ratio"]).c_str(),
                   fmt(m["zeta_std"]).c_str());
    else
      std::fprintf(out, "    %s\n",
                   m.value("divergent", false) ? "unstable: the response diverged"
                                               : m.value("message", std::string("not measured")).c_str());
    const auto& live = j["live_measured"];
    if (live.is_object())
      std::fprintf(out, "    live run:   freq_ratio = %s, zeta_hat = %s\n", fmt(live["freq_ratio"]).c_str(),
                   fmt(live["zeta_hat"]).c_str());
    if (j.contains("agreement"))
      std::fprintf(out, "    difference: freq_ratio %s, zeta_hat %s\n",
                   fmt(j["agreement"]["freq_ratio"], "%.3g").c_str(),
                   fmt(j["agreement"]["zeta_hat"], "%.3g").c_str());
  } else {
    std::fprintf(out, "  not measured: %s\n", j.value("measured_note", std::string()).c_str());
  }
  const auto& t = j["timing"];
  if (t.is_object()) {
    const auto& w = t["wake_latency_us"];
    const auto& c = t["compute_us"];
    std::fprintf(out,
                 "  timing of %lld frames: wake-up latency p50 %s / p99 %s / max %s us, compute p50 %s / p99 "
                 "%s / max %s us, "
                 "%lld overruns, %lld slips%s\n",
                 static_cast<long long>(t["frames"].get<std::int64_t>()), fmt(w["p50"], "%.3g").c_str(),
                 fmt(w["p99"], "%.3g").c_str(), fmt(w["max"], "%.3g").c_str(), fmt(c["p50"], "%.3g").c_str(),
                 fmt(c["p99"], "%.3g").c_str(), fmt(c["max"], "%.3g").c_str(),
                 static_cast<long long>(t["overruns"].get<std::int64_t>()),
                 static_cast<long long>(t["slips"].get<std::int64_t>()),
                 !j.contains("timing_matches_live")     ? ""
                 : j["timing_matches_live"].get<bool>() ? " (the same as the live run's)"
                                                        : " (differs from the live run's: frames missing?)");
  }
}

}  // namespace

CLI::App* add_analyze_command(CLI::App& app, AnalyzeOptions& o) {
  auto* a = app.add_subcommand(
      "analyze",
      "Read back a run recorded in an LCM log (lcm-logger or --lcm-url file://LOG) and measure it");
  a->add_option("LOG", o.log, "The LCM log file")->required()->type_name(kFile);
  a->add_option("--lcm-channel,--channel", o.channel, "Channel prefix of the run (default HYBRIDSIM)")
      ->type_name("PREFIX");
  a->add_option("--json", o.json, "Write the analysis JSON to FILE ('-' for stdout)")->type_name(kFile);
  a->add_option(
       "--csv", o.csv,
       "Export the frames as CSV to FILE ('-' for stdout): the columns of run --csv, then seq and timing")
      ->type_name(kFile);
  a->add_flag("--quiet,-q", o.quiet, "No human-readable report");
  a->footer(
      "Examples:\n"
      "  lcm-logger -f run.lcmlog &  hybridsim --clock realtime ...;  hybridsim analyze run.lcmlog\n"
      "  hybridsim --lcm-url file://run.lcmlog --duration 5s;  hybridsim analyze run.lcmlog --json - --csv "
      "frames.csv\n"
      "Exit codes: 0 a whole log, 1 a damaged or incomplete log (what is whole is analysed), 2 bad input.");
  return a;
}

int analyze_command(const AnalyzeOptions& o) {
  if (o.csv == "-" && o.json == "-")
    throw InputError("--csv: --csv - and --json - cannot both write to stdout");
  check_distinct_files({{"--csv", o.csv}, {"--json", o.json}}, {{"LOG", o.log}});
  // Opened before the log is read, so that a bad path fails before the work.
  std::optional<PendingFile> csv_out;
  if (!o.csv.empty()) csv_out.emplace(o.csv, "--csv");
  std::optional<OutputFile> json_out;
  if (!o.json.empty()) json_out.emplace(o.json, "--json");
  // A signal ends the reading between two events; what was read is analysed and written
  // (issue 26, item 9: before, SIGINT lost it all and left 0-byte .partial files).
  StopOnSignal signals;
  const LcmLog log =
      read_run_log(o.log, o.channel, signals.flag());  // InputError: not a log, no hybridsim messages
  const LogAnalysis a = analyze_lcm_log(log);
  // One failed output does not discard the other: each is tried, then the first error thrown.
  std::string lost;
  if (csv_out) {
    try {
      write_frames_csv(log, *csv_out);
    } catch (const RunError& e) {
      lost = e.what();
    }
  }
  if (json_out) {
    json_out->stream() << a.json.dump(2) << '\n';
    const std::string e = json_out->try_finish();
    if (lost.empty()) lost = e;
  }
  if (!lost.empty()) throw RunError(lost);
  if (!o.quiet) print_report(o.json == "-" || o.csv == "-" ? stderr : stdout, log, a);
  if (log.stopped) {
    std::fprintf(stderr,
                 "hybridsim: stopped by %s after %llu of %llu bytes; the outputs hold what was read\n",
                 signal_name(signals.signal()).c_str(), static_cast<unsigned long long>(log.stopped_at),
                 static_cast<unsigned long long>(log.bytes));
    return 128 + signals.signal();
  }
  const bool damaged =
      !log.problems.empty() || log.missing > 0 || !log.last_run || log.last_run->status != "end";
  return damaged ? 1 : 0;
}

}  // namespace hybridsim::cli
