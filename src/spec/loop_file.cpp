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
#include "hybridsim/spec/table_io.hpp"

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
    if (s == index.end()) c.fail(where + "." + it.key(), "no such state");
    g(s->second) = number(c, it.value(), where + "." + it.key());
  }
  return g;
}

}  // namespace

void loop_from_json(const json& j, const std::string& origin, const std::string& base_dir, LoopSpec& spec) {
  const Ctx c{origin};
  if (!j.is_object()) c.fail("top level", "expected an object");
  LoopSpec out = spec;
  out.name = std::filesystem::path(origin).stem().string();
  if (const auto it = j.find("name"); it != j.end()) {
    if (!it->is_string() || it->get_ref<const std::string&>().empty())
      c.fail("name", "expected a non-empty string");
    out.name = it->get<std::string>();
  }
  out.a = out.zeta = std::numeric_limits<double>::quiet_NaN();

  const json& states = member(c, j, "states", "top level");
  if (!states.is_array() || states.empty()) c.fail("states", "expected a non-empty array");
  std::map<std::string, long> index;
  out.patch.states.clear();
  for (std::size_t i = 0; i < states.size(); ++i) {
    const std::string w = "states[" + std::to_string(i) + "]";
    const json& s = states[i];
    if (!s.is_object()) c.fail(w, "expected {\"name\": ..., \"initial\": ...}");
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
  out.patch.E = j.contains("input") ? gains(c, j["input"], index, n, "input") : Eigen::VectorXd::Zero(n);
  out.patch.rhs = nullptr;

  const json& chans = member(c, j, "channels", "top level");
  if (!chans.is_array() || chans.empty()) c.fail("channels", "expected a non-empty array");
  std::map<std::string, std::size_t> chan_index;
  out.channels.clear();
  for (std::size_t i = 0; i < chans.size(); ++i) {
    const std::string w = "channels[" + std::to_string(i) + "]";
    const json& ch = chans[i];
    if (!ch.is_object()) c.fail(w, "expected an object");
    const json& name = member(c, ch, "name", w);
    if (!name.is_string() || name.get<std::string>().empty())
      c.fail(w + ".name", "expected a non-empty string");
    if (chan_index.count(name.get<std::string>()))
      c.fail(w + ".name", "duplicate channel '" + name.get<std::string>() + "'");
    ChannelSpec spec_ch{name.get<std::string>(), Eigen::RowVectorXd::Zero(n)};
    if (ch.contains("state")) {
      if (!ch["state"].is_string() || !index.count(ch["state"].get<std::string>()))
        c.fail(w + ".state", "no such state");
      spec_ch.row(index[ch["state"].get<std::string>()]) = 1.0;
    } else if (ch.contains("reads")) {
      spec_ch.row = gains(c, ch["reads"], index, n, w + ".reads").transpose();
    } else {
      c.fail(w, "needs \"state\": NAME or \"reads\": {\"state\": gain, ...}");
    }
    chan_index[spec_ch.name] = i;
    out.channels.push_back(std::move(spec_ch));
  }

  const json& funcs = member(c, j, "functions", "top level");
  if (!funcs.is_array() || funcs.empty()) c.fail("functions", "expected a non-empty array");
  out.functions.clear();
  out.patch.B = Eigen::MatrixXd::Zero(n, static_cast<long>(funcs.size()));
  for (std::size_t i = 0; i < funcs.size(); ++i) {
    const std::string w = "functions[" + std::to_string(i) + "]";
    const json& f = funcs[i];
    if (!f.is_object()) c.fail(w, "expected an object");
    const json& tab = member(c, f, "table", w);
    FunctionTable table;
    if (tab.is_string()) {
      std::filesystem::path p(tab.get<std::string>());
      if (p.is_relative()) p = std::filesystem::path(base_dir) / p;
      table = load_table_file(p.string());
    } else {
      table = table_from_json(tab, origin + ": " + w + ".table");
    }
    out.patch.B.col(static_cast<long>(i)) = gains(c, member(c, f, "dac", w), index, n, w + ".dac");
    FunctionSpec fs{std::move(table), {}};
    for (const auto& ax : fs.table.axes()) {
      auto it = chan_index.find(ax.name);
      if (it == chan_index.end()) c.fail(w + ".table", "input '" + ax.name + "' is not a channel");
      fs.inputs.push_back(it->second);
    }
    out.functions.push_back(std::move(fs));
  }
  spec = std::move(out);
}

void load_loop_file(const std::string& path, LoopSpec& spec) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  loop_from_text(read_input_file(path, "loop file", InputCaps::kLoopFile), path, dir.empty() ? "." : dir,
                 spec);
}

void loop_from_text(const std::string& text, const std::string& path, const std::string& base_dir,
                    LoopSpec& spec) {
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) throw InputError(path + ": empty loop file");
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    const std::size_t pos = std::min<std::size_t>(e.byte, text.size());
    const long line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(pos ? pos - 1 : 0), '\n');
    throw InputError(path + ":" + std::to_string(line) + ": malformed JSON (" + json_reason(e.what()) + ")");
  } catch (const json::out_of_range& e) {
    // A number too large for a double ("1e999") is reported so, not as a parse error.
    throw InputError(path + ": malformed JSON (" + json_reason(e.what()) + ")");
  }
  loop_from_json(j, path, base_dir, spec);
}

}  // namespace hybridsim
