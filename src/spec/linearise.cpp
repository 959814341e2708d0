#include "hybridsim/spec/linearise.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <Eigen/LU>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/units.hpp"

namespace hybridsim {

namespace {

// Central differences: truncation error ~ h^2 |g'''|, rounding ~ eps |g| / h; the sum is
// least at h ~ eps^(1/3) times the variable's scale (about 6e-6 max(|v|, typical)).
const double kStep = std::cbrt(std::numeric_limits<double>::epsilon());
// Estimated relative error of a Jacobian entry above which the linearisation warns.
constexpr double kWarnRelative = 1e-6;

// The loop's right-hand side and its sampled functions at a point, with one evaluator of
// its own (the evaluator is not shareable).
class Plant {
 public:
  explicit Plant(const LoopSpec& s) : s_(s), m_(*s.patch.equations), ev_(s.patch.equations, 0.0) {}

  std::size_t n() const { return m_.states.size(); }
  std::size_t nu() const { return m_.dacs.size(); }
  std::size_t np() const { return m_.parameters.size(); }
  const EquationModel& model() const { return m_; }

  // The channel values at x; false (and failure()) when an expression is not finite.
  bool channels(const double* x, std::vector<double>& v) {
    v.resize(s_.channels.size());
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (m_.channel_is_expression(k)) {
        if (!ev_.channel(k, 0.0, x, v[k])) return false;
      } else {
        v[k] = 0;
        for (std::size_t i = 0; i < n(); ++i) v[k] += s_.channels[k].row(static_cast<long>(i)) * x[i];
      }
    }
    return true;
  }

  // The DAC outputs the tables give for the channel values (no quantization).
  void dacs(const std::vector<double>& ch, std::vector<double>& u) const {
    u.resize(s_.functions.size());
    double in[FunctionTable::kMaxInputs];
    for (std::size_t j = 0; j < u.size(); ++j) {
      const FunctionSpec& f = s_.functions[j];
      for (std::size_t a = 0; a < f.inputs.size(); ++a) in[a] = ch[f.inputs[a]];
      u[j] = f.table.evaluate(in);
    }
  }

  bool rhs(const double* x, const double* u, double f, const double* p, double* xdot) {
    ev_.clear_failure();
    return ev_.rhs_with(0.0, x, u, f, p, xdot);
  }

  const std::string& failure() const { return ev_.failure(); }

 private:
  const LoopSpec& s_;
  const EquationModel& m_;
  EquationEvaluator ev_;
};

// Index of `name` among the states (>= 0) or the parameters (-1 - index); throws otherwise.
long find_name(const EquationModel& m, const std::string& name, const std::string& what) {
  for (std::size_t i = 0; i < m.states.size(); ++i)
    if (m.states[i] == name) return static_cast<long>(i);
  for (std::size_t i = 0; i < m.parameters.size(); ++i)
    if (m.parameters[i].first == name) return -1 - static_cast<long>(i);
  std::string known;
  for (const auto& s : m.states) known += " " + s;
  for (const auto& p : m.parameters) known += " " + p.first;
  throw InputError(what + ": '" + name + "' is not a state or parameter of the loop (names:" + known + ")");
}

std::string point_text(const EquationModel& m, const std::vector<double>& x) {
  std::string s;
  for (std::size_t i = 0; i < m.states.size(); ++i)
    s += (i ? ", " : "") + m.states[i] + " = " + format_double(x[i]);
  return s;
}

// Fills u, channels and xdot of `op` from op.x and op.params.
void complete(Plant& P, OperatingPoint& op, const std::string& what) {
  if (!P.channels(op.x.data(), op.channels)) throw InputError(what + ": " + P.failure());
  P.dacs(op.channels, op.u);
  op.xdot.assign(P.n(), 0.0);
  if (!P.rhs(op.x.data(), op.u.data(), 0.0, op.params.data(), op.xdot.data()))
    throw InputError(what + ": " + P.failure());
}

OperatingPoint initial_point(const LoopSpec& spec) {
  OperatingPoint op;
  for (const auto& st : spec.patch.states) op.x.push_back(st.initial);
  for (const auto& p : spec.patch.equations->parameters) op.params.push_back(p.second);
  op.how = "initial";
  return op;
}

void need_equations(const LoopSpec& spec, const char* what) {
  if (!spec.patch.equations)
    throw InputError(std::string(what) +
                     ": the loop's analog side is linear (\"A\"); only a loop with \"equations\" "
                     "has a trim");
}

}  // namespace

