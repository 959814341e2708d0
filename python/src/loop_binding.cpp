// hybridsim._hybridsim.Loop: the built-in loop, a loop file, or a loop-file document from
// Python (hybridsim.Loop wraps it), and the keyword arguments read into LoopSettings.
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/choice_names.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_digest.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/spec/table_io.hpp"
#include "hybridsim/spec/units.hpp"
#include "hybridsim/telemetry/report.hpp"
#include "json_py.hpp"
#include "py_loop.hpp"

namespace py = pybind11;

namespace hybridsim::python {

namespace {

std::string type_name(const py::handle& v) { return py::str(py::type::of(v).attr("__name__")); }

template <class E>
E choice_of(const py::handle& v, const NamedValues<E>& names, const std::string& key) {
  std::string list;
  for (const auto& [n, e] : names) list += (list.empty() ? "" : ", ") + n;
  if (!py::isinstance<py::str>(v))
    throw InputError(key + ": expected one of " + list + " (a string), got " + type_name(v));
  const std::string s = py::str(v);
  for (const auto& [n, e] : names)
    if (n == s) return e;
  throw InputError(key + ": '" + s + "' is not one of " + list);
}

bool bool_of(const py::handle& v, const std::string& key) {
  if (py::isinstance<py::bool_>(v) || type_name(v) == "bool_") return v.cast<bool>();
  throw InputError(key + ": expected True or False, got " + type_name(v));
}

std::int64_t count_of(const py::handle& v, const std::string& key, std::int64_t lo, std::int64_t hi) {
  if (py::isinstance<py::bool_>(v) || !py::hasattr(v, "__index__"))
    throw InputError(key + ": expected an integer, got " + type_name(v));
  const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(v.ptr()));
  if (!i) throw py::error_already_set();
  // Compared as Python ints, so that 2**70 is "too large", not an overflow.
  if (py::int_(lo) > i || i > py::int_(hi))
    throw InputError(key + ": must be " + std::to_string(lo) + " to " + std::to_string(hi) + ", got " +
                     std::string(py::str(py::handle(i))));
  return i.cast<std::int64_t>();
}

std::uint64_t seed_of(const py::handle& v, const std::string& key) {
  if (py::isinstance<py::bool_>(v) || !py::hasattr(v, "__index__"))
    throw InputError(key + ": expected an integer, got " + type_name(v));
  const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(v.ptr()));
  if (!i) throw py::error_already_set();
  if (py::int_(0) > i || i > py::int_(std::numeric_limits<std::uint64_t>::max()))
    throw InputError(key + ": must be 0 to 2^64 - 1, got " + std::string(py::str(py::handle(i))));
  return i.cast<std::uint64_t>();
}

InputSpec input_from(const py::handle& kind, const py::handle& amplitude, const py::handle& freq) {
  InputSpec in;
  if (!kind.is_none()) in.kind = choice_of(kind, input_names(), "input");
  if (!amplitude.is_none()) in.amplitude = number_of(amplitude, "amplitude");
  if (!freq.is_none()) {
    in.freq_rad_s = py::isinstance<py::str>(freq) ? parse_frequency(py::str(freq), "input_freq")
                                                  : 2 * M_PI * number_of(freq, "input_freq");
  }
  if (in.kind == InputSpec::Kind::Sine && freq.is_none())
    throw InputError("input_freq: a sine input needs a frequency");
  return in;
}

double loop_frequency(const py::handle& freq, const py::handle& a) {
  if (!freq.is_none() && !a.is_none()) throw InputError("freq: give freq or a, not both");
  double w = 2 * M_PI;
  if (!freq.is_none())
    w = py::isinstance<py::str>(freq) ? parse_frequency(py::str(freq), "freq")
                                      : 2 * M_PI * number_of(freq, "freq");
  if (!a.is_none()) w = py::isinstance<py::str>(a) ? parse_frequency(py::str(a), "a") : number_of(a, "a");
  if (!(w > 0) || !std::isfinite(w))
    throw InputError(std::string(a.is_none() ? "freq" : "a") + ": must be a positive finite frequency");
  return w;
}

