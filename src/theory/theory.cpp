#include "hybridsim/theory/theory.hpp"

#include <algorithm>
#include <limits>
#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <unsupported/Eigen/MatrixFunctions>

#include "hybridsim/analog/analog_model.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/frame_bounds.hpp"
#include "hybridsim/spec/units.hpp"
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
  const Eigen::MatrixXd& B = r.balanced_transition.size() ? r.balanced_transition : r.transition;
  const long n = B.rows();
  const Eigen::MatrixXd H = Eigen::HessenbergDecomposition<Eigen::MatrixXd>(B).matrixH();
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

// Power of two nearest v (> 0): scaling by it is exact.
double pow2_near(double v) { return std::exp2(std::round(std::log2(v))); }

// Parlett-Reinsch balancing (LAPACK dgebal's scaling step, radix 2, 1-norms, no
// permutation): d such that D^-1 A D has each off-diagonal row and column of about equal
// norm. Rows or columns that are zero off the diagonal keep d = 1.
Eigen::VectorXd balance_scaling(const Eigen::MatrixXd& A) {
  const long n = A.rows();
  Eigen::MatrixXd B = A.cwiseAbs();
  Eigen::VectorXd d = Eigen::VectorXd::Ones(n);
  for (int sweep = 0; sweep < 64; ++sweep) {
    bool done = true;
    for (long i = 0; i < n; ++i) {
      double c = 0, r = 0;
      for (long k = 0; k < n; ++k)
        if (k != i) c += B(k, i), r += B(i, k);
      if (!(c > 0) || !(r > 0) || !std::isfinite(c) || !std::isfinite(r)) continue;
      const double s = c + r;
      double f = 1;
      while (c < r / 2) f *= 2, c *= 4;
      while (c >= 2 * r) f /= 2, c /= 4;
      if ((c + r) / f < 0.95 * s) {
        done = false;
        d(i) *= f;
        for (long k = 0; k < n; ++k) B(i, k) /= f, B(k, i) *= f;
      }
    }
    if (done) break;
  }
  return d;
}

// The scaling of the loop's state [x; u] and of its channel words. The frame map is only
// well defined as a whole, so balance the loop it discretises: over one frame (time unit
// T) x moves by A T x + B T u, and the computation replaces u by about J feed [x; u]
// (times the backward difference's gain). Its cycles carry the products (aT)^2, zeta aT,
// T/T_f: balanced, the same loop at any absolute frequency has entries of the same size.
struct Scaling {
  Eigen::VectorXd xu;       ///< [x; u]
  Eigen::VectorXd channel;  ///< one per channel word
};
Scaling loop_scaling(const Eigen::MatrixXd& M, const Eigen::MatrixXd& feed, const Eigen::MatrixXd& J,
                     double T, double gain) {
  const long nxu = M.rows(), m = J.rows(), N = nxu - m;
  Eigen::MatrixXd L(nxu, nxu);
  L.topRows(N) = M.topRows(N) * T;
  L.bottomRows(m).noalias() = gain * J * feed;
  Scaling s;
  s.xu = balance_scaling(L);
  s.channel.resize(feed.rows());
  for (long k = 0; k < feed.rows(); ++k) {
    const double big = (feed.row(k).cwiseAbs().cwiseProduct(s.xu.transpose())).maxCoeff();
    s.channel(k) = big > 0 && std::isfinite(big) ? pow2_near(big) : 1.0;
  }
  return s;
}

// Condition number kappa = |x| |y| / |y^T x| of the simple eigenvalue z of B (x right, y
// left eigenvector): a perturbation E moves z by about kappa |E|. The vectors come from
// two steps of inverse iteration on one LU of B - z I, so a defective eigenvalue
// elsewhere (a Jordan block of delays at z = 0) spoils only its own number.
double eigen_condition(const Eigen::MatrixXd& B, std::complex<double> z) {
  const long n = B.rows();
  const double norm = B.norm();
  // The shift keeps the LU's last pivot off an exact zero.
  const std::complex<double> shift = z + std::complex<double>(1, 1) * (1e-14 * (norm + std::abs(z)));
  const Eigen::PartialPivLU<Eigen::MatrixXcd> lu(B.cast<std::complex<double>>() -
                                                 shift * Eigen::MatrixXcd::Identity(n, n));
  const Eigen::VectorXcd start = Eigen::VectorXcd::Constant(n, std::complex<double>(1.0, 0.5));
  Eigen::VectorXcd x = lu.solve(start), y = lu.transpose().solve(start);
  x = lu.solve((x / x.norm()).eval());
  y = lu.transpose().solve((y / y.norm()).eval());
  const double k = x.norm() * y.norm() / std::abs((y.transpose() * x).value());
  return std::isfinite(k) ? std::max(1.0, k) : std::numeric_limits<double>::infinity();
}

