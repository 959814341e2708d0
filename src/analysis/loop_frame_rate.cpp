#include "hybridsim/analysis/loop_frame_rate.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/units.hpp"
#include "search_grid.hpp"

namespace hybridsim {

namespace {

// One mechanism's scan of the modes asked for: the same grid, bisection and reading of
// the crossing as required_frame_rate() of the paper's loop, on the tracked roots.
struct Scan {
  const ModeTracker& tracker;
  const LoopFrameRateQuery& q;
  bool relative;

  bool within(const TrackedPoint& p, std::size_t k) const {
    const LoopMode& m = tracker.modes()[k];
    const ModeErrors e = mode_errors(m, p, k, relative);
    if (!keeps_stability(p, tracker.modes()) || !e.has_root) return false;
    if (m.kind == LoopMode::Kind::Pair && !e.oscillatory) return false;
    return e.freq_error <= q.max_error && e.damping_error <= q.max_error;
  }
  bool stable(const TrackedPoint& p) const { return keeps_stability(p, tracker.modes(), true); }
};

}  // namespace

std::vector<int> parse_mode_choice(const std::string& text, std::size_t n, const std::string& flag) {
  if (text.empty() || text == "all") return {};
  char* end = nullptr;
  const long k = std::strtol(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '\0')
    throw InputError(flag + ": '" + text + "' is not a mode number (1.." + std::to_string(n) + ") or all");
  if (k < 1 || static_cast<std::size_t>(k) > n)
    throw InputError(flag + ": " + text + " is out of range: the loop has " + std::to_string(n) +
                     (n == 1 ? " mode (1)" : " modes (1.." + std::to_string(n) + ")"));
  return {static_cast<int>(k)};
}

LoopFrameRate required_frame_rate(const LoopSpec& spec, const LoopFrameRateQuery& q) {
  if (!(q.max_error > 0) || !(q.max_error < 1))
    throw InputError("--max-error: must be in (0, 100%), got " + format_short(q.max_error));
  if (!(q.tf_ratio > 0) || !std::isfinite(q.tf_ratio)) throw InputError("--tf-ratio: must be positive");
  if (!(q.aT_min > 0) || !(q.aT_max > q.aT_min) || q.points_per_decade < 1)
    throw InputError("require: bad search range");
  if (q.mechanisms.empty()) throw InputError("--mechanisms: no mechanism");

  LoopFrameRate out;
  out.loop = spec.name;
  {
    LoopSpec s = spec;
    apply_mechanism(s, spec.frame(), Mechanism::None, q.tf_ratio);
    out.modes = continuous_modes(analyze(s, q.theory));
  }
  const auto& modes = out.modes;
  for (int k : q.modes)
    if (k < 1 || static_cast<std::size_t>(k) > modes.size())
      throw InputError("--mode: " + std::to_string(k) + " is out of range: the loop has " +
                       std::to_string(modes.size()) + " modes");
  std::vector<std::size_t> asked;
  if (q.modes.empty())
    for (std::size_t k = 0; k < modes.size(); ++k) asked.push_back(k);
  else
    for (int k : q.modes) asked.push_back(static_cast<std::size_t>(k - 1));

  double fastest = 0, slowest = 0;
  for (const auto& m : modes)
    if (m.kind != LoopMode::Kind::Neutral) {
      fastest = std::max(fastest, m.a);
      slowest = slowest > 0 ? std::min(slowest, m.a) : m.a;
    }
  if (!(fastest > 0))
    throw InputError(spec.name + ": the continuous loop has no mode with dynamics (every root is s = 0)");
  const bool relative = q.damping == DampingErrorKind::Relative;
  const auto grid = detail::log_grid(q.aT_min / fastest, q.aT_max / slowest, q.points_per_decade);

  for (Mechanism mech : q.mechanisms) {
    auto at = [&spec, mech, &q](double T) {
      LoopSpec s = spec;
      apply_mechanism(s, T, mech, q.tf_ratio);
      return s;
    };
    const ModeTracker tracker(at, modes, q.theory);
    const Scan scan{tracker, q, relative};

    // Which modes the bound applies to; for them, the first grid index outside it.
    std::vector<LoopModeAnswer> ans(asked.size());
    std::vector<bool> open(asked.size(), false);
    std::vector<std::size_t> cross(asked.size(), grid.size());
    // Each mode is judged from the grid point where its own |s| T reaches aT_min: before
    // it the frame is the continuous loop for that mode (a stiff loop's slow mode while
    // the scan starts at aT_min of the fast one), its errors below what the theory resolves.
    std::vector<std::size_t> first(asked.size(), 0);
    for (std::size_t j = 0; j < asked.size(); ++j)
      while (first[j] + 1 < grid.size() && modes[asked[j]].a * grid[first[j]] < q.aT_min * (1 - 1e-12))
        ++first[j];
    for (std::size_t j = 0; j < asked.size(); ++j) {
      const LoopMode& m = modes[asked[j]];
      ans[j].mode = m.number;
      ans[j].mechanism = mech;
      if (m.kind == LoopMode::Kind::Neutral) {
        ans[j].applicable = false;
        ans[j].note = "neutral mode (s = 0): no frequency or damping for the frame to get wrong";
      } else if (relative && m.kind == LoopMode::Kind::Pair && !(std::abs(m.zeta) > 1e-12)) {
        ans[j].applicable = false;
        ans[j].note =
            "undamped pair: a relative damping error needs zeta != 0 (use --damping-error absolute)";
      } else {
        open[j] = true;
      }
    }

    std::vector<TrackedPoint> pts;
    pts.reserve(grid.size());
    std::size_t stab_cross = grid.size();
    for (std::size_t i = 0; i < grid.size(); ++i) {
      pts.push_back(i == 0 ? tracker.start(grid[0]) : tracker.step(pts.back(), grid[i]));
      const TrackedPoint& p = pts.back();
      if (stab_cross == grid.size() && !scan.stable(p)) stab_cross = i;
      bool all_done = stab_cross < grid.size();
      for (std::size_t j = 0; j < asked.size(); ++j) {
        if (!open[j] || cross[j] < grid.size()) continue;
        if (i < first[j]) {
          all_done = false;
        } else if (!scan.within(p, asked[j]))
          cross[j] = i;
        else
          all_done = false;
      }
      if (all_done) break;
    }

    // The stability limit (the loop's, the same for every mode).
    double limit = std::numeric_limits<double>::quiet_NaN();
    std::string limit_note;
    if (stab_cross == 0)
      limit_note = "unstable already at T = " + format_short(grid[0]) + " s (the smallest frame searched)";
    else if (stab_cross == grid.size())
      limit_note = "stable over the whole scan, up to T = " + format_short(grid.back()) + " s";
    else
      limit = detail::bisect_log(grid[stab_cross - 1], grid[stab_cross],
                                 [&](double T) { return scan.stable(tracker.step(pts[stab_cross - 1], T)); });
    // keeps_stability() does not blame the frame for a mode the continuous loop already
    // grows: say so, or "stable" would read as the loop's verdict.
    std::string growing;
    for (const LoopMode& m : modes)
      if (m.s.real() > 0)
        growing +=
            (growing.empty() ? "" : ", ") + m.name() + " (Re s = " + format_short(m.s.real()) + " 1/s)";
    if (!growing.empty())
      limit_note =
          "the continuous loop is unstable (" + growing +
          " grows): the hybrid loop is unstable at every frame; its other roots: " +
          (limit_note.empty() ? "inside the unit circle up to the frame under 'unstable at'"
           : limit_note.rfind("stable over", 0) == 0 ? "inside the unit circle" + limit_note.substr(6)
                                                     : limit_note);

    for (std::size_t j = 0; j < asked.size(); ++j) {
      LoopModeAnswer& a = ans[j];
      const std::size_t k = asked[j];
      const LoopMode& m = modes[k];
      a.stability_limit_frame_s = limit;
      a.stability_note = limit_note;
      if (!open[j] || cross[j] <= first[j]) {
        out.answers.push_back(a);
        continue;
      }
      a.found = true;
      TrackedPoint at_max;
      if (cross[j] >= pts.size()) {
        a.unbounded = true;
        a.max_frame_s = grid.back();
        at_max = pts.back();
      } else {
        const TrackedPoint& before = pts[cross[j] - 1];
        a.max_frame_s = detail::bisect_log(before.T, grid[cross[j]],
                                           [&](double T) { return scan.within(tracker.step(before, T), k); });
        const TrackedPoint past = tracker.step(before, a.max_frame_s * (1 + 1e-9));
        const ModeErrors pe = mode_errors(m, past, k, relative);
        if (!keeps_stability(past, modes))
          a.limited_by = "stability";
        else if (!pe.has_root)
          a.limited_by = "no root left";
        else if (m.kind == LoopMode::Kind::Pair && !pe.oscillatory)
          a.limited_by = "no oscillatory pair";
        else
          a.limited_by = pe.freq_error > q.max_error ? "frequency" : "damping";
        at_max = tracker.step(before, a.max_frame_s);
      }
      const ModeErrors e = mode_errors(m, at_max, k, relative);
      a.freq_error = e.freq_error;
      a.damping_error = e.damping_error;
      a.max_aT = m.a * a.max_frame_s;
      a.frames_per_s = 1 / a.max_frame_s;
      a.frames_per_radian = 1 / a.max_aT;
      a.frames_per_cycle = kTwoPi / a.max_aT;
      out.answers.push_back(a);
    }
  }
  // Mode-major: every mechanism of mode 1, then of mode 2, ...
  std::stable_sort(out.answers.begin(), out.answers.end(),
                   [](const LoopModeAnswer& x, const LoopModeAnswer& y) { return x.mode < y.mode; });
  return out;
}

nlohmann::json loop_frame_rate_json(const LoopFrameRateQuery& q, const LoopFrameRate& r) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  auto str = [](const std::string& s) { return s.empty() ? nlohmann::json() : nlohmann::json(s); };
  const bool rel = q.damping == DampingErrorKind::Relative;
  nlohmann::json j;
  j["loop"] = r.loop;
  j["tf_ratio"] = q.tf_ratio;
  j["bound"] = {
      {"max_error", q.max_error},
      {"max_error_pct", 100 * q.max_error},
      {"damping_error", to_string(q.damping)},
      {"damping_error_definition", rel ? "|zeta_hat - zeta| / |zeta|" : "|zeta_hat - zeta|"},
      {"freq_error_definition",
       "pair: |freq_ratio - 1|, freq_ratio = omega_hat / Im s (damped frequency of the mode's continuous "
       "root "
       "s); real root: |omega_hat| / |s|"},
      {"zeta_hat_definition", "-sigma_hat / |s| (paper's convention, a = |s|)"},
  };
  j["search"] = {{"aT_min", q.aT_min}, {"aT_max", q.aT_max}, {"points_per_decade", q.points_per_decade}};
  nlohmann::json modes = nlohmann::json::array();
  for (const LoopMode& m : r.modes) {
    nlohmann::json ms = nlohmann::json::array();
    for (const LoopModeAnswer& a : r.answers) {
      if (a.mode != m.number) continue;
      ms.push_back({
          {"name", to_string(a.mechanism)},
          {"applicable", a.applicable},
          {"found", a.found},
          {"unbounded", a.unbounded},
          {"max_frame_s", num(a.max_frame_s)},
          {"frames_per_s", num(a.frames_per_s)},
          {"max_aT", num(a.max_aT)},
          {"frames_per_radian", num(a.frames_per_radian)},
          {"frames_per_cycle", num(a.frames_per_cycle)},
          {"limited_by", str(a.limited_by)},
          {"freq_error", num(a.freq_error)},
          {"damping_error", num(a.damping_error)},
          {"stability_limit_frame_s", num(a.stability_limit_frame_s)},
          {"stability_note", str(a.stability_note)},
          {"note", str(a.note)},
      });
    }
    if (ms.empty()) continue;  // a mode not asked for
    modes.push_back({{"number", m.number},
                     {"name", m.name()},
                     {"kind", to_string(m.kind)},
                     {"s", {{"re", m.s.real()}, {"im", m.s.imag()}}},
                     {"freq_hz", m.freq_hz()},
                     {"zeta", m.zeta},
                     {"mechanisms", std::move(ms)}});
  }
  j["modes"] = std::move(modes);
  return j;
}

}  // namespace hybridsim
