#pragma once
// Analog equations written as text (loop files' "equations"): x_i' = g_i(x, u, t, f, p)
// over the states x, the DAC outputs u (by their function's name), the time t, the input
// f and the parameters p, plus channels that read an expression of the states. Parsed by
// muparser; every name is checked when the file is loaded.
#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace hybridsim {

namespace fmi {
struct FmuSetup;
}

/// The text of a nonlinear analog patch, immutable once loaded (copies of a LoopSpec share
/// it). Each user of it (one per analog model, so one per thread) makes its own
/// EquationEvaluator.
struct EquationModel {
  std::string origin;                                      ///< loop file, for messages
  std::vector<std::string> states;                         ///< patch state order
  std::vector<std::string> dacs;                           ///< function names, DAC order
  std::vector<std::pair<std::string, double>> parameters;  ///< name, value
  std::vector<std::string> rhs;                            ///< one expression per state
  std::vector<std::string> channels;                       ///< per channel; "" = linear row
  std::vector<std::string> rhs_where;                      ///< key path of each rhs, for messages
  /// A loop file's "fmu": the FMU evaluates x' and the channels instead of rhs and channels
  /// (which then hold the FMU variables' names); no parameters (the FMU's are set in it).
  std::shared_ptr<const fmi::FmuSetup> fmu;

  bool channel_is_expression(std::size_t k) const { return k < channels.size() && !channels[k].empty(); }
};

/// Checks that `expr` parses to exactly one value over the model's names; throws
/// InputError "ORIGIN: WHERE: PROBLEM at character N (...)" naming the muparser message.
/// channel: the expression may use only the states and parameters.
void check_expression(const EquationModel& m, const std::string& expr, const std::string& where,
                      bool channel = false);

/// Checks the names of a model: valid identifiers, distinct, not a built-in function or
/// constant, not "t" or "f". `kind_where` names each one's key path. Throws InputError.
void check_names(const std::string& origin, const std::vector<std::pair<std::string, std::string>>& names);

/// Compiled equations over preallocated variables: evaluation does not allocate (the
/// real-time analog thread calls it). Not thread-safe: one evaluator per thread.
class EquationEvaluator {
 public:
  /// `frame_s` turns a failure's time into a frame number in messages.
  EquationEvaluator(std::shared_ptr<const EquationModel> model, double frame_s);
  ~EquationEvaluator();
  EquationEvaluator(const EquationEvaluator&) = delete;
  EquationEvaluator& operator=(const EquationEvaluator&) = delete;

  /// xdot = g(t, x, u, f). False when an equation gives NaN or +-inf: failure() then says
  /// which, when and with what values, and xdot is left as computed.
  bool rhs(double t, const double* x, const double* u, double f, double* xdot);
  /// The same with the parameters replaced by `params` (in model order); for the trim.
  bool rhs_with(double t, const double* x, const double* u, double f, const double* params, double* xdot);
  /// Channel k's expression at x (only when model().channel_is_expression(k)). False when
  /// it is not finite (failure() says so).
  bool channel(std::size_t k, double t, const double* x, double& v);

  const std::string& failure() const { return failure_; }
  void clear_failure() { failure_.clear(); }
  bool failed() const { return !failure_.empty(); }
  const EquationModel& model() const { return *model_; }

 private:
  struct Impl;
  void fail(const std::string& what, double t, double value);
  bool fmu_rhs(double t, const double* x, const double* u, double f, double* xdot);
  void fmu_fail(const std::string& what, double t);
  std::shared_ptr<const EquationModel> model_;
  std::unique_ptr<Impl> impl_;
  double frame_s_;
  std::string failure_;
};

}  // namespace hybridsim