// Eigenvalues of B, first isolating those a zero column or row (off the diagonal, within
// the rows and columns still active) exposes, as LAPACK dgebal's permutation step does:
// the delay states (p without a DAC delay, a word kept for one frame) give exact zero
// eigenvalues that way, and the QR iteration runs on the smaller rest.
Eigen::VectorXcd eigenvalues_isolated(const Eigen::MatrixXd& B) {
  const long n = B.rows();
  std::vector<long> active(static_cast<std::size_t>(n));
  for (long i = 0; i < n; ++i) active[static_cast<std::size_t>(i)] = i;
  Eigen::VectorXcd v(n);
  long found = 0;
  for (bool again = true; again && !active.empty();) {
    again = false;
    for (std::size_t a = 0; a < active.size(); ++a) {
      const long j = active[a];
      bool col = true, row = true;
      for (long k : active)
        if (k != j) col = col && B(k, j) == 0.0, row = row && B(j, k) == 0.0;
      if (col || row) {
        v(found++) = std::complex<double>(B(j, j), 0.0);
        active.erase(active.begin() + static_cast<long>(a));
        again = true;
        break;
      }
    }
  }
  if (!active.empty()) {
    const long m = static_cast<long>(active.size());
    Eigen::EigenSolver<Eigen::MatrixXd> es;
    if (m == n) {
      es.compute(B, false);
    } else {
      Eigen::MatrixXd R(m, m);
      for (long r = 0; r < m; ++r)
        for (long c = 0; c < m; ++c)
          R(r, c) = B(active[static_cast<std::size_t>(r)], active[static_cast<std::size_t>(c)]);
      es.compute(R, false);
    }
    if (es.info() != Eigen::Success) throw RunError("theory: eigenvalue computation failed");
    for (long i = 0; i < m; ++i) v(found++) = es.eigenvalues()(i);
  }
  return v;
}

// Jacobian of every function with respect to every channel at the operating point.
Eigen::MatrixXd table_jacobian(const LoopSpec& spec, const std::vector<double>& op) {
  const std::size_t nch = spec.channels.size();
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(static_cast<long>(spec.functions.size()), static_cast<long>(nch));
  for (std::size_t j = 0; j < spec.functions.size(); ++j) {
    const auto& f = spec.functions[j];
    double in[FunctionTable::kMaxInputs] = {}, g[FunctionTable::kMaxInputs] = {};
    for (std::size_t i = 0; i < f.inputs.size(); ++i) in[i] = op.empty() ? 0.0 : op[f.inputs[i]];
    f.table.gradient(in, g);
    for (std::size_t i = 0; i < f.inputs.size(); ++i)
      J(static_cast<long>(j), static_cast<long>(f.inputs[i])) += g[i];
  }
  return J;
}

}  // namespace

