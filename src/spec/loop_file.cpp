#include "hybridsim/spec/loop_file.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/input_file.hpp"
#include "hybridsim/spec/json_keys.hpp"
#include "hybridsim/spec/strict_json.hpp"
#include "hybridsim/spec/table_io.hpp"
#include "loop_file_fmu.hpp"

namespace hybridsim {

namespace {

using nlohmann::json;

struct Ctx {
  std::string origin;
  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InputError(origin + ": " + where + ": " + what);
  }
};

double number(const Ctx& c, const json& v, const std::string& where) {
  if (!v.is_number()) c.fail(where, "expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) c.fail(where, "not a finite number");
  return d;
}

const json& member(const Ctx& c, const json& obj, const char* key, const std::string& where) {
  if (!obj.contains(key)) c.fail(where, std::string("missing \"") + key + "\"");
  return obj.at(key);
}

// {"state name": gain, ...} -> a vector over the states.
Eigen::VectorXd gains(const Ctx& c, const json& v, const std::map<std::string, long>& index, long n,
                      const std::string& where) {
  if (!v.is_object()) c.fail(where, "expected an object {\"state\": gain, ...}");
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  for (auto it = v.begin(); it != v.end(); ++it) {
    auto s = index.find(it.key());
    if (s == index.end()) {
      std::vector<std::string> names;
      for (const auto& [name, i] : index) names.push_back(name);
      const std::string near = nearest_key(it.key(), names);
      c.fail(where + "." + it.key(),
             "no such state" + (near.empty() ? "" : " (did you mean '" + near + "'?)"));
    }
    g(s->second) = number(c, it.value(), where + "." + it.key());
  }
  return g;
}

// {"name": number, ...} with every name one of `names`.
std::vector<std::pair<std::string, double>> named_numbers(const Ctx& c, const json& v,
                                                          const std::vector<std::string>& names,
                                                          const std::string& where, const char* kind) {
  if (!v.is_object()) c.fail(where, std::string("expected an object {\"") + kind + "\": number, ...}");
  std::vector<std::pair<std::string, double>> out;
  for (auto it = v.begin(); it != v.end(); ++it) {
    if (std::find(names.begin(), names.end(), it.key()) == names.end())
      c.fail(where + "." + it.key(), std::string("no such ") + kind);
    out.emplace_back(it.key(), number(c, it.value(), where + "." + it.key()));
  }
  return out;
}

std::vector<std::string> name_list(const Ctx& c, const json& v, const std::vector<std::string>& names,
                                   const std::string& where, const char* kind) {
  if (!v.is_array()) c.fail(where, std::string("expected an array of ") + kind + " names");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::string w = where + "[" + std::to_string(i) + "]";
    if (!v[i].is_string()) c.fail(w, "expected a name");
    const std::string n = v[i].get<std::string>();
    if (std::find(names.begin(), names.end(), n) == names.end()) c.fail(w, "'" + n + "': no such " + kind);
    if (std::find(out.begin(), out.end(), n) != out.end()) c.fail(w, "'" + n + "' listed twice");
    out.push_back(n);
  }
  return out;
}

void trim_from_json(const Ctx& c, const json& t, const EquationModel& eq, TrimSpec& trim) {
  if (!t.is_object()) c.fail("trim", "expected an object");
  check_keys(t, c.origin, "trim", {"at", "zero", "free", "typical", "perturb"});
  std::vector<std::string> unknowns = eq.states;
  for (const auto& p : eq.parameters) unknowns.push_back(p.first);
  trim.given = true;
  if (t.contains("at")) {
    for (const char* k : {"zero", "free"})
      if (t.contains(k))
        c.fail(std::string("trim.") + k, "a given operating point (\"at\") is not solved for");
    trim.at = named_numbers(c, t["at"], eq.states, "trim.at", "state");
  } else {
    trim.zero = t.contains("zero") ? name_list(c, t["zero"], eq.states, "trim.zero", "state") : eq.states;
    trim.free =
        t.contains("free") ? name_list(c, t["free"], unknowns, "trim.free", "state or parameter") : trim.zero;
    if (trim.free.size() != trim.zero.size())
      c.fail("trim", std::to_string(trim.zero.size()) + " states held still (\"zero\") but " +
                         std::to_string(trim.free.size()) +
                         " unknowns (\"free\"): the trim needs as many unknowns as equations");
    if (t.contains("typical"))
      trim.typical = named_numbers(c, t["typical"], unknowns, "trim.typical", "unknown");
    for (const auto& [name, v] : trim.typical)
      if (!(v > 0)) c.fail("trim.typical." + name, "must be positive");
  }
  if (t.contains("perturb"))
    trim.perturb = named_numbers(c, t["perturb"], eq.states, "trim.perturb", "state");
}

// The loop's order and channels against their limits, before any matrix is built (a file
// of 20,000 one-input functions made a frame map of 20,000^2 doubles and more).
void check_size(const Ctx& c, const json& j, const json& states) {
  const auto funcs = j.find("functions");
  const std::size_t nf = funcs != j.end() && funcs->is_array() ? funcs->size() : 0;
  if (states.size() + nf > kMaxLoopOrder)
    c.fail(nf ? "functions" : "states", std::to_string(states.size()) + " states and " + std::to_string(nf) +
                                            " functions: a loop has at most " +
                                            std::to_string(kMaxLoopOrder) + " states and functions together");
  const auto chans = j.find("channels");
  if (chans != j.end() && chans->is_array() && chans->size() > kMaxChannels)
    c.fail("channels",
           std::to_string(chans->size()) + " channels: a loop has at most " + std::to_string(kMaxChannels));
}

// muparser refuses an expression of kMaxExpressionChars or more ("Expression too long. at
// character 1", the whole text echoed): said here with the limit, without the text.
void check_length(const Ctx& c, const std::string& expr, const std::string& where) {
  if (expr.size() > kMaxExpressionChars)
    c.fail(where, "the expression is " + std::to_string(expr.size()) +
                      " characters long; an expression has at most " + std::to_string(kMaxExpressionChars) +
                      " (muparser's limit)");
}

// A table file given by name: relative names are beside the loop file.
std::string table_path(const std::string& base_dir, const std::string& name) {
  std::filesystem::path p(name);
  if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
  return p.string();
}

std::string loop_file_dir(const std::string& path) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return dir.empty() ? "." : dir;
}

}  // namespace

