#pragma once
// The one description of a hybrid loop. The emulator runs it and the theory analyses
// the very same object, so the two cannot drift apart. A new loop is a new LoopSpec
// (built from flags, or read from a loop file), never new code.
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "hybridsim/spec/equations.hpp"
#include "hybridsim/spec/table.hpp"

namespace hybridsim {

/// One analog state (an integrator output) of the patch.
struct StateSpec {
  std::string name;
  double initial = 0.0;
};

/// A user-supplied nonlinear right-hand side for the analog patch:
/// xdot = g(t, x, u, f), x the patch states, u the DAC outputs, f the input f(t).
using NonlinearRhs = std::function<void(double t, const double* x, const double* u, double f, double* xdot)>;

/// The analog computer's patch: integrators and summers, as a linear state space
/// x' = A x + B u + E f(t), where u are the DAC outputs (zero-order hold). When `rhs` is
/// set it replaces the linear form in the emulator; A, B, E then describe its
/// linearisation (used by the theory). `equations` is the same from a loop file's text
/// (x' = g(x, u, t, f)); it too replaces the linear form in the emulator.
struct AnalogPatch {
  std::vector<StateSpec> states;
  Eigen::MatrixXd A;                               ///< n x n
  Eigen::MatrixXd B;                               ///< n x m: DAC j enters through column j
  Eigen::VectorXd E;                               ///< n: where the input f(t) enters
  NonlinearRhs rhs;                                ///< optional nonlinear replacement of A x + B u + E f
  std::shared_ptr<const EquationModel> equations;  ///< optional: the loop file's equations

  bool nonlinear() const { return rhs || equations; }

  std::size_t n() const { return states.size(); }
  std::size_t m() const { return static_cast<std::size_t>(B.cols()); }
};

/// One ADC channel: it reads the analog signal row . x (usually one state), or an
/// expression of the states (EquationModel::channels; `row` is then zero until
/// linearise() sets it to the expression's gradient).
struct ChannelSpec {
  std::string name;
  Eigen::RowVectorXd row;  ///< 1 x n
};

/// How a loop with equations is brought to the point the theory linearises it at (a loop
/// file's "trim"; docs/loop-file.md). Names are states or parameters.
struct TrimSpec {
  bool given = false;  ///< the file has a "trim" object
  /// A given operating point (no solve): these states at these values, the others at
  /// their initial values. Empty: solve.
  std::vector<std::pair<std::string, double>> at;
  std::vector<std::string> zero;  ///< states with x' = 0 at the trim (solve; default all)
  std::vector<std::string> free;  ///< unknowns of the solve: states and parameters (default: zero)
  std::vector<std::pair<std::string, double>> typical;  ///< magnitudes for the step rule (default 1)
  std::vector<std::pair<std::string, double>> perturb;  ///< added to the trim state for a run
};

/// One function generator: a table of some channels, driving one DAC (in order: the
/// j-th function drives DAC j, i.e. column j of B).
struct FunctionSpec {
  FunctionTable table;
  std::vector<std::size_t> inputs;  ///< channel index for each table axis
};

/// Where the derivative used by rate updating comes from.
enum class Derivative { Analog, Filtered, Digital };
const char* to_string(Derivative d);

/// Rate updating: the ADC is fed v + h v' instead of v.
struct UpdateSpec {
  bool enabled = false;
  Derivative derivative = Derivative::Analog;
  /// h; NaN = automatic: T/2 (hold) + DAC delay (+ T_f when filtered).
  double horizon_s = std::numeric_limits<double>::quiet_NaN();
  double tf_s = 0.0;  ///< differentiator lag T_f of Derivative::Filtered
};

/// Frame timing of the digital computer.
struct TimingSpec {
  double frame_s = 1.6e-3;  ///< T
  /// Delay from the sample instant to the DAC update; NaN = T (the next frame clock).
  double dac_delay_s = std::numeric_limits<double>::quiet_NaN();
  double duration_s = 10.0;
};

/// The multiplexed ADC with optional sample-hold amplifiers.
struct AdcSpec {
  bool sample_hold = true;         ///< false: channel k is sampled at nT + k t_conv
  double conversion_time_s = 0.0;  ///< per channel
  int bits = 0;                    ///< 0: no quantization
  double range = 10.0;             ///< full scale: codes cover [-range, range)
  double noise_rms = 0.0;          ///< Gaussian noise added before conversion
  std::uint64_t seed = 1;
};

/// The DACs (one per function), zero-order hold.
struct DacSpec {
  int bits = 0;          ///< 0: no quantization
  double range = 100.0;  ///< full scale: codes cover [-range, range)
  /// Outputs held until the first frame's result reaches the DACs (empty: 0). A loop
  /// started at its trim holds the trim's values (at_operating_point), as a hybrid
  /// computer's DACs are loaded before it is put in operate.
  std::vector<double> initial;
};

/// The forcing f(t) of the loop.
struct InputSpec {
  enum class Kind { Initial, Step, Impulse, Sine };
  Kind kind = Kind::Initial;
  double amplitude = 1.0;   ///< step height, impulse area, sine amplitude
  double freq_rad_s = 0.0;  ///< sine frequency
};
const char* to_string(InputSpec::Kind k);

/// How the analog patch is integrated.
struct SolverSpec {
  enum class Integrator { Cvode, Exact };
  enum class Method { Adams, Bdf };
  Integrator integrator = Integrator::Cvode;
  Method method = Method::Adams;
  /// NaN: the method's default, tight enough for 1e-9 agreement with the exact
  /// discretization over 2000 frames: 1e-10 for Adams, 1e-12 for BDF (whose local error
  /// estimate lets more error through at the same tolerance: measured 7.8e-9 at 1e-10).
  double rtol = std::numeric_limits<double>::quiet_NaN();
  /// NaN: rtol / 100.
  double atol = std::numeric_limits<double>::quiet_NaN();
  /// CVODE with SUNDIALS' own serial vector kernels instead of the project's optimised
  /// copies (which must give bit-identical trajectories; tests compare the two).
  bool sundials_vector_ops = false;

