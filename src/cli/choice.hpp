#pragma once
// The CLI's enumerated flag values: one parser, so every flag words its error the same way.
#include <initializer_list>
#include <string>
#include <utility>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim::cli {

/// The value named `v` among `options` (name, value), in the order given; InputError
/// "FLAG: unknown value 'v' (choose a, b, ...)" otherwise.
template <class E>
E choose(const std::string& v, const std::string& flag, std::initializer_list<std::pair<const char*, E>> options) {
  std::string names;
  for (const auto& [name, e] : options) {
    if (v == name) return e;
    names += (names.empty() ? "" : ", ") + std::string(name);
  }
  throw InputError(flag + ": unknown value '" + v + "' (choose " + names + ")");
}

}  // namespace hybridsim::cli
