#pragma once
// One instantiated FMU: what a loop file asks of it (FmuSetup: parameters, the inputs the
// DACs and f(t) drive, the variables the channels read) and the standard's calls that
// evaluate it as an analog patch x' = g(t, x, u, f). Not thread-safe: one instance per
// analog model, i.e. per thread. Evaluation does not allocate.
#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hybridsim/fmi/fmu_model.hpp"

namespace hybridsim::fmi {

/// A parameter value set before initialisation: every element of variables[var], row-major.
struct ParameterSetting {
  std::size_t var = 0;
  std::vector<double> values;
};

/// What a loop file's "fmu" section asks of an FMU. Immutable once built (shared).
struct FmuSetup {
  std::shared_ptr<const FmuModel> model;
  std::vector<ParameterSetting> parameters;
  /// The input each DAC drives, in DAC order (none: that DAC drives nothing, e.g. to
  /// watch an FMU without inputs).
  std::vector<std::optional<FmuElement>> inputs;
  std::optional<FmuElement> forcing;  ///< driven by f(t) (the loop file's "input")
  std::vector<FmuElement> channels;   ///< read by the ADC channels, in channel order
};

/// An instance in continuous-time mode after initialisation.
class FmuInstance {
 public:
  /// Instantiates, sets the parameters, initialises (event mode, then continuous-time
  /// mode). Throws FmuError when a call fails (naming it and the FMU's log message) or the
  /// FMU asks for a time event or terminates during initialisation.
  explicit FmuInstance(std::shared_ptr<const FmuSetup> setup);
  ~FmuInstance();
  FmuInstance(const FmuInstance&) = delete;
  FmuInstance& operator=(const FmuInstance&) = delete;

  std::size_t states() const { return nx_; }
  /// The continuous states after initialisation (the FMU's own initial values).
  const std::vector<double>& initial_states() const { return x_init_; }

  /// xdot = the state derivatives at time t, states x, DAC outputs u, forcing f. False when
  /// a call does not return OK or Warning (error() says which and the FMU's message).
  bool derivatives(double t, const double* x, const double* u, double f, double* xdot);
  /// The value of channel k's variable at states x (inputs and time as last given).
  bool channel(std::size_t k, const double* x, double& value);
  /// The value of any real element at states x (inputs as last given).
  bool value(const FmuElement& e, const double* x, double& v);
  /// Sets the inputs the DACs and f drive (for a value() read at given inputs).
  bool set_inputs(const double* u, double f);

  /// The last failure: "FMU PATH: fmi2GetDerivatives returned Error (message)".
  const std::string& error() const { return error_; }

 private:
  struct Impl;
  bool fail(const char* call, int status);
  bool set_states(const double* x);
  bool read(std::size_t var, double*& values);
  std::shared_ptr<const FmuSetup> setup_;
  std::unique_ptr<Impl> impl_;
  std::size_t nx_ = 0;
  std::vector<double> x_init_;
  std::string error_;
};

}  // namespace hybridsim::fmi
