#include "loop_options.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <tuple>

#include "choice.hpp"
#include "frequency_options.hpp"
#include "value_types.hpp"
#include "whole_number.hpp"

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/spec/loop_settings.hpp"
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
  add_choice<InputSpec::Kind>(app, "--input", o.input, input_names(), "Forcing f(t) (default initial)")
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
      ->group(conv)
      ->type_name("BITS")
      ->check(whole_number_in(0, 32, "bits, 0: no quantization"));
  app.add_option("--adc-range", o.adc_range, "ADC full scale: codes cover [-R, R) (default 10)")
      ->group(conv)
      ->type_name(kNumber);
  app.add_option("--dac-bits", o.dac_bits, "DAC resolution in bits (default 0: no quantization)")
      ->group(conv)
      ->type_name("BITS")
      ->check(whole_number_in(0, 32, "bits, 0: no quantization"));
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

// A flag counts when the command line gave it (a loop file's settings fill the others);
// without a parser (a program filling LoopOptions itself) every flag counts.
bool given(const LoopOptions& o, const char* flag) { return !o.app || o.app->count(flag) > 0; }

/// A value of the loop's own scale (an initial state, a forcing, a noise level, a full
/// scale): past 1e150 its square overflows and the run fails deep inside (a table
/// breakpoint, CVODE, the eigen-solver) without naming the flag (issue 26, item 12).
constexpr double kMaxMagnitude = 1e150;

double magnitude(const std::string& text, const char* flag) {
  const double v = parse_number(text, flag);
  if (!(std::abs(v) <= kMaxMagnitude))
    throw InputError(std::string(flag) + ": " + text +
                     " is too large (at most 1e150 in magnitude, past which its square overflows)");
  return v;
}

/// The flags the command line gave, as settings named by their flags (spec: the loop, for
/// the check of a frame without a unit).
LoopSettings command_line_settings(const LoopOptions& o, const LoopSpec& spec) {
  LoopSettings s;
  const auto duration = [&](Setting<double>& to, const std::string& text, const char* flag) {
    if (given(o, flag) && !text.empty()) to.set(parse_duration(text, flag), flag);
  };
  const auto number = [&](Setting<double>& to, const std::string& text, const char* flag) {
    if (given(o, flag) && !text.empty()) to.set(parse_number(text, flag), flag);
  };
  // Values of the loop's scale: bounded as magnitude() bounds them.
  const auto scaled = [&](Setting<double>& to, const std::string& text, const char* flag) {
    if (given(o, flag) && !text.empty()) to.set(magnitude(text, flag), flag);
  };
  if (given(o, "--aT") && !o.aT.empty()) s.aT.set(parse_number(o.aT, "--aT"), "--aT");
  duration(s.frame_s, o.frame, "--frame");
  if (s.frame_s) {
    // A bare number is seconds; "--frame 1.6" for 1.6 ms would run an unstable loop.
    const bool bare = o.frame.find_first_not_of("0123456789.eE+-") == std::string::npos;
    if (bare && std::isfinite(spec.a) && spec.a * *s.frame_s > 1)
      throw InputError("--frame: " + o.frame + " is read as seconds (aT = " +
                       std::to_string(spec.a * *s.frame_s) + "); give a unit, e.g. " + o.frame + "ms");
  }
  duration(s.duration_s, o.duration, "--duration");
  duration(s.dac_delay_s, o.dac_delay, "--dac-delay");
  if (given(o, "--update") && o.update) s.update.set(true, "--update");
  if (given(o, "--derivative") && (o.app || o.derivative != Derivative::Analog))
    s.derivative.set(o.derivative, "--derivative");
  duration(s.tf_s, o.tf, "--tf");
  duration(s.horizon_s, o.horizon, "--horizon");
  if (s.horizon_s && !(std::abs(*s.horizon_s) <= kMaxMagnitude))
    throw InputError("--horizon: " + o.horizon +
                     " is too large (at most 1e150 s, past which h a^2 overflows)");
  if (given(o, "--no-sample-hold") && o.no_sample_hold) s.sample_hold.set(false, "--no-sample-hold");
  duration(s.conversion_time_s, o.conversion_time, "--conversion-time");
  if (given(o, "--adc-bits")) s.adc_bits.set(o.adc_bits, "--adc-bits");
  scaled(s.adc_range, o.adc_range, "--adc-range");
  scaled(s.noise, o.noise, "--noise");
  if (given(o, "--seed")) s.seed.set(o.seed, "--seed");
  if (given(o, "--dac-bits")) s.dac_bits.set(o.dac_bits, "--dac-bits");
  scaled(s.dac_range, o.dac_range, "--dac-range");
  // A full scale whose code step is subnormal saturates or zeroes every sample (1e-320 with
  // --adc-bits 12 saturated them all and exited 0).
  for (const auto& [range, text, flag] : {std::tuple{&s.adc_range, &o.adc_range, "--adc-range"},
                                          std::tuple{&s.dac_range, &o.dac_range, "--dac-range"}})
    if (*range && **range > 0 && **range < 1 / kMaxMagnitude)
      throw InputError(std::string(flag) + ": " + *text + " is too small (at least 1e-150)");
  if (given(o, "--integrator")) s.integrator.set(o.integrator, "--integrator");
  if (given(o, "--solver")) s.solver.set(o.solver, "--solver");
  number(s.rtol, o.rtol, "--rtol");
  number(s.atol, o.atol, "--atol");
  return s;
}

}  // namespace

LoopSpec make_spec(const LoopOptions& o, bool runs) {
  InputSpec input;
  input.kind = o.input;
  input.amplitude = magnitude(o.amplitude, "--amplitude");
  if (!o.input_freq.empty()) input.freq_rad_s = parse_frequency(o.input_freq, "--input-freq");
  if (input.kind == InputSpec::Kind::Sine && o.input_freq.empty())
    throw InputError("--input-freq: a sine input needs a frequency");

  LoopSpec spec;
  LoopSettings file;  // the loop file's own settings, which the flags override
  if (!o.loop_file.empty()) {
    spec.input = input;
    std::vector<LoopFileSetting> settings;
    load_loop_file(o.loop_file, spec, &settings);
    file = settings_of(settings);
  } else {
    BuiltinLoopParams p;
    p.a = parse_loop_frequency(o.freq, o.a);
    p.zeta = parse_number(o.zeta, "--zeta");
    if (p.zeta < 0) throw InputError("--zeta: must be >= 0, got " + o.zeta);
    // The loop's coefficient 2 zeta a must be a number, or every frame computes inf.
    if (!std::isfinite(2 * p.zeta * p.a))
      throw InputError("--zeta: too large (2 zeta a overflows), got " + o.zeta);
    p.x0 = o.x0.empty() ? (input.kind == InputSpec::Kind::Initial ? 1.0 : 0.0) : magnitude(o.x0, "--x0");
    p.xdot0 = magnitude(o.xdot0, "--xdot0");
    p.input = input;
    spec = make_builtin_loop(p);
    if (!o.table_file.empty()) use_table(spec, load_table_file(o.table_file));
  }
  apply_settings(spec, file.overridden_by(command_line_settings(o, spec)),
                 runs ? SettingsUse::Run : SettingsUse::Analyze);
  return spec;
}

std::string loop_origin(const LoopOptions& o) {
  std::string from;
  if (!o.loop_file.empty()) from += "--loop " + o.loop_file;
  if (!o.table_file.empty()) from += (from.empty() ? "--table " : " --table ") + o.table_file;
  return from;
}

}  // namespace hybridsim::cli
