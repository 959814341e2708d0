#include "loop_options.hpp"

#include <cmath>

#include "choice.hpp"

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/spec/table_io.hpp"
#include "hybridsim/spec/units.hpp"

namespace hybridsim::cli {

void add_loop_options(CLI::App& app, LoopOptions& o) {
  const char* loop = "Loop";
  app.add_option("--loop", o.loop_file, "Loop file (JSON, docs/loop-file.md) instead of the built-in loop")->group(loop);
  app.add_option("--table", o.table_file, "Function table F(x, xdot) for the built-in loop (CSV or JSON, docs/tables.md)")->group(loop);
  app.add_option("--freq", o.freq, "Natural frequency of the built-in loop, with unit: 1Hz, 6.28rad/s (default 1Hz)")->group(loop);
  app.add_option("--a", o.a, "Natural frequency a in rad/s (alternative to --freq)")->group(loop);
  app.add_option("--zeta", o.zeta, "Damping ratio of the built-in loop (default 0.2)")->group(loop);
  app.add_option("--x0", o.x0, "x(0) of the built-in loop (default 1 with --input initial, else 0)")->group(loop);
  app.add_option("--xdot0", o.xdot0, "x'(0) of the built-in loop (default 0)")->group(loop);
  app.add_option("--input", o.input, "Forcing f(t): initial | step | impulse | sine (default initial)")->group(loop);
  app.add_option("--amplitude", o.amplitude, "Step height, impulse area or sine amplitude (default 1)")->group(loop);
  app.add_option("--input-freq", o.input_freq, "Sine input frequency, with unit (Hz or rad/s)")->group(loop);

  const char* frame = "Frame timing";
  app.add_option("--frame", o.frame, "Frame time T, with unit: 1.6ms, 100us (default 1.6ms)")->group(frame);
  app.add_option("--aT", o.aT, "Frame time as the dimensionless aT (T = aT / a; built-in loop; instead of --frame)")->group(frame);
  app.add_option("--duration", o.duration, "Simulated time (default 10s)")->group(frame);
  app.add_option("--dac-delay", o.dac_delay, "Sample-to-DAC delay D, 0 < D <= T (default T: the next frame clock)")->group(frame);

  const char* upd = "Rate updating";
  app.add_flag("--update", o.update, "Feed each ADC channel v + h v' (rate updating)")->group(upd);
  app.add_option("--derivative", o.derivative, "Source of v': analog | filtered | digital (default analog)")->group(upd);
  app.add_option("--tf", o.tf, "Differentiator lag T_f of --derivative filtered, with unit")->group(upd);
  app.add_option("--horizon", o.horizon, "Override h (default T/2 + DAC delay, + T_f when filtered)")->group(upd);

  const char* conv = "Converters";
  app.add_flag("--no-sample-hold", o.no_sample_hold, "No sample-hold: channel k is sampled at nT + k t_conv")->group(conv);
  app.add_option("--conversion-time", o.conversion_time, "ADC conversion time per channel, with unit (default 0)")->group(conv);
  app.add_option("--adc-bits", o.adc_bits, "ADC resolution in bits (default 0: no quantization)")->group(conv);
  app.add_option("--adc-range", o.adc_range, "ADC full scale: codes cover [-R, R) (default 10)")->group(conv);
  app.add_option("--dac-bits", o.dac_bits, "DAC resolution in bits (default 0: no quantization)")->group(conv);
  app.add_option("--dac-range", o.dac_range, "DAC full scale (default 100)")->group(conv);
  app.add_option("--noise", o.noise, "RMS of Gaussian noise at the ADC input (default 0)")->group(conv);
  app.add_option("--seed", o.seed, "Noise seed (default 1)")->group(conv);

  const char* sol = "Analog integration";
  app.add_option("--integrator", o.integrator, "cvode | exact (matrix exponential, linear patches) (default cvode)")->group(sol);
  app.add_option("--solver", o.solver, "CVODE method: adams | bdf (default adams)")->group(sol);
  app.add_option("--rtol", o.rtol, "CVODE relative tolerance (default 1e-10 adams, 1e-12 bdf)")->group(sol);
  app.add_option("--atol", o.atol, "CVODE absolute tolerance (default rtol/100)")->group(sol);
}

LoopSpec make_spec(const LoopOptions& o) {
  InputSpec input;
  input.kind = choose<InputSpec::Kind>(o.input, "--input",
                                       {{"initial", InputSpec::Kind::Initial},
                                        {"step", InputSpec::Kind::Step},
                                        {"impulse", InputSpec::Kind::Impulse},
                                        {"sine", InputSpec::Kind::Sine}});
  input.amplitude = parse_number(o.amplitude, "--amplitude");
  if (!o.input_freq.empty()) input.freq_rad_s = parse_frequency(o.input_freq, "--input-freq");
  if (input.kind == InputSpec::Kind::Sine && o.input_freq.empty()) throw InputError("--input-freq: a sine input needs a frequency");

  LoopSpec spec;
  if (!o.loop_file.empty()) {
    for (const auto* f : {&o.freq, &o.a, &o.x0, &o.table_file})
      if (!f->empty()) throw InputError("--loop: --freq, --a, --x0 and --table describe the built-in loop; put them in the loop file");
    spec.input = input;
    load_loop_file(o.loop_file, spec);
  } else {
    BuiltinLoopParams p;
    if (!o.freq.empty() && !o.a.empty()) throw InputError("--a: give --freq or --a, not both");
    if (!o.freq.empty()) p.a = parse_frequency(o.freq, "--freq");
    if (!o.a.empty()) p.a = o.a.find_first_not_of("0123456789.eE+-") == std::string::npos ? parse_number(o.a, "--a")
                                                                                     : parse_frequency(o.a, "--a");
    if (!(p.a > 0)) throw InputError(std::string(o.a.empty() ? "--freq" : "--a") + ": must be positive");
    p.zeta = parse_number(o.zeta, "--zeta");
    if (p.zeta < 0) throw InputError("--zeta: must be >= 0, got " + o.zeta);
    p.x0 = o.x0.empty() ? (input.kind == InputSpec::Kind::Initial ? 1.0 : 0.0) : parse_number(o.x0, "--x0");
    p.xdot0 = parse_number(o.xdot0, "--xdot0");
    p.input = input;
    spec = make_builtin_loop(p);
    if (!o.table_file.empty()) use_table(spec, load_table_file(o.table_file));
  }

  if (!o.aT.empty()) {
    if (!o.frame.empty()) throw InputError("--aT: give --frame or --aT, not both");
    if (!std::isfinite(spec.a)) throw InputError("--aT: needs the built-in loop (a loop file has no single a); use --frame");
    const double aT = parse_number(o.aT, "--aT");
    if (!(aT > 0)) throw InputError("--aT: must be positive, got " + o.aT);
    spec.timing.frame_s = aT / spec.a;
  } else {
    spec.timing.frame_s = parse_duration(o.frame.empty() ? "1.6ms" : o.frame, "--frame");
  }
  spec.timing.duration_s = parse_duration(o.duration, "--duration");
  if (!o.dac_delay.empty()) spec.timing.dac_delay_s = parse_duration(o.dac_delay, "--dac-delay");

  spec.update.enabled = o.update;
  spec.update.derivative = choose<Derivative>(
      o.derivative, "--derivative",
      {{"analog", Derivative::Analog}, {"filtered", Derivative::Filtered}, {"digital", Derivative::Digital}});
  if (!o.tf.empty()) spec.update.tf_s = parse_duration(o.tf, "--tf");
  if (!o.horizon.empty()) spec.update.horizon_s = parse_duration(o.horizon, "--horizon");
  if (!o.update && (!o.tf.empty() || !o.horizon.empty() || o.derivative != "analog"))
    throw InputError("--update: --derivative, --tf and --horizon need --update");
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

  spec.solver.integrator = choose<SolverSpec::Integrator>(
      o.integrator, "--integrator", {{"cvode", SolverSpec::Integrator::Cvode}, {"exact", SolverSpec::Integrator::Exact}});
  spec.solver.method =
      choose<SolverSpec::Method>(o.solver, "--solver", {{"adams", SolverSpec::Method::Adams}, {"bdf", SolverSpec::Method::Bdf}});
  if (!o.rtol.empty()) spec.solver.rtol = parse_number(o.rtol, "--rtol");
  if (!o.atol.empty()) spec.solver.atol = parse_number(o.atol, "--atol");

  validate(spec);
  return spec;
}

}  // namespace hybridsim::cli