void loop_from_json(const json& j, const std::string& origin, const std::string& base_dir, LoopSpec& spec,
                    std::vector<LoopFileSetting>* settings) {
  const Ctx c{origin};
  if (!j.is_object()) c.fail("top level", "expected an object");
  check_keys(j, origin, "",
             {"name", "description", "states", "A", "input", "parameters", "equations", "channels",
              "functions", "trim", "timing", "update", "adc", "dac", "solver", "fmu"});
  // Checked whether or not the caller takes them: a bad section is a bad file.
  std::vector<LoopFileSetting> flags = loop_file_settings(j, origin);
  LoopSpec out = spec;
  out.name = std::filesystem::path(origin).stem().string();
  if (const auto it = j.find("name"); it != j.end()) {
    if (!it->is_string() || it->get_ref<const std::string&>().empty())
      c.fail("name", "expected a non-empty string");
    out.name = it->get<std::string>();
  }
  if (const auto it = j.find("description"); it != j.end() && !it->is_string())
    c.fail("description", "expected a string");
  out.a = out.zeta = std::numeric_limits<double>::quiet_NaN();
  out.trim = TrimSpec{};
  if (j.contains("fmu")) {  // the analog patch is an FMU (loop_file_fmu.cpp)
    fmu_loop_from_json(j, origin, base_dir, out);
    if (const auto it = j.find("trim"); it != j.end()) trim_from_json(c, *it, *out.patch.equations, out.trim);
    spec = std::move(out);
    if (settings) *settings = std::move(flags);
    return;
  }

  const json& states = member(c, j, "states", "top level");
  if (!states.is_array() || states.empty()) c.fail("states", "expected a non-empty array");
  check_size(c, j, states);
  std::map<std::string, long> index;
  out.patch.states.clear();
  for (std::size_t i = 0; i < states.size(); ++i) {
    const std::string w = "states[" + std::to_string(i) + "]";
    const json& s = states[i];
    if (!s.is_object()) c.fail(w, "expected {\"name\": ..., \"initial\": ...}");
    check_keys(s, origin, w, {"name", "initial"});
    const json& name = member(c, s, "name", w);
    if (!name.is_string() || name.get<std::string>().empty())
      c.fail(w + ".name", "expected a non-empty string");
    if (index.count(name.get<std::string>()))
      c.fail(w + ".name", "duplicate state '" + name.get<std::string>() + "'");
    index[name.get<std::string>()] = static_cast<long>(i);
    out.patch.states.push_back(
        {name.get<std::string>(), s.contains("initial") ? number(c, s["initial"], w + ".initial") : 0.0});
  }
  const long n = static_cast<long>(states.size());
  const bool with_equations = j.contains("equations");

  auto eq = std::make_shared<EquationModel>();
  eq->origin = origin;
  if (with_equations) {
    // The equations give the whole right-hand side; a matrix beside them would be a second
    // description that could disagree.
    if (j.contains("A")) c.fail("A", "give \"equations\" or \"A\", not both (A is the equations' Jacobian)");
    if (j.contains("input"))
      c.fail("input", "with \"equations\" the input enters through them (the name f), not \"input\"");
    for (const auto& st : out.patch.states) eq->states.push_back(st.name);
    if (const auto it = j.find("parameters"); it != j.end()) {
      if (!it->is_object()) c.fail("parameters", "expected an object {\"name\": number, ...}");
      for (auto p = it->begin(); p != it->end(); ++p)
        eq->parameters.emplace_back(p.key(), number(c, p.value(), "parameters." + p.key()));
    }
  } else {
    if (j.contains("parameters"))
      c.fail("parameters", "parameters are for \"equations\"; this loop has none");
    if (j.contains("trim")) c.fail("trim", "a trim is for \"equations\"; a linear patch (\"A\") has none");
    const json& A = member(c, j, "A", "top level");
    if (!A.is_array() || static_cast<long>(A.size()) != n)
      c.fail("A", "expected " + std::to_string(n) + " rows (one per state)");
    out.patch.A.resize(n, n);
    for (long r = 0; r < n; ++r) {
      const json& row = A[static_cast<std::size_t>(r)];
      if (!row.is_array() || static_cast<long>(row.size()) != n)
        c.fail("A[" + std::to_string(r) + "]", "expected " + std::to_string(n) + " numbers");
      for (long k = 0; k < n; ++k)
        out.patch.A(r, k) = number(c, row[static_cast<std::size_t>(k)],
                                   "A[" + std::to_string(r) + "][" + std::to_string(k) + "]");
    }
  }
  out.patch.E = j.contains("input") ? gains(c, j["input"], index, n, "input") : Eigen::VectorXd::Zero(n);
  out.patch.rhs = nullptr;
  out.patch.equations = nullptr;

  const json& chans = member(c, j, "channels", "top level");
  if (!chans.is_array() || chans.empty()) c.fail("channels", "expected a non-empty array");
  std::map<std::string, std::size_t> chan_index;
  out.channels.clear();
  std::vector<std::pair<std::string, std::string>> channel_exprs;  // expression, key path
  for (std::size_t i = 0; i < chans.size(); ++i) {
    const std::string w = "channels[" + std::to_string(i) + "]";
    const json& ch = chans[i];
    if (!ch.is_object()) c.fail(w, "expected an object");
    check_keys(ch, origin, w, {"name", "state", "reads"});
    const json& name = member(c, ch, "name", w);
    if (!name.is_string() || name.get<std::string>().empty())
      c.fail(w + ".name", "expected a non-empty string");
    if (chan_index.count(name.get<std::string>()))
      c.fail(w + ".name", "duplicate channel '" + name.get<std::string>() + "'");
    ChannelSpec spec_ch{name.get<std::string>(), Eigen::RowVectorXd::Zero(n)};
    std::string expr;
    if (ch.contains("state") && ch.contains("reads")) c.fail(w, "give \"state\" or \"reads\", not both");
    if (ch.contains("state")) {
      if (!ch["state"].is_string() || !index.count(ch["state"].get<std::string>()))
        c.fail(w + ".state", "no such state");
      spec_ch.row(index[ch["state"].get<std::string>()]) = 1.0;
    } else if (ch.contains("reads") && ch["reads"].is_string()) {
      if (!with_equations)
        c.fail(w + ".reads",
               "an expression needs \"equations\"; a linear patch reads {\"state\": gain, ...}");
      expr = ch["reads"].get<std::string>();
    } else if (ch.contains("reads")) {
      spec_ch.row = gains(c, ch["reads"], index, n, w + ".reads").transpose();
    } else {
      c.fail(w, "needs \"state\": NAME or \"reads\": {\"state\": gain, ...}");
    }
    channel_exprs.emplace_back(expr, w + ".reads");
    chan_index[spec_ch.name] = i;
    out.channels.push_back(std::move(spec_ch));
  }

  const json& funcs = member(c, j, "functions", "top level");
  if (!funcs.is_array() || funcs.empty()) c.fail("functions", "expected a non-empty array");
  out.functions.clear();
  out.patch.B = Eigen::MatrixXd::Zero(n, static_cast<long>(funcs.size()));
  std::vector<std::pair<std::string, std::string>> names;  // for the equations' name check
  for (std::size_t i = 0; i < funcs.size(); ++i) {
    const std::string w = "functions[" + std::to_string(i) + "]";
    const json& f = funcs[i];
    if (!f.is_object()) c.fail(w, "expected an object");
    check_keys(f, origin, w, {"name", "dac", "table"});
    if (const auto it = f.find("name"); it != f.end()) {
      if (!it->is_string() || it->get_ref<const std::string&>().empty())
        c.fail(w + ".name", "expected a non-empty string");
      names.emplace_back(it->get<std::string>(), w + ".name");
    } else if (with_equations) {
      c.fail(w, "missing \"name\" (the equations read the function's DAC output by its name)");
    }
    const json& tab = member(c, f, "table", w);
    FunctionTable table;
    if (tab.is_string()) {
      // The table's own message names the table file; the loop file's key says which one.
      try {
        table = load_table_file(table_path(base_dir, tab.get<std::string>()));
      } catch (const InputError& e) {
        c.fail(w + ".table", e.what());
      }
    } else {
      table = table_from_json(tab, origin + ": " + w + ".table");
    }
    if (with_equations) {
      if (f.contains("dac"))
        c.fail(w + ".dac", "with \"equations\" a function's output enters only through them, by its name");
      eq->dacs.push_back(f["name"].get<std::string>());
    } else {
      out.patch.B.col(static_cast<long>(i)) = gains(c, member(c, f, "dac", w), index, n, w + ".dac");
    }
    FunctionSpec fs{std::move(table), {}};
    for (const auto& ax : fs.table.axes()) {
      auto it = chan_index.find(ax.name);
      if (it == chan_index.end()) c.fail(w + ".table", "input '" + ax.name + "' is not a channel");
      fs.inputs.push_back(it->second);
    }
    out.functions.push_back(std::move(fs));
  }

  if (with_equations) {
    std::vector<std::pair<std::string, std::string>> all;
    for (std::size_t i = 0; i < out.patch.states.size(); ++i)
      all.emplace_back(out.patch.states[i].name, "states[" + std::to_string(i) + "].name");
    all.insert(all.end(), names.begin(), names.end());
    for (const auto& p : eq->parameters) all.emplace_back(p.first, "parameters." + p.first);
    check_names(origin, all);

    const json& eqs = j["equations"];
    if (!eqs.is_object()) c.fail("equations", "expected an object {\"state\": \"expression\", ...}");
    for (auto it = eqs.begin(); it != eqs.end(); ++it)
      if (!index.count(it.key())) {
        std::string msg = "no such state";
        std::vector<std::string> cands;
        for (const auto& st : out.patch.states) cands.push_back(st.name);
        if (const std::string near = nearest_key(it.key(), cands); !near.empty())
          msg += " (did you mean '" + near + "'?)";
        c.fail("equations." + it.key(), msg);
      }
    for (const auto& st : out.patch.states) {
      const std::string w = "equations." + st.name;
      if (!eqs.contains(st.name)) c.fail("equations", "missing the equation of state '" + st.name + "'");
      const json& e = eqs[st.name];
      if (!e.is_string() || e.get<std::string>().find_first_not_of(" \t") == std::string::npos)
        c.fail(w, "expected an expression (a non-empty string)");
      eq->rhs.push_back(e.get<std::string>());
      eq->rhs_where.push_back(w);
    }
    for (std::size_t i = 0; i < eq->rhs.size(); ++i) {
      check_length(c, eq->rhs[i], eq->rhs_where[i]);
      check_expression(*eq, eq->rhs[i], eq->rhs_where[i]);
    }
    for (const auto& [expr, w] : channel_exprs) {
      eq->channels.push_back(expr);
      check_length(c, expr, w);
      if (!expr.empty()) check_expression(*eq, expr, w, /*channel=*/true);
    }
    if (const auto it = j.find("trim"); it != j.end()) trim_from_json(c, *it, *eq, out.trim);
    // Until linearise_loop sets them: a zero linearisation of the right size.
    out.patch.A = Eigen::MatrixXd::Zero(n, n);
    out.patch.equations = std::move(eq);
  }
  spec = std::move(out);
  if (settings) *settings = std::move(flags);
}

