// `hybridsim sweep --loop FILE --frame VALUES`: each mode's hybrid frequency and damping
// errors over the frame times, per updating mechanism (run_loop_sweep), as a table, CSV
// and JSON. Theory only: measuring a mode of any loop is `run --mode`.
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "hybridsim/analysis/loop_frame_rate.hpp"
#include "hybridsim/analysis/loop_sweep.hpp"
#include "hybridsim/study/prepared_loop.hpp"
#include "hybridsim/analysis/sweep.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/linearise.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/spec/units.hpp"
#include "output_file.hpp"
#include "sweep_options.hpp"

namespace hybridsim::cli {

namespace {

std::string loop_cell(double v, const char* f) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

}  // namespace

int sweep_loop_command(const SweepCommandOptions& o) {
  refuse_with_loop({{"--freq", o.freq}, {"--a", o.a}, {"--zeta", o.zeta}, {"--aT", o.aT}},
                   "sweep --loop gives the errors over --frame");
  if (o.frame.empty())
    throw InputError("--frame: sweep --loop needs the frame times, e.g. --frame 1ms:20ms:x2");
  if (!o.plot.empty())
    throw InputError("--plot: not with --loop (tools/plot-sweep draws the built-in sweep); write --csv");
  if (o.csv == "-" && o.json == "-")
    throw InputError("--csv: --csv - and --json - cannot both write to stdout");
  check_distinct_files({{"--csv", o.csv}, {"--json", o.json}}, loop_inputs(o.loop_file));
  LoopSpec spec = linear_loop_for(o.loop_file, o.op);
  LoopSweepOptions lo;
  lo.frames_s = parse_duration_values(o.frame, "--frame");
  lo.mechanisms = parse_mechanisms(o.mechanisms, "--mechanisms");
  lo.tf_ratio = parse_number(o.tf_ratio, "--tf-ratio");
  const std::vector<LoopMode> modes = continuous_modes_of(spec, lo.tf_ratio, lo.theory);
  lo.modes = parse_mode_choice(o.mode, modes.size(), "--mode");
  std::optional<OutputFile> csv_out, json_out;
  if (!o.csv.empty()) csv_out.emplace(o.csv, "--csv");
  if (!o.json.empty()) json_out.emplace(o.json, "--json");
  const auto pts = run_loop_sweep(spec, modes, lo);
  if (csv_out) {
    write_loop_sweep_csv(csv_out->stream(), pts);
    csv_out->finish();
  }
  if (json_out) {
    json_out->stream() << loop_sweep_json(spec.name, modes, lo, pts).dump(2) << '\n';
    json_out->finish();
  }
  if (o.quiet) return 0;
  std::FILE* out = o.json == "-" || o.csv == "-" ? stderr : stdout;
  std::fprintf(out, "hybridsim sweep: loop %s, %zu frames x %zu mechanisms x %zu modes, theory only\n",
               spec.name.c_str(), lo.frames_s.size(), lo.mechanisms.size(),
               lo.modes.empty() ? modes.size() : lo.modes.size());
  for (const LoopMode& m : modes) std::fprintf(out, "  %s\n", m.name().c_str());
  std::fprintf(out,
               "  freq err %% = 100 (omega^/Im s - 1); zeta err = -sigma^/|s| - zeta (each mode against its "
               "continuous root s)\n");
  std::fprintf(out, "  %10s %-9s %4s %9s %8s %-8s %11s %11s\n", "frame", "mechanism", "mode", "|s|T",
               "max|z|", "", "freq err %", "zeta err");
  for (const auto& p : pts)
    std::fprintf(out, "  %10s %-9s %4d %9.4g %8.5f %-8s %11s %11s\n",
                 (loop_cell(p.frame_s * 1e3, "%.4g") + " ms").c_str(), to_string(p.mechanism), p.mode, p.aT,
                 p.max_abs_root,
                 p.marginal ? "MARGINAL"
                 : p.stable ? ""
                            : "UNSTABLE",
                 loop_cell(p.freq_err_pct, "%.5f").c_str(), loop_cell(p.zeta_err, "%.6f").c_str());
  if (!o.no_measure)
    std::fprintf(out, "  (no measured points with --loop: measure a mode with run --loop FILE --mode N)\n");
  return 0;
}

}  // namespace hybridsim::cli
