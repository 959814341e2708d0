// Measurement of the dominant mode of a sampled response: a matrix-pencil (Hua & Sarkar)
// fit on a strided Hankel matrix built from all start samples.
//
// Method, in order:
//  1. Divergence: the first sample that is not finite or exceeds divergence_limit ends
//     the usable data; the response is reported divergent and only a growth rate fitted
//     on the samples before it is reported (never a stable fit).
//  2. The record is cut where the signal has decayed to 1e-9 of its peak (later samples
//     are round-off only).
//  3. Stride k: the smallest lag m (doubling) whose relative RMS difference
//     D(m) = rms(y[n+m] - y[n]) / rms(y[n]) reaches 0.15, scaled so that D(k) ~ 0.3: each
//     used sample then advances the dominant mode by ~0.3 rad (|s| k T ~ 0.3), far from
//     the pi ambiguity of arg(z^k). The stride is then re-chosen from the fitted mode
//     if its step is far from that, and checked against aliasing by a refit at 2k/3 (a
//     mode whose angle per stride exceeds pi shows another apparent frequency there).
//  4. Skip: with k >= 8 (frame tiny against the dynamics) the first k + 16 frames, in
//     which fast extraneous modes (|z| ~ sqrt(aT)) decay; otherwise nothing, and the
//     extraneous modes are fitted as modes of their own.
//  5. Hankel matrix H with rows (y[j], y[j+k], ..., y[j+Lk]) for every start j (all
//     k interleaved sub-sequences share the roots w = z^k), normalised to the peak,
//     L + 1 <= 21 columns, at most 12000 rows; block Householder QR, then SVD of R;
//     model order M = singular values above the noise floor (3..8x the median of the
//     smallest quarter); w = eig(pinv(V1) V2) from the right singular vectors.
//  6. The dominant mode: with s_ideal (the caller's ideal root, from a and zeta), the
//     significant mode whose frame root is nearest e^{s_ideal T} (significance against
//     the modes that do not grow); a real pick takes the next-nearest real root as its
//     split partner and is reported by the slower; a runner-up within kAmbiguity of the
//     distance is named. Without it, the complex pair of largest energy in the fit (the
//     energy of its least-squares amplitudes over the rows) or the one nearest
//     omega_hint; else the slowest significant positive real mode (a real double root
//     is averaged).
//  7. Uncertainty: the largest of (a) the RMS change over 8 (16 on small problems)
//     refits with white noise of the level left in the discarded singular values
//     (parametric bootstrap), (b) the standard error over 8 fits on disjoint
//     interleaved sample groups (k >= 4; catches correlated noise such as
//     quantization), (c) the change with model order M + 2.
//  8. Growth: the dominant mode growing beyond 3x its uncertainty, or another
//     significant mode at least doubling over the record, makes the result divergent,
//     provided the samples show it (the last tenth's peak above the first tenth's);
//     otherwise it is taken for a glitch at the record's end (or a ramp).
//  9. Noise-limited tail: trailing blocks whose RMS is below 3x that noise level are
//     dropped and the fit repeated once.
#include "hybridsim/analysis/mode_fit.hpp"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <limits>
#include <numeric>
#include <sstream>