void load_loop_file(const std::string& path, LoopSpec& spec, std::vector<LoopFileSetting>* settings) {
  loop_from_text(read_input_file(path, "loop file", InputCaps::kLoopFile), path, loop_file_dir(path), spec,
                 settings);
}

std::vector<LoopFileTable> loop_file_tables(const json& j, const std::string& base_dir) {
  std::vector<LoopFileTable> out;
  if (!j.is_object()) return out;
  if (const std::string fmu = loop_file_fmu_path(j, base_dir); !fmu.empty()) out.push_back({fmu, "fmu.path"});
  const auto funcs = j.find("functions");
  if (funcs == j.end() || !funcs->is_array()) return out;
  for (std::size_t i = 0; i < funcs->size(); ++i) {
    const json& f = (*funcs)[i];
    if (!f.is_object()) continue;
    const auto tab = f.find("table");
    if (tab != f.end() && tab->is_string() && !tab->get_ref<const std::string&>().empty())
      out.push_back(
          {table_path(base_dir, tab->get<std::string>()), "functions[" + std::to_string(i) + "].table"});
  }
  return out;
}

std::vector<LoopFileTable> loop_file_tables(const std::string& path) {
  try {
    return loop_file_tables(json::parse(read_input_file(path, "loop file", InputCaps::kLoopFile)),
                            loop_file_dir(path));
  } catch (const InputError&) {
  } catch (const json::exception&) {
  }
  return {};  // not a loop file: load_loop_file says why
}

void loop_from_text(const std::string& text, const std::string& path, const std::string& base_dir,
                    LoopSpec& spec, std::vector<LoopFileSetting>* settings) {
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) throw InputError(path + ": empty loop file");
  json j;
  try {
    j = parse_strict_json(text, path);
  } catch (const json::parse_error& e) {
    const std::size_t pos = std::min<std::size_t>(e.byte, text.size());
    const long line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(pos ? pos - 1 : 0), '\n');
    throw InputError(path + ":" + std::to_string(line) + ": malformed JSON (" + json_reason(e.what()) + ")");
  } catch (const json::out_of_range& e) {
    // A number too large for a double ("1e999") is reported so, not as a parse error.
    throw InputError(path + ": malformed JSON (" + json_reason(e.what()) + ")");
  }
  loop_from_json(j, path, base_dir, spec, settings);
}

}  // namespace hybridsim
