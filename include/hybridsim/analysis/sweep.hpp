#pragma once
// Sweeps of the paper's loop over zeta and aT for each updating mechanism (Figure 3.1 and
// its aT counterpart): exact theory, the paper's series where they apply, and points
// measured from emulator runs. Points run in parallel, each with its own LoopSpec and
// Emulator.
#include <atomic>
#include <cstddef>
#include <functional>
#include <iosfwd>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// Values of a swept parameter: "lo:hi:step" (linear, hi included to 1e-9 of a step),
/// "lo:hi:xF" (geometric, factor F > 1, for log axes), "v" or "v1,v2,...". Throws
/// InputError "FLAG: ..." on a bad range, a step <= 0, a factor <= 1, lo > hi, or more
/// than max_points values.
std::vector<double> parse_sweep_values(const std::string& text, const std::string& flag,
                                       std::size_t max_points = 100000);

/// The same forms with durations ("1ms:20ms:x1.5", "1ms:5ms:1ms", "2ms,5ms"), in seconds.
std::vector<double> parse_duration_values(const std::string& text, const std::string& flag,
                                          std::size_t max_points = 100000);

/// What to sweep.
struct SweepOptions {
  std::vector<double> zetas{0.2};
  std::vector<double> aTs{0.1};
  std::vector<Mechanism> mechanisms = all_mechanisms();
  double a = 2 * 3.14159265358979323846;  ///< rad/s; the errors do not depend on it
  double tf_ratio = 0.5;                  ///< T_f = tf_ratio T for the filtered mechanism
  bool measure = true;                    ///< run the emulator at every point
  SolverSpec::Integrator integrator = SolverSpec::Integrator::Exact;
  unsigned threads = 0;  ///< 0: std::thread::hardware_concurrency()
  /// Called (serialised, from worker threads) after each point with (done, total).
  std::function<void(std::size_t, std::size_t)> progress;
};

/// Validates the options (zeta >= 0, aT > 0, tf_ratio > 0, non-empty lists); throws
/// InputError naming the flag (--zeta, --aT, --tf-ratio, --mechanisms).
void validate(const SweepOptions& o);

/// One point of a sweep and one mechanism. Errors are in the paper's convention:
/// freq_err_pct = 100 (freq_ratio - 1), zeta_err = zeta_hat - zeta. NaN: not available
/// (no series for the mechanism, no oscillatory pair, not measured, ...).
struct SweepPoint {
  double zeta = 0, aT = 0;
  Mechanism mechanism = Mechanism::None;
  bool stable = false;
  double max_abs_root = 0;
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  bool marginal = false;  ///< |max|z| - 1| inside the theory's marginal band: no verdict
  /// The hybrid loop's principal root is complex (false: its pair has split into real
  /// roots, or the ideal loop has none; the frequency figures are then NaN).
  bool exact_oscillatory = false;
  /// The pair has split into two real roots (largest |z| first); exact_zeta_hat is the
  /// slower one's.
  bool exact_split = false;
  struct RealRoot {
    double z, sigma;
  };
  std::vector<RealRoot> exact_real_roots;
  double exact_freq_ratio = nan, exact_zeta_hat = nan;
  double exact_freq_err_pct = nan, exact_zeta_err = nan;
  std::string series_source;  ///< "series 3.3/3.4", "series 4.1/4.2" or ""
  double series_freq_err_pct = nan, series_zeta_err = nan;
  /// skipped (no measurement asked), ok, unstable (divergent run, not fitted), real-mode
  /// (the measured dominant mode is real: no figures), failed.
  std::string measured_status = "skipped";
  double measured_freq_err_pct = nan, measured_zeta_err = nan;
  double measured_freq_err_pct_unc = nan, measured_zeta_err_unc = nan;  ///< 1 sigma
  std::string measured_message;
  double frames_per_radian() const { return 1 / aT; }
};

/// Runs the sweep: points ordered by zeta, then aT, then mechanism (in the options' order).
std::vector<SweepPoint> run_sweep(const SweepOptions& o);

/// The points of a sweep that were computed (run_sweep_until).
struct PartialSweep {
  std::vector<SweepPoint> points;  ///< in run_sweep's order, those not computed left out
  std::size_t total = 0;           ///< the points of the whole sweep
  bool stopped = false;            ///< `stop` was set before every point was computed
};

/// run_sweep that a signal can stop (`hybridsim sweep` keeps what it computed): once
/// `stop` (may be null) is set no point is started, the ones under way finish (one point
/// is one sweep_point). An error of a point is rethrown.
PartialSweep run_sweep_until(const SweepOptions& o, const std::atomic<bool>* stop);

/// Computes one point (the unit of work of run_sweep).
SweepPoint sweep_point(double zeta, double aT, Mechanism m, const SweepOptions& o);

/// The CSV header, in column order.
const std::vector<std::string>& sweep_csv_columns();
/// One row per point and mechanism; empty cells where a value is not available.
void write_sweep_csv(std::ostream& os, const std::vector<SweepPoint>& points);

/// {"sweep": {zeta[], aT[], mechanisms[], a_rad_s, tf_ratio, measured, integrator},
///  "conventions": {...}, "points": [{zeta, aT, frames_per_radian, mechanism, stable,
///  stability: stable|marginal|unstable, max_abs_root, exact: {oscillatory, freq_ratio
///  (null when split), zeta_hat, freq_err_pct, zeta_err, real_roots: [{z, sigma}] when split},
///  series: null | {source, freq_err_pct, zeta_err}, measured: null | {status,
///  freq_err_pct, zeta_err, uncertainty: {freq_err_pct, zeta_err}, message}}]}
nlohmann::json sweep_json(const SweepOptions& o, const std::vector<SweepPoint>& points);

}  // namespace hybridsim
