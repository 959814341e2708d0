#include "hybridsim/theory/theory.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <unsupported/Eigen/MatrixFunctions>

#include "hybridsim/analog/analog_model.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/frame_schedule.hpp"

namespace hybridsim {

ZRoot z_to_s(std::complex<double> z, double T) {
  ZRoot r;
  r.z = z;
  r.abs = std::abs(z);
  r.sigma = std::log(r.abs) / T;
  r.omega = std::atan2(z.imag(), z.real()) / T;
  return r;
}

RootFigures figures_of(double sigma, double omega, double a, double zeta) {
  RootFigures f;
  const double s_abs = std::hypot(sigma, omega);
  f.freq_ratio = omega / (a * std::sqrt(1 - zeta * zeta));
  f.zeta_hat = -sigma / a;
  f.a_hat_ratio = s_abs / a;
  f.zeta_std = -sigma / s_abs;
  return f;
}

std::vector<double> characteristic_polynomial(const TheoryResult& r) {
  // La Budde's recurrence on the upper Hessenberg form H: p_k(z) = (z - h_kk) p_{k-1}(z)
  // - sum_{i<k} h_ik (prod_{j=i+1..k} h_{j,j-1}) p_{i-1}(z); polynomials low power first.
  const long n = r.transition.rows();
  const Eigen::MatrixXd H = Eigen::HessenbergDecomposition<Eigen::MatrixXd>(r.transition).matrixH();
  std::vector<std::vector<double>> p(static_cast<std::size_t>(n + 1));
  p[0] = {1.0};
  for (long k = 1; k <= n; ++k) {
    std::vector<double> q(static_cast<std::size_t>(k + 1), 0.0);
    const auto& prev = p[static_cast<std::size_t>(k - 1)];
    for (std::size_t d = 0; d < prev.size(); ++d) {
      q[d + 1] += prev[d];
      q[d] -= H(k - 1, k - 1) * prev[d];
    }
    double prod = 1.0;
    for (long i = k - 1; i >= 1; --i) {
      prod *= H(i, i - 1);
      const double c = H(i - 1, k - 1) * prod;
      const auto& pi = p[static_cast<std::size_t>(i - 1)];
      for (std::size_t d = 0; d < pi.size(); ++d) q[d] -= c * pi[d];
    }
    p[static_cast<std::size_t>(k)] = std::move(q);
  }
  std::vector<double> low = p[static_cast<std::size_t>(n)];
  // Remove z^delay_roots: those low coefficients are zero to round-off.
  low.erase(low.begin(), low.begin() + std::min<long>(r.delay_roots, static_cast<long>(low.size()) - 1));
  return {low.rbegin(), low.rend()};
}

namespace {

// Jacobian of every function with respect to every channel at the operating point.
Eigen::MatrixXd table_jacobian(const LoopSpec& spec, const std::vector<double>& op) {
  const std::size_t nch = spec.channels.size();
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(static_cast<long>(spec.functions.size()), static_cast<long>(nch));
  for (std::size_t j = 0; j < spec.functions.size(); ++j) {
    const auto& f = spec.functions[j];
    double in[FunctionTable::kMaxInputs] = {}, g[FunctionTable::kMaxInputs] = {};
    for (std::size_t i = 0; i < f.inputs.size(); ++i) in[i] = op.empty() ? 0.0 : op[f.inputs[i]];
    f.table.gradient(in, g);
    for (std::size_t i = 0; i < f.inputs.size(); ++i) J(static_cast<long>(j), static_cast<long>(f.inputs[i])) += g[i];
  }
  return J;
}

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

}  // namespace

TheoryResult analyse(const LoopSpec& spec, const TheoryOptions& opt) {
  validate(spec);
  if (!opt.operating_point.empty() && opt.operating_point.size() != spec.channels.size())
    throw InputError("--op: needs one value per channel (" + std::to_string(spec.channels.size()) + ")");
  const AnalogModel model(spec);
  const FrameSchedule schedule(spec);
  const double T = spec.frame();
  const long N = static_cast<long>(model.states()), m = static_cast<long>(model.dacs());
  const long nch = static_cast<long>(model.channels());
  const bool digital = spec.update.enabled && spec.update.derivative == Derivative::Digital;
  const double h = model.analog_horizon();
  const double g = digital ? spec.horizon() / T : 0.0;  // backward-difference gain

  // xi = [x (N) ; u held DAC (m) ; p computed, not yet applied (m) ; q last words (digital)]
  const long ix = 0, iu = N, ip = N + m, iq = N + 2 * m;
  const long dim = iq + (digital ? nch : 0);
  TheoryResult R;
  for (const auto& s : spec.patch.states) R.state_names.push_back(s.name);
  for (long i = static_cast<long>(spec.patch.n()); i < N; ++i)
    R.state_names.push_back("w_" + spec.channels[static_cast<std::size_t>(i) - spec.patch.n()].name);
  for (const auto& f : spec.functions) R.state_names.push_back("dac_" + f.table.name());
  for (const auto& f : spec.functions) R.state_names.push_back("next_" + f.table.name());
  if (digital)
    for (const auto& c : spec.channels) R.state_names.push_back("prev_" + c.name);

  const Eigen::MatrixXd J = table_jacobian(spec, opt.operating_point);

  // Continuous part over an interval of constant DAC: [x; u]' = [[A, B], [0, 0]] [x; u].
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(N + m, N + m);
  M.topLeftCorner(N, N) = model.A();
  M.topRightCorner(N, m) = model.B();

  // Psi maps the state at the frame's start to the current state; rows are replaced as
  // the frame's events happen, in the emulator's order.
  Eigen::MatrixXd Psi = Eigen::MatrixXd::Identity(dim, dim);
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(nch, dim);  // each channel's converted word
  // ADC feed as a row over [x; u]: C0 x + h C1 (A x + B u) (the input f is not part of
  // the homogeneous dynamics).
  Eigen::MatrixXd feed(nch, N + m);
  feed.leftCols(N) = model.C0() + h * model.C1() * model.A();
  feed.rightCols(m) = h * model.C1() * model.B();

  const auto& instants = schedule.instants();
  for (std::size_t i = 0; i < instants.size(); ++i) {
    for (const FrameEvent& ev : instants[i].events) {
      if (ev.kind == FrameEvent::Kind::Sample) {
        const long k = static_cast<long>(ev.channel);
        W.row(k) = feed.row(k) * Psi.topRows(N + m);
      } else {
        Psi.middleRows(iu, m) = Psi.middleRows(ip, m);
      }
    }
    if (instants[i].compute_after) {
      Eigen::MatrixXd upd = W;
      if (digital) {
        upd = (1 + g) * W - g * Psi.middleRows(iq, nch);
        Psi.middleRows(iq, nch) = W;
      }
      Psi.middleRows(ip, m) = J * upd;
    }
    const Eigen::MatrixXd P = (M * schedule.segment(i)).exp();
    Psi.topRows(N + m) = (P * Psi.topRows(N + m)).eval();
  }
  (void)ix;
  R.transition = Psi;

  Eigen::EigenSolver<Eigen::MatrixXd> es(Psi, false);
  if (es.info() != Eigen::Success) throw RunError("theory: eigenvalue computation failed");
  const double scale = std::max(1.0, Psi.cwiseAbs().maxCoeff());
  for (long i = 0; i < dim; ++i) {
    const std::complex<double> z = es.eigenvalues()(i);
    if (std::abs(z) <= 1e-13 * scale) {
      ++R.delay_roots;
      continue;
    }
    R.roots.push_back(z_to_s(z, T));
  }
  std::sort(R.roots.begin(), R.roots.end(), [](const ZRoot& a, const ZRoot& b) {
    return a.abs != b.abs ? a.abs > b.abs : a.z.imag() > b.z.imag();
  });
  R.max_abs_root = R.roots.empty() ? 0.0 : R.roots.front().abs;
  R.stable = R.max_abs_root < 1.0;

  // The ideal loop: the patch closed through the linearised tables without sampling.
  const long n = static_cast<long>(spec.patch.n());
  Eigen::MatrixXd C(nch, n);
  for (long k = 0; k < nch; ++k) C.row(k) = spec.channels[static_cast<std::size_t>(k)].row;
  const Eigen::MatrixXd Ac = spec.patch.A + spec.patch.B * J * C;
  Eigen::EigenSolver<Eigen::MatrixXd> ideal(Ac, false);
  for (long i = 0; i < n; ++i) R.ideal_roots.push_back(ideal.eigenvalues()(i));
  // The dominant ideal pair: the oscillatory root (Im > 0) decaying slowest; without one,
  // the slowest real root.
  std::complex<double> s_ideal;
  bool found = false;
  for (const auto& s : R.ideal_roots)
    if (s.imag() > 1e-12 * std::abs(s) && (!found || s.real() > s_ideal.real())) s_ideal = s, found = true;
  R.oscillatory = found;
  if (!found)
    for (const auto& s : R.ideal_roots)
      if (!found || s.real() > s_ideal.real()) s_ideal = s, found = true;
  R.a = std::abs(s_ideal);
  R.zeta = R.a > 0 ? -s_ideal.real() / R.a : 0.0;
  if (std::isfinite(spec.a) && std::isfinite(spec.zeta) && spec.zeta < 1) {
    // The built-in loop names its ideal parameters; they agree with the ideal root.
    R.a = spec.a;
    R.zeta = spec.zeta;
  }

  // The principal root: nearest e^{s T} of the ideal root, taken with Im z >= 0.
  const std::complex<double> target = std::exp(s_ideal * T);
  double best = 1e300;
  for (std::size_t i = 0; i < R.roots.size(); ++i) {
    if (R.oscillatory && R.roots[i].z.imag() < 0) continue;
    const double d = std::abs(R.roots[i].z - target);
    if (d < best) best = d, R.principal = static_cast<int>(i);
  }
  for (std::size_t i = 0; i < R.roots.size(); ++i) {
    if (static_cast<int>(i) == R.principal) continue;
    // The principal root's conjugate is not extraneous.
    if (R.principal >= 0 && R.oscillatory && std::abs(R.roots[i].z - std::conj(R.roots[R.principal].z)) <= 1e-12 * R.roots[i].abs)
      continue;
    R.extraneous.push_back(static_cast<int>(i));
  }
  if (R.principal >= 0) {
    const auto& p = R.roots[static_cast<std::size_t>(R.principal)];
    R.figures = figures_of(p.sigma, p.omega, R.a, R.zeta);
  }
  if (!R.stable) {
    R.message = "unstable (max|z| = " + fmt(R.max_abs_root) + ")";
  } else if (!R.oscillatory) {
    R.message = "zeta >= 1: the ideal loop has no oscillatory pair (overdamped); the dominant root is real";
  }
  return R;
}

}  // namespace hybridsim