namespace hybridsim {
namespace {

using cd = std::complex<double>;

constexpr std::size_t kMinSamples = 8;     // fewer used samples: not fitted
constexpr std::size_t kMinDecimated = 16;  // used samples per sub-sequence, at least
constexpr double kTailRel = 1e-9;          // data below this fraction of the peak: dropped
constexpr double kStepTarget = 0.3;        // |s| k T per used sample
constexpr std::size_t kMaxCols = 21;       // pencil columns L + 1
constexpr std::size_t kMaxRows = 12000;    // Hankel rows (start samples), evenly thinned
constexpr int kMaxOrder = 12;
constexpr int kBootstrap = 8;          // refits with noise (16 on small problems)
constexpr int kGroups = 8;             // disjoint sample groups for the spread
constexpr double kSignificant = 1e-3;  // energy fraction for a mode to count

struct Layout {
  std::size_t n0 = 0, n1 = 0;  // used range [n0, n1)
  std::size_t k = 1;           // stride
  std::size_t L = 0;           // pencil columns - 1
};

/// The samples seen by the fit: y[n] * scale, plus deterministic white noise of RMS
/// `noise` (replica `rep`) for the bootstrap refits.
struct Sampler {
  const double* y = nullptr;
  double scale = 1;
  double noise = 0;
  int rep = 0;
  double operator()(std::size_t n) const;
};

struct Pencil {
  bool ok = false;
  std::vector<cd> w;           // roots of the strided sequence, w = z^k
  std::vector<double> energy;  // energy of each mode in the fit
  Eigen::VectorXd sv;
  int M = 0;
  std::size_t rows = 0;
  double noise_sigma = 0;   // per-sample noise left in the discarded singular values
  double residual_rel = 0;  // Frobenius residual of the rank-M approximation, relative
};

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// Deterministic unit-variance noise for sample n of replica r (uniform, zero mean).
double unit_noise(std::size_t n, int r) {
  const std::uint64_t h = splitmix64(static_cast<std::uint64_t>(n) * 0x2545F4914F6CDD1DULL ^
                                     (static_cast<std::uint64_t>(r) + 1) * 0x9E3779B97F4A7C15ULL);
  const double u = static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);  // [0,1)
  return (2.0 * u - 1.0) * std::sqrt(3.0);
}

double Sampler::operator()(std::size_t n) const {
  const double v = y[n] * scale;
  return noise > 0 ? v + noise * unit_noise(n, rep) : v;
}

/// Start samples of the Hankel rows; group >= 0 keeps only the rows whose sub-sequence
/// (offset modulo k) falls in group `group` of `groups` (disjoint samples per group).
std::vector<std::size_t> make_rows(const Layout& lay, int group, int groups) {
  std::vector<std::size_t> rows;
  const std::size_t span = lay.L * lay.k;
  if (lay.n1 <= lay.n0 + span) return rows;
  const std::size_t count = lay.n1 - lay.n0 - span;
  std::size_t step = std::max<std::size_t>(1, (count + kMaxRows - 1) / kMaxRows);
  if (step > 1 && lay.k > 1) {
    while (std::gcd(step, lay.k) != 1) ++step;  // visit every sub-sequence
  }
  rows.reserve(count / step + 1);
  for (std::size_t j = lay.n0; j < lay.n0 + count; j += step) {
    if (group >= 0) {
      const std::size_t off = (j - lay.n0) % lay.k;
      if (static_cast<int>(off * static_cast<std::size_t>(groups) / lay.k) != group) continue;
    }
    rows.push_back(j);
  }
  return rows;
}

/// Matrix pencil on the strided Hankel matrix. M_fixed > 0 fixes the model order.
Pencil pencil(const Sampler& y, const std::vector<std::size_t>& rows, const Layout& lay, int M_fixed,
              int M_cap, bool want_energy = true) {
  Pencil p;
  const Eigen::Index cols = static_cast<Eigen::Index>(lay.L) + 1;
  const Eigen::Index nr = static_cast<Eigen::Index>(rows.size());
  if (cols < 3 || nr < cols) return p;
  // R factor of the Hankel matrix H, by QR of [R; next block of rows] block after block
  // (cache-sized blocks; H itself is never formed).
  constexpr Eigen::Index kBlock = 512;
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(cols, cols);
  Eigen::MatrixXd B;
  for (Eigen::Index i0 = 0; i0 < nr; i0 += kBlock) {
    const Eigen::Index nb = std::min(kBlock, nr - i0);
    B.resize(cols + nb, cols);
    B.topRows(cols) = R;
    for (Eigen::Index c = 0; c < cols; ++c) {
      const std::size_t off = static_cast<std::size_t>(c) * lay.k;
      for (Eigen::Index i = 0; i < nb; ++i) B(cols + i, c) = y(rows[static_cast<std::size_t>(i0 + i)] + off);
    }
    Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(B);
    R = B.topRows(cols).triangularView<Eigen::Upper>();
  }
  if (!R.allFinite()) return p;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(R, Eigen::ComputeFullV);
  p.sv = svd.singularValues();
  if (!(p.sv(0) > 0) || !std::isfinite(p.sv(0))) return p;

  int M = 0;
  if (M_fixed > 0) {
    M = std::min<int>(M_fixed, static_cast<int>(cols) - 1);
  } else {
    // Noise floor: median of the smallest quarter of the spectrum (at least 2 values).
    const Eigen::Index nlow = std::max<Eigen::Index>(2, cols / 4);
    std::vector<double> lower(p.sv.data() + (cols - nlow), p.sv.data() + cols);
    std::nth_element(lower.begin(), lower.begin() + lower.size() / 2, lower.end());
    const double floor = lower[lower.size() / 2];
    // Above the largest noise singular value: they spread up to ~(1 + 2 sqrt(cols/rows))
    // times their median for white noise (Marchenko-Pastur), ~5x the lower quartile
    // for a square matrix.
    const double fac = 3.0 + 5.0 * std::sqrt(static_cast<double>(cols) / static_cast<double>(nr));
    const double thr = std::max(fac * floor, 1e-14 * p.sv(0));
    while (M < cols && p.sv(M) > thr) ++M;
    M = std::clamp(M, 1, std::max(1, M_cap));
  }
  p.M = M;
  p.rows = rows.size();

  double tail = 0, total = 0;
  for (Eigen::Index i = 0; i < cols; ++i) {
    total += p.sv(i) * p.sv(i);
    if (i >= M) tail += p.sv(i) * p.sv(i);
  }
  p.residual_rel = std::sqrt(tail / total);
  const double dof = static_cast<double>(nr - M) * static_cast<double>(cols - M);
  p.noise_sigma = dof > 0 ? std::sqrt(tail / dof) : 0.0;

  const Eigen::MatrixXd VM = svd.matrixV().leftCols(M);
  const Eigen::MatrixXd Vt = VM.topRows(cols - 1);
  const Eigen::MatrixXd Vb = VM.bottomRows(cols - 1);
  const Eigen::MatrixXd A = Vt.colPivHouseholderQr().solve(Vb);
  if (!A.allFinite()) return p;
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  if (es.info() != Eigen::Success) return p;
  const Eigen::VectorXcd ev = es.eigenvalues();

  // Energy of each mode: sum over the rows of its squared LS amplitude on the Vandermonde
  // basis (the mode's energy in the record), through R: ||H p||^2 = ||R p||^2.
  Eigen::MatrixXcd V(cols, M);
  for (int i = 0; i < M; ++i) {
    cd z = 1.0;
    for (Eigen::Index c = 0; c < cols; ++c) {
      V(c, i) = z;
      z *= ev(i);
    }
  }
  const Eigen::MatrixXcd P = V.completeOrthogonalDecomposition().pseudoInverse();  // M x cols
  const Eigen::MatrixXcd Rc = R.cast<cd>();
  p.w.resize(static_cast<std::size_t>(M));
  p.energy.assign(static_cast<std::size_t>(M), 0.0);
  if (!want_energy) {
    for (int i = 0; i < M; ++i) p.w[static_cast<std::size_t>(i)] = ev(i);
    p.ok = true;
    return p;
  }
  for (int i = 0; i < M; ++i) {
    p.w[static_cast<std::size_t>(i)] = ev(i);
    const Eigen::VectorXcd coef = Rc * P.row(i).transpose();
    const double e = coef.squaredNorm();
    p.energy[static_cast<std::size_t>(i)] = std::isfinite(e) ? e : 0.0;
  }
  p.ok = true;
  return p;
}

/// s = ln(w) / (k T); -inf real part for w = 0.
cd root_to_s(cd w, double kT) {
  if (std::abs(w) < 1e-300) return {-std::numeric_limits<double>::infinity(), 0.0};
  return std::log(w) / kT;
}

struct Pick {
  int idx = -1;
  bool complex = false;
  int partner = -1;  // the other real root of a split pair (real pick only)
  int alt = -1;      // a near-equal candidate (ambiguous choice)
};

double mode_energy(const Pencil& p, std::size_t i) {
  return p.w[i].imag() != 0 ? 2 * p.energy[i] : p.energy[i];
}

/// Nearest e^{s_ideal dt} in the z plane among the significant modes (Im w >= 0): the
/// rule that defines the principal root, on measured roots. A real pick (a split pair)
/// gets its partner, the next-nearest real root; the next-nearest other mode within
/// kAmbiguity of the distance is reported as the alternative.
Pick select_by_ideal(const Pencil& p, double kT, double dt, cd s_ideal, double emax) {
  Pick pick;
  const cd zi = std::exp(s_ideal * dt);
  struct Cand {
    int i;
    double d;
    cd s;
  };
  std::vector<Cand> c;
  for (std::size_t i = 0; i < p.w.size(); ++i) {
    if (p.w[i].imag() < 0 || std::abs(p.w[i]) < 1e-300) continue;
    if (mode_energy(p, i) < kSignificant * emax) continue;
    const cd s = root_to_s(p.w[i], kT);
    if (!std::isfinite(s.real())) continue;
    c.push_back({static_cast<int>(i), std::abs(std::exp(s * dt) - zi), s});
  }
  if (c.empty()) return pick;
  std::sort(c.begin(), c.end(), [](const Cand& a, const Cand& b) { return a.d < b.d; });
  pick.idx = c[0].i;
  pick.complex = p.w[static_cast<std::size_t>(c[0].i)].imag() > 0;
  // Roots within 1e-5 of each other are one (double) root split by round-off.
  auto same = [&](const Cand& a, const Cand& b) {
    return std::abs(a.s - b.s) <= 1e-5 * std::max(std::abs(a.s), std::abs(b.s));
  };
  std::size_t next = 1;
  if (!pick.complex && s_ideal.imag() > 0) {
    // The ideal loop oscillates, so a real principal is a member of a split pair. When
    // the nearest mode is a lone real one and a complex mode is not much farther, one
    // record cannot tell which is the loop's own: an extraneous real root (the DAC
    // delay's, rising from z = 0) beside the principal pair, or the slower member of a
    // split pair beside a complex pair its faster member formed with that extraneous root
    // (or beside the updating's extraneous pair). The configurations look alike (no
    // updating, aT 0.3: zeta 0.8 is the first, 0.85 the second, at distance ratios 2.2
    // and 3.1), and only the roots' paths in T tell them apart (the theory follows them).
    // So the nearest is reported and the complex one is named as the other candidate.
    int reals = 0;
    for (std::size_t j = 0; j < c.size(); ++j)
      if (p.w[static_cast<std::size_t>(c[j].i)].imag() == 0 && (j == 0 || !same(c[0], c[j]))) ++reals;
    if (reals < 2) {
      for (std::size_t j = 1; j < c.size(); ++j) {
        if (p.w[static_cast<std::size_t>(c[j].i)].imag() == 0) continue;
        if (c[j].d <= kLoneRealAmbiguity * c[0].d) pick.alt = c[j].i;
        return pick;
      }
    }
  }
  if (!pick.complex) {
    for (std::size_t j = 1; j < c.size(); ++j) {
      if (p.w[static_cast<std::size_t>(c[j].i)].imag() != 0 || same(c[0], c[j])) continue;
      pick.partner = c[j].i;
      break;
    }
  }
  for (; next < c.size(); ++next) {
    if (c[next].i == pick.partner || same(c[0], c[next])) continue;
    if (c[next].d <= kAmbiguity * c[0].d) pick.alt = c[next].i;
    break;
  }
  if (pick.alt < 0 && pick.partner >= 0 && s_ideal.imag() > 0) {
    // A split pair's principal is its slower member. When the partner decays more slowly
    // than the nearest real mode and is not much farther (analog updating with a DAC delay
    // and no sample-hold at aT ~1.5: the pair split into z = 0.19 and -0.46, the nearer
    // 0.19 by 1.35x), one record cannot tell the slower member from an extraneous real root
    // either: the partner is named as the other candidate.
    const auto& w = p.w;
    for (const Cand& k : c)
      if (k.i == pick.partner &&
          std::abs(w[static_cast<std::size_t>(k.i)]) > std::abs(w[static_cast<std::size_t>(pick.idx)]) &&
          k.d <= kLoneRealAmbiguity * c[0].d)
        pick.alt = k.i;
  }
  return pick;
}

/// The dominant mode: nearest the ideal root (s_ideal given), else the complex pair of
/// largest energy (or nearest omega_hint), else the slowest-decaying significant
/// positive real mode.
Pick select_mode(const Pencil& p, double kT, double dt, const ModeFitOptions& opt) {
  Pick pick;
  double emax = 0;
  for (std::size_t i = 0; i < p.w.size(); ++i)
    if (std::abs(p.w[i]) > 1e-300) emax = std::max(emax, mode_energy(p, i));
  if (!(emax > 0)) return pick;
  if (opt.s_ideal != 0.0) {
    // Significance against the modes that do not grow when there are any: a growing mode
    // fitted to a glitch at the record's end (real-time jitter) can carry a huge energy.
    double edec = 0;
    for (std::size_t i = 0; i < p.w.size(); ++i)
      if (std::abs(p.w[i]) <= 1 && std::abs(p.w[i]) > 1e-300) edec = std::max(edec, mode_energy(p, i));
    return select_by_ideal(p, kT, dt, opt.s_ideal, edec > 0 ? edec : emax);
  }
  const double omega_hint = opt.omega_hint;
  double best = -1;
  for (std::size_t i = 0; i < p.w.size(); ++i) {
    if (!(p.w[i].imag() > 0)) continue;
    const double e = 2 * p.energy[i];
    if (e < kSignificant * emax) continue;
    double score = e;
    if (omega_hint > 0) {
      const double om = root_to_s(p.w[i], kT).imag();
      score = -std::abs(std::log(om / omega_hint));
    }
    if (score > best) {
      best = score;
      pick.idx = static_cast<int>(i);
      pick.complex = true;
    }
  }
  if (pick.idx >= 0) return pick;
  double wbest = 0;
  for (std::size_t i = 0; i < p.w.size(); ++i) {
    if (p.w[i].imag() != 0 || !(p.w[i].real() > 0)) continue;
    if (p.energy[i] < kSignificant * emax) continue;
    if (p.w[i].real() > wbest) {
      wbest = p.w[i].real();
      pick.idx = static_cast<int>(i);
    }
  }
  return pick;
}

/// s of mode `idx`; a real root is averaged with the other real roots within 1e-5
/// relative of it: a double real root (critical damping) comes out of the pencil split
/// by ~sqrt(round-off), but the mean of the split pair is well conditioned.
cd mode_s(const Pencil& p, std::size_t idx, double kT) {
  const cd s = root_to_s(p.w[idx], kT);
  if (p.w[idx].imag() != 0 || !std::isfinite(s.real())) return s;
  double sum = s.real();
  int n = 1;
  for (std::size_t j = 0; j < p.w.size(); ++j) {
    if (j == idx || p.w[j].imag() != 0 || !(p.w[j].real() > 0)) continue;
    const double sj = std::log(p.w[j].real()) / kT;
    if (std::abs(sj - s.real()) <= 1e-5 * std::abs(s.real())) {
      sum += sj;
      ++n;
    }
  }
  return {sum / n, 0.0};
}

/// Root of `p` nearest (in the s plane) to `s_ref` (through mode_s), or NaN.
cd nearest_s(const Pencil& p, cd s_ref, double kT) {
  cd best{std::numeric_limits<double>::quiet_NaN(), 0.0};
  double dbest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p.w.size(); ++i) {
    const cd s = root_to_s(p.w[i], kT);
    if (!std::isfinite(s.real())) continue;
    const double d = std::abs(s - s_ref);
    if (d < dbest) {
      dbest = d;
      best = mode_s(p, i, kT);
    }
  }
  return best;
}

