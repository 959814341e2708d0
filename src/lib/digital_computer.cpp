#include "hybridsim/digital_computer.hpp"

#include <cmath>

#include "hybridsim/errors.hpp"

namespace hybridsim {

DigitalComputer::DigitalComputer(const LoopSpec& spec)
    : spec_(spec),
      adc_(spec.adc.bits, spec.adc.range, spec.adc.noise_rms, spec.adc.seed),
      digital_update_(spec.update.enabled && spec.update.derivative == Derivative::Digital) {
  const std::size_t nch = spec.channels.size(), m = spec.functions.size();
  raw_.assign(nch, 0.0);
  word_.assign(nch, 0.0);
  upd_.assign(nch, 0.0);
  prev_word_.assign(nch, 0.0);
  fn_.assign(m, 0.0);
  in_.assign(FunctionTable::kMaxInputs, 0.0);
  out_[0].assign(m, 0.0);
  out_[1].assign(m, 0.0);
  zeros_.assign(m, 0.0);
  cursors_.reserve(m);
  for (const auto& f : spec.functions) {
    cursors_.emplace_back(f.table);
    dac_q_.emplace_back(spec.dac.bits, spec.dac.range);
  }
  if (digital_update_) digital_gain_ = spec.horizon() / spec.frame();
}

void DigitalComputer::sample(std::size_t k, double raw, double feed) {
  raw_[k] = raw;
  word_[k] = adc_.convert(feed);
}

void DigitalComputer::compute(std::int64_t n) {
  const std::size_t nch = raw_.size();
  if (digital_update_) {
    // Backward difference of successive converted samples; frame 0 has no previous
    // sample and uses a zero derivative.
    for (std::size_t k = 0; k < nch; ++k) {
      const double d = n == 0 ? 0.0 : word_[k] - prev_word_[k];
      upd_[k] = word_[k] + digital_gain_ * d;
      prev_word_[k] = word_[k];
    }
  } else {
    for (std::size_t k = 0; k < nch; ++k) upd_[k] = word_[k];
  }
  double* out = out_[n & 1].data();
  for (std::size_t j = 0; j < cursors_.size(); ++j) {
    const auto& f = spec_.functions[j];
    for (std::size_t i = 0; i < f.inputs.size(); ++i) {
      const double v = upd_[f.inputs[i]];
      if (std::isnan(v))
        throw RunError("frame " + std::to_string(n) + ": input '" + spec_.channels[f.inputs[i]].name +
                       "' of function '" + f.table.name() + "' is NaN (the loop diverged)");
      in_[i] = v;
    }
    fn_[j] = cursors_[j].evaluate(in_.data());
    if (!std::isfinite(fn_[j]))
      throw RunError("frame " + std::to_string(n) + ": function '" + f.table.name() + "' gave " +
                     (std::isnan(fn_[j]) ? "NaN" : "an infinite value") + " (the loop diverged)");
    out[j] = dac_q_[j](fn_[j]);
  }
}

const double* DigitalComputer::outputs(std::int64_t n) const {
  return n < 0 ? zeros_.data() : out_[n & 1].data();
}

std::uint64_t DigitalComputer::dac_saturations() const {
  std::uint64_t s = 0;
  for (const auto& q : dac_q_) s += q.saturations();
  return s;
}

std::uint64_t DigitalComputer::table_out_of_range() const {
  std::uint64_t s = 0;
  for (const auto& c : cursors_) s += c.out_of_range_total();
  return s;
}

}  // namespace hybridsim
