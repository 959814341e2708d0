#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "hybridsim/errors.hpp"
#include "hybridsim/integrator.hpp"

namespace hybridsim {
namespace {

// z = [x (analog, N) ; u (held DAC values, m) ; g (input generator)], z' = M z with
// u' = 0 and g generating f(t) = amplitude * g_0: constant for a step, [sin, cos] for a
// sine. Between events z(t + tau) = exp(M tau) z(t) exactly.
class ExactIntegrator final : public AnalogIntegrator {
 public:
  ExactIntegrator(const AnalogModel& model, const LoopSpec& spec, const FrameSchedule& schedule) {
    if (!model.linear()) throw InputError("--integrator: exact needs a linear patch");
    N_ = model.states();
    m_ = model.dacs();
    std::size_t ng = 0;
    const auto kind = spec.input.kind;
    if (kind == InputSpec::Kind::Step) ng = 1;
    if (kind == InputSpec::Kind::Sine) ng = 2;
    Z_ = N_ + m_ + ng;
    const long N = static_cast<long>(N_), m = static_cast<long>(m_), Z = static_cast<long>(Z_);
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(Z, Z);
    M.topLeftCorner(N, N) = model.A();
    M.block(0, N, N, m) = model.B();
    if (ng > 0) M.block(0, N + m, N, 1) = spec.input.amplitude * model.E();
    if (kind == InputSpec::Kind::Sine) {
      const double w = spec.input.freq_rad_s;
      M(N + m, N + m + 1) = w;   // (sin)' = w cos
      M(N + m + 1, N + m) = -w;  // (cos)' = -w sin
    }
    M_ = M;
    g0_.assign(ng, 0.0);
    if (kind == InputSpec::Kind::Step) g0_[0] = 1.0;
    if (kind == InputSpec::Kind::Sine) g0_[1] = 1.0;

    for (std::size_t i = 0; i < schedule.instants().size(); ++i) {
      const Eigen::MatrixXd P = (M * schedule.segment(i)).exp();
      std::vector<double> rm(Z_ * Z_);
      for (long r = 0; r < Z; ++r)
        for (long c = 0; c < Z; ++c) rm[static_cast<std::size_t>(r * Z + c)] = P(r, c);
      phi_.push_back(std::move(rm));
    }
    z_.assign(Z_, 0.0);
    tmp_.assign(Z_, 0.0);
    multiply_ = pick_multiply(Z_);
  }

  void start(double t0, const double* x0, const double* u) override {
    for (std::size_t i = 0; i < N_; ++i) z_[i] = x0[i];
    for (std::size_t j = 0; j < m_; ++j) z_[N_ + j] = u[j];
    // The generator state at t0 = 0 (runs always start at 0).
    for (std::size_t k = 0; k < g0_.size(); ++k) z_[N_ + m_ + k] = g0_[k];
    t_ = t0;
  }

  void advance(double t, std::size_t segment) override {
    if (segment == kAnySegment) {
      if (t <= t_) return;
      // An arbitrary interval: its exponential now (real-time wake-time samples only).
      const long Z = static_cast<long>(Z_);
      const Eigen::MatrixXd P = (M_ * (t - t_)).exp();
      for (long r = 0; r < Z; ++r) {
        double s = 0;
        for (long c = 0; c < Z; ++c) s += P(r, c) * z_[static_cast<std::size_t>(c)];
        tmp_[static_cast<std::size_t>(r)] = s;
      }
      z_.swap(tmp_);
      t_ = t;
      return;
    }
    multiply_(phi_[segment].data(), z_.data(), tmp_.data(), Z_);
    z_.swap(tmp_);
    t_ = t;
  }

  void set_dac(const double* u) override {
    for (std::size_t j = 0; j < m_; ++j) z_[N_ + j] = u[j];
    ++restarts_;
    last_restart_t_ = t_;
  }

  const double* state() const override { return z_.data(); }
  const double* dac() const override { return z_.data() + N_; }
  double time() const override { return t_; }
  IntegratorStats stats() const override {
    IntegratorStats s;
    s.restarts = restarts_;
    s.last_restart_t = last_restart_t_;
    return s;
  }

 private:
  using Multiply = void (*)(const double*, const double*, double*, std::size_t);
  // Small loops (the paper's loop has Z = 3) run at a fixed size the compiler unrolls.
  template <std::size_t Z>
  static void multiply_fixed(const double* P, const double* z, double* out, std::size_t) {
    for (std::size_t r = 0; r < Z; ++r) {
      double s = 0;
      for (std::size_t c = 0; c < Z; ++c) s += P[r * Z + c] * z[c];
      out[r] = s;
    }
  }
  static void multiply_any(const double* P, const double* z, double* out, std::size_t Z) {
    for (std::size_t r = 0; r < Z; ++r) {
      double s = 0;
      for (std::size_t c = 0; c < Z; ++c) s += P[r * Z + c] * z[c];
      out[r] = s;
    }
  }
  static Multiply pick_multiply(std::size_t Z) {
    switch (Z) {
      case 2: return &multiply_fixed<2>;
      case 3: return &multiply_fixed<3>;
      case 4: return &multiply_fixed<4>;
      case 5: return &multiply_fixed<5>;
      case 6: return &multiply_fixed<6>;
      case 7: return &multiply_fixed<7>;
      case 8: return &multiply_fixed<8>;
      default: return &multiply_any;
    }
  }

  Multiply multiply_ = &multiply_any;
  std::size_t N_ = 0, m_ = 0, Z_ = 0;
  std::vector<std::vector<double>> phi_;
  Eigen::MatrixXd M_;
  std::vector<double> z_, tmp_, g0_;
  double t_ = 0;
  std::uint64_t restarts_ = 0;
  double last_restart_t_ = -1;
};

}  // namespace

std::unique_ptr<AnalogIntegrator> make_exact_integrator(const AnalogModel& model, const LoopSpec& spec,
                                                        const FrameSchedule& schedule) {
  return std::make_unique<ExactIntegrator>(model, spec, schedule);
}

}  // namespace hybridsim