PyLoop builtin(const py::handle& freq, const py::handle& a, const py::handle& zeta, const py::handle& table,
               const py::handle& x0, const py::handle& xdot0, const py::handle& input,
               const py::handle& amplitude, const py::handle& input_freq) {
  BuiltinLoopParams p;
  p.a = loop_frequency(freq, a);
  p.zeta = zeta.is_none() ? 0.2 : number_of(zeta, "zeta");
  if (p.zeta < 0) throw InputError("zeta: must be >= 0, got " + format_short(p.zeta));
  if (!std::isfinite(2 * p.zeta * p.a)) throw InputError("zeta: too large (2 zeta a overflows)");
  p.input = input_from(input, amplitude, input_freq);
  p.x0 = x0.is_none() ? (p.input.kind == InputSpec::Kind::Initial ? 1.0 : 0.0) : number_of(x0, "x0");
  p.xdot0 = xdot0.is_none() ? 0.0 : number_of(xdot0, "xdot0");
  PyLoop l;
  l.spec = make_builtin_loop(p);
  l.builtin = true;
  l.origin = "the built-in loop";
  if (!table.is_none()) {
    const std::string path = py::str(py::module_::import("os").attr("fspath")(table));
    use_table(l.spec, load_table_file(path));
    l.origin += " with table " + path;
    l.table_file = path;
  }
  return l;
}

PyLoop from_file(const py::handle& path_like, const py::handle& input, const py::handle& amplitude,
                 const py::handle& input_freq) {
  const std::string path = py::str(py::module_::import("os").attr("fspath")(path_like));
  PyLoop l;
  l.spec.input = input_from(input, amplitude, input_freq);
  std::vector<LoopFileSetting> file;
  load_loop_file(path, l.spec, &file);
  l.settings = settings_of(file);
  l.origin = "loop file " + path;
  l.loop_file = path;
  return l;
}

PyLoop from_text(const std::string& text, const std::string& origin, const std::string& base_dir,
                 const py::handle& input, const py::handle& amplitude, const py::handle& input_freq) {
  PyLoop l;
  l.spec.input = input_from(input, amplitude, input_freq);
  std::vector<LoopFileSetting> file;
  loop_from_text(text, origin, base_dir, l.spec, &file);
  l.settings = settings_of(file);
  l.origin = origin;
  return l;
}

// The states' and parameters' names of `m`, for messages.
std::string names_of(const EquationModel& m) {
  std::string known;
  for (const auto& st : m.states) known += " " + st;
  for (const auto& p : m.parameters) known += " " + p.first;
  return known;
}

// `l` with `values` held: a parameter takes its value, a state starts at its value, and the
// trim solves for neither (they leave trim.free, made explicit when the file gave none), so
// that the trim finds the loop's rest at these values. A value is a number or a string with
// an angle unit ("2deg"). Throws InputError naming `key` and the name.
PyLoop held_at(const PyLoop& l, const py::dict& values, const std::string& key) {
  if (!l.spec.patch.equations)
    throw InputError(key + ": the loop is linear (no \"equations\"): it has no parameters or trim to hold");
  PyLoop out = l;
  auto model = std::make_shared<EquationModel>(*l.spec.patch.equations);
  TrimSpec& trim = out.spec.trim;
  if (trim.free.empty()) {
    // The defaults (docs/loop-file.md): the held-still states, every state when none are named.
    if (trim.zero.empty())
      for (const auto& st : model->states) trim.free.push_back(st);
    else
      trim.free = trim.zero;
  }
  std::string text;
  for (const auto& [k, v] : values) {
    if (!py::isinstance<py::str>(k)) throw InputError(key + ": names must be strings");
    const std::string name = py::str(k);
    const double value = py::isinstance<py::str>(v)
                             ? parse_named_values(name + "=" + std::string(py::str(v)), key).at(0).second
                             : number_of(v, key + "[" + name + "]");
    bool found = false;
    for (std::size_t i = 0; i < model->states.size(); ++i)
      if (model->states[i] == name) out.spec.patch.states[i].initial = value, found = true;
    for (auto& p : model->parameters)
      if (p.first == name) p.second = value, found = true;
    if (!found)
      throw InputError(key + ": '" + name +
                       "' is not a state or parameter of the loop (names:" + names_of(*model) + ")");
    std::erase(trim.free, name);
    for (auto& [n, at] : trim.at)
      if (n == name) at = value;
    text += (text.empty() ? "" : ", ") + name + " = " + format_short(value);
  }
  out.spec.patch.equations = std::move(model);
  out.origin = l.origin + " held at " + text;
  return out;
}

