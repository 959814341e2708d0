#pragma once
// The names by which the command line (--derivative, --integrator, --solver) and a loop
// file's settings (update.derivative, solver.integrator, solver.method) choose the spec's
// enumerated options: one table each, so the two inputs cannot drift apart.
#include <string>
#include <utility>
#include <vector>

#include "hybridsim/spec/loop_spec.hpp"

namespace hybridsim {

/// The names of an enum's values, in the order help and errors list them.
template <class E>
using NamedValues = std::vector<std::pair<std::string, E>>;

/// --derivative / update.derivative.
inline const NamedValues<Derivative>& derivative_names() {
  static const NamedValues<Derivative> v = {
      {"analog", Derivative::Analog}, {"filtered", Derivative::Filtered}, {"digital", Derivative::Digital}};
  return v;
}

/// --integrator / solver.integrator.
inline const NamedValues<InputSpec::Kind>& input_names() {
  static const NamedValues<InputSpec::Kind> v = {{"initial", InputSpec::Kind::Initial},
                                                 {"step", InputSpec::Kind::Step},
                                                 {"impulse", InputSpec::Kind::Impulse},
                                                 {"sine", InputSpec::Kind::Sine}};
  return v;
}

inline const NamedValues<SolverSpec::Integrator>& integrator_names() {
  static const NamedValues<SolverSpec::Integrator> v = {{"cvode", SolverSpec::Integrator::Cvode},
                                                        {"exact", SolverSpec::Integrator::Exact}};
  return v;
}

/// --solver / solver.method.
inline const NamedValues<SolverSpec::Method>& method_names() {
  static const NamedValues<SolverSpec::Method> v = {{"adams", SolverSpec::Method::Adams},
                                                    {"bdf", SolverSpec::Method::Bdf}};
  return v;
}

/// The names alone, in the table's order.
template <class E>
std::vector<std::string> names_of(const NamedValues<E>& values) {
  std::vector<std::string> names;
  for (const auto& [name, e] : values) names.push_back(name);
  return names;
}

}  // namespace hybridsim