OperatingPoint operating_point_at(const LoopSpec& spec,
                                  const std::vector<std::pair<std::string, double>>& values,
                                  const std::string& what) {
  need_equations(spec, what.c_str());
  OperatingPoint op = initial_point(spec);
  for (const auto& [name, v] : values) {
    const long i = find_name(*spec.patch.equations, name, what);
    if (i >= 0)
      op.x[static_cast<std::size_t>(i)] = v;
    else
      op.params[static_cast<std::size_t>(-1 - i)] = v;
  }
  op.how = "given";
  Plant P(spec);
  complete(P, op, what);
  return op;
}

OperatingPoint trim(const LoopSpec& spec) {
  need_equations(spec, "trim");
  Plant P(spec);
  const EquationModel& m = P.model();
  const TrimSpec& T = spec.trim;
  std::vector<std::size_t> rows;  // the states held still
  if (T.zero.empty())
    for (std::size_t i = 0; i < P.n(); ++i) rows.push_back(i);
  else
    for (const auto& z : T.zero) rows.push_back(static_cast<std::size_t>(find_name(m, z, "trim.zero")));
  std::vector<long> unknowns;
  if (T.free.empty())
    for (std::size_t r : rows) unknowns.push_back(static_cast<long>(r));
  else
    for (const auto& f : T.free) unknowns.push_back(find_name(m, f, "trim.free"));
  if (unknowns.size() != rows.size())
    throw InputError("trim: " + std::to_string(rows.size()) + " states held still but " +
                     std::to_string(unknowns.size()) + " unknowns");
  const std::size_t N = rows.size();

  OperatingPoint op = initial_point(spec);
  auto value = [&](long k) -> double& {
    return k >= 0 ? op.x[static_cast<std::size_t>(k)] : op.params[static_cast<std::size_t>(-1 - k)];
  };
  auto name_of = [&](long k) {
    return k >= 0 ? m.states[static_cast<std::size_t>(k)]
                  : m.parameters[static_cast<std::size_t>(-1 - k)].first;
  };
  std::vector<double> typical(N, 1.0);
  for (std::size_t i = 0; i < N; ++i)
    for (const auto& [name, v] : T.typical)
      if (name == name_of(unknowns[i])) typical[i] = v;

  std::vector<double> ch, u, xdot(P.n());
  // The residual x'[rows] at the current op; false when the equations are not finite there.
  auto residual = [&](Eigen::VectorXd& r) {
    if (!P.channels(op.x.data(), ch)) return false;
    P.dacs(ch, u);
    if (!P.rhs(op.x.data(), u.data(), 0.0, op.params.data(), xdot.data())) return false;
    r.resize(static_cast<long>(N));
    for (std::size_t i = 0; i < N; ++i) r(static_cast<long>(i)) = xdot[rows[i]];
    return true;
  };
  Eigen::VectorXd r, rp, rm;
  if (!residual(r)) throw InputError("trim: at the initial values: " + P.failure());
  constexpr int kMaxIterations = 50;
  // Converged when every x' is this small against its row's largest term: the rows'
  // scales differ (rad/s against ft/s^2), so the test is per row, by the Jacobian.
  constexpr double kTol = 1e-10;
  Eigen::MatrixXd J(static_cast<long>(N), static_cast<long>(N));
  for (int it = 0;; ++it) {
    // The Jacobian of the residual by central differences.
    for (std::size_t c = 0; c < N; ++c) {
      double& z = value(unknowns[c]);
      const double z0 = z, h = kStep * std::max(std::abs(z0), typical[c]);
      z = z0 + h;
      const bool okp = residual(rp);
      z = z0 - h;
      const bool okm = residual(rm);
      z = z0;
      if (!okp || !okm) throw InputError("trim: differencing " + name_of(unknowns[c]) + ": " + P.failure());
      J.col(static_cast<long>(c)) = (rp - rm) / (2 * h);
    }
    residual(r);
    double worst = 0;
    long worst_row = 0;
    for (long i = 0; i < r.size(); ++i) {
      double scale = 0;
      for (long c = 0; c < J.cols(); ++c)
        scale = std::max(scale, std::abs(J(i, c)) * typical[static_cast<std::size_t>(c)]);
      const double rel = std::abs(r(i)) / std::max(scale, 1e-300);
      if (rel > worst) worst = rel, worst_row = i;
    }
    if (worst <= kTol) {
      op.iterations = it;
      break;
    }
    if (it == kMaxIterations)
      throw InputError("trim: Newton did not converge in " + std::to_string(kMaxIterations) +
                       " iterations: " + m.states[rows[static_cast<std::size_t>(worst_row)]] +
                       "' = " + format_double(r(worst_row)) + " at " + point_text(m, op.x) +
                       "; start nearer the trim (the states' \"initial\") or give \"trim\": {\"at\": ...}");
    Eigen::FullPivLU<Eigen::MatrixXd> lu(J);
    if (lu.rank() < static_cast<long>(N)) {
      std::string names;
      for (long k : unknowns) names += " " + name_of(k);
      throw InputError("trim: the Jacobian of x' = 0 is singular at " + point_text(m, op.x) +
                       ": the unknowns" + names +
                       " do not determine the held states (choose \"free\" and \"zero\" in \"trim\")");
    }
    const Eigen::VectorXd dz = lu.solve(-r);
    // Damped: halve the step until the residual falls (a full Newton step overshoots far
    // from the trim, where the equations are most nonlinear).
    const double r0 = r.lpNorm<Eigen::Infinity>();
    std::vector<double> z0(N);
    for (std::size_t c = 0; c < N; ++c) z0[c] = value(unknowns[c]);
    bool accepted = false;
    for (double lambda = 1; lambda > 1e-6 && !accepted; lambda /= 2) {
      for (std::size_t c = 0; c < N; ++c) value(unknowns[c]) = z0[c] + lambda * dz(static_cast<long>(c));
      Eigen::VectorXd rt;
      accepted = residual(rt) && rt.lpNorm<Eigen::Infinity>() < (1 - 1e-4 * lambda) * r0;
    }
    if (!accepted) {
      for (std::size_t c = 0; c < N; ++c) value(unknowns[c]) = z0[c];
      throw InputError("trim: Newton found no step that reduces x' at " + point_text(m, op.x) +
                       " (max |x'| = " + format_double(r0) +
                       "): no equilibrium near the initial values, or one the tables' " +
                       "cells hide; start nearer it or give \"trim\": {\"at\": ...}");
    }
  }
  op.how = "trim";
  complete(P, op, "trim");
  return op;
}

