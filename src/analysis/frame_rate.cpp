#include "hybridsim/analysis/frame_rate.hpp"

#include <cmath>
#include <functional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/units.hpp"
#include "hybridsim/theory/theory.hpp"
#include "search_grid.hpp"

namespace hybridsim {

namespace {

using detail::bisect_log;
using detail::log_grid;

}  // namespace

const char* to_string(Mechanism m) {
  switch (m) {
    case Mechanism::None:
      return "none";
    case Mechanism::Analog:
      return "analog";
    case Mechanism::Filtered:
      return "filtered";
    case Mechanism::Digital:
      return "digital";
  }
  return "?";
}

const char* to_string(DampingErrorKind k) {
  return k == DampingErrorKind::Relative ? "relative" : "absolute";
}

std::vector<Mechanism> all_mechanisms() {
  return {Mechanism::None, Mechanism::Analog, Mechanism::Filtered, Mechanism::Digital};
}

Mechanism parse_mechanism(const std::string& name, const std::string& flag) {
  for (Mechanism m : all_mechanisms())
    if (name == to_string(m)) return m;
  throw InputError(flag + ": unknown mechanism '" + name +
                   "' (choose none, analog, filtered, digital or all)");
}

std::vector<Mechanism> parse_mechanisms(const std::string& list, const std::string& flag) {
  if (list == "all") return all_mechanisms();
  std::vector<Mechanism> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const Mechanism m = parse_mechanism(item, flag);
    for (Mechanism o : out)
      if (o == m) throw InputError(flag + ": mechanism '" + item + "' given twice");
    out.push_back(m);
  }
  if (out.empty()) throw InputError(flag + ": empty mechanism list");
  return out;
}

void apply_mechanism(LoopSpec& s, double T, Mechanism m, double tf_ratio) {
  s.timing.frame_s = T;
  s.timing.dac_delay_s = std::numeric_limits<double>::quiet_NaN();
  s.update = UpdateSpec{};
  s.update.enabled = m != Mechanism::None;
  if (m == Mechanism::Filtered) {
    s.update.derivative = Derivative::Filtered;
    s.update.tf_s = tf_ratio * s.timing.frame_s;
  }
  if (m == Mechanism::Digital) s.update.derivative = Derivative::Digital;
  // The run must hold at least one frame; callers that run the loop size it themselves.
  s.timing.duration_s = std::max(s.timing.duration_s, 2 * s.timing.frame_s);
}

LoopSpec make_mechanism_loop(double a, double zeta, double aT, Mechanism m, double tf_ratio) {
  BuiltinLoopParams p;
  p.a = a;
  p.zeta = zeta;
  LoopSpec s = make_builtin_loop(p);
  apply_mechanism(s, aT / a, m, tf_ratio);
  return s;
}

LoopErrors loop_errors(double zeta, double aT, Mechanism m, double tf_ratio, DampingErrorKind kind) {
  // The errors are dimensionless: a = 1 rad/s.
  const TheoryResult t = analyze(make_mechanism_loop(1.0, zeta, aT, m, tf_ratio));
  LoopErrors e;
  e.stable = t.stable;
  e.max_abs_root = t.max_abs_root;
  // A split pair still has a damping figure (of its slower real root), not a frequency.
  if (t.principal < 0 || !(t.oscillatory || t.split)) return e;
  e.has_pair = t.oscillatory;
  e.zeta_hat = t.figures.zeta_hat;
  const double dz = std::abs(e.zeta_hat - zeta);
  e.damping_error = kind == DampingErrorKind::Relative ? dz / zeta : dz;
  if (e.has_pair) {
    e.freq_ratio = t.figures.freq_ratio;
    e.freq_error = std::abs(e.freq_ratio - 1);
  }
  return e;
}

double stability_limit_aT(double zeta, Mechanism m, double tf_ratio, double lo, double hi, int per_decade,
                          bool* unstable_at_lo) {
  auto stable = [&](double aT) {
    return analyze(make_mechanism_loop(1.0, zeta, aT, m, tf_ratio)).max_abs_root < 1.0;
  };
  if (unstable_at_lo) *unstable_at_lo = false;
  const auto grid = log_grid(lo, hi, per_decade);
  if (!stable(grid.front())) {
    if (unstable_at_lo) *unstable_at_lo = true;
    return std::numeric_limits<double>::quiet_NaN();
  }
  for (std::size_t i = 1; i < grid.size(); ++i)
    if (!stable(grid[i])) return bisect_log(grid[i - 1], grid[i], stable);
  return std::numeric_limits<double>::quiet_NaN();
}

