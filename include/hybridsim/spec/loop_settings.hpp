#pragma once
// How a loop is run, apart from what it is: frame timing, rate updating, converters and the
// analog integrator, each setting either given (with where it was given, for messages) or
// left to the loop. A loop file's "timing", "update", "adc", "dac" and "solver" sections,
// the command line's flags and the Python keyword arguments all become LoopSettings, and
// one function applies them, so that a file's "frame": "40ms" runs at 40 ms whichever of
// them loads it, and a flag overrides a file's value through the same type.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

struct LoopFileSetting;

/// One setting: unset, or a value with its origin ("--frame", "loop.json: timing.frame").
template <class T>
struct Setting {
  std::optional<T> value;
  std::string origin;

  explicit operator bool() const { return value.has_value(); }
  const T& operator*() const { return *value; }
  void set(T v, std::string from) { value = std::move(v), origin = std::move(from); }
};

/// The run settings of a loop (docs/loop-file.md's sections, the loop flags of the CLI).
/// Each names the flag it stands for (kFlags) so that a check names it and its origin.
struct LoopSettings {
  Setting<double> frame_s;  ///< T
  Setting<double> aT;       ///< T = aT / a (a loop with one natural frequency a); excludes frame_s
  Setting<double> duration_s;
  Setting<double> dac_delay_s;
  Setting<bool> update;
  Setting<Derivative> derivative;
  Setting<double> tf_s;
  Setting<double> horizon_s;
  Setting<bool> sample_hold;
  Setting<double> conversion_time_s;
  Setting<int> adc_bits;
  Setting<double> adc_range;
  Setting<double> noise;
  Setting<std::uint64_t> seed;
  Setting<int> dac_bits;
  Setting<double> dac_range;
  Setting<SolverSpec::Integrator> integrator;
  Setting<SolverSpec::Method> solver;
  Setting<double> rtol;
  Setting<double> atol;

  /// These settings with every one that `over` gives replaced by it (a flag over a file).
  LoopSettings overridden_by(const LoopSettings& over) const;
  /// True when none is given.
  bool empty() const;
};

/// How apply_settings treats the duration.
enum class SettingsUse {
  Run,      ///< the loop is run: the duration and the frame are checked as a run needs them
  Analyze,  ///< only analysed (theory): the duration is clamped into [T, T kMaxFrames / 2], so
            ///< neither a frame longer than it nor a nominal run past the frame bound stops it
};

/// Sets `spec`'s timing, updating, converters and solver from `s` (what `s` leaves unset
/// keeps spec's value) and validates the result. Throws InputError "ORIGIN: problem",
/// naming where the offending value came from: an updating setting without updating on,
/// T_f without the filtered derivative, aT on a loop without one natural frequency, and
/// every check of validate().
void apply_settings(LoopSpec& spec, const LoopSettings& s, SettingsUse use = SettingsUse::Run);

/// A loop file's flag settings (loop_file_settings()) as typed settings, each value checked
/// and named by its key ("PATH: timing.frame (--frame)").
LoopSettings settings_of(const std::vector<LoopFileSetting>& file);

/// The loop a loop file describes with its own settings applied (what a program that loads
/// the file runs). `settings`, when given, receives those settings, to be overridden and
/// applied again (apply_settings(spec, settings->overridden_by(mine))). Throws InputError.
LoopSpec read_loop_file(const std::string& path, LoopSettings* settings = nullptr,
                        SettingsUse use = SettingsUse::Run);

}  // namespace hybridsim