struct Analysis {
  bool ok = false;
  std::string message;
  Pencil p;
  Pick pick;
  cd s;  // selected continuous-time root (rad/s), imag >= 0
  cd w;  // its strided z root
  double sig_unc = 0, om_unc = 0;
  std::size_t rows = 0;
};

Analysis analyze(const Sampler& y, const Layout& lay, double dt, const ModeFitOptions& opt) {
  Analysis an;
  const double kT = static_cast<double>(lay.k) * dt;
  const std::vector<std::size_t> rows = make_rows(lay, -1, 0);
  const int cols = static_cast<int>(lay.L) + 1;
  const int cap = std::min(kMaxOrder, cols - 2);
  const int order = opt.order > 0 ? static_cast<int>(opt.order) : 0;
  an.p = pencil(y, rows, lay, order, cap);
  an.rows = rows.size();
  if (!an.p.ok) {
    an.message = "the pencil fit failed (too few samples for the model order)";
    return an;
  }
  an.pick = select_mode(an.p, kT, dt, opt);
  if (an.pick.idx < 0) {
    an.message = "no decaying or oscillating mode found in the samples";
    return an;
  }
  // A split pair is reported by its slower root: the one that dominates the response.
  if (an.pick.partner >= 0 && an.p.w[static_cast<std::size_t>(an.pick.partner)].real() >
                                  an.p.w[static_cast<std::size_t>(an.pick.idx)].real()) {
    std::swap(an.pick.idx, an.pick.partner);
    // The partner named as the other candidate is now the reported root: the other
    // candidate is the nearer one it was compared with.
    if (an.pick.alt == an.pick.idx) an.pick.alt = an.pick.partner;
  }
  an.w = an.p.w[static_cast<std::size_t>(an.pick.idx)];
  an.s = mode_s(an.p, static_cast<std::size_t>(an.pick.idx), kT);
  const int M = an.p.M;

  // (a) parametric bootstrap with the noise level left in the residual.
  double bs = 0, bo = 0;
  int nb = 0;
  if (an.p.noise_sigma > 0) {
    const double sn = an.p.noise_sigma;
    const int nrep = an.rows * static_cast<std::size_t>(cols) > 100000 ? kBootstrap : 2 * kBootstrap;
    for (int r = 0; r < nrep; ++r) {
      Sampler yr = y;
      yr.noise = sn;
      yr.rep = r;
      const Pencil q = pencil(yr, rows, lay, M, cap, false);
      if (!q.ok) continue;
      const cd s = nearest_s(q, an.s, kT);
      if (!std::isfinite(s.real())) continue;
      bs += std::pow(s.real() - an.s.real(), 2);
      bo += std::pow(std::abs(s.imag()) - an.s.imag(), 2);
      ++nb;
    }
  }
  if (nb > 0) {
    an.sig_unc = std::sqrt(bs / nb);
    an.om_unc = std::sqrt(bo / nb);
  }
  // (b) disjoint interleaved groups of sub-sequences.
  const int G = static_cast<int>(std::min<std::size_t>(kGroups, lay.k));
  if (G >= 4) {
    std::vector<cd> sg;
    for (int g = 0; g < G; ++g) {
      const std::vector<std::size_t> rg = make_rows(lay, g, G);
      if (rg.size() < 2 * static_cast<std::size_t>(cols)) continue;
      const Pencil q = pencil(y, rg, lay, M, cap, false);
      if (!q.ok) continue;
      const cd s = nearest_s(q, an.s, kT);
      if (std::isfinite(s.real())) sg.emplace_back(s.real(), std::abs(s.imag()));
    }
    if (sg.size() >= 4) {
      cd mean = 0;
      for (const cd& s : sg) mean += s;
      mean /= static_cast<double>(sg.size());
      double vs = 0, vo = 0;
      for (const cd& s : sg) {
        vs += std::pow(s.real() - mean.real(), 2);
        vo += std::pow(s.imag() - mean.imag(), 2);
      }
      const double n = static_cast<double>(sg.size());
      an.sig_unc = std::max(an.sig_unc, std::sqrt(vs / (n - 1) / n));
      an.om_unc = std::max(an.om_unc, std::sqrt(vo / (n - 1) / n));
    }
  }
  // (c) sensitivity to the model order.
  if (2 * (M + 2) <= cols) {
    const Pencil q = pencil(y, rows, lay, M + 2, cap, false);
    if (q.ok) {
      const cd s = nearest_s(q, an.s, kT);
      if (std::isfinite(s.real())) {
        an.sig_unc = std::max(an.sig_unc, std::abs(s.real() - an.s.real()));
        an.om_unc = std::max(an.om_unc, std::abs(std::abs(s.imag()) - an.s.imag()));
      }
    }
  }
  an.ok = true;
  return an;
}

