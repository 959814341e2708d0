// `hybridsim fmu FILE.fmu`: the FMI version, the model, its continuous states, inputs,
// outputs and parameters with their start values and units, and its event indicators: the
// names a loop file's "fmu" section, channels and functions use (docs/fmi.md).
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "fmu_command.hpp"
#include "json_output.hpp"
#include "hybridsim/fmi/fmu_model.hpp"
#include "hybridsim/spec/errors.hpp"

namespace hybridsim::cli {

namespace {

std::string start_text(const fmi::FmuVariable& v) {
  std::string s;
  for (const auto& w : v.start) s += (s.empty() ? "" : " ") + w;
  return s;
}

std::string shape(const fmi::FmuVariable& v) {
  std::string s;
  for (std::size_t d : v.dims) s += (s.empty() ? "" : "x") + std::to_string(d);
  return s;
}

nlohmann::json variable_json(const fmi::FmuVariable& v) {
  nlohmann::json j = {{"name", v.name},           {"type", v.type},
                      {"causality", v.causality}, {"variability", v.variability},
                      {"unit", v.unit},           {"description", v.description}};
  j["start"] = v.start;
  j["dims"] = v.dims;
  return j;
}

void print_group(std::FILE* out, const char* title, const fmi::FmuModel& m, const char* causality) {
  std::size_t count = 0;
  for (const auto& v : m.variables())
    if (v.causality == causality) ++count;
  std::fprintf(out, "%s (%zu):\n", title, count);
  for (const auto& v : m.variables()) {
    if (v.causality != causality) continue;
    std::string name = v.name;
    if (!v.dims.empty()) name += " [" + shape(v) + "]";
    char line[512];
    std::snprintf(line, sizeof line, "  %-20s %-8s %-10s %-10s start %-14s %s", name.c_str(), v.type.c_str(),
                  v.variability.c_str(), v.unit.empty() ? "-" : v.unit.c_str(),
                  v.start.empty() ? "-" : start_text(v).c_str(), v.description.c_str());
    std::string text = line;
    text.erase(text.find_last_not_of(' ') + 1);
    std::fprintf(out, "%s\n", text.c_str());
  }
}

}  // namespace

CLI::App* add_fmu_command(CLI::App& app, FmuCommandOptions& o) {
  CLI::App* c = app.add_subcommand("fmu", "Show what an FMU declares (states, inputs, outputs, parameters)");
  c->add_option("file", o.file, "The FMU (.fmu, FMI 2.0 or 3.0)")->required()->type_name("FILE.fmu");
  c->add_option("--json", o.json, "Also write it as JSON to FILE ('-': standard output)")->type_name("FILE");
  c->footer(
      "The names it shows are the ones a loop file's \"fmu\" section uses (docs/fmi.md):\n"
      "channels[].variable, functions[].input, input, fmu.parameters, fmu.initial_states.\n"
      "Examples:\n"
      "  hybridsim fmu Plant.fmu                  its FMI version, states, inputs, outputs, parameters\n"
      "  hybridsim fmu Plant.fmu --json -         the same as JSON, for scripts\n"
      "Exit codes: 0 ok, 2 not a readable FMU.");
  return c;
}

int fmu_command(const FmuCommandOptions& o) {
  std::shared_ptr<const fmi::FmuModel> m;
  try {
    m = fmi::FmuModel::load(o.file, /*with_binary=*/false);
  } catch (const fmi::FmuError& e) {
    throw InputError(e.what());
  }
  if (!o.json.empty()) {
    nlohmann::json j = {{"file", o.file},
                        {"fmi_version", m->version_text()},
                        {"model_name", m->model_name()},
                        {"model_exchange", m->model_exchange()},
                        {"co_simulation", m->co_simulation()},
                        {"directional_derivatives", m->provides_directional_derivatives()},
                        {"event_indicators", m->event_indicators()}};
    j["states"] = nlohmann::json::array();
    for (const auto& s : m->states()) j["states"].push_back(s.name);
    j["variables"] = nlohmann::json::array();
    for (const auto& v : m->variables()) j["variables"].push_back(variable_json(v));
    write_json_output(o.json, j);
    if (o.json == "-") return 0;
  }
  std::FILE* out = stdout;
  std::fprintf(out, "FMU %s: FMI %s, model %s\n", o.file.c_str(), m->version_text().c_str(),
               m->model_name().c_str());
  std::fprintf(out, "interfaces: %s%s%s\n",
               m->model_exchange() ? ("Model Exchange (" + m->identifier() + ")").c_str() : "",
               m->model_exchange() && m->co_simulation() ? ", " : "",
               m->co_simulation() ? "Co-Simulation" : "");
  if (!m->model_exchange())
    std::fprintf(out, "  no Model Exchange interface: hybridsim cannot use it as a plant\n");
  std::fprintf(out, "directional derivatives: %s\n", m->provides_directional_derivatives() ? "yes" : "no");
  std::fprintf(out, "event indicators: %zu%s\n", m->event_indicators(),
               m->event_indicators() ? " (state events: hybridsim refuses such an FMU as a plant)" : "");
  std::fprintf(out, "continuous states (%zu, in the FMU's order; fmu.initial_states, channels[].variable):\n",
               m->states().size());
  for (const auto& s : m->states()) {
    const auto& v = m->variables()[s.var];
    std::fprintf(out, "  %-20s %-10s start %s\n", s.name.c_str(), v.unit.empty() ? "-" : v.unit.c_str(),
                 s.offset < v.start.size() ? v.start[s.offset].c_str() : "-");
  }
  print_group(out, "inputs (functions[].input, input)", *m, "input");
  print_group(out, "outputs (channels[].variable)", *m, "output");
  print_group(out, "parameters (fmu.parameters)", *m, "parameter");
  return 0;
}

}  // namespace hybridsim::cli
