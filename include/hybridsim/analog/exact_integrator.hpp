#pragma once
// The exact integrator's class, internal to the library: the emulator's frame loop sees
// it whole so that the per-frame work (one small matrix-vector product per schedule
// segment, one dot product per ADC channel) is inlined at a size fixed at compile time.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "hybridsim/analog/integrator.hpp"

namespace hybridsim {

/// z = [x (analog, N) ; g (input generator) ; u (held DAC values, m)], z' = M z with
/// u' = 0 and g generating f(t) = amplitude * g_0: constant for a step, [sin, cos] for a
/// sine. Between events z(t + tau) = exp(M tau) z(t) exactly. The held values come last:
/// their rows of exp(M tau) are the identity, so only the first R = N + |g| rows move
/// and only those are multiplied. What the ADC reads is linear in z too: v_k = c_k . z
/// and v_k + h v_k' = (c_k + h c1_k M) . z, so a sample is one dot product per channel.
class ExactIntegrator final : public AnalogIntegrator {
 public:
  ExactIntegrator(const AnalogModel& model, const LoopSpec& spec, const FrameSchedule& schedule);

  void start(double t0, const double* x0, const double* u) override;
  void advance(double t, std::size_t segment) override {
    if (segment == kAnySegment) return advance_any(t);
    multiply(&phi_[segment * R_ * Z_], R_, Z_);
    t_ = t;
  }
  void set_dac(const double* u) override { hold(u, R_, m_); }
  void read_channels(const std::size_t* channels, std::size_t count, double* raw, double* feed) override {
    read_rows(channels, count, raw, feed, Z_, [](std::size_t, double, double) {});
  }
  const double* state() const override { return z_.data(); }
  const double* dac() const override { return z_.data() + R_; }
  double time() const override { return t_; }
  IntegratorStats stats() const override;

  /// Size of z, and how many of its rows move (all but the held DAC values).
  std::size_t size() const { return Z_; }
  std::size_t moving() const { return R_; }

  /// advance() and read_channels() with the sizes known at compile time (Z == size(),
  /// R == moving()): the same arithmetic in the same order, so bit-identical, but unrolled.
  template <std::size_t Z, std::size_t R>
  void advance_fixed(double t, std::size_t segment) {
    multiply_fixed<Z, R>(&phi_[segment * R * Z]);
    t_ = t;
  }
  template <std::size_t Z, std::size_t R>
  void set_dac_fixed(const double* u) {
    hold(u, R, Z - R);
  }
  /// read_channels() at the compile-time size, handing each channel's values to
  /// latch(i, raw, feed) as well, straight from registers.
  template <std::size_t Z, class Latch>
  void read_channels_fixed(const std::size_t* channels, std::size_t count, double* raw, double* feed,
                           Latch&& latch) {
    read_rows(channels, count, raw, feed, Z, latch);
  }

 private:
  [[gnu::always_inline]] inline void hold(const double* u, std::size_t R, std::size_t m) {
    double* held = z_.data() + R;
    for (std::size_t j = 0; j < m; ++j) held[j] = u[j];
    ++restarts_;
    last_restart_t_ = t_;
  }
  /// c . z over Z terms, the first term starting the sum (no 0 + ... add).
  [[gnu::always_inline]] static inline double dot(const double* c, const double* z, std::size_t Z) {
    double s = c[0] * z[0];
    for (std::size_t j = 1; j < Z; ++j) s += c[j] * z[j];
    return s;
  }
  // The moving rows: z[0:R] <- P z with P R x Z. At compile-time sizes the products stay
  // in a local array (registers) until all rows are done; the runtime sizes go through
  // tmp_. The same sums in the same order.
  [[gnu::always_inline]] static inline void product(const double* P, const double* z, double* out,
                                                    std::size_t R, std::size_t Z) {
    for (std::size_t r = 0; r < R; ++r) out[r] = dot(P + r * Z, z, Z);
  }
  [[gnu::always_inline]] inline void multiply(const double* P, std::size_t R, std::size_t Z) {
    product(P, z_.data(), tmp_.data(), R, Z);
    for (std::size_t r = 0; r < R; ++r) z_[r] = tmp_[r];
  }
  template <std::size_t Z, std::size_t R>
  [[gnu::always_inline]] inline void multiply_fixed(const double* P) {
    double out[R];
    product(P, z_.data(), out, R, Z);
    for (std::size_t r = 0; r < R; ++r) z_[r] = out[r];
  }
  template <class Latch>
  [[gnu::always_inline]] inline void read_rows(const std::size_t* channels, std::size_t count, double* raw,
                                               double* feed, std::size_t Z, Latch&& latch) const {
    const double* z = z_.data();
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t k = channels[i];
      // A channel that reads one state (most do) takes it as is: a dot product here would
      // lengthen the loop's feedback path by a multiply and Z - 1 adds.
      const std::size_t u = unit_[k];
      const double s = u != kDense ? z[u] : dot(&raw_rows_[k * Z], z, Z);
      const double v = updating_ ? dot(&feed_rows_[k * Z], z, Z) : s;
      raw[i] = s;
      feed[i] = v;
      latch(i, s, v);
    }
  }
  void advance_any(double t);

  std::size_t N_ = 0, m_ = 0, Z_ = 0, R_ = 0;
  bool updating_ = false;                     // analog or filtered rate updating: feed != raw
  std::vector<double> phi_;                   // exp(M segment_i)'s moving rows, row-major, one after another
  std::vector<double> raw_rows_, feed_rows_;  // per channel, Z each
  static constexpr std::size_t kDense = static_cast<std::size_t>(-1);
  std::vector<std::size_t> unit_;  // per channel: j when its raw row is e_j, else kDense
  Eigen::MatrixXd M_;
  std::vector<double> z_, tmp_, g0_;
  double t_ = 0;
  std::uint64_t restarts_ = 0;
  double last_restart_t_ = -1;
};

}  // namespace hybridsim
