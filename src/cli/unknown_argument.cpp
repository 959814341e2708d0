#include "unknown_argument.hpp"

#include <algorithm>
#include <cctype>
#include <string_view>

#include <CLI/CLI.hpp>

namespace hybridsim::cli {

namespace {

// Every spelling of every flag `app` and its parents accept ("--frame", "-q", "--help").
std::vector<std::string> flag_names(const CLI::App& app) {
  std::vector<std::string> out;
  for (const CLI::App* a = &app; a != nullptr; a = a->get_parent()) {
    for (const CLI::Option* o : a->get_options()) {
      if (o->get_group().empty()) continue;  // hidden: not one to suggest
      for (const std::string& l : o->get_lnames()) out.push_back("--" + l);
      for (const std::string& s : o->get_snames()) out.push_back("-" + s);
    }
  }
  return out;
}

std::string flag_of(const std::string& arg) {
  const std::size_t eq = arg.find('=');
  return eq == std::string::npos ? arg : arg.substr(0, eq);
}

bool is_flag(const std::string& arg) {
  return arg.size() > 1 && arg[0] == '-' && !std::isdigit(static_cast<unsigned char>(arg[1]));
}

// The option `arg` names in `app` or a parent, nullptr if none.
const CLI::Option* option_named(const CLI::App& app, const std::string& arg) {
  if (!is_flag(arg)) return nullptr;
  for (const CLI::App* a = &app; a != nullptr; a = a->get_parent())
    if (const CLI::Option* o = a->get_option_no_throw(flag_of(arg))) return o;
  return nullptr;
}

// A unit that parse_duration or parse_frequency knows, typed apart from its number.
bool is_unit(const std::string& w) {
  for (const char* u : {"s", "ms", "us", "\xC2\xB5s", "ns", "min", "Hz", "hz", "kHz", "rad/s"})
    if (w == u) return true;
  return false;
}

std::string command_name(const CLI::App& sub) {
  return sub.get_parent() == nullptr ? "hybridsim" : "hybridsim " + sub.get_name();
}

}  // namespace

std::size_t typo_distance(const std::string& a, const std::string& b) {
  // Damerau-Levenshtein (optimal string alignment): a swapped pair of letters is one typo.
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

std::string nearest_name(const std::string& word, const std::vector<std::string>& candidates) {
  // Long inputs are not compared: a typo is short, and the table is quadratic in length.
  if (word.empty() || word.size() > 64) return "";
  std::string_view core(word);
  while (!core.empty() && core.front() == '-') core.remove_prefix(1);
  const std::size_t allowed = core.size() < 5 ? 1 : std::max<std::size_t>(2, core.size() / 3);
  std::string best;
  std::size_t best_d = allowed + 1;
  for (const std::string& c : candidates) {
    if (c.size() > 64) continue;
    const std::size_t dist = typo_distance(word, c);
    if (dist < best_d) best = c, best_d = dist;
  }
  return best_d <= allowed ? best : "";
}

std::string explain_unexpected(const CLI::App& sub, const std::vector<std::string>& args) {
  const std::vector<std::string> left = sub.remaining(true);
  if (left.empty()) return "";
  // The first leftover in the order the user typed it (CLI11 lists them otherwise).
  std::size_t k = args.size();
  for (std::size_t i = 0; i < args.size() && k == args.size(); ++i)
    if (std::find(left.begin(), left.end(), args[i]) != left.end()) k = i;
  const std::string arg = k < args.size() ? args[k] : left.front();
  const std::string cmd = command_name(sub);

  if (is_flag(arg)) {
    const std::string flag = flag_of(arg);
    const std::string near = nearest_name(flag, flag_names(sub));
    if (!near.empty()) return flag + ": no such flag for " + cmd + " (did you mean " + near + "?)";
    return flag + ": no such flag for " + cmd + " (" + cmd + " --help lists them)";
  }
  if (k < args.size() && k > 0) {
    const std::string& prev = args[k - 1];
    if (const CLI::Option* o = option_named(sub, prev);
        o && o->get_items_expected_max() == 0 && prev.find('=') == std::string::npos)
      return "'" + arg + "': " + flag_of(prev) + " is a switch and takes no value (give " + flag_of(prev) +
             " alone to turn it on, leave it out for off)";
    if (k > 1 && !is_flag(prev) && is_unit(arg)) {
      const std::string& flag = args[k - 2];
      if (const CLI::Option* o = option_named(sub, flag); o && o->get_items_expected_max() == 1)
        return "'" + arg + "': not expected after " + flag + " " + prev +
               " (a value is one argument: write " + flag + " " + prev + arg + ", or quote it: " + flag +
               " '" + prev + " " + arg + "')";
    }
  }
  if (k < args.size() && k > 0)
    return "'" + arg + "': not expected after " + args[k - 1] + " (" + cmd + " --help lists what it takes)";
  return "'" + arg + "': not expected (" + cmd + " --help lists what it takes)";
}

std::string explain_unknown_subcommand(const std::string& word, const std::vector<std::string>& subcommands) {
  if (word.empty() || is_flag(word)) return "";
  const std::string near = nearest_name(word, subcommands);
  if (near.empty()) return "";
  return "unknown subcommand '" + word + "' (did you mean '" + near + "'?)";
}

}  // namespace hybridsim::cli
