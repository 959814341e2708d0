#pragma once
// The loop's damping and frequency measured from the emulator's own output (never from
// the theory): the sampled response in, the dominant mode in both conventions out.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/analysis/mode_fit.hpp"
#include "hybridsim/theory/theory.hpp"

namespace hybridsim {

/// The measured dominant mode of a run.
struct Measurement {
  bool ok = false;                    ///< a mode was identified
  bool divergent = false;             ///< the response grew without bound: unstable, not fitted
  bool oscillatory = true;            ///< false: the dominant mode is real
  std::int64_t diverged_frame = -1;   ///< first frame whose channel feed left the ADC range
  double sigma = 0, omega = 0;        ///< 1/s, rad/s
  RootFigures figures;                ///< against the ideal a and zeta
  double freq_ratio_uncertainty = 0;  ///< fit resolution (ModeFit::sigma_uncertainty), relative
  double zeta_hat_uncertainty = 0;    ///< fit resolution, absolute
  std::size_t samples_used = 0;
  std::size_t stride = 1;  ///< frames per recorded sample (ResponseRecorder::stride)
  /// Real dominant mode (oscillatory false): the fitted real roots, the split principal
  /// pair's two when there is one, slower first; zeta_hat is the slower one's.
  std::vector<RealRoot> real_roots;
  /// Another mode was nearly as good a candidate for the principal one (ModeFit).
  bool ambiguous = false;
  double alt_sigma = 0, alt_omega = 0;  ///< that mode, 1/s, rad/s (alt_omega 0: real)
  double a_ideal = 0, omega_ideal = 0;  ///< the ideal a and damped frequency the figures use
  /// Non-empty when ADC/DAC quantization or ADC noise is on: the loop is then not the
  /// linear one the theory describes, and by about how much (relative per sample).
  std::string nonlinear_note;
  double nonlinear_rel = 0;  ///< that per-sample departure, relative to the initial amplitude
  std::string message;
};

/// Records the measured signal of every frame: one channel's variable at its sample
/// instant (channel 0 by default: x for the built-in loop), and the first frame any
/// channel's ADC feed left the ADC range.
///
/// Memory is bounded: at most kCapacity samples, reserved up front. When the buffer is
/// full it keeps every other sample and records every other frame from then on, so the
/// record always spans the whole run at a sample interval of stride() frames. The
/// thinning is spread over the following frames (kCompactPerFrame moves each, new
/// samples parked in a small reserved side buffer meanwhile): a real-time frame never
/// pays for moving the whole record at once.
///
/// Divergence: a channel feed that is not finite or whose magnitude exceeds its
/// divergence_bound() (kDivergenceFactor times the widest breakpoint of the table axes
/// that read it, and of the ADC range when the ADC quantizes) ends the run: on_frame
/// throws RunError("diverged at frame N: ..."), after the sinks added before it saw
/// frame N. Far past its table a function is extrapolated garbage.
class ResponseRecorder final : public FrameSink {
 public:
  static constexpr std::size_t kCapacity = std::size_t{1} << 21;
  static constexpr double kDivergenceFactor = 1e3;
  static constexpr std::size_t kCompactPerFrame = 64;

  /// `channel`: the index in spec.channels of the measured one; throws InputError
  /// ("--measure-channel: ...") when out of range.
  explicit ResponseRecorder(const LoopSpec& spec, std::size_t channel = 0);
  void on_frame(const FrameRecord& r) override;
  /// The measured channel's value at the loop's operating point (a trimmed nonlinear
  /// loop rests there, not at 0): samples are recorded as deviations from it, as the
  /// linearised theory describes them. Set before the run.
  void set_offset(double v) { offset_ = v; }
  double offset() const { return offset_; }
  /// The measured channel's samples, one every stride() frames from frame 0 (call after the run:
  /// it completes a thinning still under way).
  const std::vector<double>& samples() const;
  std::size_t stride() const { return stride_; }
  std::size_t channel() const { return channel_; }
  std::int64_t left_adc_range_at() const { return left_range_; }
  /// The frame that crossed divergence_bound() (the run stopped there), or -1.
  std::int64_t diverged_at() const { return diverged_; }
  /// Channel `k`'s bound (infinity: only a non-finite value counts).
  double divergence_bound(std::size_t k) const { return bounds_.at(k); }
  /// RMS of the ADC noise plus quantization error per sample (q / sqrt(12) per
  /// converter), relative to the initial amplitude; 0 for a linear loop.
  double nonlinear_rel() const { return nonlinear_rel_; }
  const std::string& nonlinear_note() const { return nonlinear_note_; }

 private:
  double range_;
  double offset_ = 0;
  std::size_t channel_ = 0;
  std::vector<double> bounds_;
  double nonlinear_rel_ = 0;
  std::string nonlinear_note_;
  void compact_step() const;

  // Mutable: samples() completes a pending thinning (the record's value is unchanged).
  mutable std::vector<double> y_;
  mutable std::vector<double> side_;    // samples that arrive while y_ is thinned
  mutable std::size_t compact_at_ = 0;  // next slot of y_ to fill; 0: no thinning under way
  std::size_t stride_ = 1;
  std::int64_t seen_ = 0;
  std::int64_t left_range_ = -1;
  std::int64_t diverged_ = -1;
};

/// Measures the dominant mode of `y` (sampled every T) and expresses it against the
/// ideal a and zeta (TheoryResult::a, ::zeta).
Measurement measure(const std::vector<double>& y, double T, double a, double zeta,
                    const ModeFitOptions& opt = {});

/// measure() on a recorder's samples (at its stride, frame time T); a run the recorder
/// stopped for divergence is reported divergent whatever the fit of the frames before.
Measurement measure(const ResponseRecorder& rec, double T, double a, double zeta,
                    const ModeFitOptions& opt = {});

/// measured.{ok, divergent, oscillatory, diverged_frame, sigma, omega, freq_ratio (null
/// unless oscillatory), zeta_hat, a_hat_ratio, zeta_std, real_roots [{z, sigma}] (null
/// unless real), ambiguous, alternative {sigma, omega, freq_ratio, zeta_hat} (null unless
/// ambiguous), fit_resolution: {freq_ratio, zeta_hat}, samples_used, stride, linear_theory
/// (null, or {departure, note} with quantization/noise), message}
nlohmann::json measured_json(const Measurement& m);

/// theory.exact.{freq_ratio, zeta_hat, a_hat_ratio, zeta_std, max_abs_root, stable,
/// roots[{re, im, abs, sigma, omega, kind}], message}
nlohmann::json theory_exact_json(const TheoryResult& t);

}  // namespace hybridsim
