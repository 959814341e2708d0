// `hybridsim theory`: the prediction alone, from the same loop flags as `run`. A loop with
// equations is first brought to its operating point (--op, the file's "trim", or a trim
// solve) and linearised there (spec/linearise.hpp).
#include <cmath>
#include <complex>
#include <limits>

#include "analysis_report.hpp"
#include "commands.hpp"
#include "json_output.hpp"
#include "output_file.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/study/study_report.hpp"
#include "hybridsim/spec/units.hpp"
#include "hybridsim/telemetry/report.hpp"

namespace hybridsim::cli {

namespace {

void print_point(std::FILE* out, const LoopSpec& spec, const OperatingPoint& op) {
  const EquationModel& m = *spec.patch.equations;
  std::fprintf(out, "  operating point (%s", op.how.c_str());
  if (op.how == "trim") std::fprintf(out, ", %d Newton iterations", op.iterations);
  std::fprintf(out, "):\n    states    ");
  for (std::size_t i = 0; i < m.states.size(); ++i)
    std::fprintf(out, " %s = %.10g", m.states[i].c_str(), op.x[i]);
  double worst = 0;
  for (double v : op.xdot) worst = std::max(worst, std::abs(v));
  std::fprintf(out, "  (max |x'| = %.3g)\n", worst);
  if (!m.parameters.empty()) {
    std::fprintf(out, "    parameters");
    for (std::size_t i = 0; i < m.parameters.size(); ++i)
      std::fprintf(out, " %s = %.10g", m.parameters[i].first.c_str(), op.params[i]);
    std::fprintf(out, "\n");
  }
  std::fprintf(out, "    channels  ");
  for (std::size_t k = 0; k < spec.channels.size(); ++k)
    std::fprintf(out, " %s = %.10g", spec.channels[k].name.c_str(), op.channels[k]);
  std::fprintf(out, "\n    DACs      ");
  for (std::size_t i = 0; i < m.dacs.size(); ++i)
    std::fprintf(out, " %s = %.10g", m.dacs[i].c_str(), op.u[i]);
  std::fprintf(out, "\n");
}

void print_patch(std::FILE* out, const LoopSpec& spec, const LoopSpec& lin) {
  const EquationModel& m = *spec.patch.equations;
  std::fprintf(out, "  linear patch there, x' = A x + B u + E f (deviations):\n    %-10s", "");
  for (const auto& s : m.states) std::fprintf(out, " %13s", ("A " + s).c_str());
  for (const auto& d : m.dacs) std::fprintf(out, " %13s", ("B " + d).c_str());
  std::fprintf(out, " %13s\n", "E f");
  for (long i = 0; i < lin.patch.A.rows(); ++i) {
    std::fprintf(out, "    %-10s", (m.states[static_cast<std::size_t>(i)] + "'").c_str());
    for (long j = 0; j < lin.patch.A.cols(); ++j) std::fprintf(out, " %13.6g", lin.patch.A(i, j));
    for (long j = 0; j < lin.patch.B.cols(); ++j) std::fprintf(out, " %13.6g", lin.patch.B(i, j));
    std::fprintf(out, " %13.6g\n", lin.patch.E(i));
  }
  for (std::size_t k = 0; k < lin.channels.size(); ++k) {
    std::fprintf(out, "    channel %s =", lin.channels[k].name.c_str());
    for (long i = 0; i < lin.channels[k].row.size(); ++i)
      if (lin.channels[k].row(i) != 0)
        std::fprintf(out, " %+.6g %s", lin.channels[k].row(i), m.states[static_cast<std::size_t>(i)].c_str());
    std::fprintf(out, "\n");
  }
  for (const auto& f : lin.functions) {
    std::fprintf(out, "    table %s slopes:", f.table.name().c_str());
    const auto& v = f.table.values();
    for (std::size_t a = 0; a < f.table.inputs(); ++a)
      // The corner (1, -1, ...) minus (-1, -1, ...) along axis a is twice the slope.
      std::fprintf(out, " d/d%s %.6g", f.table.axes()[a].name.c_str(),
                   (v[std::size_t{1} << (f.table.inputs() - 1 - a)] - v[0]) / 2);
    std::fprintf(out, "\n");
  }
}

void print_modes(std::FILE* out, const std::vector<ModePair>& modes) {
  std::fprintf(out, "  modes: continuous (T -> 0) beside the hybrid loop's\n");
  std::fprintf(out, "    %13s %13s %10s %10s   %13s %13s %10s %10s\n", "sigma 1/s", "omega rad/s", "wn rad/s",
               "zeta", "sigma^", "omega^", "wn^", "zeta^");
  for (const auto& m : modes)
    std::fprintf(out, "    %13.6g %13.6g %10.6g %10.6g   %13.6g %13.6g %10.6g %10.6g\n", m.s.real(),
                 m.s.imag(), std::abs(m.s), mode_zeta(m.s), m.s_hat.real(), m.s_hat.imag(), std::abs(m.s_hat),
                 mode_zeta(m.s_hat));
}

}  // namespace

int theory_command(const TheoryCommandOptions& o) {
  check_distinct_files({{"--json", o.json}}, loop_inputs(o.loop.loop_file, o.loop.table_file));
  const LoopSpec spec = make_spec(o.loop, /*runs=*/false);
  // The same first step as run's (study/prepared_loop.hpp): the operating point (--op, the
  // file's trim, or a trim solve), the linearisation there, its theory.
  PrepareOptions popt;
  if (!o.op.empty()) popt.op = parse_named_values(o.op, "--op");
  popt.loop_origin = loop_origin(o.loop);
  const PreparedLoop prepared = prepare(spec, popt);
  const nlohmann::json j = theory_document(spec, prepared);
  std::FILE* out = o.json == "-" ? stderr : stdout;
  if (spec.patch.equations) {
    const OperatingPoint& op = *prepared.op;
    const LinearisationReport& rep = prepared.linearisation;
    const LoopSpec& lin = prepared.linear;
    const TheoryResult& t = prepared.full_theory;
    const auto modes = pair_modes(prepared);
    if (!o.json.empty()) write_json_output(o.json, j);
    if (!o.quiet) {
      std::fprintf(
          out, "hybridsim theory: loop %s (%s), frame T = %.6g s, %s\n", spec.name.c_str(),
          spec.patch.equations->fmu ? "FMU" : "equations", spec.frame(),
          spec.update.enabled
              ? (std::string("updating, ") + to_string(spec.update.derivative) + " derivative").c_str()
              : "no updating");
      print_point(out, spec, op);
      print_patch(out, spec, lin);
      std::fprintf(
          out,
          "  Jacobian: central differences, h = cbrt(eps) max(|v|, 1); estimated error %.2g (relative)\n",
          rep.max_relative_error);
      for (const auto& w : rep.warnings) std::fprintf(out, "  warning: %s\n", w.c_str());
      print_modes(out, modes);
      print_analysis(out, lin, t, nullptr);
    }
    return 0;
  }
  const TheoryResult& t = prepared.full_theory;
  if (!o.json.empty()) write_json_output(o.json, j);
  if (!o.quiet) {
    std::fprintf(out, "hybridsim theory: loop %s, frame T = %.6g s", spec.name.c_str(), spec.frame());
    if (std::isfinite(spec.a)) std::fprintf(out, " (aT = %.6g)", spec.a * spec.frame());
    std::fprintf(out, ", %s\n",
                 spec.update.enabled
                     ? (std::string("updating, ") + to_string(spec.update.derivative) + " derivative").c_str()
                     : "no updating");
    print_analysis(out, spec, t, nullptr);
  }
  return 0;
}

}  // namespace hybridsim::cli
