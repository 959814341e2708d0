#include "hybridsim/analog/analog_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hybridsim {

namespace {
std::vector<double> row_major(const Eigen::MatrixXd& M) {
  std::vector<double> v(static_cast<std::size_t>(M.size()));
  for (long i = 0; i < M.rows(); ++i)
    for (long j = 0; j < M.cols(); ++j) v[static_cast<std::size_t>(i * M.cols() + j)] = M(i, j);
  return v;
}
}  // namespace

AnalogModel::AnalogModel(const LoopSpec& spec)
    : n_(spec.patch.n()), m_(spec.patch.m()), rhs_(spec.patch.rhs), input_(spec.input) {
  const std::size_t nch = spec.channels.size();
  const bool filtered = spec.update.enabled && spec.update.derivative == Derivative::Filtered;
  const bool analog = spec.update.enabled && spec.update.derivative == Derivative::Analog;
  n_aug_ = n_ + (filtered ? nch : 0);
  const long N = static_cast<long>(n_aug_), n = static_cast<long>(n_);

  A_ = Eigen::MatrixXd::Zero(N, N);
  B_ = Eigen::MatrixXd::Zero(N, static_cast<long>(m_));
  E_ = Eigen::VectorXd::Zero(N);
  A_.topLeftCorner(n, n) = spec.patch.A;
  B_.topRows(n) = spec.patch.B;
  E_.head(n) = spec.patch.E;

  C0_ = Eigen::MatrixXd::Zero(static_cast<long>(nch), N);
  C1_ = Eigen::MatrixXd::Zero(static_cast<long>(nch), N);
  for (std::size_t k = 0; k < nch; ++k) C0_.row(static_cast<long>(k)).head(n) = spec.channels[k].row;

  if (filtered) {
    tf_ = spec.update.tf_s;
    for (std::size_t k = 0; k < nch; ++k) {
      const long w = n + static_cast<long>(k);
      A_.row(w).head(n) = spec.channels[k].row / tf_;
      A_(w, w) = -1.0 / tf_;
      C1_(static_cast<long>(k), w) = 1.0;  // w' is the filtered derivative
    }
  } else if (analog) {
    C1_ = C0_;  // v' = row . x'
  }
  h_ = (filtered || analog) ? spec.horizon() : 0.0;

  x0_ = Eigen::VectorXd::Zero(N);
  for (long i = 0; i < n; ++i) x0_(i) = spec.patch.states[static_cast<std::size_t>(i)].initial;
  if (spec.input.kind == InputSpec::Kind::Impulse) x0_.head(n) += spec.input.amplitude * spec.patch.E;
  if (filtered)
    for (std::size_t k = 0; k < nch; ++k)
      x0_(n + static_cast<long>(k)) = spec.channels[k].row.dot(x0_.head(n));

  a_rm_ = row_major(A_);
  b_rm_ = row_major(B_);
  c0_rm_ = row_major(C0_);
  c1_rm_ = row_major(C1_);
  // After the row-major copies: channel_value() of a linear channel reads them.
  if (spec.patch.equations) {
    eq_ = std::make_unique<EquationEvaluator>(spec.patch.equations, spec.frame());
    expr_channel_.resize(nch);
    for (std::size_t k = 0; k < nch; ++k) expr_channel_[k] = spec.patch.equations->channel_is_expression(k);
    scratch_.assign(n_aug_, 0.0);
    if (filtered)
      for (std::size_t k = 0; k < nch; ++k) x0_(n + static_cast<long>(k)) = channel_value(k, x0_.data());
  }
}

double AnalogModel::input(double t) const {
  switch (input_.kind) {
    case InputSpec::Kind::Step:
      return t >= 0 ? input_.amplitude : 0.0;
    case InputSpec::Kind::Sine:
      return input_.amplitude * std::sin(input_.freq_rad_s * t);
    case InputSpec::Kind::Initial:
    case InputSpec::Kind::Impulse:
      return 0.0;
  }
  return 0.0;
}

void AnalogModel::derivative(double t, const double* x, const double* u, double* xdot) const {
  const double f = input(t);
  std::size_t first_linear_row = 0;
  if (eq_) {
    eq_->rhs(t, x, u, f, xdot);
    // The differentiator rows from the channels' own (possibly nonlinear) values.
    for (std::size_t k = n_; k < n_aug_; ++k) xdot[k] = (channel_value(k - n_, x) - x[k]) / tf_;
    return;
  }
  if (rhs_) {
    rhs_(t, x, u, f, xdot);
    first_linear_row = n_;  // the filter rows stay linear
  }
  for (std::size_t i = first_linear_row; i < n_aug_; ++i) {
    const double* a = &a_rm_[i * n_aug_];
    const double* b = &b_rm_[i * m_];
    double s = E_[static_cast<long>(i)] * f;
    for (std::size_t j = 0; j < n_aug_; ++j) s += a[j] * x[j];
    for (std::size_t j = 0; j < m_; ++j) s += b[j] * u[j];
    xdot[i] = s;
  }
}

double AnalogModel::channel_value(std::size_t k, const double* x) const {
  if (eq_ && expr_channel_[k]) {
    double v = 0;
    eq_->channel(k, 0.0, x, v);
    return v;
  }
  const double* c = &c0_rm_[k * n_aug_];
  double s = 0;
  for (std::size_t j = 0; j < n_aug_; ++j) s += c[j] * x[j];
  return s;
}

double AnalogModel::adc_feed(std::size_t k, const double* x, const double* xdot) const {
  double s = channel_value(k, x);
  if (h_ != 0.0) {
    if (eq_ && expr_channel_[k] && tf_ == 0.0) return s + h_ * directional(k, x, xdot);
    const double* c = &c1_rm_[k * n_aug_];
    double d = 0;
    for (std::size_t j = 0; j < n_aug_; ++j) d += c[j] * xdot[j];
    s += h_ * d;
  }
  return s;
}

}  // namespace hybridsim

namespace hybridsim {

// v' = grad(v) . x' of an expression channel as the central difference of v along x':
// [v(x + delta x') - v(x - delta x')] / (2 delta), with delta such that no state moves by
// more than cbrt(eps) max(|x_i|, 1) (the step that balances the O(delta^2) truncation
// against rounding, relative error about 1e-11). Two evaluations, no allocation.
double AnalogModel::directional(std::size_t k, const double* x, const double* xdot) const {
  constexpr double kCbrtEps = 6.055454452393343e-06;
  double delta = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n_; ++i)
    if (xdot[i] != 0.0) delta = std::min(delta, kCbrtEps * std::max(std::abs(x[i]), 1.0) / std::abs(xdot[i]));
  if (!std::isfinite(delta)) return 0.0;
  for (std::size_t i = 0; i < n_; ++i) scratch_[i] = x[i] + delta * xdot[i];
  double hi = 0, lo = 0;
  eq_->channel(k, 0.0, scratch_.data(), hi);
  for (std::size_t i = 0; i < n_; ++i) scratch_[i] = x[i] - delta * xdot[i];
  eq_->channel(k, 0.0, scratch_.data(), lo);
  return (hi - lo) / (2 * delta);
}

}  // namespace hybridsim