  double effective_rtol() const {
    if (!std::isnan(rtol)) return rtol;
    return method == Method::Adams ? 1e-10 : 1e-12;
  }
  double effective_atol() const { return std::isnan(atol) ? effective_rtol() * 1e-2 : atol; }
};
const char* to_string(SolverSpec::Integrator i);
const char* to_string(SolverSpec::Method m);

/// Everything about one loop.
struct LoopSpec {
  std::string name = "builtin";
  AnalogPatch patch;
  std::vector<ChannelSpec> channels;
  std::vector<FunctionSpec> functions;
  TimingSpec timing;
  UpdateSpec update;
  AdcSpec adc;
  DacSpec dac;
  InputSpec input;
  SolverSpec solver;
  TrimSpec trim;
  /// The ideal second-order parameters when the loop is the paper's (built-in) loop;
  /// NaN for other loops. Reporting only: the emulator and the theory never read them.
  double a = std::numeric_limits<double>::quiet_NaN();
  double zeta = std::numeric_limits<double>::quiet_NaN();

  double frame() const { return timing.frame_s; }
  /// The effective DAC delay (T when unset).
  double dac_delay() const { return std::isnan(timing.dac_delay_s) ? timing.frame_s : timing.dac_delay_s; }
  /// The effective update horizon h (0 when updating is off).
  double horizon() const;
  /// Number of frames run: floor(duration / T), from an integer count.
  std::int64_t frames() const;
  /// Sample offset of channel k within a frame.
  double sample_offset(std::size_t k) const {
    return adc.sample_hold ? 0.0 : static_cast<double>(k) * adc.conversion_time_s;
  }
};

/// Checks a LoopSpec for consistency; throws InputError naming the flag (or loop-file key)
/// and the problem: dimensions, positive durations, frame <= duration, delays, bits, ...
void validate(const LoopSpec& spec);

}  // namespace hybridsim
