#pragma once
// The loop's damping and frequency measured from the emulator's own output (never from
// the theory): the sampled response in, the dominant mode in both conventions out.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/analysis/mode_fit.hpp"
#include "hybridsim/theory/theory.hpp"

namespace hybridsim {

/// The measured dominant mode of a run.
struct Measurement {
  bool ok = false;          ///< a mode was identified
  bool divergent = false;   ///< the response grew without bound: unstable, not fitted
  bool oscillatory = true;  ///< false: the dominant mode is real
  std::int64_t diverged_frame = -1;  ///< first frame whose channel feed left the ADC range
  double sigma = 0, omega = 0;       ///< 1/s, rad/s
  RootFigures figures;               ///< against the ideal a and zeta
  double freq_ratio_uncertainty = 0; ///< 1-sigma, relative
  double zeta_hat_uncertainty = 0;   ///< 1-sigma, absolute
  std::size_t samples_used = 0;
  std::string message;
};

/// Records the measured signal of every frame: channel 0's variable at its sample
/// instant (x for the built-in loop), and the first frame any channel's ADC feed left
/// the ADC range.
class ResponseRecorder final : public FrameSink {
 public:
  explicit ResponseRecorder(const LoopSpec& spec);
  void on_frame(const FrameRecord& r) override;
  const std::vector<double>& samples() const { return y_; }
  std::int64_t left_adc_range_at() const { return left_range_; }

 private:
  double range_;
  std::vector<double> y_;
  std::int64_t left_range_ = -1;
};

/// Measures the dominant mode of `y` (sampled every T) and expresses it against the
/// ideal a and zeta (TheoryResult::a, ::zeta).
Measurement measure(const std::vector<double>& y, double T, double a, double zeta, const ModeFitOptions& opt = {});

/// measured.{ok, divergent, oscillatory, diverged_frame, sigma, omega, freq_ratio,
/// zeta_hat, a_hat_ratio, zeta_std, uncertainty: {freq_ratio, zeta_hat}, samples_used, message}
nlohmann::json measured_json(const Measurement& m);

/// theory.exact.{freq_ratio, zeta_hat, a_hat_ratio, zeta_std, max_abs_root, stable,
/// roots[{re, im, abs, sigma, omega, kind}], message}
nlohmann::json theory_exact_json(const TheoryResult& t);

}  // namespace hybridsim
