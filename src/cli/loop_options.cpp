#include "loop_options.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "choice.hpp"
#include "frequency_options.hpp"
#include "value_types.hpp"

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/spec/frame_bounds.hpp"
#include "hybridsim/spec/table_io.hpp"
#include "hybridsim/spec/units.hpp"

namespace hybridsim::cli {

namespace {

// The names of the enum flags: the spec's tables (choice_names.hpp), which a loop file's
// settings check against too.
const Choices<Derivative>& kDerivatives = derivative_names();
const Choices<SolverSpec::Integrator>& kIntegrators = integrator_names();
const Choices<SolverSpec::Method>& kMethods = method_names();

}  // namespace

void add_loop_options(CLI::App& app, LoopOptions& o) {
  o.app = &app;
  const char* loop = "Loop";
  auto* loop_file = app.add_option("--loop", o.loop_file,
                                   "Loop file (JSON, docs/loop-file.md) instead of the built-in loop; it "
                                   "holds what --freq, --a, --x0 "
                                   "and --table set for the built-in one (use --frame, not --aT)")
                        ->group(loop)
                        ->type_name(kFile);
  auto* table =
      app.add_option("--table", o.table_file,
                     "Function table F(x, xdot) for the built-in loop (CSV or JSON, docs/tables.md)")
          ->group(loop)
          ->type_name(kFile);
  const FrequencyFlags freq = add_frequency_options(
      app, o.freq, o.a, "Natural frequency of the built-in loop, with unit: 1Hz, 6.28rad/s (default 1Hz)");
  freq.freq->group(loop);
  freq.a->group(loop);
  app.add_option("--zeta", o.zeta, "Damping ratio of the built-in loop (default 0.2)")
      ->group(loop)
      ->type_name(kNumber);
  auto* x0 =
      app.add_option("--x0", o.x0, "x(0) of the built-in loop (default 1 with --input initial, else 0)")
          ->group(loop)
          ->type_name(kNumber);
  app.add_option("--xdot0", o.xdot0, "x'(0) of the built-in loop (default 0)")
      ->group(loop)
      ->type_name(kNumber);
  add_choice<InputSpec::Kind>(app, "--input", o.input,
                              {{"initial", InputSpec::Kind::Initial},
                               {"step", InputSpec::Kind::Step},
                               {"impulse", InputSpec::Kind::Impulse},
                               {"sine", InputSpec::Kind::Sine}},
                              "Forcing f(t) (default initial)")
      ->group(loop);
  app.add_option("--amplitude", o.amplitude, "Step height, impulse area or sine amplitude (default 1)")
      ->group(loop)
      ->type_name(kNumber);
  app.add_option("--input-freq", o.input_freq, "Sine input frequency, with unit (Hz or rad/s)")
      ->group(loop)
      ->type_name(kFrequency);
  // A loop file describes its own patch, initial values and functions.
  for (CLI::Option* builtin : {freq.freq, freq.a, x0, table}) loop_file->excludes(builtin);

  const char* frame = "Frame timing";
  auto* frame_opt =
      app.add_option("--frame", o.frame, "Frame time T, with unit: 1.6ms, 100us (default 1.6ms)")
          ->group(frame)
          ->type_name(kDuration);
  app.add_option("--aT", o.aT,
                 "Frame time as the dimensionless aT (T = aT / a; built-in loop; instead of --frame)")
      ->group(frame)
      ->type_name(kNumber)
      ->excludes(frame_opt)
      ->excludes(loop_file);  // a loop file has no single a
  app.add_option("--duration", o.duration, "Simulated time (default 10s)")
      ->group(frame)
      ->type_name(kDuration);
  app.add_option("--dac-delay", o.dac_delay,
                 "Sample-to-DAC delay D, 0 < D <= T (default T: the next frame clock)")
      ->group(frame)
      ->type_name(kDuration);

  const char* upd = "Rate updating";
  app.add_flag("--update", o.update, "Feed each ADC channel v + h v' (rate updating)")->group(upd);
  add_choice<Derivative>(app, "--derivative", o.derivative, kDerivatives, "Source of v' (default analog)")
      ->group(upd);
  // These need updating on: checked in make_spec, where a loop file's "update" may turn it on.
  app.add_option("--tf", o.tf, "Differentiator lag T_f of --derivative filtered, with unit")
      ->group(upd)
      ->type_name(kDuration);
  app.add_option("--horizon", o.horizon, "Override h (default T/2 + DAC delay, + T_f when filtered)")
      ->group(upd)
      ->type_name(kDuration);

  const char* conv = "Converters";
  app.add_flag("--no-sample-hold", o.no_sample_hold, "No sample-hold: channel k is sampled at nT + k t_conv")
      ->group(conv);
  app.add_option("--conversion-time", o.conversion_time,
                 "ADC conversion time per channel, with unit (default 0)")
      ->group(conv)
      ->type_name(kDuration);
  app.add_option("--adc-bits", o.adc_bits, "ADC resolution in bits (default 0: no quantization)")
      ->group(conv);
  app.add_option("--adc-range", o.adc_range, "ADC full scale: codes cover [-R, R) (default 10)")
      ->group(conv)
      ->type_name(kNumber);
  app.add_option("--dac-bits", o.dac_bits, "DAC resolution in bits (default 0: no quantization)")
      ->group(conv);
  app.add_option("--dac-range", o.dac_range, "DAC full scale (default 100)")->group(conv)->type_name(kNumber);
  app.add_option("--noise", o.noise, "RMS of Gaussian noise at the ADC input (default 0)")
      ->group(conv)
      ->type_name(kNumber);
  // CLI11 reads "-1" into an unsigned as 2^64 - 1, and saturates a number past 2^64 - 1:
  // a negative or too large seed is a mistake, not a seed.
  app.add_option("--seed", o.seed, "Noise seed, 0 to 2^64 - 1 (default 1)")
      ->group(conv)
      ->check(CLI::Validator(
          [](std::string& v) {
            if (v.rfind('-', 0) == 0) return "must be >= 0, got " + v;
            errno = 0;
            char* end = nullptr;
            (void)std::strtoull(v.c_str(), &end, 10);
            if (errno == ERANGE) return "must be at most 2^64 - 1 = 18446744073709551615, got " + v;
            return std::string();
          },
          ""));

  const char* sol = "Analog integration";
  add_choice<SolverSpec::Integrator>(app, "--integrator", o.integrator, kIntegrators,
                                     "cvode, or exact (matrix exponential, linear patches) (default cvode)")
      ->group(sol);
  add_choice<SolverSpec::Method>(app, "--solver", o.solver, kMethods, "CVODE method (default adams)")
      ->group(sol);
  app.add_option("--rtol", o.rtol, "CVODE relative tolerance (default 1e-10 adams, 1e-12 bdf)")
      ->group(sol)
      ->type_name(kNumber);
  app.add_option("--atol", o.atol, "CVODE absolute tolerance (default rtol/100)")
      ->group(sol)
      ->type_name(kNumber);
}

namespace {

bool on_command_line(const LoopOptions& o, const std::string& flag) {
  return o.app && o.app->count(flag) > 0;
}

template <class Enum>
Enum choice_of(const std::string& v, const Choices<Enum>& choices) {
  for (const auto& [name, e] : choices)
    if (v == name) return e;
  throw InputError("'" + v + "': not a known choice");  // loop_file_settings checked it
}

int bits_of(const LoopFileSetting& s) {
  const unsigned long long v = std::stoull(s.value);
  if (v > 64) throw InputError(s.where + ": must be 0-64 bits, got " + s.value);
  return static_cast<int>(v);
}

/// A loop file's settings into the flags the command line left alone; each value checked
/// here so that a bad one names the file's key. Returns flag -> key of those it applied.
std::vector<std::pair<std::string, std::string>> apply_file_settings(
    LoopOptions& o, const std::vector<LoopFileSetting>& file) {
  std::vector<std::pair<std::string, std::string>> applied;
  for (const LoopFileSetting& s : file) {
    if (on_command_line(o, s.flag)) continue;
    const std::string& f = s.flag;
    const std::string& v = s.value;
    if (f == "--frame" || f == "--duration" || f == "--dac-delay" || f == "--tf" || f == "--horizon" ||
        f == "--conversion-time") {
      parse_duration(v, s.where);
      (f == "--frame"       ? o.frame
       : f == "--duration"  ? o.duration
       : f == "--dac-delay" ? o.dac_delay
       : f == "--tf"        ? o.tf
       : f == "--horizon"   ? o.horizon
                            : o.conversion_time) = v;
    } else if (f == "--adc-range" || f == "--noise" || f == "--dac-range" || f == "--rtol" || f == "--atol") {
      parse_number(v, s.where);
      (f == "--adc-range"   ? o.adc_range
       : f == "--noise"     ? o.noise
       : f == "--dac-range" ? o.dac_range
       : f == "--rtol"      ? o.rtol
                            : o.atol) = v;
    } else if (f == "--update") {
      o.update = v == "true";
    } else if (f == "--no-sample-hold") {
      o.no_sample_hold = v == "true";
    } else if (f == "--derivative") {
      o.derivative = choice_of(v, kDerivatives);
    } else if (f == "--integrator") {
      o.integrator = choice_of(v, kIntegrators);
    } else if (f == "--solver") {
      o.solver = choice_of(v, kMethods);
    } else if (f == "--adc-bits") {
      o.adc_bits = bits_of(s);
    } else if (f == "--dac-bits") {
      o.dac_bits = bits_of(s);
    } else if (f == "--seed") {
      o.seed = std::stoull(v);
    } else {
      throw InputError(s.where + ": no flag " + f);  // a section key without a mapping here
    }
    applied.emplace_back(f, s.where);
  }
  return applied;
}

/// Where the value of `flag` came from, for messages: the file's key or the flag.
std::string source_of(const std::vector<std::pair<std::string, std::string>>& applied,
                      const std::string& flag) {
  for (const auto& [f, where] : applied)
    if (f == flag) return where + " (" + flag + ")";
  return flag;
}

/// The updating flags need updating on, from the command line or the loop file.
void check_update_needed(const LoopOptions& o,
                         const std::vector<std::pair<std::string, std::string>>& applied) {
  if (o.update) return;
  for (const char* flag : {"--derivative", "--tf", "--horizon"}) {
    const bool from_file =
        std::any_of(applied.begin(), applied.end(), [&](const auto& a) { return a.first == flag; });
    if (on_command_line(o, flag) || from_file)
      throw InputError(source_of(applied, flag) + ": needs rate updating on (--update" +
                       (o.loop_file.empty() ? "" : ", or \"update\": {\"enabled\": true} in the loop file") +
                       ")");
  }
}

LoopSpec build_spec(const LoopOptions& o, LoopSpec spec, bool runs);

}  // namespace

LoopSpec make_spec(const LoopOptions& given, bool runs) {
  LoopOptions o = given;
  InputSpec input;
  input.kind = o.input;
  input.amplitude = parse_number(o.amplitude, "--amplitude");
  if (!o.input_freq.empty()) input.freq_rad_s = parse_frequency(o.input_freq, "--input-freq");
  if (input.kind == InputSpec::Kind::Sine && o.input_freq.empty())
    throw InputError("--input-freq: a sine input needs a frequency");

  LoopSpec spec;
  std::vector<std::pair<std::string, std::string>> applied;
  if (!o.loop_file.empty()) {
    spec.input = input;
    std::vector<LoopFileSetting> file;
    load_loop_file(o.loop_file, spec, &file);
    applied = apply_file_settings(o, file);
  } else {
    BuiltinLoopParams p;
    p.a = parse_loop_frequency(o.freq, o.a);
    p.zeta = parse_number(o.zeta, "--zeta");
    if (p.zeta < 0) throw InputError("--zeta: must be >= 0, got " + o.zeta);
    // The loop's coefficient 2 zeta a must be a number, or every frame computes inf.
    if (!std::isfinite(2 * p.zeta * p.a))
      throw InputError("--zeta: too large (2 zeta a overflows), got " + o.zeta);
    p.x0 = o.x0.empty() ? (input.kind == InputSpec::Kind::Initial ? 1.0 : 0.0) : parse_number(o.x0, "--x0");
    p.xdot0 = parse_number(o.xdot0, "--xdot0");
    p.input = input;
    spec = make_builtin_loop(p);
    if (!o.table_file.empty()) use_table(spec, load_table_file(o.table_file));
  }
  check_update_needed(o, applied);
  try {
    return build_spec(o, std::move(spec), runs);
  } catch (const InputError& e) {
    // A check below names the flag; a value the loop file gave is named by its key too.
    const std::string what = e.what();
    for (const auto& [flag, where] : applied)
      if (what.rfind(flag + ":", 0) == 0)
        throw InputError(where + " (" + flag + ")" + what.substr(flag.size()));
    throw;
  }
}

namespace {

LoopSpec build_spec(const LoopOptions& o, LoopSpec spec, bool runs) {
  if (!o.aT.empty()) {
    const double aT = parse_number(o.aT, "--aT");
    if (!(aT > 0)) throw InputError("--aT: must be positive, got " + o.aT);
    spec.timing.frame_s = aT / spec.a;
  } else {
    spec.timing.frame_s = parse_duration(o.frame.empty() ? "1.6ms" : o.frame, "--frame");
    // A bare number is seconds; "--frame 1.6" for 1.6 ms would run an unstable loop.
    const bool bare = !o.frame.empty() && o.frame.find_first_not_of("0123456789.eE+-") == std::string::npos;
    if (bare && std::isfinite(spec.a) && spec.a * spec.timing.frame_s > 1)
      throw InputError("--frame: " + o.frame +
                       " is read as seconds (aT = " + std::to_string(spec.a * spec.timing.frame_s) +
                       "); give a unit, e.g. " + o.frame + "ms");
  }
  spec.timing.duration_s = parse_duration(o.duration, "--duration");
  // Nothing is run (theory): the duration is only the spec's nominal one, so neither a frame
  // longer than it (a slow loop at a large aT) nor one so short that the nominal run would
  // pass the frame-count bound (a 1e5 rad/s loop at aT 1e-7) stops the analysis. Half the bound,
  // so that rounding in duration / frame cannot reach it.
  if (!runs)
    spec.timing.duration_s = std::clamp(spec.timing.duration_s, spec.timing.frame_s,
                                        spec.timing.frame_s * static_cast<double>(kMaxFrames / 2));
  if (!o.dac_delay.empty()) spec.timing.dac_delay_s = parse_duration(o.dac_delay, "--dac-delay");

  spec.update.enabled = o.update;
  spec.update.derivative = o.derivative;
  if (!o.tf.empty()) spec.update.tf_s = parse_duration(o.tf, "--tf");
  if (!o.horizon.empty()) spec.update.horizon_s = parse_duration(o.horizon, "--horizon");
  if (!o.tf.empty() && spec.update.derivative != Derivative::Filtered)
    throw InputError("--tf: only --derivative filtered has a T_f");

  spec.adc.sample_hold = !o.no_sample_hold;
  spec.adc.conversion_time_s = parse_duration(o.conversion_time, "--conversion-time");
  spec.adc.bits = o.adc_bits;
  spec.adc.range = parse_number(o.adc_range, "--adc-range");
  spec.adc.noise_rms = parse_number(o.noise, "--noise");
  spec.adc.seed = o.seed;
  spec.dac.bits = o.dac_bits;
  spec.dac.range = parse_number(o.dac_range, "--dac-range");

  spec.solver.integrator = o.integrator;
  spec.solver.method = o.solver;
  if (!o.rtol.empty()) spec.solver.rtol = parse_number(o.rtol, "--rtol");
  if (!o.atol.empty()) spec.solver.atol = parse_number(o.atol, "--atol");

  validate(spec);
  return spec;
}

}  // namespace

std::vector<std::pair<std::string, double>> parse_named_values(const std::string& text,
                                                               const std::string& flag) {
  std::vector<std::pair<std::string, double>> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = trim_blanks(text.substr(start, comma - start));
    start = comma + 1;
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw InputError(flag + ": '" + item + "' is not NAME=VALUE");
    const std::string name = trim_blanks(item.substr(0, eq));
    std::string value = trim_blanks(item.substr(eq + 1));
    double scale = 1;
    // Angles: the equations work in radians, a user thinks of an angle of attack in degrees.
    for (const auto& [unit, factor] :
         {std::pair<const char*, double>{"deg", std::acos(-1.0) / 180}, {"rad", 1.0}}) {
      const std::string u = unit;
      if (value.size() > u.size() && value.compare(value.size() - u.size(), u.size(), u) == 0) {
        value = trim_blanks(value.substr(0, value.size() - u.size()));
        scale = factor;
        break;
      }
    }
    for (const auto& prev : out)
      if (prev.first == name) throw InputError(flag + ": '" + name + "' given twice");
    out.emplace_back(name, scale * parse_number(value, flag + " " + name));
  }
  return out;
}

}  // namespace hybridsim::cli
