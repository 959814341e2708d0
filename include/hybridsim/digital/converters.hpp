#pragma once
// Converter models: the uniform quantizer both the ADC and the DACs use, and the ADC's
// channel chain (noise, then conversion).
#include <cstdint>
#include <random>

namespace hybridsim {

/// A bipolar uniform quantizer of `bits` bits over [-range, range): the code is
/// round(v / lsb), lsb = 2 range / 2^bits, clamped to the code range, which counts as a
/// saturation. bits = 0 is a pass-through.
class Quantizer {
 public:
  Quantizer(int bits, double range);
  double operator()(double v) { return bits_ > 0 ? quantize(v) : v; }
  double lsb() const { return lsb_; }
  bool enabled() const { return bits_ > 0; }
  std::uint64_t saturations() const { return saturations_; }

 private:
  double quantize(double v);
  int bits_;
  double lsb_ = 0, min_code_ = 0, max_code_ = 0;
  std::uint64_t saturations_ = 0;
};

/// The multiplexed ADC: optional Gaussian noise on its input, then quantization.
class Adc {
 public:
  Adc(int bits, double range, double noise_rms, std::uint64_t seed);
  double convert(double v) { return noise_rms_ > 0 ? convert_noisy(v) : q_(v); }
  const Quantizer& quantizer() const { return q_; }
  /// False: convert() returns its input unchanged.
  bool alters() const { return noise_rms_ > 0 || q_.enabled(); }

 private:
  double convert_noisy(double v);
  Quantizer q_;
  double noise_rms_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace hybridsim
