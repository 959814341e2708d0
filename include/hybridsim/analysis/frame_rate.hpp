#pragma once
// "What frame rate do I need": the largest frame time that keeps the paper's loop's
// damped-frequency and damping errors within a bound, per updating mechanism, and the
// frame time at which the loop goes unstable. Searched with the exact theory (analyze()).
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hybridsim/spec/frame_bounds.hpp"
#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// The ways the paper's loop can feed its ADCs (section 4).
enum class Mechanism {
  None,      ///< no updating (Fig. 2.1)
  Analog,    ///< updating, derivative available in analog form (Fig. 4.2)
  Filtered,  ///< updating through a bandwidth-limited differentiator with lag T_f
  Digital,   ///< updating with a backward-difference derivative in the digital computer
};
const char* to_string(Mechanism m);
/// "none" | "analog" | "filtered" | "digital"; throws InputError "FLAG: unknown mechanism ...".
Mechanism parse_mechanism(const std::string& name, const std::string& flag);
/// A comma list of mechanism names, or "all"; throws InputError naming the flag.
std::vector<Mechanism> parse_mechanisms(const std::string& list, const std::string& flag);
/// none, analog, filtered, digital.
std::vector<Mechanism> all_mechanisms();

/// Sets `s` to frame T with the mechanism's updating and the paper's timing: the DAC at
/// the next frame clock, h automatic, T_f = tf_ratio T when filtered; the duration at
/// least two frames. Every other field (patch, channels, converters) is kept.
void apply_mechanism(LoopSpec& s, double T, Mechanism m, double tf_ratio = 0.5);

/// The built-in loop (a, zeta) with frame T = aT / a and the mechanism's updating; the
/// filtered differentiator's lag is T_f = tf_ratio T. Initial condition x(0) = 1.
LoopSpec make_mechanism_loop(double a, double zeta, double aT, Mechanism m, double tf_ratio = 0.5);

/// How the damping error is bounded.
enum class DampingErrorKind {
  Relative,  ///< |zeta_hat - zeta| / zeta
  Absolute,  ///< |zeta_hat - zeta|
};
const char* to_string(DampingErrorKind k);

/// The errors of one loop by the exact theory, in the paper's convention.
struct LoopErrors {
  bool stable = false;
  bool has_pair = false;  ///< the principal root is complex (a damped frequency exists)
  double max_abs_root = 0;
  double freq_error = std::numeric_limits<double>::quiet_NaN();     ///< |freq_ratio - 1|
  double damping_error = std::numeric_limits<double>::quiet_NaN();  ///< per the kind
  double freq_ratio = std::numeric_limits<double>::quiet_NaN();
  double zeta_hat = std::numeric_limits<double>::quiet_NaN();
};
LoopErrors loop_errors(double zeta, double aT, Mechanism m, double tf_ratio, DampingErrorKind kind);

/// A frame-rate requirement.
struct FrameRateQuery {
  double a = 2 * 3.14159265358979323846;  ///< rad/s (only scales aT into seconds)
  double zeta = 0.2;
  double max_error = 0.01;  ///< the bound on both errors (fraction, 0.01 = 1%)
  DampingErrorKind damping = DampingErrorKind::Relative;
  double tf_ratio = 0.5;
  std::vector<Mechanism> mechanisms = all_mechanisms();
  /// The search range of aT: the log-grid scan starts at aT_min and goes up to aT_max.
  double aT_min = kMinAT;  ///< the shortest frame the theory resolves (spec/frame_bounds.hpp)
  double aT_max = 20.0;
  int points_per_decade = 48;
};

/// The answer for one mechanism.
struct FrameRateAnswer {
  Mechanism mechanism = Mechanism::None;
  /// A frame meeting the bound exists within [aT_min, ...]. false: even aT_min fails
  /// (max_aT etc. NaN).
  bool found = false;
  /// true: no crossing found below the stability limit / aT_max (the bound holds over the
  /// whole stable range scanned; max_aT is then where the scan stopped).
  bool unbounded = false;
  double max_aT = std::numeric_limits<double>::quiet_NaN();  ///< first crossing of the bound
  double max_frame_s = std::numeric_limits<double>::quiet_NaN();
  double frames_per_radian = std::numeric_limits<double>::quiet_NaN();  ///< 1 / aT
  double frames_per_cycle = std::numeric_limits<double>::quiet_NaN();   ///< 2 pi / aT
  std::string limited_by;  ///< "frequency", "damping", "stability" or "" (not found)
  double freq_error = std::numeric_limits<double>::quiet_NaN();     ///< at max_aT
  double damping_error = std::numeric_limits<double>::quiet_NaN();  ///< at max_aT
  /// aT where max|z| first reaches 1 scanning upward (bisected to ~1e-12 relative); NaN:
  /// stable over the whole scan (stability_note says so) or already unstable at aT_min.
  double stability_limit_aT = std::numeric_limits<double>::quiet_NaN();
  double stability_limit_frame_s = std::numeric_limits<double>::quiet_NaN();
  std::string stability_note;
};

/// Searches each mechanism: the exact theory on a log grid of aT from aT_min upward,
/// then bisection between the last grid point within the bound and the first outside
/// (the errors need not be monotonic: the first crossing is reported). Throws
/// InputError for a bad query (zeta outside (0, 1) for a relative bound or [0, 1) for an
/// absolute one, max_error <= 0, ...).
std::vector<FrameRateAnswer> required_frame_rate(const FrameRateQuery& q);

/// The first aT in [lo, hi] (log-grid scan, then bisection) where max|z| reaches 1, NaN
/// when none; `unstable_at_lo` is set when the loop is already unstable at lo.
double stability_limit_aT(double zeta, Mechanism m, double tf_ratio, double lo, double hi,
                          int points_per_decade, bool* unstable_at_lo = nullptr);

/// {"bound": {max_error, max_error_pct, damping_error, freq_error}, "a_rad_s", "zeta",
///  "mechanisms": [{name, found, max_aT, max_frame_s, frames_per_radian, frames_per_cycle,
///  limited_by, freq_error, damping_error, stability_limit_aT, stability_limit_frame_s,
///  stability_note}]}
nlohmann::json frame_rate_json(const FrameRateQuery& q, const std::vector<FrameRateAnswer>& answers);

}  // namespace hybridsim