/// The fitted root `s` is s_ideal's mode: its frame root lies nearer e^{s_ideal dt} than
/// the root of every other mode of the loop (always true without other_modes).
bool is_the_mode(cd s, double dt, const ModeFitOptions& opt) {
  if (opt.s_ideal == 0.0 || opt.other_modes.empty()) return true;
  const cd z = std::exp(cd(s.real(), std::abs(s.imag())) * dt);
  const double d = std::abs(z - std::exp(opt.s_ideal * dt));
  for (const cd& o : opt.other_modes)
    if (std::abs(z - std::exp(cd(o.real(), std::abs(o.imag())) * dt)) < d) return false;
  return true;
}

/// Stride from the relative RMS difference at doubling lags.
std::size_t auto_stride(const std::vector<double>& y, std::size_t n1, std::size_t kmax) {
  for (std::size_t m = 1; m <= kmax; m *= 2) {
    const std::size_t s = std::min<std::size_t>(2 * m + 4, n1 / 4);
    if (n1 < s + m + 8) break;
    const std::size_t step = std::max<std::size_t>(1, (n1 - m - s) / 200000);
    double num = 0, den = 0;
    for (std::size_t n = s; n + m < n1; n += step) {
      num += (y[n + m] - y[n]) * (y[n + m] - y[n]);
      den += y[n] * y[n];
    }
    if (!(den > 0)) break;
    const double D = std::sqrt(num / den);
    if (D >= 0.5 * kStepTarget) {
      const double k = std::round(static_cast<double>(m) * kStepTarget / D);
      return std::clamp<std::size_t>(static_cast<std::size_t>(std::max(1.0, k)), 1, kmax);
    }
  }
  return kmax;
}

