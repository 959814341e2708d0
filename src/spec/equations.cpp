#include "hybridsim/spec/equations.hpp"

#include <cctype>
#include <cmath>
#include <set>

#include <muParser.h>

#include "hybridsim/fmi/fmu_instance.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/json_keys.hpp"
#include "hybridsim/spec/units.hpp"

namespace hybridsim {

namespace {

// muparser has no two-argument power function (only the ^ operator).
double pow2(double a, double b) { return std::pow(a, b); }

// A parser with the project's extra functions; variables are bound by the caller.
// muparser's own _pi is 3.141592653589 (13 digits: 2.5e-13 relative), which a table in
// degrees (180/_pi*alpha) would carry into every lookup; the full doubles replace them.
void add_functions(mu::Parser& p) {
  p.DefineFun("pow", pow2);
  p.DefineConst("_pi", std::acos(-1.0));
  p.DefineConst("_e", std::exp(1.0));
}

// Variable order in an evaluator's storage: states, DAC outputs, t, f, parameters.
// Below muparser's own limit on an identifier's length (100 in muparser 2.3).
constexpr std::size_t kMaxNameLength = 64;

struct Layout {
  std::size_t n, m, np;
  std::size_t t() const { return n + m; }
  std::size_t f() const { return n + m + 1; }
  std::size_t param(std::size_t i) const { return n + m + 2 + i; }
  std::size_t size() const { return n + m + 2 + np; }
};

Layout layout_of(const EquationModel& m) { return {m.states.size(), m.dacs.size(), m.parameters.size()}; }

// A channel's expression sees only the states and parameters: an ADC reads the analog
// variables, not the DACs or the forcing.
void bind(mu::Parser& p, const EquationModel& m, std::vector<double>& vars, bool channel = false) {
  const Layout L = layout_of(m);
  for (std::size_t i = 0; i < L.n; ++i) p.DefineVar(m.states[i], &vars[i]);
  if (!channel) {
    for (std::size_t j = 0; j < L.m; ++j) p.DefineVar(m.dacs[j], &vars[L.n + j]);
    p.DefineVar("t", &vars[L.t()]);
    p.DefineVar("f", &vars[L.f()]);
  }
  for (std::size_t i = 0; i < L.np; ++i) p.DefineVar(m.parameters[i].first, &vars[L.param(i)]);
}

}  // namespace

void check_names(const std::string& origin, const std::vector<std::pair<std::string, std::string>>& names) {
  mu::Parser p;
  add_functions(p);
  const auto funs = p.GetFunDef();
  const auto consts = p.GetConst();
  std::set<std::string> seen{"t", "f"};
  for (const auto& [name, where] : names) {
    const bool ident =
        !name.empty() && !std::isdigit(static_cast<unsigned char>(name[0])) &&
        name.find_first_not_of("0123456789_abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ") ==
            std::string::npos;
    if (!ident)
      throw InputError(origin + ": " + where + ": '" + name +
                       "' cannot be used in equations (letters, digits and _, not starting with a digit)");
    // muparser refuses longer identifiers (found by fuzz_loop_file: an uncaught ParserError).
    if (name.size() > kMaxNameLength)
      throw InputError(origin + ": " + where + ": '" + name.substr(0, 20) + "...' is " +
                       std::to_string(name.size()) + " characters long; names in equations have at most " +
                       std::to_string(kMaxNameLength));
    if (funs.count(name) || consts.count(name))
      throw InputError(origin + ": " + where + ": '" + name + "' is a built-in function or constant");
    if (name == "t" || name == "f")
      throw InputError(origin + ": " + where + ": '" + name + "' is reserved (t: time, f: the input)");
    if (!seen.insert(name).second)
      throw InputError(origin + ": " + where + ": '" + name +
                       "' is already the name of a state, function or parameter");
  }
}

void check_expression(const EquationModel& m, const std::string& expr, const std::string& where,
                      bool channel) {
  std::vector<double> vars(layout_of(m).size(), 0.0);
  mu::Parser p;
  add_functions(p);
  try {
    bind(p, m, vars, channel);
    p.SetExpr(expr);
    int results = 0;
    p.Eval(results);
    if (results != 1)
      throw InputError(m.origin + ": " + where + ": \"" + expr + "\" gives " + std::to_string(results) +
                       " values (a comma outside a function call?); an expression gives one");
  } catch (const mu::Parser::exception_type& e) {
    std::string msg = m.origin + ": " + where + ": ";
    if (e.GetCode() == mu::ecUNASSIGNABLE_TOKEN) {
      // muparser calls it a token; to a user it is a name that the file never defined.
      std::vector<std::string> known = m.states;
      if (!channel) known.insert(known.end(), m.dacs.begin(), m.dacs.end());
      for (const auto& prm : m.parameters) known.push_back(prm.first);
      if (!channel) known.insert(known.end(), {"t", "f"});
      msg += "unknown name '" + e.GetToken() + "'";
      if (const std::string near = nearest_key(e.GetToken(), known); !near.empty())
        msg += " (did you mean '" + near + "'?)";
      msg += channel ? "; a channel reads the states and parameters" : "";
    } else {
      // muparser's own "at position N" counts from 0; the character below counts from 1.
      std::string text = e.GetMsg();
      if (const auto at = text.find(" at position "); at != std::string::npos) {
        std::size_t end = at + 13;
        while (end < text.size() && std::isdigit(static_cast<unsigned char>(text[end]))) ++end;
        if (end < text.size() && text[end] == '.') ++end;
        text.erase(at, end - at);
      }
      msg += text;
    }
    if (e.GetPos() >= 0) msg += " at character " + std::to_string(e.GetPos() + 1) + " of \"" + expr + "\"";
    throw InputError(msg);
  }
}

struct EquationEvaluator::Impl {
  std::vector<double> vars;
  std::vector<mu::Parser> rhs;
  std::vector<mu::Parser> channels;       // empty parser for a linear channel
  std::unique_ptr<fmi::FmuInstance> fmu;  // a loop file's "fmu" instead of the parsers
};

EquationEvaluator::EquationEvaluator(std::shared_ptr<const EquationModel> model, double frame_s)
    : model_(std::move(model)), impl_(std::make_unique<Impl>()), frame_s_(frame_s) {
  const EquationModel& m = *model_;
  const Layout L = layout_of(m);
  impl_->vars.assign(L.size(), 0.0);
  for (std::size_t i = 0; i < L.np; ++i) impl_->vars[L.param(i)] = m.parameters[i].second;
  if (m.fmu) {
    try {
      impl_->fmu = std::make_unique<fmi::FmuInstance>(m.fmu);
    } catch (const fmi::FmuError& e) {
      throw InputError(m.origin + ": fmu: " + e.what());
    }
    return;
  }
  // The parsers keep the addresses of vars: it is sized once and never reallocated.
  impl_->rhs.resize(m.rhs.size());
  impl_->channels.resize(m.channels.size());
  auto compile = [&](mu::Parser& p, const std::string& expr, bool channel) {
    add_functions(p);
    bind(p, m, impl_->vars, channel);
    p.SetExpr(expr);
    p.Eval();  // parses into bytecode now, not in the first real-time call
  };
  try {
    for (std::size_t i = 0; i < m.rhs.size(); ++i) compile(impl_->rhs[i], m.rhs[i], false);
    for (std::size_t k = 0; k < m.channels.size(); ++k)
      if (!m.channels[k].empty()) compile(impl_->channels[k], m.channels[k], true);
  } catch (const mu::Parser::exception_type& e) {
    // Checked at load time; reaching this is a model built in code without the checks.
    throw InputError(m.origin + ": " + e.GetMsg());
  }
}

EquationEvaluator::~EquationEvaluator() = default;

bool EquationEvaluator::rhs(double t, const double* x, const double* u, double f, double* xdot) {
  const Layout L = layout_of(*model_);
  double* v = impl_->vars.data();
  for (std::size_t i = 0; i < L.n; ++i) v[i] = x[i];
  for (std::size_t j = 0; j < L.m; ++j) v[L.n + j] = u[j];
  v[L.t()] = t;
  v[L.f()] = f;
  if (impl_->fmu) return fmu_rhs(t, x, u, f, xdot);
  bool ok = true;
  for (std::size_t i = 0; i < L.n; ++i) {
    xdot[i] = impl_->rhs[i].Eval();
    // One test for NaN and both infinities: x - x is 0 only for finite x.
    if (xdot[i] - xdot[i] != 0.0 && ok) {
      fail(model_->rhs_where[i], t, xdot[i]);
      ok = false;
    }
  }
  return ok;
}

bool EquationEvaluator::rhs_with(double t, const double* x, const double* u, double f, const double* params,
                                 double* xdot) {
  const Layout L = layout_of(*model_);
  for (std::size_t i = 0; i < L.np; ++i) impl_->vars[L.param(i)] = params[i];
  const bool ok = rhs(t, x, u, f, xdot);
  for (std::size_t i = 0; i < L.np; ++i) impl_->vars[L.param(i)] = model_->parameters[i].second;
  return ok;
}

bool EquationEvaluator::channel(std::size_t k, double t, const double* x, double& value) {
  const Layout L = layout_of(*model_);
  double* v = impl_->vars.data();
  for (std::size_t i = 0; i < L.n; ++i) v[i] = x[i];
  if (impl_->fmu) {
    if (!impl_->fmu->channel(k, x, value)) {
      fmu_fail(impl_->fmu->error(), t);
      return false;
    }
  } else {
    value = impl_->channels[k].Eval();
  }
  if (value - value != 0.0) {
    fail("channels[" + std::to_string(k) + "].reads", t, value);
    return false;
  }
  return true;
}

bool EquationEvaluator::fmu_rhs(double t, const double* x, const double* u, double f, double* xdot) {
  if (!impl_->fmu->derivatives(t, x, u, f, xdot)) {
    fmu_fail(impl_->fmu->error(), t);
    return false;
  }
  for (std::size_t i = 0; i < model_->states.size(); ++i)
    if (xdot[i] - xdot[i] != 0.0) {
      fail("fmu: derivative of " + model_->states[i], t, xdot[i]);
      return false;
    }
  return true;
}

void EquationEvaluator::fmu_fail(const std::string& what, double t) {
  if (!failure_.empty()) return;
  failure_ = model_->origin + ": " + what + " at t = " + format_double(t) + " s";
  if (frame_s_ > 0)
    failure_ += " (frame " + std::to_string(static_cast<long long>(std::floor(t / frame_s_))) + ")";
}

void EquationEvaluator::fail(const std::string& what, double t, double value) {
  if (!failure_.empty()) return;  // the first failure is the cause
  const EquationModel& m = *model_;
  const Layout L = layout_of(m);
  const double* v = impl_->vars.data();
  std::string s =
      m.origin + ": " + what + " = " + format_double(value) + " at t = " + format_double(t) + " s";
  if (frame_s_ > 0) s += " (frame " + std::to_string(static_cast<long long>(std::floor(t / frame_s_))) + ")";
  s += " with";
  for (std::size_t i = 0; i < L.n; ++i) s += " " + m.states[i] + " = " + format_double(v[i]) + ",";
  for (std::size_t j = 0; j < L.m; ++j) s += " " + m.dacs[j] + " = " + format_double(v[L.n + j]) + ",";
  s += " f = " + format_double(v[L.f()]);
  failure_ = s;
}

}  // namespace hybridsim
