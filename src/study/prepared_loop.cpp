#include "hybridsim/study/prepared_loop.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <sstream>
#include <string>

#include "hybridsim/analysis/loop_frame_rate.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/units.hpp"

namespace hybridsim {

namespace {

// A linear loop's operating point is a point of its channels (where its tables are
// linearised): one value per channel, those not named at 0.
std::vector<double> channel_point(const std::vector<std::pair<std::string, double>>& op, const LoopSpec& spec,
                                  const std::string& origin) {
  std::vector<double> v(spec.channels.size(), 0.0);
  for (const auto& [name, value] : op) {
    std::size_t k = 0;
    while (k < spec.channels.size() && spec.channels[k].name != name) ++k;
    if (k == spec.channels.size()) throw InputError(origin + ": '" + name + "' is not a channel");
    v[k] = value;
  }
  return v;
}

// The theory of a loop whose values defeat the eigen-solver (a table or A entry of 1e308)
// fails with a message that names where the loop came from.
TheoryResult analyse_naming(const LoopSpec& spec, const TheoryOptions& topt, const std::string& origin) {
  try {
    return analyze(spec, topt);
  } catch (const RunError& e) {
    if (origin.empty()) throw;
    throw RunError(std::string(e.what()) + " for the loop of " + origin +
                   " (are its values finite and of sane size?)");
  }
}

// analyze() picks its principal root by its own continuation (from the frame down, halving
// where the nearest root is not clear-cut); where that and the modes' continuation from T ->
// 0 disagree (roots that meet on the way), the modes' continuation is the rule.
void adopt_dominant_root(TheoryResult& t, const std::vector<LoopMode>& modes, const TrackedPoint& tp) {
  const int d = dominant_mode(modes, t);
  if (d < 1 || t.principal < 0) return;
  const int i = tp.root[static_cast<std::size_t>(d - 1)];
  if (i < 0) return;
  const std::complex<double> z = tp.theory.roots[static_cast<std::size_t>(i)].z;
  const std::complex<double> zp = t.roots[static_cast<std::size_t>(t.principal)].z;
  const double tol = 1e-9 * std::max(1.0, std::abs(z));
  if (std::abs(z - zp) <= tol) return;
  bool same = false;
  for (int r : t.real_roots) same = same || std::abs(t.roots[static_cast<std::size_t>(r)].z - z) <= tol;
  if (same) return;  // a split pair: its slower real root is principal, the other is the pair's too
  const std::string message = t.message;
  t = focus_on_mode(tp.theory, modes[static_cast<std::size_t>(d - 1)], i);
  t.message = message;
}

OperatingPoint operating_point(const LoopSpec& spec, const std::vector<std::pair<std::string, double>>& op,
                               const std::string& origin) {
  if (!op.empty()) return operating_point_at(spec, op, origin);
  try {
    return default_operating_point(spec);
  } catch (const InputError& e) {
    // The file's trim failed ("trim: the Jacobian of x' = 0 is singular ..."): say which file.
    const std::string what = e.what();
    const std::string& file = spec.patch.equations->origin;
    if (what.rfind("trim", 0) == 0 && !file.empty()) throw InputError(file + ": " + what);
    throw;
  }
}

// A trim that lands outside a table's axes (-356 deg on a +-180 deg table) linearises the
// table's extrapolation, not the table: a warning, with the value and the axis's range.
void warn_outside_tables(const LoopSpec& spec, const OperatingPoint& op, LinearisationReport& rep) {
  for (std::size_t j = 0; j < spec.functions.size(); ++j) {
    const FunctionSpec& f = spec.functions[j];
    for (std::size_t ax = 0; ax < f.inputs.size() && ax < f.table.axes().size(); ++ax) {
      const auto& bp = f.table.axes()[ax].breakpoints;
      if (bp.empty() || f.inputs[ax] >= op.channels.size()) continue;
      const double v = op.channels[f.inputs[ax]];
      if (v >= bp.front() && v <= bp.back()) continue;
      rep.warnings.push_back("functions[" + std::to_string(j) + "] (table " + f.table.name() +
                             "): the operating point's " + f.table.axes()[ax].name + " = " + format_short(v) +
                             " is outside the table's range [" + format_short(bp.front()) + ", " +
                             format_short(bp.back()) + "]: the loop is linearised on the table's " +
                             to_string(f.table.extrapolation()) + " extrapolation there");
    }
  }
}

// CVODE weighs its error by rtol |x| + atol: around an operating point of size |x_op| that
// is an error of rtol |x_op| in a deviation perhaps 1e-5 of it (zeta_hat 1e-2 off at the
// default rtol). The run measures the deviation, so the tolerances shrink with the start's
// deviation against the point's size, down to kMinRtol (below it CVODE works at rounding).
constexpr double kMinRtol = 1e-14;

void scale_tolerances(PreparedLoop& p) {
  if (p.run.solver.integrator != SolverSpec::Integrator::Cvode) return;
  double size = 0, dev = 0;
  for (std::size_t i = 0; i < p.op->x.size(); ++i) {
    size = std::max(size, std::abs(p.op->x[i]));
    dev = std::max(dev, std::abs(p.linear.patch.states[i].initial));
  }
  if (!(dev > 0) || !(dev < size)) return;
  SolverSpec& sv = p.run.solver;
  const double rtol = sv.effective_rtol(), atol = sv.effective_atol();
  const double f = std::max(dev / size, kMinRtol / rtol);
  if (!(f < 1)) return;
  sv.rtol = rtol * f;
  sv.atol = atol * f;
  std::ostringstream os;
  os << "integrator tolerances scaled by " << format_short(f) << " (rtol " << format_short(rtol) << " -> "
     << format_short(sv.rtol) << ", atol " << format_short(atol) << " -> " << format_short(sv.atol)
     << "): the start's deviation from the operating point is " << format_short(dev) << " against its size "
     << format_short(size);
  if (f * size > dev * 1.0000001)
    os << "; at the floor rtol " << format_short(kMinRtol) << " the integrator's error is about "
       << format_short(kMinRtol * size / dev) << " of the deviation";
  p.tolerance_note = os.str();
}

// Where a run of a loop with equations starts: at the trim plus trim.perturb when the file
// asks for a perturbation, else at the states' own "initial" values (a pendulum written
// with "initial": 0.9 starts there); the DACs hold the operating point's outputs until
// the first frame's, and the linear loop starts at the same deviation from the point.
void choose_start(const LoopSpec& spec, PreparedLoop& p) {
  const OperatingPoint& op = *p.op;
  const auto& st = spec.patch.states;
  std::string values;
  bool moved = false;
  for (std::size_t i = 0; i < st.size(); ++i) {
    if (spec.trim.perturb.empty()) {
      p.run.patch.states[i].initial = st[i].initial;
      p.linear.patch.states[i].initial = st[i].initial - op.x[i];
    }
    moved = moved || p.linear.patch.states[i].initial != 0;
    values += (i ? ", " : "") + st[i].name + " = " + format_short(p.run.patch.states[i].initial);
  }
  p.start = (spec.trim.perturb.empty() ? "the states' initial values: "
                                       : "the operating point plus trim.perturb: ") +
            values;
  p.at_rest = !moved && (spec.input.kind == InputSpec::Kind::Initial || spec.input.amplitude == 0);
  scale_tolerances(p);
}

}  // namespace

std::size_t channel_index(const std::string& text, const LoopSpec& s, const std::string& origin) {
  if (text.empty()) return 0;
  for (std::size_t k = 0; k < s.channels.size(); ++k)
    if (s.channels[k].name == text) return k;
  std::string names;
  for (std::size_t k = 0; k < s.channels.size(); ++k)
    names += (k ? ", " : "") + std::to_string(k) + " " + s.channels[k].name;
  const bool digits = text.find_first_not_of("0123456789") == std::string::npos;
  if (!digits || text.size() > 9)
    throw InputError(origin + ": '" + text + "' is not a channel of loop " + s.name +
                     " (its channels: " + names + ")");
  const std::size_t k = std::stoul(text);
  if (k >= s.channels.size())
    throw InputError(origin + ": " + text + " is out of range: loop " + s.name + " has " +
                     std::to_string(s.channels.size()) + " channels (" + names + ")");
  return k;
}

LoopSpec linear_loop(const LoopSpec& spec, const std::vector<std::pair<std::string, double>>& op,
                     const std::string& op_origin,
                     std::pair<OperatingPoint, LinearisationReport>* op_report) {
  if (!spec.patch.equations) {
    if (!op.empty())
      throw InputError(op_origin + ": loop " + spec.name +
                       " is a linear loop (no \"equations\"): it has no operating point to choose");
    return spec;
  }
  const OperatingPoint point = operating_point(spec, op, op_origin);
  LinearisationReport report;
  LoopSpec lin = linearise(spec, point, &report);
  warn_outside_tables(spec, point, report);
  if (op_report) *op_report = {point, std::move(report)};
  return lin;
}

std::vector<LoopMode> continuous_modes_of(const LoopSpec& linear, double tf_ratio, const TheoryOptions& opt) {
  LoopSpec s = linear;
  apply_mechanism(s, linear.frame(), Mechanism::None, tf_ratio);
  return continuous_modes(analyze(s, opt));
}

PreparedLoop prepare(const LoopSpec& spec, const PrepareOptions& opt) {
  PreparedLoop p;
  TheoryOptions topt;
  if (spec.patch.equations) {
    p.op = operating_point(spec, opt.op, opt.op_origin);
    p.linear = linearise(spec, *p.op, &p.linearisation);
    warn_outside_tables(spec, *p.op, p.linearisation);
    p.run = at_operating_point(spec, *p.op);
    choose_start(spec, p);
  } else {
    // A linear loop runs as it is; its tables may be linearised elsewhere than the origin.
    if (!opt.op.empty()) topt.operating_point = channel_point(opt.op, spec, opt.op_origin);
    p.linear = spec;
    p.run = spec;
  }
  p.full_theory = analyse_naming(p.linear, topt, opt.loop_origin);
  p.channel = channel_index(opt.channel, p.run, opt.channel_origin);
  if (p.op) p.channel_offset = p.op->channels.at(p.channel);
  p.modes = continuous_modes(p.full_theory);
  if (!std::isfinite(spec.a) || !opt.mode.empty()) {
    p.tracked = track_modes(p.linear, p.modes, topt);
    adopt_dominant_root(p.full_theory, p.modes, p.tracked);
  }
  p.theory = p.full_theory;
  if (!opt.mode.empty()) {
    if (opt.mode == "all")
      throw InputError(opt.mode_origin + ": run measures one mode: give its number (1.." +
                       std::to_string(p.modes.size()) + ")");
    const std::vector<int> k = parse_mode_choice(opt.mode, p.modes.size(), opt.mode_origin);
    const LoopMode& m = p.modes[static_cast<std::size_t>(k.at(0) - 1)];
    if (m.kind == LoopMode::Kind::Neutral)
      throw InputError(opt.mode_origin + ": " + m.name() + " has no frequency or damping to measure");
    p.mode = m;
    p.theory = focus_on_mode(p.tracked.theory, m, p.tracked.root[static_cast<std::size_t>(k[0] - 1)]);
  }
  return p;
}

}  // namespace hybridsim
