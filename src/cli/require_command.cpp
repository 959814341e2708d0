// `hybridsim require`: the largest frame time per updating mechanism that keeps the
// damped-frequency and damping errors within a bound, and the stability limit.
#include <cmath>
#include <cstdio>
#include <iostream>

#include "choice.hpp"
#include "frequency_options.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/spec/units.hpp"
#include "json_output.hpp"
#include "sweep_options.hpp"
#include "value_types.hpp"
#include "printf_number.hpp"

namespace hybridsim::cli {

CLI::App* add_require_command(CLI::App& app, RequireCommandOptions& o) {
  auto* r = app.add_subcommand(
      "require",
      "The frame rate each updating mechanism needs to keep the frequency and damping errors within a bound");
  add_frequency_options(*r, o.freq, o.a, "Natural frequency of the loop, with unit (default 1Hz)");
  r->add_option("--zeta", o.zeta, "Damping ratio (default 0.2)")->type_name(kNumber);
  r->add_option(
       "--loop", o.loop_file,
       "Loop file (docs/loop-file.md): the answer for each mode of its continuous loop instead of one "
       "(a, zeta)")
      ->type_name(kFile);
  add_operating_point_option(*r, o.op);
  r->add_option("--mode", o.mode, "With --loop: the mode number to answer for, or all (default all)")
      ->type_name("N|all");
  r->add_option("--max-error", o.max_error, "Bound on both errors: 1% or 0.01 (default 1%)")
      ->type_name("FRACTION");
  add_choice<DampingErrorKind>(
      *r, "--damping-error", o.damping_error,
      {{"relative", DampingErrorKind::Relative}, {"absolute", DampingErrorKind::Absolute}},
      "relative: |zeta_hat - zeta| / zeta | absolute: |zeta_hat - zeta| (default relative)");
  r->add_option("--mechanisms", o.mechanisms,
                "Comma list of none, analog, filtered, digital, or all (default all)")
      ->type_name("LIST");
  r->add_option("--tf-ratio", o.tf_ratio,
                "Differentiator lag of the filtered mechanism as T_f / T (default 0.5)")
      ->type_name(kNumber);
  r->add_option("--json", o.json, "Write the answer JSON to FILE ('-' for stdout)")->type_name(kFile);
  r->add_flag("--quiet,-q", o.quiet, "No human-readable output");
  r->footer(
      "The frequency error is |freq_ratio - 1| of the damped frequency, freq_ratio = omega^/(a "
      "sqrt(1-zeta^2)), and\n"
      "zeta_hat = -sigma^/a (the paper's conventions), both from the exact theory. The search scans aT "
      "upward on a\n"
      "log grid and bisects the first crossing (the errors need not be monotonic).\n"
      "Examples:\n"
      "  hybridsim require --freq 1Hz --zeta 0.2 --max-error 1%          the paper's headline question\n"
      "  hybridsim require --freq 5Hz --zeta 0.5 --max-error 0.5% --damping-error absolute --json -\n"
      "  hybridsim require --loop docs/examples/two-modes.json --mode 2 --mechanisms none,analog    one mode "
      "of a loop "
      "file\n"
      "Exit codes: 0 ok, 2 bad input.");
  return r;
}

int require_command(const RequireCommandOptions& o) {
  if (!o.loop_file.empty()) return require_loop_command(o);
  if (!o.mode.empty()) throw InputError("--mode: needs --loop (the built-in loop has one mode)");
  if (!o.op.empty())
    throw InputError("--op: needs --loop of a loop with equations (the built-in loop is linear)");
  FrameRateQuery q;
  q.a = parse_loop_frequency(o.freq, o.a);
  q.zeta = parse_number(o.zeta.empty() ? "0.2" : o.zeta, "--zeta");
  q.max_error = parse_fraction(o.max_error, "--max-error");
  q.damping = o.damping_error;
  q.mechanisms = parse_mechanisms(o.mechanisms, "--mechanisms");
  q.tf_ratio = parse_number(o.tf_ratio, "--tf-ratio");
  const auto answers = required_frame_rate(q);
  const nlohmann::json j = frame_rate_json(q, answers);
  if (!o.json.empty()) write_json_output(o.json, j);
  if (o.quiet) return 0;
  std::FILE* out = o.json == "-" ? stderr : stdout;
  const bool rel = q.damping == DampingErrorKind::Relative;
  std::fprintf(
      out,
      "hybridsim require: a = %.6g rad/s (%.6g Hz), zeta = %g, bound %g%% on both errors (exact theory)\n",
      q.a, q.a / (2 * M_PI), q.zeta, 100 * q.max_error);
  std::fprintf(out, "  frequency error: |freq_ratio - 1|, damped frequency omega^/(a sqrt(1-zeta^2))\n");
  std::fprintf(out, "  damping error:   %s, %s with zeta_hat = -sigma^/a\n", rel ? "RELATIVE" : "ABSOLUTE",
               rel ? "|zeta_hat - zeta| / zeta" : "|zeta_hat - zeta|");
  std::fprintf(out, "  %-9s %11s %12s %11s %12s %-10s %9s %9s %13s %12s\n", "mechanism", "max aT",
               "max frame", "frames/rad", "frames/cycle", "limited by", "freq err", "damp err", "unstable at",
               "(aT)");
  for (const auto& a : answers) {
    if (!a.found) {
      std::fprintf(out, "  %-9s no frame time down to aT = %g meets the bound\n", to_string(a.mechanism),
                   q.aT_min);
    } else {
      std::fprintf(out, "  %-9s %11s %12s %11s %12s %-10s %9s %9s %13s %12s\n", to_string(a.mechanism),
                   num(a.max_aT, "%.5g").c_str(), (num(a.max_frame_s * 1e3, "%.5g") + " ms").c_str(),
                   num(a.frames_per_radian, "%.4g").c_str(), num(a.frames_per_cycle, "%.4g").c_str(),
                   a.unbounded ? "(none)" : a.limited_by.c_str(), num(100 * a.freq_error, "%.4f%%").c_str(),
                   num(rel ? 100 * a.damping_error : a.damping_error, rel ? "%.4f%%" : "%.5f").c_str(),
                   (num(a.stability_limit_frame_s * 1e3, "%.5g") + " ms").c_str(),
                   num(a.stability_limit_aT, "%.6g").c_str());
    }
    if (!a.stability_note.empty()) std::fprintf(out, "  %-9s stability: %s\n", "", a.stability_note.c_str());
  }
  std::fprintf(
      out, "  the paper (section 5): about 100 frames per radian without updating, 5 to 10 with, for 1%%\n");
  return 0;
}

}  // namespace hybridsim::cli
