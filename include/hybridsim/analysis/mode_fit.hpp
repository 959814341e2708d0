#pragma once
// Measurement of a loop's dominant oscillatory mode from its sampled response alone
// (never from the theory): the emulator's frame samples in, sigma and omega out.
#include <complex>
#include <cstddef>
#include <string>
#include <vector>

namespace hybridsim {

/// Options for fit_dominant_mode.
struct ModeFitOptions {
  /// Samples to skip at the start so that fast extraneous modes have decayed. < 0: choose
  /// automatically.
  long skip = -1;
  /// Use every k-th sample (k >= 1); 0: choose automatically so that one period of the
  /// dominant mode spans a few tens of used samples when the frame is tiny against it.
  std::size_t stride = 0;
  /// Model order of the linear-prediction / matrix-pencil fit (number of modes fitted);
  /// 0: automatic.
  std::size_t order = 0;
  /// Absolute magnitude above which the response counts as divergent (not fitted).
  double divergence_limit = 1e6;
  /// > 0: among the significant oscillatory modes pick the one whose omega (rad/s) is
  /// nearest this value instead of the one of largest energy (e.g. near the stability
  /// limit, where an extraneous pair may carry more energy than the principal pair).
  double omega_hint = 0;
  /// != 0: the ideal continuous root s (rad/s, Im s >= 0) of the loop the user
  /// described (from a and zeta, never from the theory). The principal mode is then the
  /// significant fitted mode whose frame root z = e^{s T} lies nearest e^{s_ideal T}
  /// in the z plane: the definition of the principal root, applied to measured roots.
  /// It holds up to the stability limit, where the principal pair's frequency moves
  /// further from the ideal one than an extraneous pair's (omega_hint then fails).
  /// Takes precedence over omega_hint.
  std::complex<double> s_ideal = 0;
  /// With s_ideal: the loop's other continuous roots (Im s >= 0), from its description.
  /// The fitted mode is then reported as s_ideal's only when its frame root lies nearer
  /// e^{s_ideal T} than every e^{s_j T}; else the record's start is refitted frame by frame
  /// (a fast mode is gone before the stride the slow modes set), and when that does not
  /// show the mode either, the fit is not ok and says why (gone within a few frames, or
  /// not seen on this channel) instead of reporting another mode as this one.
  std::vector<std::complex<double>> other_modes;
};

/// A fitted real mode: its frame root z and decay rate.
struct RealRoot {
  double z = 0;      ///< per frame (sample interval), 0 < z
  double sigma = 0;  ///< ln(z) / dt, 1/s
};

/// Result of fitting the dominant mode.
struct ModeFit {
  bool ok = false;          ///< a pair was identified
  bool divergent = false;   ///< response grew without bound: reported unstable, not fitted
  bool oscillatory = true;  ///< false: the dominant mode is real (overdamped), omega = 0
  long diverged_at = -1;    ///< first sample index exceeding divergence_limit (if divergent)
  double sigma = 0;         ///< decay rate, 1/s (negative when decaying)
  double omega = 0;         ///< damped angular frequency, rad/s (>= 0)
  /// Fit resolution, 1/s: the spread of refits of this record (bootstrap with its
  /// residual's noise level, disjoint sample groups, model order + 2). Not a calibrated
  /// 1-sigma across noise realisations of a loop that feeds its noise back.
  double sigma_uncertainty = 0;
  double omega_uncertainty = 0;  ///< same for omega, rad/s
  double residual_rms = 0;       ///< RMS of the fit residual relative to the signal RMS
  std::size_t samples_used = 0;
  std::size_t stride = 1;
  std::size_t order = 0;  ///< model order used (number of fitted modes)
  long skip = 0;          ///< samples skipped at the start
  /// Real modes of the fit near the selection (a split principal pair: both roots,
  /// slower first) when the dominant mode is real; sigma is then the slower one's.
  std::vector<RealRoot> real_roots;
  /// Another significant mode almost as near the ideal root as the selected one
  /// (distance within kAmbiguity of it): the choice between them is not clear-cut.
  bool ambiguous = false;
  double alt_sigma = 0;  ///< that other mode's decay rate, 1/s (if ambiguous)
  double alt_omega = 0;  ///< and its damped frequency, rad/s (0: real)
  std::string message;   ///< why not ok, in words
};

/// Two candidate modes count as near-equal when the farther one's z-plane distance to
/// the ideal root is within this factor of the nearer one's.
inline constexpr double kAmbiguity = 1.25;

/// The wider factor for a lone real mode nearest the ideal root of an oscillating loop
/// with a complex mode beside it: whether the real one is a split pair's slower member or
/// an extraneous root is decided by the roots' paths in T, which one record does not
/// show (no updating, zeta 0.7-0.8 near the stability limit: the complex mode is the
/// principal at distance ratios up to ~2.7).
inline constexpr double kLoneRealAmbiguity = 4.0;

/// Fits the dominant (slowest decaying, oscillatory if any) mode of `y`, uniformly
/// sampled every `dt` seconds. Works from aT = 0.001 to the stability limit with
/// extraneous (fast) modes present, to ~1e-9 relative on noise-free linear responses;
/// the fit resolution grows with quantization or noise in y.
ModeFit fit_dominant_mode(const std::vector<double>& y, double dt, const ModeFitOptions& opt = {});

}  // namespace hybridsim
