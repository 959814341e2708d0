#pragma once
// nlohmann::json -> Python objects (dict, list, float, int, bool, str, None) without a text
// round trip: the results' to_dict() are the CLI's --json documents, built in C++ once.
#include <nlohmann/json.hpp>
#include <pybind11/pybind11.h>

namespace hybridsim::python {

/// A document's text as a Python str; bytes that are not UTF-8 (a damaged log's strings)
/// become U+FFFD rather than an exception.
inline pybind11::str text(const std::string& s) {
  PyObject* o = PyUnicode_DecodeUTF8(s.data(), static_cast<Py_ssize_t>(s.size()), "replace");
  if (!o) throw pybind11::error_already_set();
  return pybind11::reinterpret_steal<pybind11::str>(o);
}

inline pybind11::object to_python(const nlohmann::json& j) {
  namespace py = pybind11;
  switch (j.type()) {
    case nlohmann::json::value_t::null:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(j.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(j.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float:
      return py::float_(j.get<double>());
    case nlohmann::json::value_t::string:
      return text(j.get_ref<const std::string&>());
    case nlohmann::json::value_t::array: {
      py::list l(j.size());
      std::size_t i = 0;
      for (const auto& e : j) l[i++] = to_python(e);
      return l;
    }
    case nlohmann::json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[text(it.key())] = to_python(it.value());
      return d;
    }
    default:
      return py::none();  // binary / discarded: not produced by hybridsim's documents
  }
}

}  // namespace hybridsim::python
