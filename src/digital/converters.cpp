#include "hybridsim/digital/converters.hpp"

#include <cmath>

namespace hybridsim {

Quantizer::Quantizer(int bits, double range) : bits_(bits) {
  if (bits_ > 0) {
    const double codes = std::ldexp(1.0, bits_);
    lsb_ = 2.0 * range / codes;
    min_code_ = -codes / 2;
    max_code_ = codes / 2 - 1;
  }
}

double Quantizer::quantize(double v) {
  if (std::isnan(v)) return v;  // NaN is the digital computer's to report
  double code = std::nearbyint(v / lsb_);
  if (code < min_code_) {
    code = min_code_;
    ++saturations_;
  } else if (code > max_code_) {
    code = max_code_;
    ++saturations_;
  }
  return code * lsb_;
}

Adc::Adc(int bits, double range, double noise_rms, std::uint64_t seed)
    : q_(bits, range), noise_rms_(noise_rms), rng_(seed) {}

double Adc::convert_noisy(double v) { return q_(v + noise_rms_ * normal_(rng_)); }

}  // namespace hybridsim