namespace {

// The frame map, its roots, the stability verdict and the ideal loop: everything but the
// choice of the principal root (principal, oscillatory, split, real_roots, extraneous,
// figures), which may need this at other frame times.
// What one frame's map is built from, in balanced coordinates (kept so that the map can
// be rebuilt in extended precision).
struct MapParts {
  FrameSchedule schedule;
  Eigen::MatrixXd Ms, feeds, Js;
  long N = 0, m = 0, nch = 0, dim = 0;
  bool digital = false;
  double g = 0;
};

template <class Scalar>
decltype(auto) cast_if(const Eigen::MatrixXd& A) {
  if constexpr (std::is_same_v<Scalar, double>)
    return (A);
  else
    return Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>(A.cast<Scalar>());
}

// Psi~: the frame's events replayed in the emulator's order on the balanced state; rows
// are replaced as the events happen. Scalar is double, or long double for refine_root.
template <class Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> build_map(const MapParts& mp) {
  using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  const long N = mp.N, m = mp.m, nch = mp.nch, iu = N, ip = N + m, iq = N + 2 * m;
  // No copies for double (the common path, run several times by principal_set).
  const auto& Ms = cast_if<Scalar>(mp.Ms);
  const auto& feeds = cast_if<Scalar>(mp.feeds);
  const auto& Js = cast_if<Scalar>(mp.Js);
  const Scalar g = static_cast<Scalar>(mp.g);
  Mat Psi = Mat::Identity(mp.dim, mp.dim);
  Mat W = Mat::Zero(nch, mp.dim);  // each channel's converted word
  const auto& instants = mp.schedule.instants();
  for (std::size_t i = 0; i < instants.size(); ++i) {
    for (const FrameEvent& ev : instants[i].events) {
      if (ev.kind == FrameEvent::Kind::Sample) {
        const long k = static_cast<long>(ev.channel);
        W.row(k) = feeds.row(k) * Psi.topRows(N + m);
      } else {
        Psi.middleRows(iu, m) = Psi.middleRows(ip, m);
      }
    }
    if (instants[i].compute_after) {
      if (mp.digital) {
        const Mat upd = (1 + g) * W - g * Psi.middleRows(iq, nch);
        Psi.middleRows(iq, nch) = W;
        Psi.middleRows(ip, m).noalias() = Js * upd;
      } else {
        Psi.middleRows(ip, m).noalias() = Js * W;
      }
    }
    const double seg = mp.schedule.segment(i);
    if (seg > 0) {
      const Mat P = (Ms * static_cast<Scalar>(seg)).exp();
      Psi.topRows(N + m) = (P * Psi.topRows(N + m)).eval();
    }
  }
  return Psi;
}

struct FrameAnalysis {
  TheoryResult R;
  std::complex<double> s_ideal;  ///< the dominant ideal root (Im >= 0)
  bool ideal_pair = false;       ///< it is complex
  MapParts parts;
};

FrameAnalysis analyse_frame(const LoopSpec& spec, const TheoryOptions& opt) {
  validate(spec);
  if (!opt.operating_point.empty() && opt.operating_point.size() != spec.channels.size())
    throw InputError("--op: needs one value per channel (" + std::to_string(spec.channels.size()) + ")");
  const AnalogModel model(spec);
  FrameSchedule schedule(spec);
  const double T = spec.frame();
  const long N = static_cast<long>(model.states()), m = static_cast<long>(model.dacs());
  const long nch = static_cast<long>(model.channels());
  const bool digital = spec.update.enabled && spec.update.derivative == Derivative::Digital;
  const double h = model.analog_horizon();
  const double g = digital ? spec.horizon() / T : 0.0;  // backward-difference gain

  // xi = [x (N) ; u held DAC (m) ; p computed, not yet applied (m) ; q last words (digital)]
  const long ip = N + m, iq = N + 2 * m;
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
  // ADC feed as a row over [x; u]: C0 x + h C1 (A x + B u) (the input f is not part of
  // the homogeneous dynamics).
  Eigen::MatrixXd feed(nch, N + m);
  feed.leftCols(N) = model.C0() + h * model.C1() * model.A();
  feed.rightCols(m) = h * model.C1() * model.B();

  // Work in balanced coordinates xi = S xi~ (S diagonal, powers of two, so the change is
  // exact): the raw entries scale with a^2, 1/T_f and T, and both the exponentials and the
  // eigenvalues are only accurate relative to the largest entry.
  const Scaling S = loop_scaling(M, feed, J, T, digital ? 1 + 2 * g : 1.0);
  const Eigen::VectorXd& sxu = S.xu;
  Eigen::MatrixXd Ms = sxu.cwiseInverse().asDiagonal() * M * sxu.asDiagonal();
  Eigen::MatrixXd feeds = S.channel.cwiseInverse().asDiagonal() * feed * sxu.asDiagonal();
  Eigen::MatrixXd Js = S.xu.tail(m).cwiseInverse().asDiagonal() * J * S.channel.asDiagonal();

  MapParts parts{
      std::move(schedule), std::move(Ms), std::move(feeds), std::move(Js), N, m, nch, dim, digital, g};
  Eigen::MatrixXd Psi = build_map<double>(parts);

  // The full state scaling: x and u from the balance, p like u, q like the words.
  Eigen::VectorXd sfull(dim);
  sfull.head(N + m) = sxu;
  sfull.segment(ip, m) = sxu.tail(m);
  if (digital) sfull.tail(nch) = S.channel;
  // Psi~ is the frame map in the balanced coordinates. A second balance of Psi~ itself
  // (dgebal-style) is not needed for TheoryScaling's 1e-10 over seven decades of a and
  // cost ~10% of analyze(), so the loop's balance is the one used.
  R.scaling = sfull;
  R.transition = sfull.asDiagonal() * Psi * sfull.cwiseInverse().asDiagonal();
  R.balanced_transition = std::move(Psi);

  const double scale = std::max(1.0, R.balanced_transition.cwiseAbs().maxCoeff());
  const Eigen::VectorXcd eig = eigenvalues_isolated(R.balanced_transition);
  for (long i = 0; i < dim; ++i) {
    const std::complex<double> z = eig(i);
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
  // max|z| is known to about kappa eps |Psi~| (first order). At 1e-4 from 1 neither a
  // simple root with kappa |Psi~| < 4e9 nor a Jordan block of three (error ~ eps^(1/3) ~
  // 6e-6) can turn the verdict, so the condition numbers are only computed nearer 1,
  // where the band may need widening.
  if (std::abs(R.max_abs_root - 1.0) < kConditionCheckBand) {
    double cond_max = 1.0;
    for (std::size_t i = 0; i < R.roots.size(); ++i) {
      ZRoot& r = R.roots[i];
      if (std::abs(r.abs - R.max_abs_root) > 1e-6 * R.max_abs_root) continue;
      // A real matrix's conjugate roots share one condition number (sorted Im > 0 first).
      if (i > 0 && r.z.imag() < 0 && R.roots[i - 1].z == std::conj(r.z))
        r.condition = R.roots[i - 1].condition;
      else
        r.condition = eigen_condition(R.balanced_transition, r.z);
      cond_max = std::max(cond_max, r.condition);
    }
    R.max_abs_root_error = cond_max * std::numeric_limits<double>::epsilon() * R.balanced_transition.norm();
  }
  R.marginal_band =
      std::isnan(R.max_abs_root_error) ? kMarginalBand : std::max(kMarginalBand, 100 * R.max_abs_root_error);
  R.marginal = std::abs(R.max_abs_root - 1.0) < R.marginal_band;
  R.stable = !R.marginal && R.max_abs_root < 1.0;

  // The ideal loop: the patch closed through the linearised tables without sampling.
  // The built-in loop names its a and zeta, and its ideal roots are -zeta a +- i a
  // sqrt(1 - zeta^2) (F is linear); a loop file's come from an eigen solve of A + B J C,
  // balanced first (it holds a^2 next to 1).
  const long n = static_cast<long>(spec.patch.n());
  const bool named = std::isfinite(spec.a) && std::isfinite(spec.zeta) && spec.zeta < 1;
  // A built-in loop given its own table (use_table) has its own ideal roots.
  const bool builtin_f = named && n == 2 && J.rows() == 1 && J.cols() == 2 &&
                         std::abs(J(0, 0) - spec.a * spec.a) <= 1e-12 * spec.a * spec.a &&
                         std::abs(J(0, 1) - 2 * spec.zeta * spec.a) <= 1e-12 * spec.a;
  if (builtin_f) {
    const std::complex<double> s(-spec.zeta * spec.a, spec.a * std::sqrt(1 - spec.zeta * spec.zeta));
    R.ideal_roots = {s, std::conj(s)};
  } else {
    Eigen::MatrixXd C(nch, n);
    for (long k = 0; k < nch; ++k) C.row(k) = spec.channels[static_cast<std::size_t>(k)].row;
    const Eigen::MatrixXd Ac = spec.patch.A + spec.patch.B * J * C;
    const Eigen::VectorXd dc = balance_scaling(Ac);
    Eigen::EigenSolver<Eigen::MatrixXd> ideal(dc.cwiseInverse().asDiagonal() * Ac * dc.asDiagonal(), false);
    if (ideal.info() != Eigen::Success) throw RunError("theory: eigenvalue computation failed (ideal loop)");
    for (long i = 0; i < n; ++i) R.ideal_roots.push_back(ideal.eigenvalues()(i));
  }
  // The dominant ideal pair: the oscillatory root (Im > 0) decaying slowest; without one,
  // the slowest real root.
  std::complex<double> s_ideal;
  bool found = false;
  for (const auto& s : R.ideal_roots)
    if (s.imag() > 1e-12 * std::abs(s) && (!found || s.real() > s_ideal.real())) s_ideal = s, found = true;
  const bool ideal_pair = found;
  if (!found)
    for (const auto& s : R.ideal_roots)
      if (!found || s.real() > s_ideal.real()) s_ideal = s, found = true;
  R.a = std::abs(s_ideal);
  R.zeta = R.a > 0 ? -s_ideal.real() / R.a : 0.0;
  if (named) {
    // The built-in loop names its ideal parameters; they agree with the ideal root.
    R.a = spec.a;
    R.zeta = spec.zeta;
  }

  if (R.marginal) {
    R.message = "marginal (max|z| = " + format_short(R.max_abs_root) + " is within " +
                format_short(R.marginal_band) + " of 1: stability cannot be decided)";
  } else if (!R.stable) {
    R.message = "unstable (max|z| = " + format_short(R.max_abs_root) + ")";
  } else if (!ideal_pair) {
    R.message = "zeta >= 1: the ideal loop has no oscillatory pair (overdamped); the dominant root is real";
  }
  return {std::move(R), s_ideal, ideal_pair, std::move(parts)};
}

// Where ln z of a root is small (a short frame: |z| - 1 ~ -zeta aT), a double z gives sigma
// and omega only to about eps / |ln z| relative: 4e-9 at aT 1e-6. Such a root is refined
// on the map rebuilt in long double (x87, eps 5e-20) by two-sided Rayleigh quotient
// iteration from the double root, and its s taken from the refined z without cancelling.
constexpr double kRefineBelow = 1e-3;  // |ln|z|| or |arg z| under this: refine

bool needs_refining(std::complex<double> z) {
  const double lnabs = std::abs(std::log(std::abs(z)));
  const double arg = std::abs(std::arg(z));
  return lnabs < kRefineBelow || (arg > 0 && arg < kRefineBelow);
}

std::complex<long double> refine_root(const Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>& B,
                                      std::complex<double> z0) {
  using C = std::complex<long double>;
  using MatC = Eigen::Matrix<C, Eigen::Dynamic, Eigen::Dynamic>;
  using VecC = Eigen::Matrix<C, Eigen::Dynamic, 1>;
  const long n = B.rows();
  const MatC Bc = B.cast<C>();
  const long double norm = B.cwiseAbs().maxCoeff();
  C z(z0.real(), z0.imag());
  const bool real = z0.imag() == 0;
  VecC x = VecC::Constant(n, C(1.0L, 0.5L)), y = x;
  for (int it = 0; it < 2; ++it) {
    // The shift keeps the LU's last pivot off an exact zero once z has converged.
    const C shift = z + C(1, 1) * (1e-17L * (norm + std::abs(z)));
    const Eigen::PartialPivLU<MatC> lu(Bc - shift * MatC::Identity(n, n));
    x = lu.solve(x);
    y = lu.transpose().solve(y);
    x /= x.norm();
    y /= y.norm();
    const C den = (y.transpose() * x).value();
    if (std::abs(den) == 0) break;
    const C next = (y.transpose() * (Bc * x)).value() / den;
    if (!std::isfinite(next.real()) || !std::isfinite(next.imag())) break;
    z = real ? C(next.real(), 0) : next;
  }
  // Only a refinement: a step that went to another root (clustered roots) is not taken.
  const C back(z0.real(), z0.imag());
  if (std::abs(z - back) > 1e-10L * std::max<long double>(1, std::abs(back))) return back;
  return z;
}

void set_refined(ZRoot& r, std::complex<long double> z, double T) {
  const long double re = z.real(), im = z.imag();
  // ln|z| = log1p(|z|^2 - 1) / 2 with |z|^2 - 1 = (re - 1)(re + 1) + im^2 formed without
  // cancelling against 1.
  const long double lnabs = 0.5L * std::log1p((re - 1) * (re + 1) + im * im);
  r.z = std::complex<double>(static_cast<double>(re), static_cast<double>(im));
  r.abs = static_cast<double>(std::exp(lnabs));
  r.sigma = static_cast<double>(lnabs / static_cast<long double>(T));
  r.omega = static_cast<double>(std::atan2(im, re) / static_cast<long double>(T));
}

// The same loop with every time of the frame scaled by lambda (frame, DAC delay, update
// horizon, T_f, conversion time): the frame shrinks against the loop's own dynamics.
LoopSpec scaled_frame(const LoopSpec& spec, double lambda) {
  LoopSpec s = spec;
  s.timing.frame_s *= lambda;
  s.timing.duration_s *= lambda;
  if (!std::isnan(s.timing.dac_delay_s)) s.timing.dac_delay_s *= lambda;
  if (!std::isnan(s.update.horizon_s)) s.update.horizon_s *= lambda;
  s.update.tf_s *= lambda;
  s.adc.conversion_time_s *= lambda;
  return s;
}

// The roots that belong to the ideal dominant root: its pair (two, conjugate at small
// frames) or, for a real ideal root, that one root. Indices into roots.
using RootSet = std::vector<int>;

// The best and second-best assignment of `count` distinct roots to the predicted
// positions, by the sum of distances; the second best as a set of roots differs from the
// best (so a pair's two members swapping does not count as an alternative).
struct Match {
  RootSet best;
  double cost = 1e300, runner_up = 1e300;
};
Match match_roots(const std::vector<ZRoot>& roots, const std::vector<std::complex<double>>& predicted) {
  // Allocation-free in the loop: this runs on every analyze() (the fast path).
  const int n = static_cast<int>(roots.size());
  auto dist = [&](int i, std::size_t k) {
    return std::abs(roots[static_cast<std::size_t>(i)].z - predicted[k]);
  };
  int bi = -1, bj = -1;  // the best set, as (i, j) in assignment order; j = -1 for one root
  double cost = 1e300, runner_up = 1e300;
  auto offer = [&](int i, int j, double c) {
    const bool same_set = bi >= 0 && ((i == bi && j == bj) || (i == bj && j == bi));
    if (same_set) {
      if (c < cost) bi = i, bj = j, cost = c;
    } else if (c < cost) {
      runner_up = cost;
      bi = i, bj = j, cost = c;
    } else {
      runner_up = std::min(runner_up, c);
    }
  };
  if (predicted.size() == 1) {
    for (int i = 0; i < n; ++i) offer(i, -1, dist(i, 0));
  } else {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        if (i != j) offer(i, j, dist(i, 0) + dist(j, 1));
  }
  Match m;
  m.cost = cost, m.runner_up = runner_up;
  if (bi >= 0) m.best = bj >= 0 ? RootSet{bi, bj} : RootSet{bi};
  return m;
}

// The assignment is trusted when the next candidate set is this much farther away.
constexpr double kUnambiguous = 4.0;

// The principal set at the given frame: the roots nearest e^{s_ideal T} (the pair: the
// nearest with Im z >= 0 and its conjugate). While the frame is short against the loop
// that choice is unambiguous; where another root is nearly as near (a filter pole, an
// extraneous root on its way up), the principal set is followed from a shorter frame
// instead: each step predicts the tracked roots from their s values at the last two
// frames, and a step is halved until the match is unambiguous. The principal root is
// defined by continuity in the frame time, and nearness is only its small-frame limit.
// At a meeting (the climb's step down to 1e-10 of the frame and still no clear match) each
// tracked root takes, among the roots about as near its prediction as the runner-up set
// allows, the slowest (largest |z|): continuity cannot tell the roots of a double root
// apart, and the nearest one would depend on rounding (the same loop at a = 1 and a = 1e5
// picked different roots). Returns the chosen set; *choice set when there was a choice.
RootSet slowest_at_meeting(const std::vector<ZRoot>& roots,
                           const std::vector<std::complex<double>>& predicted, const Match& m, bool* choice) {
  RootSet out = m.best;
  for (std::size_t k = 0; k < out.size(); ++k) {
    const double reach = m.runner_up * (1 + 1e-9);
    int pick = out[k];
    for (int i = 0; i < static_cast<int>(roots.size()); ++i) {
      bool used = false;
      for (std::size_t j = 0; j < out.size(); ++j) used = used || (j != k && out[j] == i);
      if (used || i == out[k] || std::abs(roots[static_cast<std::size_t>(i)].z - predicted[k]) > reach)
        continue;
      *choice = true;
      const ZRoot& a = roots[static_cast<std::size_t>(i)];
      const ZRoot& b = roots[static_cast<std::size_t>(pick)];
      if (a.abs > b.abs || (a.abs == b.abs && a.z.imag() > b.z.imag())) pick = i;
    }
    out[k] = pick;
  }
  return out;
}

RootSet principal_set(const LoopSpec& spec, const TheoryOptions& opt, const FrameAnalysis& at_one,
                      double* met_at) {
  const TheoryResult& R = at_one.R;
  if (R.roots.empty()) return {};
  const double T = spec.frame();
  auto nearest_set = [&](const std::vector<ZRoot>& roots, double frame, double* ratio) {
    const std::complex<double> target = std::exp(at_one.s_ideal * frame);
    std::vector<std::complex<double>> predicted{target};
    if (at_one.ideal_pair) predicted.push_back(std::conj(target));
    const Match m = match_roots(roots, predicted);
    *ratio = m.runner_up / std::max(m.cost, 1e-300);
    return m.best;
  };
  double ratio = 0;
  RootSet set = nearest_set(R.roots, T, &ratio);
  if (ratio >= kUnambiguous || set.empty()) return set;

  // Shrink the frame until the choice is clear, keeping each level's roots for the climb.
  struct Level {
    double lambda;
    std::vector<ZRoot> roots;
  };
  std::vector<Level> levels{{1.0, R.roots}};
  RootSet tracked;
  for (int k = 0; k < 60; ++k) {
    const double lambda = levels.back().lambda * 0.5;
    levels.push_back({lambda, analyse_frame(scaled_frame(spec, lambda), opt).R.roots});
    tracked = nearest_set(levels.back().roots, lambda * T, &ratio);
    if (ratio >= kUnambiguous) break;
  }
  if (tracked.empty() || ratio < kUnambiguous) return set;
  // Climb back to the full frame through the kept levels, halving a step that leaves the
  // match ambiguous. The prediction is linear in the frame time: in s while the tracked
  // roots stay clear of z = 0 (a root of fixed s is then predicted exactly), else in z (a
  // root passing through z = 0, as a split pair's faster member does, has s -> -inf);
  // the first step, with no earlier point, keeps s fixed (z -> z^(step/lambda)).
  auto s_of = [&](std::complex<double> z, double lambda) { return std::log(z) / (lambda * T); };
  std::vector<std::complex<double>> z_now, z_prev;
  double lambda = levels.back().lambda;
  for (int i : tracked) z_now.push_back(levels.back().roots[static_cast<std::size_t>(i)].z);
  levels.pop_back();
  double lambda_prev = -1;
  // The step grows by doubling from the last accepted one, not back to the next kept
  // level: a pair that splits and whose faster member meets an extraneous root a moment
  // later (no updating, zeta ~0.82, a window of 2e-4 in aT) must not be stepped over.
  // Where a tracked root meets another no step resolves them; the nearest assignment is
  // taken once the step is down to 1e-10 of the frame (at a meeting of two real roots
  // either choice gives the same set), and the climb is bounded in frames analysed.
  double delta = levels.back().lambda - lambda;
  int budget = 4000;
  while (lambda < 1.0) {
    const double target = levels.back().lambda;
    double step = std::min(target, lambda + delta);
    for (;;) {
      const bool kept = step == target;
      if (!kept && --budget < 0) return set;
      const std::vector<ZRoot> fresh =
          kept ? std::vector<ZRoot>{} : analyse_frame(scaled_frame(spec, step), opt).R.roots;
      const std::vector<ZRoot>& roots = kept ? levels.back().roots : fresh;
      bool clear_of_zero = lambda_prev > 0;
      for (std::size_t k = 0; k < z_now.size() && clear_of_zero; ++k)
        clear_of_zero = std::abs(z_now[k]) > 0.05 && std::abs(z_prev[k]) > 0.05 &&
                        std::abs(std::arg(z_now[k])) < 2.5 && std::abs(std::arg(z_prev[k])) < 2.5;
      std::vector<std::complex<double>> predicted;
      for (std::size_t k = 0; k < z_now.size(); ++k) {
        const double r = (step - lambda) / (lambda - lambda_prev);
        if (clear_of_zero) {
          const std::complex<double> s0 = s_of(z_prev[k], lambda_prev), s1 = s_of(z_now[k], lambda);
          predicted.push_back(std::exp((s1 + (s1 - s0) * r) * (step * T)));
        } else if (lambda_prev > 0) {
          predicted.push_back(z_now[k] + (z_now[k] - z_prev[k]) * r);
        } else {
          predicted.push_back(std::pow(z_now[k], step / lambda));
        }
      }
      const Match m = match_roots(roots, predicted);
      if (m.best.empty()) return set;
      const bool clear = m.runner_up >= kUnambiguous * m.cost;
      if (clear || step - lambda <= 1e-10 * step) {
        bool choice = false;
        const RootSet chosen = clear ? m.best : slowest_at_meeting(roots, predicted, m, &choice);
        if (choice) *met_at = step;
        z_prev = z_now;
        z_now.clear();
        for (int i : chosen) z_now.push_back(roots[static_cast<std::size_t>(i)].z);
        delta = 2 * (step - lambda);
        lambda_prev = lambda;
        lambda = step;
        if (kept) levels.pop_back();
        if (lambda >= 1.0) return chosen;  // indices into R.roots: the level kept at 1
        break;
      }
      step = lambda + 0.5 * (step - lambda);
    }
  }
  return set;
}

}  // namespace

TheoryResult analyze(const LoopSpec& spec, const TheoryOptions& opt) {
  FrameAnalysis fa = analyse_frame(spec, opt);
  // A loop with a single a was bounded by validate(); a loop file by its dominant ideal root.
  if (opt.frame_asked && !std::isfinite(spec.a) && std::abs(fa.s_ideal) * spec.frame() < kMinAT)
    throw InputError("--frame: " + format_short(spec.frame()) + " s is " +
                     format_short(std::abs(fa.s_ideal) * spec.frame()) +
                     " of the time constant of the loop's mode (" + format_short(std::abs(fa.s_ideal)) +
                     " rad/s), below " + format_short(kMinAT) + ": " + kMinATWhy);
  TheoryResult& R = fa.R;
  const bool ideal_pair = fa.ideal_pair;
  double met_at = 0;  // the frame ratio of a meeting the principal root went through, if any
  RootSet set = principal_set(spec, opt, fa, &met_at);
  std::sort(set.begin(), set.end());  // roots are sorted by decreasing |z|
  auto is_real = [&](int i) { return R.roots[static_cast<std::size_t>(i)].z.imag() == 0; };
  std::vector<int> in_set;
  if (!set.empty()) {
    if (!ideal_pair) {
      R.principal = set[0];
      in_set = {set[0]};
    } else {
      RootSet reals;
      for (int i : set)
        if (is_real(i)) reals.push_back(i);
      if (reals.empty()) {
        // Still a complex pair: the member with Im z > 0 (the other is its conjugate).
        R.principal = R.roots[static_cast<std::size_t>(set[0])].z.imag() > 0 ? set[0] : set[1];
        R.oscillatory = true;
      } else {
        // The pair has split into real roots; past a second meeting one of them has joined
        // an extraneous root in a new complex pair, and only one real root is left.
        R.split = true;
        R.real_roots = reals;
        R.principal = reals[0];
      }
      in_set = R.oscillatory ? RootSet{R.principal} : R.real_roots;
    }
  }
  for (std::size_t i = 0; i < R.roots.size(); ++i) {
    if (std::find(in_set.begin(), in_set.end(), static_cast<int>(i)) != in_set.end()) continue;
    // The principal root's conjugate is not extraneous.
    if (R.oscillatory && std::abs(R.roots[i].z - std::conj(R.roots[R.principal].z)) <= 1e-12 * R.roots[i].abs)
      continue;
    R.extraneous.push_back(static_cast<int>(i));
  }
  if (met_at > 0) {
    const double Tm = met_at * spec.frame();
    R.meeting_frame_s = Tm;
    const std::string note =
        "the principal root met another root at T = " + format_short(Tm) + " s" +
        (std::isfinite(spec.a) ? " (aT = " + format_short(spec.a * Tm) + ")" : std::string()) +
        ": continuity cannot tell the two apart there; the slower (larger |z|) is taken as principal";
    R.message = R.message.empty() ? note : R.message + "; " + note;
  }
  if (R.principal >= 0) {
    // The principal root(s) and the conjugate, refined where a short frame needs it.
    std::vector<std::size_t> mine(in_set.begin(), in_set.end());
    if (R.oscillatory)
      for (std::size_t i = 0; i < R.roots.size(); ++i)
        if (static_cast<int>(i) != R.principal &&
            std::abs(R.roots[i].z - std::conj(R.roots[R.principal].z)) <= 1e-12 * R.roots[i].abs)
          mine.push_back(i);
    bool refine = false;
    for (std::size_t i : mine) refine = refine || needs_refining(R.roots[i].z);
    if (refine) {
      const auto B = build_map<long double>(fa.parts);
      const double T = spec.frame();
      // The principal's conjugate (oscillatory: mine = {principal, conjugate}) is not
      // refined again.
      std::complex<long double> zp(0, 0);
      for (std::size_t i : mine) {
        const bool conjugate = R.oscillatory && static_cast<int>(i) != R.principal;
        const std::complex<long double> zr = conjugate ? std::conj(zp) : refine_root(B, R.roots[i].z);
        if (static_cast<int>(i) == R.principal) zp = zr;
        set_refined(R.roots[i], zr, T);
      }
    }
    const auto& p = R.roots[static_cast<std::size_t>(R.principal)];
    R.figures = figures_of(p.sigma, p.omega, R.a, R.zeta);
  }
  return std::move(R);
}

void refine_roots(const LoopSpec& spec, const TheoryOptions& opt, TheoryResult& r,
                  const std::vector<int>& which) {
  std::vector<std::size_t> todo;
  for (int i : which)
    if (i >= 0 && static_cast<std::size_t>(i) < r.roots.size() &&
        needs_refining(r.roots[static_cast<std::size_t>(i)].z))
      todo.push_back(static_cast<std::size_t>(i));
  if (todo.empty()) return;
  const auto B = build_map<long double>(analyse_frame(spec, opt).parts);
  for (std::size_t i : todo) set_refined(r.roots[i], refine_root(B, r.roots[i].z), spec.frame());
}

std::vector<double> root_conditions(const TheoryResult& r) {
  std::vector<double> out;
  for (const auto& root : r.roots) out.push_back(eigen_condition(r.balanced_transition, root.z));
  return out;
}

const char* stability_verdict(const TheoryResult& r) {
  return r.marginal ? "marginal" : r.stable ? "stable" : "unstable";
}

}  // namespace hybridsim