std::vector<FrameRateAnswer> required_frame_rate(const FrameRateQuery& q) {
  if (!(q.a > 0) || !std::isfinite(q.a)) throw InputError("--freq: must be positive");
  if (!(q.zeta >= 0) || !(q.zeta < 1))
    throw InputError("--zeta: must be in [0, 1) (the frequency error needs an oscillatory pair), got " +
                     format_short(q.zeta));
  if (q.damping == DampingErrorKind::Relative && !(q.zeta > 0))
    throw InputError("--zeta: a relative damping error needs zeta > 0 (use --damping-error absolute)");
  if (!(q.max_error > 0) || !(q.max_error < 1))
    throw InputError("--max-error: must be in (0, 100%), got " + format_short(q.max_error));
  if (!(q.tf_ratio > 0) || !std::isfinite(q.tf_ratio)) throw InputError("--tf-ratio: must be positive");
  if (!(q.aT_min > 0) || !(q.aT_max > q.aT_min) || q.points_per_decade < 1)
    throw InputError("require: bad aT search range");

  std::vector<FrameRateAnswer> out;
  for (Mechanism m : q.mechanisms) {
    FrameRateAnswer ans;
    ans.mechanism = m;
    auto errors = [&](double aT) { return loop_errors(q.zeta, aT, m, q.tf_ratio, q.damping); };
    auto within = [&](double aT) {
      const LoopErrors e = errors(aT);
      return e.stable && e.has_pair && e.freq_error <= q.max_error && e.damping_error <= q.max_error;
    };

    bool unstable_at_lo = false;
    ans.stability_limit_aT =
        stability_limit_aT(q.zeta, m, q.tf_ratio, q.aT_min, q.aT_max, q.points_per_decade, &unstable_at_lo);
    ans.stability_limit_frame_s = ans.stability_limit_aT / q.a;
    if (unstable_at_lo)
      ans.stability_note =
          "unstable already at aT = " + format_short(q.aT_min) + " (the smallest aT searched)";
    else if (std::isnan(ans.stability_limit_aT))
      ans.stability_note = "stable over the whole scan, up to aT = " + format_short(q.aT_max);

    const auto grid = log_grid(q.aT_min, q.aT_max, q.points_per_decade);
    if (within(grid.front())) {
      ans.found = true;
      std::size_t i = 1;
      while (i < grid.size() && within(grid[i])) ++i;
      if (i == grid.size()) {
        ans.unbounded = true;
        ans.max_aT = grid.back();
      } else {
        ans.max_aT = bisect_log(grid[i - 1], grid[i], within);
        // Which error crosses: look just past the boundary.
        const LoopErrors past = errors(ans.max_aT * (1 + 1e-9));
        if (!past.stable)
          ans.limited_by = "stability";
        else if (!past.has_pair)
          ans.limited_by = "no oscillatory pair";
        else
          ans.limited_by = past.freq_error > q.max_error ? "frequency" : "damping";
      }
      const LoopErrors at = errors(ans.max_aT);
      ans.freq_error = at.freq_error;
      ans.damping_error = at.damping_error;
      ans.max_frame_s = ans.max_aT / q.a;
      ans.frames_per_radian = 1 / ans.max_aT;
      ans.frames_per_cycle = kTwoPi / ans.max_aT;
    }
    out.push_back(ans);
  }
  return out;
}

nlohmann::json frame_rate_json(const FrameRateQuery& q, const std::vector<FrameRateAnswer>& answers) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json j;
  j["a_rad_s"] = q.a;
  j["freq_hz"] = q.a / kTwoPi;
  j["zeta"] = q.zeta;
  j["tf_ratio"] = q.tf_ratio;
  j["bound"] = {
      {"max_error", q.max_error},
      {"max_error_pct", 100 * q.max_error},
      {"damping_error", to_string(q.damping)},
      {"damping_error_definition",
       q.damping == DampingErrorKind::Relative ? "|zeta_hat - zeta| / zeta" : "|zeta_hat - zeta|"},
      {"freq_error_definition",
       "|freq_ratio - 1|, freq_ratio = omega_hat / (a sqrt(1 - zeta^2)) (damped frequency)"},
      {"zeta_hat_definition", "-sigma_hat / a (paper's convention)"},
  };
  j["search"] = {{"aT_min", q.aT_min}, {"aT_max", q.aT_max}, {"points_per_decade", q.points_per_decade}};
  nlohmann::json ms = nlohmann::json::array();
  for (const auto& a : answers) {
    ms.push_back({
        {"name", to_string(a.mechanism)},
        {"found", a.found},
        {"unbounded", a.unbounded},
        {"max_aT", num(a.max_aT)},
        {"max_frame_s", num(a.max_frame_s)},
        {"frames_per_radian", num(a.frames_per_radian)},
        {"frames_per_cycle", num(a.frames_per_cycle)},
        {"limited_by", a.limited_by.empty() ? nlohmann::json() : nlohmann::json(a.limited_by)},
        {"freq_error", num(a.freq_error)},
        {"damping_error", num(a.damping_error)},
        {"stability_limit_aT", num(a.stability_limit_aT)},
        {"stability_limit_frame_s", num(a.stability_limit_frame_s)},
        {"stability_note", a.stability_note.empty() ? nlohmann::json() : nlohmann::json(a.stability_note)},
    });
  }
  j["mechanisms"] = ms;
  return j;
}

}  // namespace hybridsim