std::size_t stride_cap(std::size_t nrange) {
  return std::max<std::size_t>(1, (nrange - 1) / (kMinDecimated - 1));
}

Layout make_layout(std::size_t n0, std::size_t n1, std::size_t k) {
  Layout lay;
  lay.n0 = n0;
  lay.n1 = n1;
  lay.k = k;
  const std::size_t nd = (n1 - n0 - 1) / k + 1;  // samples per sub-sequence
  // As many columns as rows when the record is short (k = 1), at most kMaxCols.
  lay.L = std::min<std::size_t>(kMaxCols - 1, std::max<std::size_t>(2, (nd - 1) / 2));
  return lay;
}

/// Fit of y[0, n_lim) without the divergence check; `res` gets the result fields.
void fit_range(const std::vector<double>& y, std::size_t n_lim, double dt, const ModeFitOptions& opt,
               ModeFit& res) {
  double peak = 0, ymin = std::numeric_limits<double>::infinity(), ymax = -ymin;
  for (std::size_t n = 0; n < n_lim; ++n) {
    peak = std::max(peak, std::abs(y[n]));
    ymin = std::min(ymin, y[n]);
    ymax = std::max(ymax, y[n]);
  }
  if (n_lim < kMinSamples) {
    res.message =
        "too few samples (" + std::to_string(n_lim) + ", need at least " + std::to_string(kMinSamples) + ")";
    return;
  }
  if (!(peak > 0)) {
    res.message = "the signal is identically zero";
    return;
  }
  if (ymax - ymin <= 1e-12 * peak) {
    res.message = "the signal is constant: no decaying or oscillating mode";
    return;
  }
  std::size_t n1 = n_lim;
  while (n1 > 0 && std::abs(y[n1 - 1]) < kTailRel * peak) --n1;

  std::size_t k = opt.stride > 0 ? opt.stride : auto_stride(y, n1, stride_cap(n1));
  auto skip_for = [&](std::size_t kk) -> std::size_t {
    if (opt.skip >= 0) return static_cast<std::size_t>(opt.skip);
    return kk >= 8 ? std::min<std::size_t>(kk + 16, n1 / 10) : 0;
  };

  Analysis an;
  Layout lay;
  double scale = 1;
  std::size_t kceil = std::numeric_limits<std::size_t>::max();  // strides found aliased
  for (int iter = 0; iter < 8; ++iter) {
    const std::size_t n0 = skip_for(k);
    if (n0 >= n1 || n1 - n0 < kMinSamples) {
      res.message = "too few samples after skipping " + std::to_string(n0) +
                    " and dropping the decayed tail (" + std::to_string(n1 > n0 ? n1 - n0 : 0) + " left)";
      return;
    }
    if (opt.stride == 0) k = std::min(k, stride_cap(n1 - n0));
    if (opt.stride > 0 && (n1 - n0 - 1) / k + 1 < kMinSamples) {
      res.message = "too few samples for stride " + std::to_string(k);
      return;
    }
    lay = make_layout(n0, n1, k);
    double pk = 0;
    for (std::size_t n = n0; n < n1; ++n) pk = std::max(pk, std::abs(y[n]));
    if (!(pk > 0)) {
      res.message = "the signal is zero after the skipped samples";
      return;
    }
    scale = 1.0 / pk;
    Sampler ys;
    ys.y = y.data();
    ys.scale = scale;
    an = analyze(ys, lay, dt, opt);
    if (!an.ok || opt.stride > 0) break;
    // Re-choose the stride from the fitted mode when it is far from the target step.
    const double step = std::abs(std::log(an.w));
    const double ang = std::abs(std::arg(an.w));
    std::size_t knew = k;
    if (ang > 2.0 && k > 1) {
      knew = std::max<std::size_t>(1, static_cast<std::size_t>(static_cast<double>(k) * 0.6 / ang));
      kceil = knew;
    } else if (step < 0.05 && step > 0) {
      knew = std::min({kceil, stride_cap(n1 - skip_for(k)),
                       static_cast<std::size_t>(static_cast<double>(k) * kStepTarget / step)});
      knew = std::max(knew, k);
    }
    if (knew == k && k > 1) {
      // Aliasing check: a mode whose true angle per stride exceeds pi shows a different
      // apparent frequency at another stride; refit at 2k/3 and compare.
      const std::size_t k2 = std::max<std::size_t>(1, 2 * k / 3);
      const Layout lay2 = make_layout(n0, n1, k2);
      const int cols2 = static_cast<int>(lay2.L) + 1;
      const Pencil q = pencil(ys, make_rows(lay2, -1, 0), lay2, 0, std::min(kMaxOrder, cols2 - 2), false);
      const cd s2 = q.ok ? nearest_s(q, an.s, static_cast<double>(k2) * dt) : cd(NAN, 0);
      const double tol = 10 * std::hypot(an.sig_unc, an.om_unc) + 1e-6 * std::abs(an.s);
      if (!(std::abs(s2 - an.s) <= tol)) {
        knew = std::max<std::size_t>(1, k / 3);
        kceil = knew;
      }
    }
    if (knew == k) break;
    k = knew;
  }
  // Noise-limited tail: blocks at the end whose RMS is below 3x the noise left in the
  // fit carry no signal; drop them and refit once.
  if (an.ok && an.p.noise_sigma > 0) {
    const double sn = an.p.noise_sigma / scale;
    const std::size_t B = std::max<std::size_t>(8, 4 * lay.k);
    std::size_t m1 = lay.n1;
    while (m1 >= lay.n0 + 2 * B) {
      double ss = 0;
      for (std::size_t n = m1 - B; n < m1; ++n) ss += y[n] * y[n];
      if (std::sqrt(ss / static_cast<double>(B)) > 3 * sn) break;
      m1 -= B;
    }
    const std::size_t used = lay.n1 - lay.n0;
    if (m1 + std::max(B, used / 20) <= lay.n1 && m1 - lay.n0 >= 2 * kMinSamples) {
      const Layout lay2 = make_layout(lay.n0, m1, lay.k);
      Sampler ys;
      ys.y = y.data();
      ys.scale = scale;
      Analysis an2 = analyze(ys, lay2, dt, opt);
      if (an2.ok) {
        an = std::move(an2);
        lay = lay2;
      }
    }
  }
  if (an.ok && !is_the_mode(an.s, dt, opt)) {
    // Not the mode asked for: a fast mode is gone before the slow modes' stride and skip
    // see it. Refit the record's start frame by frame, over ~25 time constants of it.
    const double per_frame = std::abs(opt.s_ideal) * dt;  // e-folds (radians) a sample
    const std::size_t want = static_cast<std::size_t>(std::ceil(25.0 / std::max(per_frame, 1e-300)));
    const std::size_t span = std::min(n1, std::max<std::size_t>(4 * kMinSamples, std::min(want, kMaxRows)));
    Analysis near;
    Layout lay_near;
    if (span >= 2 * kMinSamples) {
      lay_near = make_layout(0, span, 1);
      double pk = 0;
      for (std::size_t n = 0; n < span; ++n) pk = std::max(pk, std::abs(y[n]));
      Sampler ys;
      ys.y = y.data();
      ys.scale = pk > 0 ? 1.0 / pk : 1.0;
      near = analyze(ys, lay_near, dt, opt);
    }
    if (near.ok && is_the_mode(near.s, dt, opt)) {
      an = std::move(near);
      lay = lay_near;
    } else {
      std::ostringstream os;
      os << "the mode asked for (s = " << opt.s_ideal.real();
      if (opt.s_ideal.imag() != 0)
        os << (opt.s_ideal.imag() > 0 ? " + " : " - ") << std::abs(opt.s_ideal.imag()) << "i";
      os << " 1/s) is not seen in this record: ";
      const double frames_to_1e9 = std::log(1e9) / std::max(-opt.s_ideal.real() * dt, 1e-300);
      if (opt.s_ideal.real() < 0 && frames_to_1e9 < 2.0 * kMinSamples)
        os << "it decays by 1e9 within " << std::ceil(frames_to_1e9) << " frames, too few to fit";
      else
        os << "no fitted mode lies nearer it than the loop's other modes (it is not excited enough on "
              "this channel)";
      os << "; the fit's nearest mode, sigma " << an.s.real() << " 1/s, omega " << std::abs(an.s.imag())
         << " rad/s, belongs to another mode";
      res.stride = lay.k;
      res.skip = static_cast<long>(lay.n0);
      res.samples_used = lay.n1 - lay.n0;
      res.message = os.str();
      return;
    }
  }
  res.stride = lay.k;
  res.skip = static_cast<long>(lay.n0);
  res.samples_used = lay.n1 - lay.n0;
  if (!an.ok) {
    res.message = an.message;
    return;
  }
  res.order = static_cast<std::size_t>(an.p.M);
  res.residual_rms = an.p.residual_rel;
  res.sigma = an.s.real();
  res.omega = an.pick.complex ? an.s.imag() : 0.0;
  res.sigma_uncertainty = an.sig_unc;
  res.omega_uncertainty = an.pick.complex ? an.om_unc : 0.0;
  res.oscillatory = an.pick.complex;
  const double kTr = static_cast<double>(lay.k) * dt;
  if (!an.pick.complex) {
    for (int i : {an.pick.idx, an.pick.partner}) {
      if (i < 0) continue;
      const double sr = root_to_s(an.p.w[static_cast<std::size_t>(i)], kTr).real();
      // A negative real root (s at the Nyquist frequency) keeps its sign when the record
      // is not subsampled, as the theory's real_roots do.
      const double zr = an.p.w[static_cast<std::size_t>(i)].real();
      res.real_roots.push_back({lay.k == 1 && zr < 0 ? -std::exp(sr * dt) : std::exp(sr * dt), sr});
    }
  }
  if (an.pick.alt >= 0) {
    const cd sa = root_to_s(an.p.w[static_cast<std::size_t>(an.pick.alt)], kTr);
    res.ambiguous = true;
    res.alt_sigma = sa.real();
    res.alt_omega = std::abs(sa.imag());
  }
  if (res.oscillatory && (res.omega <= 2 * res.omega_uncertainty || res.omega < 1e-3 * std::abs(res.sigma))) {
    // A pair split only by noise or round-off (a double real root): not oscillatory;
    // the mean of the pair, Re s, is the well-conditioned decay rate.
    res.oscillatory = false;
    res.omega = 0;
  }
  if (!std::isfinite(res.sigma) || !std::isfinite(res.omega)) {
    res.message = "the fit gave a non-finite root";
    res.sigma = res.omega = 0;
    return;
  }
  res.ok = true;
  if (!res.oscillatory && res.real_roots.empty())
    res.real_roots.push_back({std::exp(res.sigma * dt), res.sigma});

  // Growing envelope: the dominant mode, or any significant mode, grows over the record.
  const double kT = static_cast<double>(lay.k) * dt;
  const double trec = static_cast<double>(lay.n1 - lay.n0) * dt;
  double emax = 0;
  for (double e : an.p.energy) emax = std::max(emax, e);
  int grow = -1;
  double grow_rate = 0;
  if (res.sigma > 3 * res.sigma_uncertainty && res.sigma * trec > std::log(1.01)) {
    grow = an.pick.idx;
    grow_rate = res.sigma;
  }
  // Another significant mode counts only when it at least doubles over the record: a slow
  // decaying mode seen over a small part of its time constant (a step into a loop with a
  // near-neutral mode, the F-16's flight path) is a ramp, and a ramp fits as a pair of
  // real modes on either side of z = 1, one "growing" by a few tens of percent.
  for (std::size_t i = 0; i < an.p.w.size(); ++i) {
    if (an.p.energy[i] < kSignificant * emax) continue;
    const cd s = root_to_s(an.p.w[i], kT);
    if (s.real() * trec > std::log(2.0) && s.real() > grow_rate) {
      grow = static_cast<int>(i);
      grow_rate = s.real();
    }
  }
  if (grow >= 0) {
    // The samples must show the growth: the peak of the last tenth of the record above
    // the first tenth's. Otherwise the growing mode fits a glitch, not the loop.
    // Each window spans at least a period of the growing mode: a tenth of a short record
    // can be a quarter period, whose peak depends on the phase (150 frames of a pair
    // growing 1.45x with 63 frames a period were "taken for a glitch").
    const cd sg = root_to_s(an.p.w[static_cast<std::size_t>(grow)], kT);
    const double period = sg.imag() != 0 ? 2 * M_PI / std::abs(sg.imag()) / dt : 0.0;
    std::size_t w = std::max<std::size_t>(kMinSamples, (lay.n1 - lay.n0) / 10);
    if (period > static_cast<double>(w)) w = static_cast<std::size_t>(std::ceil(period));
    w = std::min(w, (lay.n1 - lay.n0) / 2);
    double early = 0, late = 0;
    for (std::size_t n = lay.n0; n < std::min(lay.n1, lay.n0 + w); ++n)
      early = std::max(early, std::abs(y[n]));
    for (std::size_t n = lay.n1 > w ? lay.n1 - w : 0; n < lay.n1; ++n) late = std::max(late, std::abs(y[n]));
    if (!(late > early)) {
      const cd s = root_to_s(an.p.w[static_cast<std::size_t>(grow)], kT);
      std::ostringstream os;
      os << "a growing mode (sigma = " << s.real()
         << " 1/s) fits the record, but the response does not grow: "
         << "taken for a glitch, not the loop";
      res.message = os.str();
      if (grow == an.pick.idx) {
        res.ok = false;
        res.message += "; no reliable decaying mode";
      }
      grow = -1;
    }
  }
  if (grow >= 0) {
    const cd s = root_to_s(an.p.w[static_cast<std::size_t>(grow)], kT);
    res.ok = false;
    res.divergent = true;
    res.sigma = s.real();
    res.omega = std::abs(s.imag());
    res.oscillatory = s.imag() != 0;
    std::ostringstream os;
    os << "the response grows (sigma = " << res.sigma << " 1/s): unstable, not fitted as a "
       << "decaying mode";
    res.message = os.str();
  }
}

}  // namespace

