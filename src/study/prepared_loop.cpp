#include "hybridsim/study/prepared_loop.hpp"

#include <cmath>
#include <complex>
#include <string>

#include "hybridsim/analysis/loop_frame_rate.hpp"
#include "hybridsim/spec/errors.hpp"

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
  return op.empty() ? default_operating_point(spec) : operating_point_at(spec, op, origin);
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
    p.run = at_operating_point(spec, *p.op);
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
