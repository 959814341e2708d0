// `hybridsim require --loop FILE`: the frame rate each mode of a loop file needs, per
// updating mechanism (require_frame_rate on a LoopSpec), printed one row per mode and
// mechanism.
#include <cmath>
#include <cstdio>

#include "hybridsim/analysis/loop_frame_rate.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_settings.hpp"
#include "hybridsim/study/prepared_loop.hpp"
#include "hybridsim/spec/units.hpp"
#include "json_output.hpp"
#include "loop_options.hpp"
#include "output_file.hpp"
#include "sweep_options.hpp"
#include "printf_number.hpp"

namespace hybridsim::cli {

void refuse_with_loop(const std::vector<std::pair<std::string, std::string>>& given,
                      const std::string& what) {
  for (const auto& [flag, value] : given)
    if (!value.empty())
      throw InputError(flag + ": not with --loop: a loop file has no single a or zeta; " + what +
                       " for each mode of the loop (--mode N picks one)");
}

LoopSpec linear_loop_for(const std::string& loop_file, const std::string& op) {
  // The file with its own settings (its DAC delay, converters), linearised where theory
  // --loop and run --loop linearise it (study/prepared_loop.hpp): --op, or the file's trim,
  // or a trim solve. The frame is the search's.
  const LoopSpec spec = read_loop_file(loop_file, nullptr, SettingsUse::Analyze);
  if (!spec.patch.equations && !op.empty())
    throw InputError("--op: " + loop_file +
                     " is a linear loop (no \"equations\"): it has no operating point to choose");
  return linear_loop(
      spec, op.empty() ? std::vector<std::pair<std::string, double>>{} : parse_named_values(op, "--op"));
}

void add_operating_point_option(CLI::App& app, std::string& op) {
  app.add_option("--op", op,
                 "With --loop of a loop with equations: the operating point to linearise at, e.g. "
                 "alpha=2deg,q=0 (default the file's trim, or a trim solve)")
      ->type_name("NAME=VALUE,...");
}

int require_loop_command(const RequireCommandOptions& o) {
  refuse_with_loop({{"--freq", o.freq}, {"--a", o.a}, {"--zeta", o.zeta}}, "require answers");
  check_distinct_files({{"--json", o.json}}, loop_inputs(o.loop_file));
  LoopSpec spec = linear_loop_for(o.loop_file, o.op);
  LoopFrameRateQuery q;
  q.max_error = parse_fraction(o.max_error, "--max-error");
  q.damping = o.damping_error;
  q.mechanisms = parse_mechanisms(o.mechanisms, "--mechanisms");
  q.tf_ratio = parse_number(o.tf_ratio, "--tf-ratio");
  // The number of modes, for --mode's range (the search computes them again).
  q.modes = parse_mode_choice(o.mode, continuous_modes_of(spec, q.tf_ratio, q.theory).size(), "--mode");
  const LoopFrameRate r = required_frame_rate(spec, q);
  if (!o.json.empty()) write_json_output(o.json, loop_frame_rate_json(q, r));
  if (o.quiet) return 0;
  std::FILE* out = o.json == "-" ? stderr : stdout;
  const bool rel = q.damping == DampingErrorKind::Relative;
  std::fprintf(out, "hybridsim require: loop %s, %zu mode%s, bound %g%% on both errors (exact theory)\n",
               r.loop.c_str(), r.modes.size(), r.modes.size() == 1 ? "" : "s", 100 * q.max_error);
  std::fprintf(out,
               "  each mode against its continuous root s (T -> 0), its hybrid root followed by continuation "
               "in T\n");
  std::fprintf(out, "  frequency error: |omega^/Im s - 1| (damped frequency; a real mode: |omega^|/|s|)\n");
  std::fprintf(out, "  damping error:   %s, %s with zeta_hat = -sigma^/|s|, zeta = -Re s/|s|\n",
               rel ? "RELATIVE" : "ABSOLUTE", rel ? "|zeta_hat - zeta| / |zeta|" : "|zeta_hat - zeta|");
  for (const LoopMode& m : r.modes)
    std::fprintf(out, "  %-32s s = %.6g %c %.6gi 1/s, |s| = %.6g rad/s\n", m.name().c_str(), m.s.real(),
                 m.s.imag() < 0 ? '-' : '+', std::abs(m.s.imag()), m.a);
  std::fprintf(out, "  %4s %-9s %12s %10s %9s %10s %-11s %9s %9s %12s\n", "mode", "mechanism", "max frame",
               "frames/s", "max |s|T", "frames/rad", "limited by", "freq err", "damp err", "unstable at");
  for (const LoopModeAnswer& a : r.answers) {
    if (!a.applicable) {
      std::fprintf(out, "  %4d %-9s %s\n", a.mode, to_string(a.mechanism), a.note.c_str());
    } else if (!a.found) {
      std::fprintf(out, "  %4d %-9s no frame time down to |s|T = %g meets the bound\n", a.mode,
                   to_string(a.mechanism), q.aT_min);
    } else {
      std::fprintf(out, "  %4d %-9s %12s %10s %9s %10s %-11s %9s %9s %12s\n", a.mode, to_string(a.mechanism),
                   (num(a.max_frame_s * 1e3, "%.5g") + " ms").c_str(), num(a.frames_per_s, "%.5g").c_str(),
                   num(a.max_aT, "%.5g").c_str(), num(a.frames_per_radian, "%.4g").c_str(),
                   a.unbounded ? "(none)" : a.limited_by.c_str(), num(100 * a.freq_error, "%.4f%%").c_str(),
                   num(rel ? 100 * a.damping_error : a.damping_error, rel ? "%.4f%%" : "%.5f").c_str(),
                   (num(a.stability_limit_frame_s * 1e3, "%.5g") + " ms").c_str());
    }
    if (!a.stability_note.empty() && a.mode == r.answers.front().mode)
      std::fprintf(out, "  %4s %-9s stability: %s\n", "", "", a.stability_note.c_str());
  }
  std::fprintf(out, "  unstable at: the loop's (every mode's) stability limit for that mechanism\n");
  return 0;
}

}  // namespace hybridsim::cli