py::list tables_named(const std::string& text, const std::string& base_dir) {
  py::list out;
  for (const auto& t : loop_file_tables(nlohmann::json::parse(text), base_dir))
    out.append(py::make_tuple(t.where, t.path));
  return out;
}

py::list names_of_states(const LoopSpec& s) {
  py::list l;
  for (const auto& st : s.patch.states) l.append(st.name);
  return l;
}

}  // namespace

double number_of(const py::handle& v, const std::string& key) {
  if (py::isinstance<py::bool_>(v) || py::isinstance<py::str>(v) || !py::hasattr(v, "__float__"))
    throw InputError(key + ": expected a number, got " + type_name(v));
  if (py::hasattr(v, "ndim") && v.attr("ndim").cast<int>() != 0)
    throw InputError(key + ": expected one number, got an array");
  return v.cast<double>();
}

double duration_of(const py::handle& v, const std::string& key) {
  if (py::isinstance<py::str>(v)) {
    const std::string t = py::str(v);
    // "1.6" for 1.6 ms would be 1.6 s: a string says its unit, a float is seconds.
    if (!t.empty() && t.find_first_not_of(" \t0123456789.eE+-") == std::string::npos)
      throw InputError(key + ": '" + t + "' has no unit; write '" + t +
                       "ms' or the like, or a float of seconds");
    return parse_duration(t, key);
  }
  if (py::isinstance<py::bool_>(v) || !py::hasattr(v, "__float__"))
    throw InputError(key + ": expected seconds (a number) or a string with a unit (\"1.6ms\"), got " +
                     type_name(v));
  return number_of(v, key);
}

LoopSettings settings_from(const py::dict& kw) {
  LoopSettings s;
  for (const auto& [k, v] : kw) {
    if (v.is_none()) continue;
    const std::string key = py::str(k);
    if (key == "frame")
      s.frame_s.set(duration_of(v, key), key);
    else if (key == "aT")
      s.aT.set(number_of(v, key), key);
    else if (key == "duration")
      s.duration_s.set(duration_of(v, key), key);
    else if (key == "dac_delay")
      s.dac_delay_s.set(duration_of(v, key), key);
    else if (key == "update")
      s.update.set(bool_of(v, key), key);
    else if (key == "derivative")
      s.derivative.set(choice_of(v, derivative_names(), key), key);
    else if (key == "tf")
      s.tf_s.set(duration_of(v, key), key);
    else if (key == "horizon")
      s.horizon_s.set(duration_of(v, key), key);
    else if (key == "sample_hold")
      s.sample_hold.set(bool_of(v, key), key);
    else if (key == "conversion_time")
      s.conversion_time_s.set(duration_of(v, key), key);
    else if (key == "adc_bits")
      s.adc_bits.set(static_cast<int>(count_of(v, key, 0, 64)), key);
    else if (key == "adc_range")
      s.adc_range.set(number_of(v, key), key);
    else if (key == "noise")
      s.noise.set(number_of(v, key), key);
    else if (key == "seed")
      s.seed.set(seed_of(v, key), key);
    else if (key == "dac_bits")
      s.dac_bits.set(static_cast<int>(count_of(v, key, 0, 64)), key);
    else if (key == "dac_range")
      s.dac_range.set(number_of(v, key), key);
    else if (key == "integrator")
      s.integrator.set(choice_of(v, integrator_names(), key), key);
    else if (key == "solver")
      s.solver.set(choice_of(v, method_names(), key), key);
    else if (key == "rtol")
      s.rtol.set(number_of(v, key), key);
    else if (key == "atol")
      s.atol.set(number_of(v, key), key);
    else
      throw InputError(key + ": not a loop setting");
  }
  // updating options given as "off" values (derivative=None) are skipped above; an explicit
  // update=False with derivative given is refused by apply_settings.
  return s;
}