ModeFit fit_dominant_mode(const std::vector<double>& y, double dt, const ModeFitOptions& opt) {
  ModeFit res;
  if (!(dt > 0) || !std::isfinite(dt)) {
    res.message = "the sample interval must be positive and finite";
    return res;
  }
  // Divergence: the first sample beyond the limit (or not finite) ends the usable data.
  std::size_t n_lim = y.size();
  for (std::size_t n = 0; n < y.size(); ++n) {
    if (!std::isfinite(y[n]) || std::abs(y[n]) > opt.divergence_limit) {
      n_lim = n;
      break;
    }
  }
  if (n_lim == y.size()) {
    fit_range(y, n_lim, dt, opt, res);
    return res;
  }
  res.divergent = true;
  res.diverged_at = static_cast<long>(n_lim);
  ModeFit pre;
  fit_range(y, n_lim, dt, opt, pre);
  std::ostringstream os;
  os << "the response diverges: sample " << n_lim
     << (std::isfinite(y[n_lim]) ? " exceeds the divergence limit" : " is not finite");
  if ((pre.ok || pre.divergent) && pre.sigma > 0) {
    res.sigma = pre.sigma;
    res.omega = pre.omega;
    res.oscillatory = pre.oscillatory;
    res.sigma_uncertainty = pre.sigma_uncertainty;
    res.omega_uncertainty = pre.omega_uncertainty;
    res.residual_rms = pre.residual_rms;
    res.samples_used = pre.samples_used;
    res.stride = pre.stride;
    res.order = pre.order;
    res.skip = pre.skip;
    os << "; growth rate fitted on the " << n_lim << " samples before it";
  } else {
    os << "; no reliable growth rate from the samples before it";
  }
  res.message = os.str();
  return res;
}

}  // namespace hybridsim
