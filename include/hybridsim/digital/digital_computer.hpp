#pragma once
// The digital computer of the hybrid loop, once per frame: ADC conversion of the latched
// channels, optional digital rate updating, function generation by table lookup, DAC
// quantization. It knows nothing of time: the emulator calls it at the schedule's events.
#include <cstdint>
#include <string>
#include <vector>

#include "hybridsim/digital/converters.hpp"
#include "hybridsim/spec/loop_spec.hpp"
#include "hybridsim/spec/table.hpp"

namespace hybridsim {

/// Per-frame digital processing and its counters.
class DigitalComputer {
 public:
  explicit DigitalComputer(const LoopSpec& spec);
  DigitalComputer(const DigitalComputer&) = delete;
  DigitalComputer& operator=(const DigitalComputer&) = delete;

  /// Latches and converts channel k: `raw` is the channel's variable, `feed` what the ADC
  /// is fed (raw, or raw + h v' with analog/filtered updating).
  void sample(std::size_t k, double raw, double feed) {
    raw_[k] = raw;
    word_[k] = adc_plain_ ? feed : adc_.convert(feed);  // plain: no noise, no quantization
  }
  /// sample() in a frame that will not be computed (a slipped real-time frame): the new
  /// word is converted, and updated() keeps showing the last computed frame's inputs.
  void sample_uncomputed(std::size_t k, double raw, double feed);
  /// sample() of channels[i] with raw[i], feed[i], for i < count (one instant's latch).
  void sample(const std::size_t* channels, std::size_t count, const double* raw, const double* feed) {
    for (std::size_t i = 0; i < count; ++i) sample(channels[i], raw[i], feed[i]);
  }
  /// A word converted elsewhere (the plant's ADC, across a hardware-in-the-loop link):
  /// channel k's variable and its word, as sample() would have left them.
  void latch_word(std::size_t k, double raw, double word) {
    raw_[k] = raw;
    word_[k] = word;
  }
  /// Frame n computed elsewhere (a digital computer in another process): what the frame
  /// records show and outputs(n) returns, as compute(n) would have left them. `updated`
  /// (channels()) may be null: the words are shown as the table inputs; `function`
  /// (functions()) may be null: the DAC words are shown as the function values.
  void show_remote_result(std::int64_t n, const double* updated, const double* function, const double* dac);
  /// Forms frame n's function outputs from its samples. Throws RunError naming the frame,
  /// function and input when a table input is NaN (a divergent loop), so that a NaN
  /// never reaches a DAC.
  void compute(std::int64_t n) { compute_(*this, n); }
  /// The DAC words computed in frame n (all zero for n < 0: the DAC holds 0 at start).
  const double* outputs(std::int64_t n) const { return n < 0 ? initial_.data() : out_[n & 1].data(); }

  std::size_t channels() const { return nch_; }
  std::size_t functions() const { return cursors_.size(); }
  double raw(std::size_t k) const { return raw_[k]; }            ///< the channel's variable
  double adc(std::size_t k) const { return word_[k]; }           ///< the converted word
  double updated(std::size_t k) const { return shown_in_[k]; }   ///< the table's input
  double function_value(std::size_t j) const { return fn_[j]; }  ///< before DAC quantization

  std::uint64_t adc_saturations() const { return adc_.quantizer().saturations(); }
  std::uint64_t dac_saturations() const;
  const TableCursor& cursor(std::size_t j) const { return cursors_[j]; }
  std::uint64_t table_out_of_range() const;

 private:
  /// A function's inputs as channel indices, flattened from the spec for the frame loop.
  struct Inputs {
    std::size_t count = 0;
    std::size_t channel[FunctionTable::kMaxInputs] = {};
  };
  [[noreturn]] void diverged(std::int64_t n, std::size_t j, const double* in, double value) const;
  /// compute() is one of these, chosen at construction: the general one, or one with the
  /// usual single table's dimension and extrapolation fixed at compile time (no dispatch
  /// in the frame loop). Both run compute_with(), so they do the same arithmetic.
  /// (A plain function pointer: a call through it is cheaper than through a member one.)
  using ComputeFn = void (*)(DigitalComputer&, std::int64_t);
  static ComputeFn single_table_compute(std::size_t inputs, bool clamp);
  static void compute_any(DigitalComputer& d, std::int64_t n);
  template <std::size_t D, bool Clamp>
  static void compute_single(DigitalComputer& d, std::int64_t n);
  template <std::size_t D, class Lookup>
  void compute_with(std::int64_t n, std::size_t functions, Lookup lookup);

  const LoopSpec& spec_;
  Adc adc_;
  std::vector<Quantizer> dac_q_;
  std::vector<TableCursor> cursors_;
  std::vector<Inputs> inputs_;
  std::size_t nch_;  // channels
  std::vector<double> raw_, word_, upd_, prev_word_, fn_;
  std::vector<double> out_[2];
  std::vector<double> zeros_;
  std::vector<double> remote_in_;  // show_remote_result's table inputs
  std::vector<double> initial_;    // before the first result: DacSpec::initial, or 0
  // What the tables read: upd_ with digital updating, else the words themselves (no copy
  // on the frame's feedback path). shown_in_ is what updated() shows: table_in_, or a copy
  // kept by sample_uncomputed().
  const double* table_in_ = nullptr;
  const double* shown_in_ = nullptr;
  ComputeFn compute_ = nullptr;
  bool digital_update_;
  bool adc_plain_;           // the ADC neither adds noise nor quantizes
  double digital_gain_ = 0;  // h / T of the backward difference
};

}  // namespace hybridsim
