#pragma once
// The modes of any loop and their hybrid counterparts: the continuous loop's roots (T -> 0,
// the patch closed through the linearised tables without sampling), one mode per complex
// pair and per real root, and, for a frame T, which hybrid root is each mode's, found by
// continuation from a tiny frame (each mode's root followed through a log grid of T), not
// by "the root nearest e^{sT}" at each T alone: past a few per cent of error an
// extraneous root can sit nearer e^{sT} than the mode's own.
#include <complex>
#include <functional>
#include <string>
#include <vector>

#include "hybridsim/spec/loop_spec.hpp"
#include "hybridsim/theory/theory.hpp"

namespace hybridsim {

/// One mode of the continuous loop.
struct LoopMode {
  enum class Kind {
    Pair,     ///< a complex pair (s is its Im > 0 root)
    Real,     ///< a real root s < 0 or s > 0
    Neutral,  ///< s = 0 (to 1e-9 of the loop's fastest |s|): an integrator nothing feeds back
  };
  int number = 0;  ///< 1-based, modes ordered by |s| (slowest first)
  Kind kind = Kind::Pair;
  std::complex<double> s;  ///< rad/s
  double a = 0;            ///< |s|, rad/s
  double zeta = 0;         ///< -Re s / |s| (1 for a decaying real root, -1 for a growing one)
  /// "mode 1: 1.23 Hz, zeta 0.35", "mode 2: real, s = -3.5 1/s", "mode 3: neutral, s = 0".
  std::string name() const;
  double freq_hz() const;  ///< natural frequency |s| / (2 pi)
};
const char* to_string(LoopMode::Kind k);

/// The modes of the continuous loop behind `t` (its ideal_roots), slowest first.
std::vector<LoopMode> continuous_modes(const TheoryResult& t);

/// The number (1-based) of the mode analyze() calls dominant (the pair decaying slowest,
/// else the slowest real root): TheoryResult::a, ::zeta.
int dominant_mode(const std::vector<LoopMode>& modes, const TheoryResult& t);

/// The hybrid loop at one frame T with each mode's root.
struct TrackedPoint {
  double T = 0;
  TheoryResult theory;
  /// Per mode: the index in theory.roots of its hybrid root (Im z >= 0 for a pair), -1
  /// when no root is left for it: its root has fallen under |z| = 1e-4 (the mode decays
  /// ten-thousandfold within one frame) or into the delays at z = 0.
  std::vector<int> root;
};

/// Builds the loop at frame T (the mechanism applied, e.g. by apply_mechanism).
using LoopAtFrame = std::function<LoopSpec(double T)>;

/// Follows the modes' hybrid roots through increasing T.
class ModeTracker {
 public:
  ModeTracker(LoopAtFrame loop, std::vector<LoopMode> modes, TheoryOptions opt = {});
  /// The first point: at a frame so small that every mode's root sits next to e^{sT}.
  TrackedPoint start(double T) const;
  /// The point at T > from.T, each mode's root continued from `from` (subdividing the
  /// step where a match is not clear-cut).
  TrackedPoint step(const TrackedPoint& from, double T) const;
  /// Continues from `from` to T along the log grid of points_per_decade (every point on
  /// the way, the last at T).
  std::vector<TrackedPoint> walk(const TrackedPoint& from, double T, int points_per_decade = 48) const;
  const std::vector<LoopMode>& modes() const { return modes_; }
  /// Refines p's modes' roots in long double where the frame is short against them
  /// (refine_roots): for the points a user asked for, not the ones on the way.
  void refine(TrackedPoint& p) const;
  /// The smallest frame start() trusts: 1e-5 / (the fastest mode's |s|).
  double tiny_frame() const;

 private:
  TrackedPoint analyse_at(double T) const;
  TrackedPoint step(const TrackedPoint& from, double T, int depth) const;
  void match(const TrackedPoint* from, TrackedPoint& to) const;
  LoopAtFrame loop_;
  std::vector<LoopMode> modes_;
  TheoryOptions opt_;
};

/// A mode's hybrid errors in the paper's convention against its continuous root s:
/// freq_ratio = omega^ / Im s (a pair's damped frequency), zeta_hat = -sigma^ / |s|.
struct ModeErrors {
  bool has_root = false;
  bool oscillatory = false;  ///< the hybrid root is complex
  double freq_ratio = std::numeric_limits<double>::quiet_NaN();
  double zeta_hat = std::numeric_limits<double>::quiet_NaN();
  /// Pair: |freq_ratio - 1| (1 when it has split into real roots). Real root: |omega^| /
  /// |s| (a real mode must not oscillate).
  double freq_error = std::numeric_limits<double>::quiet_NaN();
  /// |zeta_hat - zeta|, divided by |zeta| when relative (a real root: |sigma^/s - 1|).
  double damping_error = std::numeric_limits<double>::quiet_NaN();
};
/// Relative: true for |zeta_hat - zeta| / |zeta|.
ModeErrors mode_errors(const LoopMode& mode, const TrackedPoint& p, std::size_t k, bool relative);

/// Whether the hybrid loop keeps the continuous loop's stability: every root inside the
/// unit circle except the roots of modes that are not decaying in the continuous loop
/// (neutral or growing: the frame cannot be blamed for them). For a loop whose modes all
/// decay: analyze()'s verdict (stable, not marginal). `strict_only`: max|z| < 1 without
/// the marginal band (the stability-limit search).
bool keeps_stability(const TrackedPoint& p, const std::vector<LoopMode>& modes, bool strict_only = false);

/// `t` re-expressed for mode k (0-based): its hybrid root as the principal root, the
/// figures against that mode's continuous root (a = |s|, zeta), the rest extraneous.
TheoryResult focus_on_mode(const TheoryResult& t, const LoopMode& mode, int root);

/// Continues the modes of `spec` (its own frame, updating and timing) from a tiny frame
/// up to spec.frame(): the returned point is at spec.frame(), its modes' roots refined.
TrackedPoint track_modes(const LoopSpec& spec, const std::vector<LoopMode>& modes,
                         const TheoryOptions& opt = {});

}  // namespace hybridsim
