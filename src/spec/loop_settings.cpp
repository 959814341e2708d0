#include "hybridsim/spec/loop_settings.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "hybridsim/spec/choice_names.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/frame_bounds.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/spec/units.hpp"

namespace hybridsim {

namespace {

// Every setting of `a` beside the same one of `b`, with the flag it stands for (the name
// validate() gives in its messages): one list for overriding, emptiness and the origin of a
// failed check.
template <class F>
void for_each_setting(LoopSettings& a, const LoopSettings& b, F&& f) {
  f(a.frame_s, b.frame_s, "--frame");
  f(a.aT, b.aT, "--aT");
  f(a.duration_s, b.duration_s, "--duration");
  f(a.dac_delay_s, b.dac_delay_s, "--dac-delay");
  f(a.update, b.update, "--update");
  f(a.derivative, b.derivative, "--derivative");
  f(a.tf_s, b.tf_s, "--tf");
  f(a.horizon_s, b.horizon_s, "--horizon");
  f(a.sample_hold, b.sample_hold, "--no-sample-hold");
  f(a.conversion_time_s, b.conversion_time_s, "--conversion-time");
  f(a.adc_bits, b.adc_bits, "--adc-bits");
  f(a.adc_range, b.adc_range, "--adc-range");
  f(a.noise, b.noise, "--noise");
  f(a.seed, b.seed, "--seed");
  f(a.dac_bits, b.dac_bits, "--dac-bits");
  f(a.dac_range, b.dac_range, "--dac-range");
  f(a.integrator, b.integrator, "--integrator");
  f(a.solver, b.solver, "--solver");
  f(a.rtol, b.rtol, "--rtol");
  f(a.atol, b.atol, "--atol");
}

/// Where the value of `flag` came from: "ORIGIN (FLAG)" when not the flag itself.
std::string named(const std::string& origin, const std::string& flag) {
  return origin.empty() || origin == flag ? flag : origin + " (" + flag + ")";
}

template <class Enum>
Enum choice_of(const std::string& v, const NamedValues<Enum>& choices, const std::string& where) {
  for (const auto& [name, e] : choices)
    if (v == name) return e;
  throw InputError(where + ": '" + v + "': not a known choice");  // loop_file_settings checked it
}

int bits_of(const std::string& v, const std::string& where) {
  const unsigned long long n = std::stoull(v);
  if (n > 64) throw InputError(where + ": must be 0-64 bits, got " + v);
  return static_cast<int>(n);
}

void apply_checked(LoopSpec& spec, const LoopSettings& s, SettingsUse use) {
  // Updating as it will be once these settings are applied (a spec may carry a file's already).
  const bool updating = s.update ? *s.update : spec.update.enabled;
  if (!updating) {
    // An updating setting without updating is a mistake, not a no-op.
    const auto refuse = [](const std::string& origin, const char* flag) {
      // A loop file's key is "PATH: section.key": point at the file's way of turning it on too.
      const bool from_file = origin.find(": ") != std::string::npos;
      throw InputError(named(origin, flag) + ": needs rate updating on (--update" +
                       (from_file ? ", or \"update\": {\"enabled\": true} in the loop file" : "") + ")");
    };
    if (s.derivative) refuse(s.derivative.origin, "--derivative");
    if (s.tf_s) refuse(s.tf_s.origin, "--tf");
    if (s.horizon_s) refuse(s.horizon_s.origin, "--horizon");
  }
  if (s.aT) {
    if (s.frame_s) throw InputError(named(s.aT.origin, "--aT") + ": give the frame or aT, not both");
    if (!std::isfinite(spec.a))
      throw InputError(named(s.aT.origin, "--aT") + ": loop " + spec.name +
                       " has no single natural frequency a (give the frame instead)");
    if (!(*s.aT > 0))
      throw InputError(named(s.aT.origin, "--aT") + ": must be positive, got " + format_short(*s.aT));
    spec.timing.frame_s = *s.aT / spec.a;
  }
  if (s.frame_s) spec.timing.frame_s = *s.frame_s;
  if (s.duration_s) spec.timing.duration_s = *s.duration_s;
  if (use == SettingsUse::Analyze)
    spec.timing.duration_s = std::clamp(spec.timing.duration_s, spec.timing.frame_s,
                                        spec.timing.frame_s * static_cast<double>(kMaxFrames / 2));
  if (s.dac_delay_s) spec.timing.dac_delay_s = *s.dac_delay_s;
  if (s.update) spec.update.enabled = *s.update;
  if (s.derivative) spec.update.derivative = *s.derivative;
  if (s.tf_s) spec.update.tf_s = *s.tf_s;
  if (s.horizon_s) spec.update.horizon_s = *s.horizon_s;
  if (s.tf_s && spec.update.derivative != Derivative::Filtered)
    throw InputError(named(s.tf_s.origin, "--tf") + ": only --derivative filtered has a T_f");
  if (s.sample_hold) spec.adc.sample_hold = *s.sample_hold;
  if (s.conversion_time_s) spec.adc.conversion_time_s = *s.conversion_time_s;
  if (s.adc_bits) spec.adc.bits = *s.adc_bits;
  if (s.adc_range) spec.adc.range = *s.adc_range;
  if (s.noise) spec.adc.noise_rms = *s.noise;
  if (s.seed) spec.adc.seed = *s.seed;
  if (s.dac_bits) spec.dac.bits = *s.dac_bits;
  if (s.dac_range) spec.dac.range = *s.dac_range;
  if (s.integrator) spec.solver.integrator = *s.integrator;
  if (s.solver) spec.solver.method = *s.solver;
  if (s.rtol) spec.solver.rtol = *s.rtol;
  if (s.atol) spec.solver.atol = *s.atol;
  validate(spec);
}

}  // namespace

LoopSettings LoopSettings::overridden_by(const LoopSettings& over) const {
  LoopSettings out = *this;
  for_each_setting(out, over, [](auto& to, const auto& from, const char*) {
    if (from) to = from;
  });
  // Updating turned off over settings that detail it (a loop file's derivative, T_f,
  // horizon): the details go with it, rather than being refused as updating settings
  // without updating.
  if (over.update && !*over.update) {
    if (!over.derivative) out.derivative = {};
    if (!over.tf_s) out.tf_s = {};
    if (!over.horizon_s) out.horizon_s = {};
  }
  // The frame and aT are one choice: the one `over` gives replaces the other.
  if (over.frame_s && !over.aT) out.aT = {};
  if (over.aT && !over.frame_s) out.frame_s = {};
  return out;
}

bool LoopSettings::empty() const {
  bool any = false;
  LoopSettings self = *this;
  for_each_setting(self, *this,
                   [&](auto&, const auto& s, const char*) { any = any || static_cast<bool>(s); });
  return !any;
}

void apply_settings(LoopSpec& spec, const LoopSettings& s, SettingsUse use) {
  try {
    apply_checked(spec, s, use);
  } catch (const InputError& e) {
    // validate() names the flag; a value given elsewhere (a loop file's key, a keyword
    // argument) is named by its origin too.
    const std::string what = e.what();
    LoopSettings copy = s;
    std::string renamed;
    for_each_setting(copy, s, [&](auto&, const auto& v, const char* flag) {
      const std::string f = std::string(flag) + ":";
      if (renamed.empty() && v && v.origin != flag && !v.origin.empty() && what.rfind(f, 0) == 0)
        renamed = v.origin + " (" + flag + ")" + what.substr(f.size() - 1);
    });
    if (!renamed.empty()) throw InputError(renamed);
    throw;
  }
}

LoopSettings settings_of(const std::vector<LoopFileSetting>& file) {
  LoopSettings s;
  for (const LoopFileSetting& f : file) {
    const std::string& v = f.value;
    const std::string where = f.where;
    const std::string& k = f.flag;
    if (k == "--frame")
      s.frame_s.set(parse_duration(v, where), where);
    else if (k == "--duration")
      s.duration_s.set(parse_duration(v, where), where);
    else if (k == "--dac-delay")
      s.dac_delay_s.set(parse_duration(v, where), where);
    else if (k == "--tf")
      s.tf_s.set(parse_duration(v, where), where);
    else if (k == "--horizon")
      s.horizon_s.set(parse_duration(v, where), where);
    else if (k == "--conversion-time")
      s.conversion_time_s.set(parse_duration(v, where), where);
    else if (k == "--adc-range")
      s.adc_range.set(parse_number(v, where), where);
    else if (k == "--noise")
      s.noise.set(parse_number(v, where), where);
    else if (k == "--dac-range")
      s.dac_range.set(parse_number(v, where), where);
    else if (k == "--rtol")
      s.rtol.set(parse_number(v, where), where);
    else if (k == "--atol")
      s.atol.set(parse_number(v, where), where);
    else if (k == "--update")
      s.update.set(v == "true", where);
    else if (k == "--no-sample-hold")
      s.sample_hold.set(v != "true", where);
    else if (k == "--derivative")
      s.derivative.set(choice_of(v, derivative_names(), where), where);
    else if (k == "--integrator")
      s.integrator.set(choice_of(v, integrator_names(), where), where);
    else if (k == "--solver")
      s.solver.set(choice_of(v, method_names(), where), where);
    else if (k == "--adc-bits")
      s.adc_bits.set(bits_of(v, where), where);
    else if (k == "--dac-bits")
      s.dac_bits.set(bits_of(v, where), where);
    else if (k == "--seed")
      s.seed.set(std::stoull(v), where);
    else
      throw InputError(where + ": no setting " + k);  // a section key without a mapping here
  }
  return s;
}

LoopSpec read_loop_file(const std::string& path, LoopSettings* settings, SettingsUse use) {
  LoopSpec spec;
  std::vector<LoopFileSetting> file;
  load_loop_file(path, spec, &file);
  LoopSettings s = settings_of(file);
  apply_settings(spec, s, use);
  if (settings) *settings = std::move(s);
  return spec;
}

}  // namespace hybridsim
