#include "hybridsim/analysis/loop_sweep.hpp"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/units.hpp"

namespace hybridsim {

namespace {

std::string cell(double v) {
  if (!std::isfinite(v)) return "";
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

LoopSweepPoint point_of(const TrackedPoint& p, const LoopMode& m, std::size_t k, Mechanism mech) {
  LoopSweepPoint out;
  out.frame_s = p.T;
  out.mechanism = mech;
  out.mode = m.number;
  out.aT = m.a * p.T;
  out.stable = p.theory.stable;
  out.marginal = p.theory.marginal;
  out.max_abs_root = p.theory.max_abs_root;
  const int i = p.root.at(k);
  if (i < 0 || m.kind == LoopMode::Kind::Neutral) return out;
  const ZRoot& r = p.theory.roots[static_cast<std::size_t>(i)];
  out.has_root = true;
  out.oscillatory = r.z.imag() > 0;
  out.sigma = r.sigma;
  out.omega = r.omega;
  // Signed errors (the sweep's convention); mode_errors() holds the magnitudes require bounds.
  const ModeErrors e = mode_errors(m, p, k, /*relative=*/false);
  out.zeta_hat = e.zeta_hat;
  out.zeta_err = e.zeta_hat - m.zeta;
  if (m.kind == LoopMode::Kind::Pair && out.oscillatory) {
    out.freq_ratio = e.freq_ratio;
    out.freq_err_pct = 100 * (e.freq_ratio - 1);
  }
  return out;
}

}  // namespace

std::vector<LoopSweepPoint> run_loop_sweep(const LoopSpec& spec, const std::vector<LoopMode>& modes,
                                           const LoopSweepOptions& o) {
  if (o.frames_s.empty()) throw InputError("--frame: no frame time to sweep");
  for (double T : o.frames_s)
    if (!(T > 0) || !std::isfinite(T))
      throw InputError("--frame: frame times must be positive, got " + format_short(T));
  std::vector<double> frames = o.frames_s;
  std::sort(frames.begin(), frames.end());
  if (std::adjacent_find(frames.begin(), frames.end()) != frames.end())
    throw InputError("--frame: repeated value");
  if (o.mechanisms.empty()) throw InputError("--mechanisms: no mechanism");
  if (!(o.tf_ratio > 0) || !std::isfinite(o.tf_ratio)) throw InputError("--tf-ratio: must be positive");
  for (int k : o.modes)
    if (k < 1 || static_cast<std::size_t>(k) > modes.size())
      throw InputError("--mode: " + std::to_string(k) + " is out of range: the loop has " +
                       std::to_string(modes.size()) + " modes");
  std::vector<std::size_t> asked;
  if (o.modes.empty())
    for (std::size_t k = 0; k < modes.size(); ++k) asked.push_back(k);
  else
    for (int k : o.modes) asked.push_back(static_cast<std::size_t>(k - 1));

  // Per mechanism, one continuation through every frame of the grid.
  std::vector<std::vector<TrackedPoint>> tracked;
  for (const Mechanism& mech : o.mechanisms) {
    const double tf = o.tf_ratio;
    const ModeTracker tracker(
        [&spec, mech, tf](double T) {
          LoopSpec s = spec;
          apply_mechanism(s, T, mech, tf);
          return s;
        },
        modes, o.theory);
    std::vector<TrackedPoint> pts;
    const double tiny = tracker.tiny_frame();
    TrackedPoint cur = tracker.start(std::min(tiny, frames.front()));
    for (double T : frames) {
      // An asked frame is checked as theory checks it (the ones on the way are not).
      if (&mech == &o.mechanisms.front()) {
        LoopSpec s = spec;
        apply_mechanism(s, T, mech, tf);
        s.timing.duration_s = 2 * T;  // nothing runs
        (void)analyze(s, o.theory);
      }
      if (T > cur.T) cur = tracker.walk(cur, T).back();
      TrackedPoint asked = cur;
      tracker.refine(asked);
      pts.push_back(std::move(asked));
    }
    tracked.push_back(std::move(pts));
  }

  std::vector<LoopSweepPoint> out;
  for (std::size_t f = 0; f < frames.size(); ++f)
    for (std::size_t mi = 0; mi < o.mechanisms.size(); ++mi)
      for (std::size_t k : asked) out.push_back(point_of(tracked[mi][f], modes[k], k, o.mechanisms[mi]));
  return out;
}

void write_loop_sweep_csv(std::ostream& os, const std::vector<LoopSweepPoint>& pts) {
  os << "frame_s,mechanism,mode,aT,stable,max_abs_root,oscillatory,sigma,omega,freq_ratio,zeta_hat,"
        "freq_err_pct,zeta_err\n";
  for (const auto& p : pts)
    os << cell(p.frame_s) << ',' << to_string(p.mechanism) << ',' << p.mode << ',' << cell(p.aT) << ','
       << (p.stable ? "true" : "false") << ',' << cell(p.max_abs_root) << ','
       << (p.oscillatory ? "true" : "false") << ',' << cell(p.sigma) << ',' << cell(p.omega) << ','
       << cell(p.freq_ratio) << ',' << cell(p.zeta_hat) << ',' << cell(p.freq_err_pct) << ','
       << cell(p.zeta_err) << '\n';
}

nlohmann::json loop_sweep_json(const std::string& loop, const std::vector<LoopMode>& modes,
                               const LoopSweepOptions& o, const std::vector<LoopSweepPoint>& pts) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json j;
  j["loop"] = loop;
  nlohmann::json mechs = nlohmann::json::array();
  for (Mechanism m : o.mechanisms) mechs.push_back(to_string(m));
  std::vector<double> frames = o.frames_s;
  std::sort(frames.begin(), frames.end());
  j["sweep"] = {{"frames_s", frames}, {"mechanisms", mechs}, {"tf_ratio", o.tf_ratio}, {"measured", false}};
  j["conventions"] = {
      {"freq_err_pct",
       "100 (omega_hat / Im s - 1): damped frequency of the mode's hybrid root against its "
       "continuous root s"},
      {"zeta_err", "zeta_hat - zeta, zeta_hat = -sigma_hat / |s|, zeta = -Re s / |s|"},
      {"aT", "|s| T of the mode"},
      {"tracking", "each mode's hybrid root followed by continuation in T from a tiny frame"},
  };
  nlohmann::json ms = nlohmann::json::array();
  for (const LoopMode& m : modes)
    ms.push_back({{"number", m.number},
                  {"name", m.name()},
                  {"kind", to_string(m.kind)},
                  {"s", {{"re", m.s.real()}, {"im", m.s.imag()}}},
                  {"freq_hz", m.freq_hz()},
                  {"zeta", m.zeta}});
  j["modes"] = ms;
  nlohmann::json ps = nlohmann::json::array();
  for (const auto& p : pts) {
    nlohmann::json root;
    if (p.has_root) root = {{"sigma", p.sigma}, {"omega", p.omega}, {"oscillatory", p.oscillatory}};
    ps.push_back({{"frame_s", p.frame_s},
                  {"mechanism", to_string(p.mechanism)},
                  {"mode", p.mode},
                  {"aT", num(p.aT)},
                  {"stable", p.stable},
                  {"stability", p.marginal ? "marginal"
                                : p.stable ? "stable"
                                           : "unstable"},
                  {"max_abs_root", num(p.max_abs_root)},
                  {"root", root},
                  {"freq_ratio", num(p.freq_ratio)},
                  {"zeta_hat", num(p.zeta_hat)},
                  {"freq_err_pct", num(p.freq_err_pct)},
                  {"zeta_err", num(p.zeta_err)}});
  }
  j["points"] = ps;
  return j;
}

}  // namespace hybridsim
