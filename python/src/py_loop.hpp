#pragma once
// hybridsim.Loop in C++: a loop description (LoopSpec) with the settings its file gave,
// and the keyword arguments of the Python functions read into the library's own types
// (LoopSettings, durations with units), so that Python passes no flag text.
#include <string>

#include <pybind11/pybind11.h>

#include "hybridsim/spec/loop_settings.hpp"
#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim::python {

/// A loop as Python holds it: what it is (spec, before any run setting), its own settings
/// (a loop file's sections), and where it came from (for messages).
struct PyLoop {
  LoopSpec spec;
  LoopSettings settings;
  std::string origin;
  /// The files it was read from (a loop file, a table file), which no output may overwrite.
  std::string loop_file, table_file;
  bool builtin = false;
};

/// The run settings among `kw` (frame, aT, duration, dac_delay, update, derivative, tf,
/// horizon, sample_hold, conversion_time, adc_bits, adc_range, noise, seed, dac_bits,
/// dac_range, integrator, solver, rtol, atol; None = not given). Durations are float
/// seconds or strings with a unit ("1.6ms"). Throws InputError naming the keyword.
LoopSettings settings_from(const pybind11::dict& kw);

/// `loop`'s spec with its own settings overridden by `kw`'s, applied and validated.
LoopSpec spec_with(const PyLoop& loop, const pybind11::dict& kw, SettingsUse use);

/// A duration keyword: float seconds, or a string with a unit. Throws InputError naming `key`.
double duration_of(const pybind11::handle& v, const std::string& key);
/// A plain number keyword (a Python or numpy scalar). Throws InputError naming `key`.
double number_of(const pybind11::handle& v, const std::string& key);

}  // namespace hybridsim::python
