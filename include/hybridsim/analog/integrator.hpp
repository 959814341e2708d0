#pragma once
// The analog computer's integrators. The emulator drives them interval by interval over
// the frame schedule; the DAC output is constant over each interval, so an integrator
// never steps across a DAC change.
#include <cstddef>
#include <cstdint>
#include <memory>

#include "hybridsim/analog/analog_model.hpp"
#include "hybridsim/spec/frame_schedule.hpp"

namespace hybridsim {

/// Work counters of an integrator.
struct IntegratorStats {
  std::uint64_t steps = 0;      ///< internal solver steps (0 for the exact integrator)
  std::uint64_t rhs_evals = 0;  ///< right-hand-side evaluations
  std::uint64_t restarts = 0;   ///< restarts at DAC changes
  double last_restart_t = -1;   ///< time of the last restart
};

/// advance()'s segment for an arbitrary stop time.
inline constexpr std::size_t kAnySegment = static_cast<std::size_t>(-1);

/// Common interface of the CVODE and the exact (matrix-exponential) integrators.
class AnalogIntegrator {
 public:
  virtual ~AnalogIntegrator() = default;
  /// Starts at t0 from the augmented state x0 with DAC outputs u.
  virtual void start(double t0, const double* x0, const double* u) = 0;
  /// Integrates to absolute time t, the end of schedule segment `segment`, stopping
  /// exactly there. segment = kAnySegment: t is anywhere (not a schedule instant; the
  /// real-time runner's wake-time samples).
  virtual void advance(double t, std::size_t segment) = 0;
  /// The DACs took new values at the current time: restart with them.
  virtual void set_dac(const double* u) = 0;
  /// Augmented analog state at the current time.
  virtual const double* state() const = 0;
  /// DAC outputs the analog side currently sees.
  virtual const double* dac() const = 0;
  /// What ADC channels read at the current time, before any DAC change here: raw[i] is
  /// channel channels[i]'s variable, feed[i] what its ADC is fed (raw, or raw + h v' with
  /// analog or filtered rate updating). The integrator answers because it alone knows
  /// its full state (the exact one carries the DAC and input generator in it).
  virtual void read_channels(const std::size_t* channels, std::size_t count, double* raw, double* feed) = 0;
  virtual double time() const = 0;
  virtual IntegratorStats stats() const = 0;
};

/// CVODE (Adams with fixed-point iteration, or BDF with Newton and a dense solver);
/// stops at every event with CVodeSetStopTime and re-initialises at each DAC change.
std::unique_ptr<AnalogIntegrator> make_cvode_integrator(const AnalogModel& model, const SolverSpec& solver,
                                                        const FrameSchedule& schedule);

/// Exact propagation of a linear patch by the matrix exponential of the patch augmented
/// with the held DAC values and the input generator, one precomputed exponential per
/// schedule segment.
std::unique_ptr<AnalogIntegrator> make_exact_integrator(const AnalogModel& model, const LoopSpec& spec,
                                                        const FrameSchedule& schedule);

}  // namespace hybridsim
