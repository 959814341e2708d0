#include "loop_file_fmu.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "hybridsim/fmi/fmu_instance.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/json_keys.hpp"
#include "hybridsim/spec/table_io.hpp"

namespace hybridsim {

namespace {

using nlohmann::json;

struct FmuCtx {
  std::string origin;
  const fmi::FmuModel* model = nullptr;
  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InputError(origin + ": " + where + ": " + what);
  }
  const fmi::FmuVariable& var(const fmi::FmuElement& e) const { return model->variables()[e.var]; }
  // The element `name` names, or a failure at `where`.
  fmi::FmuElement element(const json& v, const std::string& where) const {
    if (!v.is_string() || v.get_ref<const std::string&>().empty())
      fail(where, "expected an FMU variable name");
    try {
      return model->element(v.get<std::string>());
    } catch (const fmi::FmuError& e) {
      fail(where, std::string(e.what()) + " (" + model->path() + ")");
    }
  }
  void need_real(const fmi::FmuElement& e, const std::string& where) const {
    if (!var(e).is_real())
      fail(where, "'" + e.name + "' is of type " + var(e).type + "; hybridsim reads and drives " +
                      (model->version() == fmi::FmiVersion::Fmi2 ? "Real" : "Float64") + " variables only");
  }
  fmi::FmuElement input(const json& v, const std::string& where) const {
    fmi::FmuElement e = element(v, where);
    if (var(e).causality != "input")
      fail(where, "'" + e.name + "' is not an input of the FMU (its causality is " + var(e).causality + ")");
    need_real(e, where);
    if (var(e).variability != "continuous")
      fail(where, "'" + e.name + "' is a " + var(e).variability + " input; a DAC drives a continuous one");
    return e;
  }
};

double finite_number(const FmuCtx& c, const json& v, const std::string& where) {
  if (!v.is_number()) c.fail(where, "expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) c.fail(where, "not a finite number");
  return d;
}

// A parameter's value: a number for a scalar, nested lists of the array's shape (row-major).
void flatten(const FmuCtx& c, const json& v, const std::vector<std::size_t>& dims, std::size_t d,
             const std::string& where, const std::string& shape, std::vector<double>& out) {
  if (d == dims.size()) {
    out.push_back(finite_number(c, v, where));
    return;
  }
  if (!v.is_array() || v.size() != dims[d])
    c.fail(where, "expected " + shape + " numbers (nested lists, row-major, as the FMU declares the array)");
  for (std::size_t i = 0; i < v.size(); ++i)
    flatten(c, v[i], dims, d + 1, where + "[" + std::to_string(i) + "]", shape, out);
}

fmi::ParameterSetting parameter(const FmuCtx& c, const std::string& name, const json& v,
                                const std::string& where) {
  const auto idx = c.model->find_variable(name);
  if (!idx) {
    try {
      c.model->element(name);  // the message with its nearest name
    } catch (const fmi::FmuError& e) {
      c.fail(where, std::string(e.what()) + " (" + c.model->path() + ")");
    }
    c.fail(where, "'" + name + "' is an element; give the whole array " + name.substr(0, name.find('[')));
  }
  const fmi::FmuVariable& var = c.model->variables()[*idx];
  if (var.causality != "parameter")
    c.fail(where, "'" + name + "' is not a parameter of the FMU (its causality is " + var.causality + ")");
  if (var.variability == "constant") c.fail(where, "'" + name + "' is a constant");
  if (!var.is_real())
    c.fail(where, "'" + name + "' is of type " + var.type + "; hybridsim sets " +
                      (c.model->version() == fmi::FmiVersion::Fmi2 ? "Real" : "Float64") +
                      " parameters only");
  std::string shape;
  for (std::size_t d : var.dims) shape += (shape.empty() ? "" : "x") + std::to_string(d);
  if (shape.empty()) shape = "1";
  fmi::ParameterSetting p{*idx, {}};
  if (var.dims.empty() && !v.is_number()) c.fail(where, "'" + name + "' is a scalar: expected a number");
  flatten(c, v, var.dims, 0, where, shape, p.values);
  return p;
}

std::string resolve(const std::string& base_dir, const std::string& name) {
  std::filesystem::path p(name);
  if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
  return p.string();
}

}  // namespace

std::string loop_file_fmu_path(const json& j, const std::string& base_dir) {
  if (!j.is_object()) return "";
  const auto f = j.find("fmu");
  if (f == j.end() || !f->is_object()) return "";
  const auto p = f->find("path");
  if (p == f->end() || !p->is_string() || p->get_ref<const std::string&>().empty()) return "";
  return resolve(base_dir, p->get<std::string>());
}

void fmu_loop_from_json(const json& j, const std::string& origin, const std::string& base_dir,
                        LoopSpec& out) {
  FmuCtx c{origin};
  for (const char* k : {"states", "A", "equations", "parameters"})
    if (j.contains(k))
      c.fail(k, std::string("give \"fmu\" or \"") + k + "\", not both (the FMU is the whole analog patch)");
  const json& f = j.at("fmu");
  if (!f.is_object()) c.fail("fmu", "expected an object {\"path\": \"MODEL.fmu\", ...}");
  check_keys(f, origin, "fmu", {"path", "parameters", "initial_states"});
  if (!f.contains("path") || !f["path"].is_string() || f["path"].get_ref<const std::string&>().empty())
    c.fail("fmu.path", "expected the FMU's file name (relative to the loop file)");
  std::shared_ptr<const fmi::FmuModel> model;
  try {
    model = fmi::FmuModel::load(resolve(base_dir, f["path"].get<std::string>()), /*with_binary=*/true);
  } catch (const fmi::FmuError& e) {
    c.fail("fmu.path", e.what());
  }
  c.model = model.get();
  if (model->event_indicators() > 0)
    c.fail("fmu.path", model->path() + ": the FMU has " + std::to_string(model->event_indicators()) +
                           " event indicators (state events); hybridsim does not handle FMU events");
  if (model->states().empty())
    c.fail("fmu.path", model->path() + ": the FMU has no continuous states; an analog patch integrates some");

  auto setup = std::make_shared<fmi::FmuSetup>();
  setup->model = model;
  if (const auto it = f.find("parameters"); it != f.end()) {
    if (!it->is_object()) c.fail("fmu.parameters", "expected an object {\"name\": value, ...}");
    for (auto p = it->begin(); p != it->end(); ++p)
      setup->parameters.push_back(parameter(c, p.key(), p.value(), "fmu.parameters." + p.key()));
  }

  // Channels read FMU variables.
  const std::size_t n = model->states().size();
  auto eq = std::make_shared<EquationModel>();
  eq->origin = origin;
  for (const auto& s : model->states()) eq->states.push_back(s.name);
  const auto chans = j.find("channels");
  if (chans == j.end()) c.fail("top level", "missing \"channels\"");
  if (!chans->is_array() || chans->empty()) c.fail("channels", "expected a non-empty array");
  out.channels.clear();
  for (std::size_t i = 0; i < chans->size(); ++i) {
    const std::string w = "channels[" + std::to_string(i) + "]";
    const json& ch = (*chans)[i];
    if (!ch.is_object()) c.fail(w, "expected an object");
    check_keys(ch, origin, w, {"name", "variable"});
    if (!ch.contains("name") || !ch["name"].is_string() || ch["name"].get_ref<const std::string&>().empty())
      c.fail(w + ".name", "expected a non-empty string");
    for (const auto& other : out.channels)
      if (other.name == ch["name"].get<std::string>())
        c.fail(w + ".name", "duplicate channel '" + other.name + "'");
    if (!ch.contains("variable")) c.fail(w, "missing \"variable\" (the FMU variable the channel reads)");
    const fmi::FmuElement e = c.element(ch["variable"], w + ".variable");
    c.need_real(e, w + ".variable");
    setup->channels.push_back(e);
    eq->channels.push_back(e.name);
    out.channels.push_back({ch["name"].get<std::string>(), Eigen::RowVectorXd::Zero(static_cast<long>(n))});
  }

  // Functions drive FMU inputs.
  const auto funcs = j.find("functions");
  if (funcs == j.end()) c.fail("top level", "missing \"functions\"");
  if (!funcs->is_array() || funcs->empty()) c.fail("functions", "expected a non-empty array");
  out.functions.clear();
  std::vector<std::string> where_input;
  for (std::size_t i = 0; i < funcs->size(); ++i) {
    const std::string w = "functions[" + std::to_string(i) + "]";
    const json& fn = (*funcs)[i];
    if (!fn.is_object()) c.fail(w, "expected an object");
    check_keys(fn, origin, w, {"name", "input", "table"});
    if (const auto it = fn.find("name");
        it != fn.end() && (!it->is_string() || it->get_ref<const std::string&>().empty()))
      c.fail(w + ".name", "expected a non-empty string");
    // Without "input" the DAC drives nothing (an FMU without inputs, watched in the loop).
    std::optional<fmi::FmuElement> in;
    if (fn.contains("input")) {
      const fmi::FmuElement e = c.input(fn["input"], w + ".input");
      for (std::size_t k = 0; k < setup->inputs.size(); ++k)
        if (setup->inputs[k] && setup->inputs[k]->var == e.var && setup->inputs[k]->offset == e.offset)
          c.fail(w + ".input", "'" + e.name + "' is driven by " + where_input[k] + " already");
      in = e;
    }
    setup->inputs.push_back(in);
    where_input.push_back(w);
    eq->dacs.push_back(in ? in->name : fn.value("name", w));
    if (!fn.contains("table")) c.fail(w, "missing \"table\"");
    const json& tab = fn["table"];
    FunctionTable table = tab.is_string() ? load_table_file(resolve(base_dir, tab.get<std::string>()))
                                          : table_from_json(tab, origin + ": " + w + ".table");
    FunctionSpec fs{std::move(table), {}};
    for (const auto& ax : fs.table.axes()) {
      const auto it = std::find_if(out.channels.begin(), out.channels.end(),
                                   [&](const ChannelSpec& s) { return s.name == ax.name; });
      if (it == out.channels.end()) c.fail(w + ".table", "input '" + ax.name + "' is not a channel");
      fs.inputs.push_back(static_cast<std::size_t>(it - out.channels.begin()));
    }
    out.functions.push_back(std::move(fs));
  }
  if (const auto it = j.find("input"); it != j.end()) {
    setup->forcing = c.input(*it, "input");
    for (std::size_t k = 0; k < setup->inputs.size(); ++k)
      if (setup->inputs[k] && setup->inputs[k]->var == setup->forcing->var &&
          setup->inputs[k]->offset == setup->forcing->offset)
        c.fail("input", "'" + setup->forcing->name + "' is driven by " + where_input[k] + " already");
  }

  // One instance now: the FMU's initial states, and a check that it initialises.
  std::vector<double> x0;
  {
    std::unique_ptr<fmi::FmuInstance> probe;
    try {
      probe = std::make_unique<fmi::FmuInstance>(setup);
    } catch (const fmi::FmuError& e) {
      c.fail("fmu", e.what());
    }
    x0 = probe->initial_states();
    if (const auto it = f.find("initial_states"); it != f.end()) {
      if (!it->is_object()) c.fail("fmu.initial_states", "expected an object {\"state\": number, ...}");
      for (auto s = it->begin(); s != it->end(); ++s) {
        const std::string w = "fmu.initial_states." + s.key();
        const auto at = std::find(eq->states.begin(), eq->states.end(), s.key());
        if (at == eq->states.end()) {
          std::string names;
          for (const auto& st : eq->states) names += (names.empty() ? "" : ", ") + st;
          c.fail(w, "'" + s.key() + "' is not a continuous state of the FMU (its states: " + names + ")");
        }
        x0[static_cast<std::size_t>(at - eq->states.begin())] = finite_number(c, s.value(), w);
      }
    }
    // A channel that an input reaches directly (feedthrough) is not a function of the states,
    // which the theory's channels are: refused rather than analysed wrongly.
    std::vector<double> u(setup->inputs.size(), 0.0);
    const std::size_t drives = setup->inputs.size() + (setup->forcing ? 1 : 0);
    for (std::size_t k = 0; k < setup->channels.size(); ++k) {
      double base = 0, moved = 0;
      std::fill(u.begin(), u.end(), 0.0);
      if (!probe->set_inputs(u.data(), 0.0) || !probe->channel(k, x0.data(), base))
        c.fail("fmu", probe->error());
      for (std::size_t d = 0; d < drives; ++d) {
        std::fill(u.begin(), u.end(), 0.0);
        const bool forcing = d == setup->inputs.size();
        if (!forcing && !setup->inputs[d]) continue;
        if (!forcing) u[d] = 1.0;
        if (!probe->set_inputs(u.data(), forcing ? 1.0 : 0.0) || !probe->channel(k, x0.data(), moved))
          c.fail("fmu", probe->error());
        if (moved != base)
          c.fail("channels[" + std::to_string(k) + "].variable",
                 "'" + setup->channels[k].name + "' depends directly on the FMU input '" +
                     (forcing ? setup->forcing->name : setup->inputs[d]->name) +
                     "' (feedthrough); a channel reads a function of the states (set the feedthrough to 0, "
                     "or read a state)");
      }
    }
  }

  out.patch.states.clear();
  for (std::size_t i = 0; i < n; ++i) out.patch.states.push_back({eq->states[i], x0[i]});
  const long ln = static_cast<long>(n);
  // Until linearise sets them: a zero linearisation of the right size.
  out.patch.A = Eigen::MatrixXd::Zero(ln, ln);
  out.patch.B = Eigen::MatrixXd::Zero(ln, static_cast<long>(setup->inputs.size()));
  out.patch.E = Eigen::VectorXd::Zero(ln);
  out.patch.rhs = nullptr;
  eq->fmu = std::move(setup);
  out.patch.equations = std::move(eq);
}

}  // namespace hybridsim
