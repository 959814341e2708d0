#include "hybridsim/digital/digital_computer.hpp"

#include <cmath>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/table_lookup.hpp"

namespace hybridsim {

DigitalComputer::DigitalComputer(const LoopSpec& spec)
    : spec_(spec),
      adc_(spec.adc.bits, spec.adc.range, spec.adc.noise_rms, spec.adc.seed),
      digital_update_(spec.update.enabled && spec.update.derivative == Derivative::Digital),
      adc_plain_(!adc_.alters()) {
  const std::size_t nch = spec.channels.size(), m = spec.functions.size();
  nch_ = nch;
  raw_.assign(nch, 0.0);
  word_.assign(nch, 0.0);
  upd_.assign(nch, 0.0);
  prev_word_.assign(nch, 0.0);
  fn_.assign(m, 0.0);
  out_[0].assign(m, 0.0);
  out_[1].assign(m, 0.0);
  initial_ = spec.dac.initial.empty() ? std::vector<double>(m, 0.0) : spec.dac.initial;
  cursors_.reserve(m);
  for (const auto& f : spec.functions) {
    cursors_.emplace_back(f.table);
    Inputs in;
    in.count = f.inputs.size();
    for (std::size_t i = 0; i < in.count; ++i) in.channel[i] = f.inputs[i];
    inputs_.push_back(in);
    dac_q_.emplace_back(spec.dac.bits, spec.dac.range);
  }
  if (digital_update_) digital_gain_ = spec.horizon() / spec.frame();
  table_in_ = shown_in_ = digital_update_ ? upd_.data() : word_.data();
  compute_ = m == 1 ? single_table_compute(spec.functions[0].inputs.size(),
                                           spec.functions[0].table.extrapolation() == Extrapolation::Clamp)
                    : &compute_any;
}

template <std::size_t D, class Lookup>
[[gnu::always_inline]] inline void DigitalComputer::compute_with(std::int64_t n, std::size_t m,
                                                                 Lookup lookup) {
  const std::size_t nch = nch_;
  if (digital_update_) {
    // Backward difference of successive converted samples; frame 0 has no previous
    // sample and uses a zero derivative.
    for (std::size_t k = 0; k < nch; ++k) {
      const double d = n == 0 ? 0.0 : word_[k] - prev_word_[k];
      upd_[k] = word_[k] + digital_gain_ * d;
      prev_word_[k] = word_[k];
    }
  }
  const double* src = table_in_;
  shown_in_ = src;
  double* out = out_[n & 1].data();
  for (std::size_t j = 0; j < m; ++j) {
    const Inputs& f = inputs_[j];
    const std::size_t count = D ? D : f.count;
    double in[FunctionTable::kMaxInputs];
    for (std::size_t i = 0; i < count; ++i) in[i] = src[f.channel[i]];
    // A NaN input gives a NaN value, so one finiteness test guards both.
    const double v = lookup(j, in);
    if (!std::isfinite(v)) [[unlikely]]
      diverged(n, j, in, v);
    fn_[j] = v;
    out[j] = dac_q_[j](v);
  }
}

void DigitalComputer::compute_any(DigitalComputer& d, std::int64_t n) {
  d.compute_with<0>(n, d.cursors_.size(),
                    [&d](std::size_t j, const double* in) { return d.cursors_[j].evaluate(in); });
}

template <std::size_t D, bool Clamp>
void DigitalComputer::compute_single(DigitalComputer& d, std::int64_t n) {
  d.compute_with<D>(n, 1,
                    [&d](std::size_t, const double* in) { return d.cursors_[0].evaluate_n<D, Clamp>(in); });
}

DigitalComputer::ComputeFn DigitalComputer::single_table_compute(std::size_t inputs, bool clamp) {
  return detail::with_table_shape(
      inputs, clamp, []<std::size_t D, bool Clamp>() -> ComputeFn { return &compute_single<D, Clamp>; },
      []() -> ComputeFn { return &compute_any; });
}

void DigitalComputer::sample_uncomputed(std::size_t k, double raw, double feed) {
  if (shown_in_ == word_.data()) {
    upd_ = word_;
    shown_in_ = upd_.data();
  }
  sample(k, raw, feed);
}

void DigitalComputer::show_remote_result(std::int64_t n, const double* updated, const double* function,
                                         const double* dac) {
  remote_in_.assign(updated ? updated : word_.data(), (updated ? updated : word_.data()) + nch_);
  shown_in_ = remote_in_.data();
  const std::size_t m = fn_.size();
  for (std::size_t j = 0; j < m; ++j) {
    fn_[j] = function ? function[j] : dac[j];
    out_[n & 1][j] = dac[j];
  }
}

void DigitalComputer::diverged(std::int64_t n, std::size_t j, const double* in, double value) const {
  const auto& f = spec_.functions[j];
  for (std::size_t i = 0; i < f.inputs.size(); ++i)
    if (std::isnan(in[i]))
      throw RunError("frame " + std::to_string(n) + ": input '" + spec_.channels[f.inputs[i]].name +
                     "' of function '" + f.table.name() + "' is NaN (the loop diverged)");
  throw RunError("frame " + std::to_string(n) + ": function '" + f.table.name() + "' gave " +
                 (std::isnan(value) ? "NaN" : "an infinite value") + " (the loop diverged)");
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
