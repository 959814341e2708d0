// `hybridsim theory`: the prediction alone, from the same loop flags as `run`.
#include <sstream>

#include "analysis_report.hpp"
#include "commands.hpp"
#include "json_output.hpp"
#include "output_file.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/telemetry/report.hpp"
#include "hybridsim/spec/units.hpp"

namespace hybridsim::cli {

namespace {

// "x=0.5,xdot=0" -> one value per channel (unnamed channels 0).
std::vector<double> parse_operating_point(const std::string& text, const LoopSpec& spec) {
  std::vector<double> op(spec.channels.size(), 0.0);
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) throw InputError("--op: '" + item + "' is not NAME=VALUE");
    const std::string name = item.substr(0, eq);
    std::size_t k = 0;
    while (k < spec.channels.size() && spec.channels[k].name != name) ++k;
    if (k == spec.channels.size()) throw InputError("--op: '" + name + "' is not a channel");
    op[k] = parse_number(item.substr(eq + 1), "--op " + name);
  }
  return op;
}

}  // namespace

int theory_command(const TheoryCommandOptions& o) {
  check_distinct_files({{"--json", o.json}}, {{"--loop", o.loop.loop_file}, {"--table", o.loop.table_file}});
  const LoopSpec spec = make_spec(o.loop, /*runs=*/false);
  TheoryOptions topt;
  if (!o.op.empty()) topt.operating_point = parse_operating_point(o.op, spec);
  const TheoryResult t = analyse(spec, topt);
  nlohmann::json j;
  j["config"] = config_json(spec);
  j["theory"] = theory_json(spec, t);
  if (!o.json.empty()) write_json_output(o.json, j);
  if (!o.quiet) {
    std::FILE* out = o.json == "-" ? stderr : stdout;
    std::fprintf(out, "hybridsim theory: loop %s, frame T = %.6g s", spec.name.c_str(), spec.frame());
    if (std::isfinite(spec.a)) std::fprintf(out, " (aT = %.6g)", spec.a * spec.frame());
    std::fprintf(out, ", %s\n",
                 spec.update.enabled
                     ? (std::string("updating, ") + to_string(spec.update.derivative) + " derivative").c_str()
                     : "no updating");
    print_analysis(out, spec, t, nullptr);
  }
  return 0;
}

}  // namespace hybridsim::cli
