#include "hybridsim/analysis/loop_modes.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/frame_bounds.hpp"
#include "hybridsim/spec/units.hpp"

namespace hybridsim {

namespace {

// A root whose |s| is below this fraction of the fastest mode's is s = 0.
constexpr double kNeutral = 1e-9;

std::string g(double v, int digits = 4) {
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

// A step's match counts as clear when the chosen root is this much nearer (relative to
// the mode's |s|) than the next candidate, or already nearer than kConverged.
constexpr double kClear = 0.5;
constexpr double kConverged = 1e-3;
// Steps shorter than this ratio of frames are not subdivided further.
constexpr double kMinStep = 1 + 1e-6;
// At most 2^kMaxDepth analyses for one step of the grid.
constexpr int kMaxDepth = 8;
// A mode whose hybrid root has fallen below this |z| decays ten-thousandfold within
// one frame: the digital side never sees it, and its s = ln z / T is no longer
// resolved (an eigenvalue that small is known only to ~eps |Psi| absolute, and roots
// near z = 0 crowd: +-2.5e-5 of a stiff mode with updating are 0.3% apart in s). It has no
// root from there on, rather than taking some extraneous root's.
constexpr double kGone = 1e-4;

}  // namespace

const char* to_string(LoopMode::Kind k) {
  switch (k) {
    case LoopMode::Kind::Pair:
      return "pair";
    case LoopMode::Kind::Real:
      return "real";
    case LoopMode::Kind::Neutral:
      return "neutral";
  }
  return "?";
}

double LoopMode::freq_hz() const { return a / kTwoPi; }

std::string LoopMode::name() const {
  const std::string head = "mode " + std::to_string(number) + ": ";
  switch (kind) {
    case Kind::Pair:
      return head + g(freq_hz()) + " Hz, zeta " + g(zeta, 3);
    case Kind::Real:
      return head + "real, s = " + g(s.real()) + " 1/s";
    case Kind::Neutral:
      return head + "neutral, s = 0";
  }
  return head;
}

std::vector<LoopMode> continuous_modes(const TheoryResult& t) {
  double fastest = 0;
  for (const auto& s : t.ideal_roots) fastest = std::max(fastest, std::abs(s));
  std::vector<LoopMode> modes;
  for (const auto& s : t.ideal_roots) {
    LoopMode m;
    m.s = s;
    m.a = std::abs(s);
    if (m.a <= kNeutral * fastest) {
      m.kind = LoopMode::Kind::Neutral;
      m.s = 0;
      m.a = 0;
      m.zeta = 0;
    } else if (std::abs(s.imag()) <= 1e-12 * m.a) {
      m.kind = LoopMode::Kind::Real;
      m.s = s.real();
      m.zeta = -s.real() / m.a;
    } else if (s.imag() > 0) {
      m.kind = LoopMode::Kind::Pair;
      m.zeta = -s.real() / m.a;
    } else {
      continue;  // the pair's conjugate
    }
    modes.push_back(m);
  }
  std::stable_sort(modes.begin(), modes.end(),
                   [](const LoopMode& x, const LoopMode& y) { return x.a < y.a; });
  for (std::size_t i = 0; i < modes.size(); ++i) modes[i].number = static_cast<int>(i) + 1;
  return modes;
}

int dominant_mode(const std::vector<LoopMode>& modes, const TheoryResult& t) {
  (void)t;
  // analyze()'s rule on the same roots: the pair decaying slowest, else the slowest real root.
  int best = -1;
  for (const auto& m : modes)
    if (m.kind == LoopMode::Kind::Pair && (best < 0 || m.s.real() > modes[best - 1].s.real()))
      best = m.number;
  if (best > 0) return best;
  for (const auto& m : modes)
    if (best < 0 || m.s.real() > modes[best - 1].s.real()) best = m.number;
  return best;
}

ModeTracker::ModeTracker(LoopAtFrame loop, std::vector<LoopMode> modes, TheoryOptions opt)
    : loop_(std::move(loop)), modes_(std::move(modes)), opt_(std::move(opt)) {}

double ModeTracker::tiny_frame() const {
  double fastest = 0;
  for (const auto& m : modes_) fastest = std::max(fastest, m.a);
  return fastest > 0 ? 1e-5 / fastest : 1e-5;
}

TrackedPoint ModeTracker::analyse_at(double T) const {
  TrackedPoint p;
  p.T = T;
  // The frames of a continuation are nobody's question (TheoryOptions::frame_asked).
  TheoryOptions opt = opt_;
  opt.frame_asked = false;
  // Nothing runs: a duration of many frames is no concern here (a stiff loop's tiny frame
  // against the file's 20 s would exceed the frame count a run may have).
  LoopSpec s = loop_(T);
  s.timing.duration_s = 2 * T;
  p.theory = analyze(s, opt);
  p.root.assign(modes_.size(), -1);
  return p;
}

namespace {

struct Candidate {
  double d;
  std::size_t mode;
  int root;
};

// Each mode's distance to each admissible root in the s plane, relative to the mode's
// |s|, from the predicted s (the mode's root at the previous frame, or its continuous root).
std::vector<Candidate> candidates(const std::vector<LoopMode>& modes,
                                  const std::vector<std::complex<double>>& pred, const TheoryResult& t) {
  double fastest = 0;
  for (const auto& m : modes) fastest = std::max(fastest, m.a);
  std::vector<Candidate> c;
  for (std::size_t k = 0; k < modes.size(); ++k) {
    const double scale = std::max(modes[k].a, 1e-6 * fastest);
    for (std::size_t i = 0; i < t.roots.size(); ++i) {
      const ZRoot& r = t.roots[i];
      if (modes[k].kind == LoopMode::Kind::Pair && r.z.imag() < 0) continue;
      const double d = std::abs(std::complex<double>(r.sigma, r.omega) - pred[k]) / scale;
      c.push_back({d, k, static_cast<int>(i)});
    }
  }
  std::sort(c.begin(), c.end(), [](const Candidate& x, const Candidate& y) { return x.d < y.d; });
  return c;
}

int conjugate_of(const TheoryResult& t, int i) {
  const ZRoot& r = t.roots[static_cast<std::size_t>(i)];
  if (r.z.imag() == 0) return -1;
  for (std::size_t j = 0; j < t.roots.size(); ++j)
    if (static_cast<int>(j) != i && std::abs(t.roots[j].z - std::conj(r.z)) <= 1e-12 * r.abs)
      return static_cast<int>(j);
  return -1;
}

}  // namespace

void ModeTracker::match(const TrackedPoint* from, TrackedPoint& to) const {
  std::vector<std::complex<double>> pred(modes_.size());
  for (std::size_t k = 0; k < modes_.size(); ++k) {
    pred[k] = modes_[k].s;
    if (from && from->root[k] >= 0) {
      const ZRoot& r = from->theory.roots[static_cast<std::size_t>(from->root[k])];
      pred[k] = {r.sigma, r.omega};
    }
  }
  // A mode gone at `from` stays gone: the roots crowd near z = 0, and which of them it
  // would be when one comes back out (digital updating lifts them again) is not resolved.
  std::vector<bool> gone(modes_.size(), false);
  for (std::size_t k = 0; k < modes_.size(); ++k)
    gone[k] = (from && from->root[k] < 0) || std::exp(pred[k].real() * to.T) < kGone;
  // Greedy, nearest pairs first; a root (and its conjugate) serves one mode.
  std::vector<bool> taken(to.theory.roots.size(), false);
  for (const Candidate& c : candidates(modes_, pred, to.theory)) {
    if (gone[c.mode] || to.root[c.mode] >= 0 || taken[static_cast<std::size_t>(c.root)]) continue;
    to.root[c.mode] = c.root;
    taken[static_cast<std::size_t>(c.root)] = true;
    const int cj = conjugate_of(to.theory, c.root);
    if (cj >= 0) taken[static_cast<std::size_t>(cj)] = true;
  }
  for (std::size_t k = 0; k < modes_.size(); ++k)
    if (to.root[k] >= 0 && to.theory.roots[static_cast<std::size_t>(to.root[k])].abs < kGone) to.root[k] = -1;
}

void ModeTracker::refine(TrackedPoint& p) const {
  TheoryOptions opt = opt_;
  opt.frame_asked = false;
  LoopSpec s = loop_(p.T);
  s.timing.duration_s = 2 * p.T;
  refine_roots(s, opt, p.theory, p.root);
}

TrackedPoint ModeTracker::start(double T) const {
  TrackedPoint p = analyse_at(T);
  match(nullptr, p);
  return p;
}

TrackedPoint ModeTracker::step(const TrackedPoint& from, double T) const { return step(from, T, 0); }

TrackedPoint ModeTracker::step(const TrackedPoint& from, double T, int depth) const {
  if (!(T > from.T)) throw RunError("ModeTracker::step: frames must increase");
  TrackedPoint p = analyse_at(T);
  match(&from, p);
  if (T / from.T <= kMinStep || depth >= kMaxDepth) return p;
  // Is every mode's choice clear-cut? (its root much nearer its prediction than any other
  // root no other mode took).
  std::vector<std::complex<double>> pred(modes_.size());
  for (std::size_t k = 0; k < modes_.size(); ++k) {
    pred[k] = modes_[k].s;
    if (from.root[k] >= 0) {
      const ZRoot& r = from.theory.roots[static_cast<std::size_t>(from.root[k])];
      pred[k] = {r.sigma, r.omega};
    }
  }
  const auto cands = candidates(modes_, pred, p.theory);
  bool clear = true;
  for (std::size_t k = 0; k < modes_.size() && clear; ++k) {
    double d1 = -1, d2 = -1;
    for (const Candidate& c : cands) {
      if (c.mode != k) continue;
      if (c.root == p.root[k])
        d1 = c.d;
      else if (d2 < 0 && conjugate_of(p.theory, c.root) != p.root[k])
        d2 = c.d;
    }
    if (d1 < 0) continue;
    if (d1 > kConverged && d2 >= 0 && d1 > kClear * d2) clear = false;
  }
  if (clear) return p;
  const TrackedPoint mid = step(from, std::sqrt(from.T * T), depth + 1);
  return step(mid, T, depth + 1);
}

std::vector<TrackedPoint> ModeTracker::walk(const TrackedPoint& from, double T, int per_decade) const {
  std::vector<TrackedPoint> out;
  if (!(T > from.T)) return out;
  const int n = std::max(1, static_cast<int>(std::ceil(std::log10(T / from.T) * per_decade)));
  const TrackedPoint* prev = &from;
  out.reserve(static_cast<std::size_t>(n));
  for (int i = 1; i <= n; ++i) {
    const double Ti = i == n ? T : from.T * std::pow(T / from.T, static_cast<double>(i) / n);
    out.push_back(step(*prev, Ti));
    prev = &out.back();
  }
  return out;
}

ModeErrors mode_errors(const LoopMode& mode, const TrackedPoint& p, std::size_t k, bool relative) {
  ModeErrors e;
  const int i = p.root.at(k);
  if (i < 0 || mode.kind == LoopMode::Kind::Neutral) return e;
  const ZRoot& r = p.theory.roots[static_cast<std::size_t>(i)];
  e.has_root = true;
  e.oscillatory = r.z.imag() > 0;
  e.zeta_hat = -r.sigma / mode.a;
  e.damping_error = std::abs(e.zeta_hat - mode.zeta) / (relative ? std::abs(mode.zeta) : 1.0);
  if (mode.kind == LoopMode::Kind::Pair) {
    if (e.oscillatory) {
      e.freq_ratio = r.omega / mode.s.imag();
      e.freq_error = std::abs(e.freq_ratio - 1);
    } else {
      e.freq_error = 1;  // split into real roots: no damped frequency at all
    }
  } else {
    e.freq_error = std::abs(r.omega) / mode.a;
  }
  return e;
}

bool keeps_stability(const TrackedPoint& p, const std::vector<LoopMode>& modes, bool strict_only) {
  const TheoryResult& t = p.theory;
  std::vector<bool> exempt(t.roots.size(), false);
  for (std::size_t k = 0; k < modes.size(); ++k) {
    if (modes[k].s.real() < 0 || p.root[k] < 0) continue;
    exempt[static_cast<std::size_t>(p.root[k])] = true;
    const int cj = conjugate_of(t, p.root[k]);
    if (cj >= 0) exempt[static_cast<std::size_t>(cj)] = true;
  }
  // The tracked root of a decaying mode slower than the marginal band (a near-neutral
  // mode: the F-16's flight-path root at small T) sits within the band of 1 as its
  // continuous root e^{sT} does: it is decided strictly, the other roots with the band.
  std::vector<bool> tracked(t.roots.size(), false);
  for (std::size_t k = 0; k < modes.size(); ++k) {
    if (!(modes[k].s.real() < 0) || p.root[k] < 0) continue;
    // A mode under kMinAT of its time constant (a stiff loop's slow mode while a scan
    // starts at the fast one's) is the continuous loop there: its root is e^{sT} = 1 -
    // 1e-13 to rounding, which may land on either side of 1 (a pair may even come out as
    // two real roots, one of them above 1: a near-double root moves by ~sqrt(eps)). The
    // continuous loop decides it: its root and every root as near it as the pair's members
    // and that rounding allow (4 |s| T + 1e-7) are exempt.
    if (modes[k].a * p.T < kMinAT) {
      const std::complex<double> z = t.roots[static_cast<std::size_t>(p.root[k])].z;
      for (std::size_t i = 0; i < t.roots.size(); ++i)
        if (std::abs(t.roots[i].z - z) <= 4 * modes[k].a * p.T + 1e-7) exempt[i] = true;
      continue;
    }
    tracked[static_cast<std::size_t>(p.root[k])] = true;
    const int cj = conjugate_of(t, p.root[k]);
    if (cj >= 0) tracked[static_cast<std::size_t>(cj)] = true;
  }
  double m = 0, m_tracked = 0;
  for (std::size_t i = 0; i < t.roots.size(); ++i) {
    if (exempt[i]) continue;
    (tracked[i] ? m_tracked : m) = std::max(tracked[i] ? m_tracked : m, t.roots[i].abs);
  }
  return strict_only ? std::max(m, m_tracked) < 1.0 : (m < 1.0 - t.marginal_band && m_tracked < 1.0);
}

TheoryResult focus_on_mode(const TheoryResult& t, const LoopMode& mode, int root) {
  TheoryResult r = t;
  r.a = mode.a;
  r.zeta = mode.zeta;
  r.principal = root;
  r.split = false;
  r.real_roots.clear();
  r.extraneous.clear();
  r.figures = RootFigures{};
  r.oscillatory = false;
  if (root < 0) return r;
  const ZRoot& p = t.roots[static_cast<std::size_t>(root)];
  r.oscillatory = mode.kind == LoopMode::Kind::Pair && p.z.imag() > 0;
  if (mode.kind == LoopMode::Kind::Pair && !r.oscillatory) {
    r.split = true;
    r.real_roots = {root};
  }
  if (r.oscillatory)
    r.figures = figures_of(p.sigma, p.omega, mode.a, mode.zeta);
  else
    r.figures.zeta_hat = mode.a > 0 ? -p.sigma / mode.a : std::numeric_limits<double>::quiet_NaN();
  const int cj = r.oscillatory ? conjugate_of(t, root) : -1;
  for (std::size_t i = 0; i < t.roots.size(); ++i)
    if (static_cast<int>(i) != root && static_cast<int>(i) != cj) r.extraneous.push_back(static_cast<int>(i));
  return r;
}

TrackedPoint track_modes(const LoopSpec& spec, const std::vector<LoopMode>& modes, const TheoryOptions& opt) {
  // The homotopy from the continuous loop to this one: every time of the frame (DAC
  // delay, T_f, h, conversion time) scaled with T, so that the loop at T = spec.frame()
  // is exactly spec and at T -> 0 the continuous loop.
  const double T0 = spec.frame();
  auto at = [spec, T0](double T) {
    LoopSpec s = spec;
    const double k = T / T0;
    s.timing.frame_s = T;
    if (!std::isnan(s.timing.dac_delay_s)) s.timing.dac_delay_s *= k;
    s.update.tf_s *= k;
    if (!std::isnan(s.update.horizon_s)) s.update.horizon_s *= k;
    s.adc.conversion_time_s *= k;
    s.timing.duration_s = std::max(s.timing.duration_s, 2 * T);
    return s;
  };
  const ModeTracker tracker(at, modes, opt);
  const double tiny = tracker.tiny_frame();
  TrackedPoint p = T0 <= tiny ? tracker.start(T0) : tracker.walk(tracker.start(tiny), T0).back();
  tracker.refine(p);
  return p;
}

}  // namespace hybridsim
