#include "hybridsim/spec/loop_digest.hpp"

#include <cstdio>
#include <cstring>

namespace hybridsim {

namespace {

/// FNV-1a over typed fields. Every variable-length part is preceded by its length, so
/// that moving a value from one part to the next changes the digest.
class Fnv {
 public:
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) {
      h_ ^= b[i];
      h_ *= 0x100000001b3ULL;
    }
  }
  void u64(std::uint64_t v) { bytes(&v, sizeof v); }
  void f64(double v) {
    if (v == 0) v = 0;  // -0 and +0 are the same setting
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    u64(bits);
  }
  void str(const std::string& s) {
    u64(s.size());
    bytes(s.data(), s.size());
  }
  void matrix(const Eigen::MatrixXd& m) {
    u64(static_cast<std::uint64_t>(m.rows()));
    u64(static_cast<std::uint64_t>(m.cols()));
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      for (Eigen::Index j = 0; j < m.cols(); ++j) f64(m(i, j));
  }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

}  // namespace

std::uint64_t loop_digest(const LoopSpec& s) {
  Fnv h;
  // Version 2: the states' initial values and the duration left out (the plant's own).
  h.str("hybridsim loop digest 2");  // the serialisation's version
  h.u64(s.patch.states.size());
  for (const auto& st : s.patch.states) h.str(st.name);
  h.matrix(s.patch.A);
  h.matrix(s.patch.B);
  h.matrix(s.patch.E);
  h.u64(s.channels.size());
  for (const auto& c : s.channels) {
    h.str(c.name);
    h.matrix(c.row);
  }
  h.u64(s.functions.size());
  for (const auto& f : s.functions) {
    h.str(f.table.name());
    h.u64(f.table.axes().size());
    for (const auto& ax : f.table.axes()) {
      h.str(ax.name);
      h.u64(ax.breakpoints.size());
      for (double b : ax.breakpoints) h.f64(b);
    }
    h.u64(f.table.values().size());
    for (double v : f.table.values()) h.f64(v);
    h.u64(static_cast<std::uint64_t>(f.table.extrapolation()));
    h.u64(f.inputs.size());
    for (std::size_t k : f.inputs) h.u64(k);
  }
  h.f64(s.timing.frame_s);
  h.f64(s.dac_delay());
  h.u64(s.update.enabled);
  if (s.update.enabled) {
    h.u64(static_cast<std::uint64_t>(s.update.derivative));
    h.f64(s.horizon());
    h.f64(s.update.tf_s);
  }
  h.u64(s.adc.sample_hold);
  h.f64(s.adc.conversion_time_s);
  h.u64(static_cast<std::uint64_t>(s.adc.bits));
  h.f64(s.adc.range);
  h.f64(s.adc.noise_rms);
  h.u64(s.adc.seed);
  h.u64(static_cast<std::uint64_t>(s.dac.bits));
  h.f64(s.dac.range);
  return h.value();
}

std::string loop_digest_hex(const LoopSpec& spec) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(loop_digest(spec)));
  return buf;
}

}  // namespace hybridsim
