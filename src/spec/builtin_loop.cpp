#include "hybridsim/spec/builtin_loop.hpp"

#include <algorithm>
#include <cmath>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim {

namespace {
std::vector<double> uniform(double lo, double hi, int n) {
  std::vector<double> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) v[static_cast<std::size_t>(i)] = lo + (hi - lo) * i / (n - 1);
  return v;
}
}  // namespace

LoopSpec make_builtin_loop(const BuiltinLoopParams& p) {
  LoopSpec s;
  s.name = "builtin";
  s.a = p.a;
  s.zeta = p.zeta;
  s.input = p.input;
  auto& patch = s.patch;
  patch.states = {{"x", p.x0}, {"xdot", p.xdot0}};
  patch.A = Eigen::MatrixXd::Zero(2, 2);
  patch.A(0, 1) = 1.0;  // x' = xdot
  patch.B = Eigen::MatrixXd::Zero(2, 1);
  patch.B(1, 0) = -1.0;  // xdot' = -c + f
  patch.E = Eigen::VectorXd::Zero(2);
  patch.E(1) = 1.0;
  ChannelSpec cx{"x", Eigen::RowVectorXd::Zero(2)}, cv{"xdot", Eigen::RowVectorXd::Zero(2)};
  cx.row(0) = 1.0;
  cv.row(1) = 1.0;
  s.channels = {cx, cv};

  // A bound on |x| over the run from the initial condition and the forcing, doubled for
  // the hybrid loop's own errors and the update's lead term.
  const double a = p.a, amp = std::abs(p.input.amplitude);
  double X = std::abs(p.x0) + std::abs(p.xdot0) / a;
  switch (p.input.kind) {
    case InputSpec::Kind::Step:
      X += 2 * amp / (a * a);
      break;
    case InputSpec::Kind::Impulse:
      X += amp / a;
      break;
    case InputSpec::Kind::Sine:
      X += amp / (a * a * std::max(2 * p.zeta * std::sqrt(std::max(1 - p.zeta * p.zeta, 0.0)), 0.05)) +
           amp / (a * a);
      break;
    case InputSpec::Kind::Initial:
      break;
  }
  if (!(X > 0) || !std::isfinite(X)) X = 1.0;
  const double rx = 2 * X, rv = 2 * X * a;
  const int npts = 9;
  std::vector<TableAxis> axes = {{"x", uniform(-rx, rx, npts), false},
                                 {"xdot", uniform(-rv, rv, npts), false}};
  std::vector<double> values;
  values.reserve(npts * npts);
  for (double x : axes[0].breakpoints)
    for (double v : axes[1].breakpoints) values.push_back(2 * p.zeta * a * v + a * a * x);
  FunctionSpec f{FunctionTable("F", std::move(axes), std::move(values), Extrapolation::Linear, "builtin F"),
                 {0, 1}};
  s.functions = {std::move(f)};
  return s;
}

void use_table(LoopSpec& spec, FunctionTable table) {
  std::vector<std::size_t> inputs;
  for (const auto& ax : table.axes()) {
    auto it = std::find_if(spec.channels.begin(), spec.channels.end(),
                           [&](const ChannelSpec& c) { return c.name == ax.name; });
    if (it == spec.channels.end()) {
      std::string names;
      for (const auto& c : spec.channels) names += (names.empty() ? "" : ", ") + c.name;
      throw InputError("--table: table '" + table.name() + "' has an input '" + ax.name +
                       "' that is not a channel (" + names + ")");
    }
    inputs.push_back(static_cast<std::size_t>(it - spec.channels.begin()));
  }
  spec.functions = {FunctionSpec{std::move(table), std::move(inputs)}};
}

}  // namespace hybridsim
