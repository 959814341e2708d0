// `hybridsim sweep`: the paper's Figure 3.1 (errors against zeta) and its counterpart
// against frames per radian, for every updating mechanism: exact theory, the paper's
// series and emulator-measured points, to CSV / JSON / SVG (through tools/plot-sweep).
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <optional>
#include <set>

#include <nlohmann/json.hpp>

#include "choice.hpp"
#include "frequency_options.hpp"
#include "output_file.hpp"
#include "plotting.hpp"
#include "realtime_options.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/frame_bounds.hpp"
#include "hybridsim/analysis/sweep.hpp"
#include "hybridsim/spec/units.hpp"
#include "sweep_options.hpp"
#include "value_types.hpp"

namespace hybridsim::cli {

namespace fs = std::filesystem;

namespace {

// A one-line progress bar on stderr, redrawn at most 10 times a second.
class ProgressBar {
 public:
  explicit ProgressBar(bool on) : on_(on), start_(std::chrono::steady_clock::now()) {}
  void update(std::size_t done, std::size_t total) {
    if (!on_) return;
    const auto now = std::chrono::steady_clock::now();
    if (done < total && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const int width = 30;
    const int fill = static_cast<int>(width * done / std::max<std::size_t>(total, 1));
    const double el = std::chrono::duration<double>(now - start_).count();
    const double eta = done ? el * static_cast<double>(total - done) / static_cast<double>(done) : 0;
    std::fprintf(stderr, "\r  sweep [%.*s%*s] %zu/%zu points, %.1fs elapsed, ~%.0fs left ", fill,
                 "##############################", width - fill, "", done, total, el, eta);
    std::fflush(stderr);
    drawn_ = true;
  }
  void finish() {
    if (drawn_) std::fprintf(stderr, "\r%*s\r", 100, "");
  }

 private:
  bool on_, drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_{};
};

std::string cell(double v, const char* f = "%10.4f") {
  if (!std::isfinite(v)) return "         -";
  char b[32];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

void print_table(std::FILE* out, const SweepOptions& so, const std::vector<SweepPoint>& pts) {
  std::fprintf(out, "hybridsim sweep: %zu zeta x %zu aT x %zu mechanisms, a = %.6g rad/s%s%s\n",
               so.zetas.size(), so.aTs.size(), so.mechanisms.size(), so.a,
               so.measure ? ", measured with the " : ", theory only",
               so.measure ? (std::string(to_string(so.integrator)) + " integrator").c_str() : "");
  std::fprintf(out,
               "  freq err %% = 100 (omega^/(a sqrt(1-zeta^2)) - 1) (damped frequency); zeta err = -sigma^/a "
               "- zeta\n");
  std::fprintf(out, "  %6s %8s %8s %-9s %7s %10s | %10s %10s %10s | %10s %10s %10s\n", "zeta", "aT",
               "frm/rad", "mechanism", "max|z|", "", "freq%exact", "series", "measured", "zeta exact",
               "series", "measured");
  for (const auto& p : pts) {
    std::fprintf(out, "  %6.3f %8.4g %8.4g %-9s %7.4f %10s | %s %s %s | %s %s %s%s\n", p.zeta, p.aT,
                 p.frames_per_radian(), to_string(p.mechanism), p.max_abs_root,
                 p.marginal ? "MARGINAL"
                 : p.stable ? ""
                            : "UNSTABLE",
                 cell(p.exact_freq_err_pct).c_str(), cell(p.series_freq_err_pct).c_str(),
                 cell(p.measured_freq_err_pct).c_str(), cell(p.exact_zeta_err, "%10.5f").c_str(),
                 cell(p.series_zeta_err, "%10.5f").c_str(), cell(p.measured_zeta_err, "%10.5f").c_str(),
                 p.measured_status == "ok" || p.measured_status == "skipped"
                     ? ""
                     : ("  measured: " + p.measured_status).c_str());
  }
  bool split = false, marginal = false;
  for (const auto& p : pts) split |= p.exact_split, marginal |= p.marginal;
  if (split)
    std::fprintf(
        out,
        "  freq%%exact '-' with a zeta figure: the principal pair has split into two real roots (no damped\n"
        "  frequency); zeta exact is the slower real root's (JSON: exact.real_roots)\n");
  if (marginal)
    std::fprintf(out,
                 "  MARGINAL: max|z| is within the theory's marginal band of 1 (docs/theory.md): no "
                 "stability verdict\n");
}

}  // namespace

CLI::App* add_sweep_command(CLI::App& app, SweepCommandOptions& o) {
  auto* s = app.add_subcommand(
      "sweep",
      "Sweep zeta and/or aT over the updating mechanisms: the paper's Figure 3.1 (theory, series, measured)");
  const char* sw = "Sweep";
  s->add_option("--zeta", o.zeta,
                "Damping ratios: lo:hi:step, lo:hi:xFACTOR (geometric), a value or a comma list (default "
                "0.05:0.95:0.05)")
      ->group(sw)
      ->type_name("VALUES");
  s->add_option("--aT", o.aT, "Dimensionless frame times aT, same forms, e.g. 0.001:0.3:x1.2 (default 0.1)")
      ->group(sw)
      ->type_name("VALUES");
  s->add_option(
       "--loop", o.loop_file,
       "Loop file (docs/loop-file.md): each mode's errors over --frame instead of the built-in loop's "
       "over --zeta and --aT (theory only)")
      ->group(sw)
      ->type_name(kFile);
  s->add_option("--frame", o.frame,
                "With --loop: frame times, same forms with a unit, e.g. 1ms:20ms:x1.5 or 2ms,5ms")
      ->group(sw)
      ->type_name("VALUES");
  add_operating_point_option(*s, o.op);
  s->add_option("--mode", o.mode, "With --loop: the mode number to sweep, or all (default all)")
      ->group(sw)
      ->type_name("N|all");
  s->add_option("--mechanisms", o.mechanisms,
                "Comma list of none, analog, filtered, digital, or all (default all)")
      ->group(sw)
      ->type_name("LIST");
  s->add_option("--tf-ratio", o.tf_ratio,
                "Differentiator lag of the filtered mechanism as T_f / T (default 0.5)")
      ->group(sw)
      ->type_name(kNumber);
  const FrequencyFlags freq = add_frequency_options(
      *s, o.freq, o.a, "Natural frequency, with unit (default 1Hz; the errors do not depend on it)");
  freq.freq->group(sw);
  freq.a->group(sw);
  add_choice<SolverSpec::Integrator>(
      *s, "--integrator", o.integrator,
      {{"exact", SolverSpec::Integrator::Exact}, {"cvode", SolverSpec::Integrator::Cvode}},
      "Measured runs (default exact)")
      ->group(sw);
  s->add_flag("--no-measure", o.no_measure, "Theory and series only, no emulator runs")->group(sw);
  s->add_option("--threads", o.threads, "Worker threads (default 0: all cores)")->group(sw)->type_name("N");
  const char* out = "Output";
  s->add_option("--csv", o.csv, "Write one row per point and mechanism to FILE ('-' for stdout)")
      ->group(out)
      ->type_name(kFile);
  s->add_option("--plot", o.plot,
                "Write the figure to FILE.svg (or .png, .pdf) with tools/plot-sweep (python3-matplotlib)")
      ->group(out)
      ->type_name(kFile);
  s->add_option("--json", o.json, "Write the sweep JSON to FILE ('-' for stdout)")
      ->group(out)
      ->type_name(kFile);
  s->add_flag("--quiet,-q", o.quiet, "No table and no progress bar")->group(out);
  s->footer(
      "Examples:\n"
      "  hybridsim sweep --zeta 0.05:0.95:0.05 --aT 0.1 --plot fig3-1.svg      the paper's Figure 3.1\n"
      "  hybridsim sweep --zeta 0.2 --aT 0.001:0.3:x1.25 --plot err-vs-rate.svg  errors against frames per "
      "radian\n"
      "  hybridsim sweep --zeta 0.1,0.2,0.5 --aT 0.01,0.1 --no-measure --csv grid.csv\n"
      "  hybridsim sweep --loop docs/examples/two-modes.json --frame 1ms:20ms:x2 --mechanisms none,analog   "
      "per mode\n"
      "Exit codes: 0 ok, 1 the plot could not be made, 2 bad input.");
  return s;
}

int sweep_command(const SweepCommandOptions& o) {
  if (!o.loop_file.empty()) return sweep_loop_command(o);
  if (!o.frame.empty()) throw InputError("--frame: needs --loop (the built-in loop sweeps --aT)");
  if (!o.mode.empty()) throw InputError("--mode: needs --loop (the built-in loop has one mode)");
  if (!o.op.empty())
    throw InputError("--op: needs --loop of a loop with equations (the built-in loop is linear)");
  SweepOptions so;
  so.zetas = parse_sweep_values(o.zeta.empty() ? "0.05:0.95:0.05" : o.zeta, "--zeta");
  so.aTs = parse_sweep_values(o.aT.empty() ? "0.1" : o.aT, "--aT");
  so.mechanisms = parse_mechanisms(o.mechanisms, "--mechanisms");
  so.tf_ratio = parse_number(o.tf_ratio, "--tf-ratio");
  so.a = parse_loop_frequency(o.freq, o.a);
  so.integrator = o.integrator;
  so.measure = !o.no_measure;
  const double threads = parse_number(o.threads, "--threads");
  if (!(threads >= 0) || threads != std::floor(threads) || threads > 4096)
    throw InputError("--threads: must be a whole number >= 0, got " + o.threads);
  so.threads = static_cast<unsigned>(threads);
  validate(so);
  // As `run --zeta`: the loop's coefficient 2 zeta a must be a number (1e308 failed deep in
  // the eigen-solver without naming the flag, issue 26, item 12).
  for (double z : so.zetas)
    if (!std::isfinite(2 * z * so.a))
      throw InputError("--zeta: too large (2 zeta a overflows), got " + format_double(z));
  if (o.csv == "-" && o.json == "-")
    throw InputError("--csv: --csv - and --json - cannot both write to stdout");
  check_distinct_files({{"--csv", o.csv}, {"--json", o.json}, {"--plot", o.plot}}, {});
  Plotter plotter;
  if (!o.plot.empty()) plotter = check_plotting(o.plot, "--plot", "plot-sweep", "HYBRIDSIM_PLOT_SWEEP");
  // Open the outputs before the sweep, so a bad path fails at once.
  std::optional<OutputFile> csv_out, json_out;
  if (!o.csv.empty()) csv_out.emplace(o.csv, "--csv");
  if (!o.json.empty()) json_out.emplace(o.json, "--json");

  ProgressBar bar(!o.quiet && isatty(STDERR_FILENO));
  so.progress = [&](std::size_t done, std::size_t total) { bar.update(done, total); };
  // A signal stops the sweep between points; the points computed are written (issue 26, item 9).
  StopOnSignal signals;
  const PartialSweep swept = run_sweep_until(so, signals.flag());
  const std::vector<SweepPoint>& pts = swept.points;
  bar.finish();

  nlohmann::json doc = sweep_json(so, pts);
  if (swept.stopped)
    doc["stopped"] = {{"signal", signal_name(signals.signal())},
                      {"points_done", pts.size()},
                      {"points_total", swept.total}};
  if (csv_out) {
    write_sweep_csv(csv_out->stream(), pts);
    csv_out->finish();
  }
  if (json_out) {
    json_out->stream() << doc.dump(2) << '\n';
    json_out->finish();
  }
  if (!o.quiet) print_table(o.json == "-" || o.csv == "-" ? stderr : stdout, so, pts);
  if (swept.stopped) {
    std::fprintf(stderr,
                 "hybridsim: stopped by %s after %zu of %zu points; the outputs hold those, no plot\n",
                 signal_name(signals.signal()).c_str(), pts.size(), swept.total);
    return 128 + signals.signal();
  }

  if (!o.plot.empty()) {
    fs::path csv = o.csv;
    fs::path tmp;
    if (o.csv.empty() || o.csv == "-") {
      char tmpl[] = "/tmp/hybridsim-sweep-XXXXXX";
      const int fd = mkstemp(tmpl);
      if (fd < 0) throw RunError("--plot: cannot create a temporary CSV");
      close(fd);
      tmp = csv = tmpl;
      std::ofstream f(tmp);
      write_sweep_csv(f, pts);
    }
    try {
      make_plot(plotter, {csv.string()}, "--plot");
    } catch (...) {
      if (!tmp.empty()) fs::remove(tmp);
      throw;
    }
    if (!tmp.empty()) fs::remove(tmp);
    if (!o.quiet)
      std::fprintf(o.json == "-" || o.csv == "-" ? stderr : stdout, "  plot written to %s\n", o.plot.c_str());
  }
  return 0;
}

}  // namespace hybridsim::cli
