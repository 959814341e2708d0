#pragma once
// The exact integrator's class, internal to the library: the emulator's frame loop sees
// it whole so that the per-frame work (one small matrix-vector product per schedule
// segment, one dot product per ADC channel) is inlined at a size fixed at compile time.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Dense>

#include "hybridsim/integrator.hpp"

namespace hybridsim {

/// z = [x (analog, N) ; u (held DAC values, m) ; g (input generator)], z' = M z with
/// u' = 0 and g generating f(t) = amplitude * g_0: constant for a step, [sin, cos] for a
/// sine. Between events z(t + tau) = exp(M tau) z(t) exactly. What the ADC reads is
/// linear in z too: v_k = c_k . z and v_k + h v_k' = (c_k + h c1_k M) . z, so a sample
/// is one dot product per channel.
class ExactIntegrator final : public AnalogIntegrator {
 public:
  ExactIntegrator(const AnalogModel& model, const LoopSpec& spec, const FrameSchedule& schedule);

  void start(double t0, const double* x0, const double* u) override;
  void advance(double t, std::size_t segment) override {
    if (segment == kAnySegment) return advance_any(t);
    multiply(&phi_[segment * Z_ * Z_], Z_);
    t_ = t;
  }
  void set_dac(const double* u) override {
    double* held = z_.data() + N_;
    if (m_ == 1) {
      held[0] = u[0];  // most loops have one DAC: no loop set-up
    } else {
      for (std::size_t j = 0; j < m_; ++j) held[j] = u[j];
    }
    ++restarts_;
    last_restart_t_ = t_;
  }
  void read_channels(const std::size_t* channels, std::size_t count, double* raw, double* feed) override {
    read_rows(channels, count, raw, feed, Z_);
  }
  const double* state() const override { return z_.data(); }
  const double* dac() const override { return z_.data() + N_; }
  double time() const override { return t_; }
  IntegratorStats stats() const override;

  /// Size of z.
  std::size_t size() const { return Z_; }

  /// advance() and read_channels() with the size of z known at compile time (Z ==
  /// size()): the same arithmetic in the same order, so bit-identical, but unrolled.
  template <std::size_t Z>
  void advance_fixed(double t, std::size_t segment) {
    multiply_fixed<Z>(&phi_[segment * Z * Z]);
    t_ = t;
  }
  template <std::size_t Z>
  void read_channels_fixed(const std::size_t* channels, std::size_t count, double* raw, double* feed) {
    read_rows(channels, count, raw, feed, Z);
  }

 private:
  // z <- P z. At a compile-time Z the products stay in a local array (registers) until
  // all rows are done; the runtime size goes through tmp_. The same sums in the same order.
  [[gnu::always_inline]] static inline void product(const double* P, const double* z, double* out, std::size_t Z) {
    for (std::size_t r = 0; r < Z; ++r) {
      double s = 0;
      for (std::size_t c = 0; c < Z; ++c) s += P[r * Z + c] * z[c];
      out[r] = s;
    }
  }
  [[gnu::always_inline]] inline void multiply(const double* P, std::size_t Z) {
    product(P, z_.data(), tmp_.data(), Z);
    for (std::size_t r = 0; r < Z; ++r) z_[r] = tmp_[r];
  }
  template <std::size_t Z>
  [[gnu::always_inline]] inline void multiply_fixed(const double* P) {
    double out[Z];
    product(P, z_.data(), out, Z);
    for (std::size_t r = 0; r < Z; ++r) z_[r] = out[r];
  }
  [[gnu::always_inline]] inline void read_rows(const std::size_t* channels, std::size_t count, double* raw,
                                               double* feed, std::size_t Z) const {
    const double* z = z_.data();
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t k = channels[i];
      const double* c = &raw_rows_[k * Z];
      double s = 0;
      for (std::size_t j = 0; j < Z; ++j) s += c[j] * z[j];
      raw[i] = s;
      if (updating_) {
        const double* f = &feed_rows_[k * Z];
        double v = 0;
        for (std::size_t j = 0; j < Z; ++j) v += f[j] * z[j];
        feed[i] = v;
      } else {
        feed[i] = s;
      }
    }
  }
  void advance_any(double t);

  std::size_t N_ = 0, m_ = 0, Z_ = 0;
  bool updating_ = false;                 // analog or filtered rate updating: feed != raw
  std::vector<double> phi_;  // exp(M segment_i), row-major, one after another
  std::vector<double> raw_rows_, feed_rows_;  // per channel, Z each
  Eigen::MatrixXd M_;
  std::vector<double> z_, tmp_, g0_;
  double t_ = 0;
  std::uint64_t restarts_ = 0;
  double last_restart_t_ = -1;
};

}  // namespace hybridsim