LoopSpec spec_with(const PyLoop& loop, const py::dict& kw, SettingsUse use) {
  LoopSpec spec = loop.spec;
  apply_settings(spec, loop.settings.overridden_by(settings_from(kw)), use);
  return spec;
}

void bind_loop(py::module_& m) {
  m.def("_loop_file_tables", &tables_named, py::arg("text"), py::arg("base_dir"),
        "The table files a loop-file document names: (key, path resolved as the loader resolves it).");
  py::class_<PyLoop>(m, "_Loop", "A loop description (hybridsim.Loop wraps it).")
      .def_static("builtin", &builtin, py::arg("freq") = py::none(), py::arg("a") = py::none(),
                  py::arg("zeta") = py::none(), py::arg("table") = py::none(), py::arg("x0") = py::none(),
                  py::arg("xdot0") = py::none(), py::arg("input") = py::none(),
                  py::arg("amplitude") = py::none(), py::arg("input_freq") = py::none())
      .def_static("from_file", &from_file, py::arg("path"), py::arg("input") = py::none(),
                  py::arg("amplitude") = py::none(), py::arg("input_freq") = py::none())
      .def_static("from_text", &from_text, py::arg("text"), py::arg("origin"), py::arg("base_dir"),
                  py::arg("input") = py::none(), py::arg("amplitude") = py::none(),
                  py::arg("input_freq") = py::none())
      .def_property_readonly("name", [](const PyLoop& l) { return l.spec.name; })
      .def_readwrite("origin", &PyLoop::origin)
      .def("held_at", &held_at, py::arg("values"), py::arg("key"))
      .def_property_readonly("parameters",
                             [](const PyLoop& l) {
                               py::dict d;
                               if (l.spec.patch.equations)
                                 for (const auto& [n, v] : l.spec.patch.equations->parameters)
                                   d[py::str(n)] = v;
                               return d;
                             })
      .def_property_readonly("is_builtin", [](const PyLoop& l) { return l.builtin; })
      .def_property_readonly("has_equations",
                             [](const PyLoop& l) { return l.spec.patch.equations != nullptr; })
      .def_property_readonly("states", [](const PyLoop& l) { return names_of_states(l.spec); })
      .def_property_readonly("channels",
                             [](const PyLoop& l) {
                               py::list c;
                               for (const auto& ch : l.spec.channels) c.append(ch.name);
                               return c;
                             })
      .def_property_readonly("functions",
                             [](const PyLoop& l) {
                               py::list f;
                               for (const auto& fn : l.spec.functions) f.append(fn.table.name());
                               return f;
                             })
      .def_property_readonly("a", [](const PyLoop& l) { return l.spec.a; })
      .def_property_readonly("zeta", [](const PyLoop& l) { return l.spec.zeta; })
      .def(
          "config",
          [](const PyLoop& l, const py::dict& kw) {
            return to_python(config_json(spec_with(l, kw, SettingsUse::Analyze)));
          },
          py::arg("settings"))
      .def(
          "digest",
          [](const PyLoop& l, const py::dict& kw) {
            return loop_digest_hex(spec_with(l, kw, SettingsUse::Analyze));
          },
          py::arg("settings"));
}

}  // namespace hybridsim::python
