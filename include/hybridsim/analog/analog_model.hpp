#pragma once
// The analog side as the emulator and the theory both see it: the patch augmented with
// the states of the filtered differentiators, the forcing f(t), and the linear map from
// the analog state to what each ADC channel is fed (v, or v + h v' when rate updating).
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// Augmented analog model derived from a LoopSpec. States: the patch's n states, then
/// (filtered updating only) one differentiator state w_k per channel, w_k' = (v_k - w_k)/T_f,
/// whose derivative w_k' is the bandwidth-limited v_k' = s/(1 + T_f s) v_k.
/// A loop with equations evaluates them (and its expression channels) with its own
/// EquationEvaluator: one model per thread.
class AnalogModel {
 public:
  explicit AnalogModel(const LoopSpec& spec);

  std::size_t states() const { return n_aug_; }  ///< augmented state count
  std::size_t patch_states() const { return n_; }
  std::size_t dacs() const { return m_; }
  std::size_t channels() const { return C0_.rows(); }
  bool linear() const { return !rhs_ && !eq_; }

  /// A loop's equations gave NaN or inf (derivative() or channel_value()): what, when and
  /// with which values. The first failure is kept.
  bool failed() const { return eq_ && eq_->failed(); }
  std::string failure() const { return eq_ ? eq_->failure() : std::string(); }

  /// The augmented linear form x' = A x + B u + E f (the linearisation when nonlinear).
  const Eigen::MatrixXd& A() const { return A_; }
  const Eigen::MatrixXd& B() const { return B_; }
  const Eigen::VectorXd& E() const { return E_; }
  /// ADC feed: s = C0 x + h C1 x' (C1 = 0 and h = 0 without analog/filtered updating).
  const Eigen::MatrixXd& C0() const { return C0_; }
  const Eigen::MatrixXd& C1() const { return C1_; }
  double analog_horizon() const { return h_; }

  /// Initial augmented state x(0+): the patch's initial values plus an impulse input's
  /// jump, filter states at rest on their channel's initial value.
  const Eigen::VectorXd& initial_state() const { return x0_; }

  /// The forcing f(t) (an impulse is folded into initial_state and reads 0 here).
  double input(double t) const;

  /// xdot = derivative at (t, x, u); x of size states(), u of size dacs(). With equations,
  /// a non-finite result sets failed().
  void derivative(double t, const double* x, const double* u, double* xdot) const;

  /// Signal fed to ADC channel k given the state and its derivative.
  double adc_feed(std::size_t k, const double* x, const double* xdot) const;
  /// The channel's own variable v_k = row . x (before updating).
  double channel_value(std::size_t k, const double* x) const;

 private:
  std::size_t n_, n_aug_, m_;
  Eigen::MatrixXd A_, B_, C0_, C1_;
  Eigen::VectorXd E_, x0_;
  NonlinearRhs rhs_;
  // Mutable: evaluating writes the evaluator's variables, not the model.
  mutable std::unique_ptr<EquationEvaluator> eq_;
  std::vector<bool> expr_channel_;
  mutable std::vector<double> scratch_;  // x +- delta x' for an expression channel's v'
  double directional(std::size_t k, const double* x, const double* xdot) const;
  double tf_ = 0, h_ = 0;
  InputSpec input_;
  // Row-major copies for the allocation-free hot path.
  std::vector<double> a_rm_, b_rm_, c0_rm_, c1_rm_;
};

}  // namespace hybridsim
