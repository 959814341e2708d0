#pragma once
// The Z-transform theory of a hybrid loop, exact for the linear(ised) loop: the one-frame
// transition matrix built from the same LoopSpec, AnalogModel and FrameSchedule the
// emulator runs, its eigenvalues (the loop's z-roots) and their equivalent s-roots.
#include <complex>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// One z-root and its equivalent continuous root (eq. A.2): sigma = ln|z|/T,
/// omega = arg(z)/T (atan2).
struct ZRoot {
  std::complex<double> z;
  double abs = 0;
  double sigma = 0;  ///< 1/s
  double omega = 0;  ///< rad/s
  /// Eigenvalue condition number kappa (>= 1, inf when defective): a perturbation E of
  /// the balanced frame map moves z by about kappa |E|. analyze() fills it only for the
  /// largest roots when max|z| is within kConditionCheckBand of 1 (NaN otherwise); see
  /// root_conditions().
  double condition = std::numeric_limits<double>::quiet_NaN();
};

/// A root's figures in both conventions, relative to the ideal (analog, delay-free)
/// root with natural frequency a and damping zeta.
struct RootFigures {
  double freq_ratio = 0;   ///< paper: omega_hat / (a sqrt(1 - zeta^2)) (damped frequency)
  double zeta_hat = 0;     ///< paper: -sigma_hat / a
  double a_hat_ratio = 0;  ///< standard: |s_hat| / a
  double zeta_std = 0;     ///< standard: -sigma_hat / |s_hat|
};

/// Options of the analysis.
struct TheoryOptions {
  /// Channel values at which the function tables are linearised (their Jacobian);
  /// empty: all zero. Exact for the built-in loop (F is linear).
  std::vector<double> operating_point;
  /// Whether a user asked for this frame. analyze() refuses an asked frame under kMinAT
  /// of the dominant mode (its roots cannot be resolved there); the frames a continuation
  /// or a scan passes through on the way (a stiff loop's slow mode at 1e-11 of its time
  /// constant while the fast one is at 1e-5) are nobody's question, and their roots only
  /// label the modes: false for those.
  bool frame_asked = true;
};

/// |max|z| - 1| below which the theory gives no stability verdict ("marginal").
inline constexpr double kMarginalBand = 1e-9;
/// Within this of 1, analyze() computes the largest roots' condition numbers and widens
/// the marginal band to 100 kappa eps |Psi~| where that exceeds kMarginalBand.
inline constexpr double kConditionCheckBand = 1e-4;

/// What the theory predicts for a loop.
struct TheoryResult {
  Eigen::MatrixXd transition;  ///< one-frame transition matrix (homogeneous part)
  /// The same map in balanced coordinates: transition = S balanced S^-1, S =
  /// diag(scaling), powers of two; its eigenvalues are the ones reported.
  Eigen::MatrixXd balanced_transition;
  Eigen::VectorXd scaling;
  std::vector<std::string> state_names;
  std::vector<ZRoot> roots;  ///< every nonzero eigenvalue, by decreasing |z|
  int delay_roots = 0;       ///< eigenvalues at z = 0 (pure delays), not listed
  double max_abs_root = 0;   ///< stability margin: stable when < 1 - marginal_band
  /// Estimated error of max_abs_root, kappa eps |Psi~| of the largest roots; NaN when
  /// max|z| is farther than kConditionCheckBand from 1 (not needed for the verdict).
  double max_abs_root_error = std::numeric_limits<double>::quiet_NaN();
  /// max(kMarginalBand, 100 max_abs_root_error): inside it the verdict is "marginal".
  double marginal_band = kMarginalBand;
  bool marginal = false;  ///< |max|z| - 1| < marginal_band: neither stable nor unstable
  bool stable = false;    ///< max|z| < 1 and not marginal
  /// The ideal loop: the patch with the linearised tables and no sampling.
  std::vector<std::complex<double>> ideal_roots;
  double a = 0, zeta = 0;  ///< of the ideal dominant pair (a = |s|, zeta = -Re s/|s|)
  /// The principal root is complex: the ideal pair is (zeta < 1) and the hybrid loop's
  /// pair has not split into real roots.
  bool oscillatory = false;
  /// The ideal pair is complex but the hybrid loop's principal root is real: its pair has
  /// split into real roots. No damped frequency (freq_ratio, a_hat_ratio, zeta_std not
  /// defined).
  bool split = false;
  /// When split: the real roots the pair split into, largest |z| first: two, or one when
  /// the other has since joined an extraneous root in a new complex pair.
  std::vector<int> real_roots;
  /// Index in roots of the principal root (Im z >= 0); when split, the slower real root.
  int principal = -1;
  RootFigures figures;  ///< of the principal root (freq_ratio 0 when split)
  /// > 0: on its way from a short frame the principal root met another root at this frame
  /// (a double root: continuity cannot tell the two apart; the slower is taken, and
  /// `message` says so). 0: no meeting.
  double meeting_frame_s = 0;
  std::vector<int> extraneous;  ///< indices in roots of the other roots
  std::string message;          ///< e.g. "unstable (max|z| = 1.03)", "zeta >= 1: ..."
};

/// Analyses `spec` exactly (matrix exponentials of the patch over the schedule's
/// intervals). Quantization, noise and saturation are not part of the linear theory.
TheoryResult analyze(const LoopSpec& spec, const TheoryOptions& opt = {});
/// The former name of analyze() (the library said "analyse", the CLI "analyze"); kept so
/// that programs written against it still build.
inline TheoryResult analyse(const LoopSpec& spec, const TheoryOptions& opt = {}) {
  return analyze(spec, opt);
}

/// Characteristic polynomial of the transition matrix, monic, highest power first, with
/// the factor z^delay_roots removed (computed from the Hessenberg form, not from the
/// roots, so that it is accurate where roots cluster near z = 1).
std::vector<double> characteristic_polynomial(const TheoryResult& r);

/// Refines the roots `which` (indices into r.roots, as analyze() returned them for `spec`)
/// where a short frame needs it (|ln|z|| or |arg z| under 1e-3): on the frame map rebuilt
/// in long double, as analyze() refines its principal root, so that every mode's s is good
/// to ~1e-10 and not only the dominant one's. The others are left as they are.
void refine_roots(const LoopSpec& spec, const TheoryOptions& opt, TheoryResult& r,
                  const std::vector<int>& which);

/// The condition number of every root in r.roots (same order), from the balanced map.
std::vector<double> root_conditions(const TheoryResult& r);

/// "stable", "marginal" or "unstable".
const char* stability_verdict(const TheoryResult& r);

/// The figures of an s-root against the ideal a and zeta.
RootFigures figures_of(double sigma, double omega, double a, double zeta);

/// Map z to s by A.2.
ZRoot z_to_s(std::complex<double> z, double T);

}  // namespace hybridsim
