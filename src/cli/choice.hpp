#pragma once
// The CLI's enumerated flag values, refused by the parser itself so every such flag words
// its error the same way: "FLAG: unknown value 'v' (choose a, b, ...)".
#include <initializer_list>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "hybridsim/spec/choice_names.hpp"
#include "hybridsim/spec/errors.hpp"

namespace hybridsim::cli {

/// The names of an enum flag's values, in the order help and errors list them.
template <class E>
using Choices = NamedValues<E>;

/// A CLI11 transformer from a name among `choices` to E. CLI11's CheckedTransformer would
/// do the mapping, but its error lists the enum's numbers and it accepts them as input
/// ("--solver 1"); this one accepts only the names.
template <class E>
CLI::Validator choice_transformer(Choices<E> choices) {
  std::string names;
  for (const auto& c : choices) names += (names.empty() ? "" : ", ") + c.first;
  return CLI::Validator(
      [choices, names](std::string& v) -> std::string {
        for (const auto& [name, e] : choices)
          if (v == name) {
            // CLI11 reads an enum through its underlying integer.
            v = std::to_string(static_cast<std::underlying_type_t<E>>(e));
            return {};
          }
        return "unknown value '" + v + "' (choose " + names + ")";
      },
      "");
}

/// Registers an enum option whose value must be one of `choices`; help shows them as
/// a|b|c in place of the type.
template <class E>
CLI::Option* add_choice(CLI::App& app, const std::string& flag, E& target, const Choices<E>& choices,
                        const std::string& help) {
  std::string type;
  for (const auto& c : choices) type += (type.empty() ? "" : "|") + c.first;
  return app.add_option(flag, target, help)->transform(choice_transformer(choices))->type_name(type);
}

/// The value named `v` among `options`; InputError in the same words otherwise. Only
/// --clock still needs it (it is read as a string; it becomes an enum flag separately).
template <class E>
E choose(const std::string& v, const std::string& flag,
         std::initializer_list<std::pair<const char*, E>> options) {
  std::string names;
  for (const auto& [name, e] : options) {
    if (v == name) return e;
    names += (names.empty() ? "" : ", ") + std::string(name);
  }
  throw InputError(flag + ": unknown value '" + v + "' (choose " + names + ")");
}

}  // namespace hybridsim::cli
