#include "hybridsim/analog/exact_integrator.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim {

ExactIntegrator::ExactIntegrator(const AnalogModel& model, const LoopSpec& spec,
                                 const FrameSchedule& schedule) {
  if (!model.linear()) throw InputError("--integrator: exact needs a linear patch");
  N_ = model.states();
  m_ = model.dacs();
  std::size_t ng = 0;
  const auto kind = spec.input.kind;
  if (kind == InputSpec::Kind::Step) ng = 1;
  if (kind == InputSpec::Kind::Sine) ng = 2;
  Z_ = N_ + m_ + ng;
  R_ = N_ + ng;
  const long N = static_cast<long>(N_), m = static_cast<long>(m_), Z = static_cast<long>(Z_);
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(Z, Z);
  M.topLeftCorner(N, N) = model.A();
  const long G = N, U = N + static_cast<long>(ng);  // where g and u start in z
  M.block(0, U, N, m) = model.B();
  if (ng > 0) M.block(0, G, N, 1) = spec.input.amplitude * model.E();
  if (kind == InputSpec::Kind::Sine) {
    const double w = spec.input.freq_rad_s;
    M(G, G + 1) = w;   // (sin)' = w cos
    M(G + 1, G) = -w;  // (cos)' = -w sin
  }
  M_ = M;
  g0_.assign(ng, 0.0);
  if (kind == InputSpec::Kind::Step) g0_[0] = 1.0;
  if (kind == InputSpec::Kind::Sine) g0_[1] = 1.0;

  for (std::size_t i = 0; i < schedule.instants().size(); ++i) {
    const Eigen::MatrixXd P = (M * schedule.segment(i)).exp();
    for (long r = 0; r < U; ++r)
      for (long c = 0; c < Z; ++c) phi_.push_back(P(r, c));
  }

  // The ADC rows over z: v = C0 x and v' = C1 x' = C1 (M z)_x, the derivative seeing the
  // DAC value held and the input generator's f(t).
  const std::size_t K = model.channels();
  const double h = model.analog_horizon();
  updating_ = h != 0.0;
  const Eigen::MatrixXd raw = model.C0();
  const Eigen::MatrixXd rate = model.C1() * M.topRows(N);
  raw_rows_.assign(K * Z_, 0.0);
  feed_rows_.assign(K * Z_, 0.0);
  for (std::size_t k = 0; k < K; ++k) {
    const long kk = static_cast<long>(k);
    for (long j = 0; j < Z; ++j) {
      const double c = j < N ? raw(kk, j) : 0.0;
      raw_rows_[k * Z_ + static_cast<std::size_t>(j)] = c;
      feed_rows_[k * Z_ + static_cast<std::size_t>(j)] = c + h * rate(kk, j);
    }
  }
  unit_.assign(K, kDense);
  for (std::size_t k = 0; k < K; ++k) {
    std::size_t ones = 0, nonzero = 0, at = 0;
    for (std::size_t j = 0; j < Z_; ++j) {
      const double c = raw_rows_[k * Z_ + j];
      nonzero += c != 0.0;
      if (c == 1.0) ++ones, at = j;
    }
    if (ones == 1 && nonzero == 1) unit_[k] = at;
  }
  z_.assign(Z_, 0.0);
  tmp_.assign(Z_, 0.0);
}

void ExactIntegrator::start(double t0, const double* x0, const double* u) {
  for (std::size_t i = 0; i < N_; ++i) z_[i] = x0[i];
  // The generator state at t0 = 0 (runs always start at 0).
  for (std::size_t k = 0; k < g0_.size(); ++k) z_[N_ + k] = g0_[k];
  for (std::size_t j = 0; j < m_; ++j) z_[R_ + j] = u[j];
  t_ = t0;
}

void ExactIntegrator::advance_any(double t) {
  if (t <= t_) return;
  // An arbitrary interval: its exponential now (real-time wake-time samples only).
  const Eigen::MatrixXd P = (M_ * (t - t_)).exp();
  std::vector<double> rm(R_ * Z_);
  for (std::size_t r = 0; r < R_; ++r)
    for (std::size_t c = 0; c < Z_; ++c) rm[r * Z_ + c] = P(static_cast<long>(r), static_cast<long>(c));
  multiply(rm.data(), R_, Z_);
  t_ = t;
}

IntegratorStats ExactIntegrator::stats() const {
  IntegratorStats s;
  s.restarts = restarts_;
  s.last_restart_t = last_restart_t_;
  return s;
}

std::unique_ptr<AnalogIntegrator> make_exact_integrator(const AnalogModel& model, const LoopSpec& spec,
                                                        const FrameSchedule& schedule) {
  return std::make_unique<ExactIntegrator>(model, spec, schedule);
}

}  // namespace hybridsim
