#pragma once
// The message of the InputError that fn throws: what bad-input tests compare.
#include <exception>
#include <functional>
#include <string>

#include "hybridsim/spec/errors.hpp"

namespace hybridsim {

inline std::string error_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("wrong exception type: ") + e.what();
  }
  return "no error";
}

}  // namespace hybridsim