OperatingPoint default_operating_point(const LoopSpec& spec) {
  need_equations(spec, "operating point");
  if (!spec.trim.at.empty()) return operating_point_at(spec, spec.trim.at, "trim.at");
  return trim(spec);
}

namespace {

// The table's linearisation at `at` in deviations: values on the corners {-1, 1}^d of
// sum_k g_k c_k, exact everywhere with linear extrapolation.
FunctionTable linear_table(const FunctionTable& t, const std::vector<double>& at) {
  const std::size_t d = t.inputs();
  std::vector<double> g(d);
  t.gradient(at.data(), g.data());
  std::vector<TableAxis> axes;
  for (const auto& a : t.axes()) axes.push_back({a.name, {-1.0, 1.0}, false});
  std::vector<double> values(std::size_t{1} << d);
  for (std::size_t corner = 0; corner < values.size(); ++corner) {
    double v = 0;
    // Row-major, last axis fastest: bit (d-1-k) of the corner is axis k.
    for (std::size_t k = 0; k < d; ++k) v += g[k] * (((corner >> (d - 1 - k)) & 1) ? 1.0 : -1.0);
    values[corner] = v;
  }
  return FunctionTable(t.name(), std::move(axes), std::move(values), Extrapolation::Linear, t.name());
}

}  // namespace

LoopSpec linearise(const LoopSpec& spec, const OperatingPoint& op, LinearisationReport* report) {
  LoopSpec out = spec;
  if (op.channels.size() != spec.channels.size())
    throw InputError("linearise: the operating point has " + std::to_string(op.channels.size()) +
                     " channel values, the loop " + std::to_string(spec.channels.size()));
  for (std::size_t j = 0; j < out.functions.size(); ++j) {
    std::vector<double> at;
    for (std::size_t a : spec.functions[j].inputs) at.push_back(op.channels[a]);
    out.functions[j].table = linear_table(spec.functions[j].table, at);
  }
  LinearisationReport rep;
  if (!spec.patch.equations) {
    if (report) *report = rep;
    return out;
  }
  Plant P(spec);
  const EquationModel& m = P.model();
  const std::size_t n = P.n(), nu = P.nu();
  std::vector<double> x = op.x, u = op.u, p = op.params, gp(n), gm(n);
  double f = 0;
  // Column c of [A B E] at step h (c < n: state c, < n + nu: DAC, else f).
  auto column = [&](std::size_t c, double h, Eigen::VectorXd& col) {
    double& v = c < n ? x[c] : c < n + nu ? u[c - n] : f;
    const double v0 = v;
    v = v0 + h;
    const bool okp = P.rhs(x.data(), u.data(), f, p.data(), gp.data());
    v = v0 - h;
    const bool okm = okp && P.rhs(x.data(), u.data(), f, p.data(), gm.data());
    v = v0;
    if (!okm) throw InputError("linearise: " + P.failure());
    col.resize(static_cast<long>(n));
    for (std::size_t i = 0; i < n; ++i) col(static_cast<long>(i)) = (gp[i] - gm[i]) / (2 * h);
  };
  const std::size_t cols = n + nu + 1;
  Eigen::MatrixXd J(static_cast<long>(n), static_cast<long>(cols)),
      err(static_cast<long>(n), static_cast<long>(cols));
  Eigen::VectorXd c1, c2;
  for (std::size_t c = 0; c < cols; ++c) {
    const double v = c < n ? x[c] : c < n + nu ? u[c - n] : 0.0;
    const double h = kStep * std::max(std::abs(v), 1.0);
    column(c, h, c1);
    column(c, 2 * h, c2);
    J.col(static_cast<long>(c)) = c1;
    // D(2h) - D(h) ~ 3 c h^2: a third of it estimates D(h)'s truncation error.
    err.col(static_cast<long>(c)) = (c2 - c1).cwiseAbs() / 3;
  }
  auto col_name = [&](std::size_t c) {
    return c < n ? m.states[c] : c < n + nu ? m.dacs[c - n] : std::string("f");
  };
  for (std::size_t i = 0; i < n; ++i) {
    const double scale = J.row(static_cast<long>(i)).cwiseAbs().maxCoeff();
    for (std::size_t c = 0; c < cols; ++c) {
      const double e = err(static_cast<long>(i), static_cast<long>(c));
      if (e == 0) continue;
      const double rel = scale > 0 ? e / scale : std::numeric_limits<double>::infinity();
      rep.max_relative_error = std::max(rep.max_relative_error, rel);
      if (rel > kWarnRelative)
        rep.warnings.push_back("d " + m.states[i] + "'/d " + col_name(c) + " = " +
                               format_double(J(static_cast<long>(i), static_cast<long>(c))) +
                               ": the central differences at h and 2h disagree by " + format_double(3 * e) +
                               " (the equation is not smooth there, e.g. abs, min or max at its kink)");
    }
  }
  out.patch.A = J.leftCols(static_cast<long>(n));
  out.patch.B = J.middleCols(static_cast<long>(n), static_cast<long>(nu));
  out.patch.E = J.col(static_cast<long>(cols - 1));
  // Expression channels: the gradient of the expression at x.
  std::vector<double> chp, chm;
  for (std::size_t k = 0; k < spec.channels.size(); ++k) {
    if (!m.channel_is_expression(k)) continue;
    Eigen::RowVectorXd row(static_cast<long>(n));
    for (std::size_t i = 0; i < n; ++i) {
      const double x0 = x[i], h = kStep * std::max(std::abs(x0), 1.0);
      x[i] = x0 + h;
      const bool okp = P.channels(x.data(), chp);
      x[i] = x0 - h;
      const bool okm = okp && P.channels(x.data(), chm);
      x[i] = x0;
      if (!okm) throw InputError("linearise: " + P.failure());
      row(static_cast<long>(i)) = (chp[k] - chm[k]) / (2 * h);
    }
    out.channels[k].row = row;
  }
  // Deviations from the operating point: a run of either loop starts from trim.perturb.
  for (std::size_t i = 0; i < n; ++i) {
    double d = 0;
    for (const auto& [name, v] : spec.trim.perturb)
      if (name == m.states[i]) d = v;
    out.patch.states[i].initial = d;
  }
  out.patch.equations = nullptr;
  out.trim = TrimSpec{};
  if (report) *report = rep;
  return out;
}

LoopSpec at_operating_point(const LoopSpec& spec, const OperatingPoint& op) {
  need_equations(spec, "at_operating_point");
  LoopSpec out = spec;
  auto eq = std::make_shared<EquationModel>(*spec.patch.equations);
  for (std::size_t i = 0; i < eq->parameters.size() && i < op.params.size(); ++i)
    eq->parameters[i].second = op.params[i];
  for (std::size_t i = 0; i < out.patch.states.size(); ++i) {
    out.patch.states[i].initial = op.x[i];
    for (const auto& [name, v] : spec.trim.perturb)
      if (name == eq->states[i]) out.patch.states[i].initial += v;
  }
  out.patch.equations = std::move(eq);
  out.dac.initial = op.u;
  return out;
}

}  // namespace hybridsim
