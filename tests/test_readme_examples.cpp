// Every example in README.md marked `<!-- example: NAME [mode] -->` is run, and its output
// compared with the README's, so the README cannot drift from the tool. Modes:
//   (none)              run each `$ cmd` line and compare its output line for line;
//   excerpt             the README's `  ...` lines stand for any number of lines;
//   run-only: REASON    run the block's commands (a ```sh block: all its lines) and require
//                       exit 0, without comparing the output (REASON says why not);
//   not-run: REASON     not run at all (the test reports REASON as its skip message);
//   netns               (with the others) run inside tools/netns-run: udpm:// stays private.
// Wall-clock figures are masked on both sides (kMasks).
#include <gtest/gtest.h>

#include <regex>
#include <string>
#include <vector>

#include "cli_runner.hpp"

namespace {

const std::string kRoot = std::string(HYBRIDSIM_TEST_DATA) + "/../..";

struct Command {
  std::string text;
  std::vector<std::string> expected;
  bool background = false;  // `$ cmd &`: started, not waited for, output not shown
};

struct Example {
  std::string name, mode, reason;
  bool netns = false;
  int line = 0;  // of the marker in README.md
  std::vector<Command> commands;
  std::vector<std::string> script;  // a ```sh block's lines (run-only)
};

std::vector<Example> parse_readme() {
  const std::vector<std::string> lines = lines_of(slurp(kRoot + "/README.md"));
  const std::regex marker(
      R"(^<!-- example: ([a-z0-9-]+)(?: (netns))?(?: (excerpt|run-only|not-run)(?:: (.*?))?)? -->$)");
  std::vector<Example> out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::smatch m;
    if (lines[i].rfind("<!-- example:", 0) != 0) continue;
    if (!std::regex_match(lines[i], m, marker)) {
      ADD_FAILURE() << "README.md:" << i + 1
                    << ": unreadable example marker (name: a-z, 0-9, -): " << lines[i];
      continue;
    }
    Example e;
    e.name = m[1];
    e.netns = m[2].matched;
    e.mode = m[3];
    e.reason = m[4];
    e.line = static_cast<int>(i + 1);
    std::size_t k = i + 1;
    if (k >= lines.size() || lines[k].rfind("```", 0) != 0) {
      ADD_FAILURE() << "README.md:" << e.line << ": example " << e.name << " is not followed by a ``` block";
      continue;
    }
    const bool sh = lines[k] == "```sh";
    for (++k; k < lines.size() && lines[k] != "```"; ++k) {
      const std::string& l = lines[k];
      if (sh) {
        e.script.push_back(l);
      } else if (l.rfind("$ ", 0) == 0) {
        Command c;
        c.text = l.substr(2);
        if (c.text.size() > 2 && c.text.compare(c.text.size() - 2, 2, " &") == 0) c.background = true;
        e.commands.push_back(c);
      } else if (!e.commands.empty()) {
        e.commands.back().expected.push_back(l);
      }
    }
    out.push_back(e);
  }
  return out;
}

// Wall-clock figures differ from run to run: replaced on both sides.
std::string mask(std::string s) {
  static const std::vector<std::pair<std::regex, std::string>> kMasks = {
      {std::regex(R"([0-9.]+ s wall \([0-9.e+]+ frames/s\))"), "<wall> s wall (<rate> frames/s)"},
      {std::regex(R"([0-9.]+ s wall)"), "<wall> s wall"},
      // A trim's residual at rounding level differs between compilers and flags.
      {std::regex(R"(\(max \|x'\| = [0-9.]+e-1[0-9]\))"), "(max |x'| = <rounding>)"},
  };
  for (const auto& [re, with] : kMasks) s = std::regex_replace(s, re, with);
  return s;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs `script` with sh from the repository's top, `hybridsim` first in PATH; stdout and
// stderr together, as a terminal shows them (not a terminal: no status line).
CliResult run_script(const std::string& script, bool netns) {
  const std::string cli = HYBRIDSIM_CLI;
  const std::string bin = cli.substr(0, cli.rfind('/'));
  char tmpl[] = "/tmp/hybridsim-readme-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  // The examples' relative paths (docs/..., tests/data/...) resolve through links in a
  // scratch directory, so that the files they write (frames.csv, run.lcmlog) stay out of
  // the source tree.
  std::string links;
  for (const char* d : {"docs", "tests", "tools", "examples"})
    links += "ln -s " + shell_quote(kRoot + "/" + d) + " " + d + " && ";
  const std::string body =
      "cd " + shell_quote(dir) + " && " + links + "PATH=" + shell_quote(bin) + ":$PATH; " + script;
  // In the namespace the examples use LCM's default URL (udpm), as a reader's shell does.
  const std::string cmd =
      (netns ? "env -u LCM_DEFAULT_URL " + kRoot + "/tools/netns-run sh -c " + shell_quote(body)
             : "LCM_DEFAULT_URL=memq:// sh -c " + shell_quote(body)) +
      " >" + dir + "/out 2>&1 </dev/null";
  CliResult r;
  const int st = std::system(cmd.c_str());
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  r.out = slurp(dir + "/out");
  if (std::system(("rm -rf " + shell_quote(dir)).c_str()) != 0) ADD_FAILURE() << "cannot remove " << dir;
  return r;
}

// The output against the README's lines; in an excerpt "  ..." matches any run of lines.
void compare(const std::string& where, const std::vector<std::string>& expected, const std::string& out,
             bool excerpt) {
  const std::vector<std::string> got = lines_of(out);
  std::size_t g = 0;
  for (std::size_t k = 0; k < expected.size(); ++k) {
    const std::string want = mask(expected[k]);
    if (excerpt && want.find_first_not_of(' ') != std::string::npos &&
        want.substr(want.find_first_not_of(' ')) == "...") {
      // Skip to the next expected line (or to the end).
      if (k + 1 == expected.size()) return;
      const std::string next = mask(expected[k + 1]);
      while (g < got.size() && mask(got[g]) != next) ++g;
      continue;
    }
    if (g >= got.size()) {
      ADD_FAILURE() << where << ": the README shows more output than the tool prints; missing line:\n"
                    << expected[k] << "\n--- the tool printed:\n"
                    << out;
      return;
    }
    if (mask(got[g]) != want) {
      ADD_FAILURE() << where << ": output line " << g + 1 << " differs\n  README: " << expected[k]
                    << "\n  tool:   " << got[g] << "\n--- the tool printed:\n"
                    << out;
      return;
    }
    ++g;
  }
  if (!excerpt && g < got.size())
    ADD_FAILURE() << where << ": the tool prints more than the README shows, from: " << got[g]
                  << "\n--- the tool printed:\n"
                  << out;
}

// gtest prints a failing parameter: its name, not its bytes.
void PrintTo(const Example& e, std::ostream* os) { *os << e.name; }

class ReadmeExample : public ::testing::TestWithParam<Example> {};

TEST_P(ReadmeExample, OutputMatchesTheReadme) {
  const Example& e = GetParam();
  const std::string where = "README.md:" + std::to_string(e.line) + " (example " + e.name + ")";
  if (e.mode == "not-run") GTEST_SKIP() << where << " not run: " << e.reason;
  if (e.mode == "run-only") {
    std::string script;
    for (const auto& l : e.script) script += l + "\n";
    for (const auto& c : e.commands) script += c.text + "\n";
    const CliResult r = run_script("set -e\n" + script, e.netns);
    EXPECT_EQ(r.code, 0) << where << " failed (exit " << r.code << "; output not compared: " << e.reason
                         << "):\n"
                         << r.out;
    return;
  }
  ASSERT_FALSE(e.commands.empty()) << where << ": no `$ command` lines";
  for (const Command& c : e.commands) {
    ASSERT_FALSE(c.background) << where << ": a background command needs run-only or not-run";
    const CliResult r = run_script(c.text, e.netns);
    compare(where + ": $ " + c.text, c.expected, r.out, e.mode == "excerpt");
  }
}

// The examples that run in a network namespace are real-time runs over udpm: their prefix
// matches tests/CMakeLists.txt's HYBRIDSIM_REALTIME_TESTS ("Hil*.*"), so ctest runs them
// alone (a loaded machine makes lcm-logger drop messages and the run exit 1).
std::vector<Example> examples(bool netns) {
  std::vector<Example> out;
  for (Example& e : parse_readme())
    if (e.netns == netns) out.push_back(e);
  return out;
}

std::string test_name(const ::testing::TestParamInfo<Example>& i) {
  std::string n = i.param.name;
  for (char& c : n)
    if (c == '-') c = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(Readme, ReadmeExample, ::testing::ValuesIn(examples(false)), test_name);
INSTANTIATE_TEST_SUITE_P(HilReadmeRealtime, ReadmeExample, ::testing::ValuesIn(examples(true)), test_name);

// The README has examples, and every ``` block with a `$ ` line is marked: an unmarked
// one would drift unseen.
TEST(Readme, EveryConsoleExampleIsMarked) {
  const std::vector<std::string> lines = lines_of(slurp(kRoot + "/README.md"));
  int marked = 0;
  for (const auto& l : lines) marked += l.rfind("<!-- example: ", 0) == 0 ? 1 : 0;
  bool in_block = false;
  std::size_t start = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].rfind("```", 0) != 0) continue;
    if (!in_block) {
      in_block = true;
      start = i;
      continue;
    }
    in_block = false;
    bool has_command = lines[start] == "```sh";
    for (std::size_t k = start + 1; k < i; ++k) has_command |= lines[k].rfind("$ ", 0) == 0;
    const bool is_marked = start > 0 && lines[start - 1].rfind("<!-- example: ", 0) == 0;
    EXPECT_TRUE(!has_command || is_marked) << "README.md:" << start + 1 << ": a command example with no "
                                           << "<!-- example: NAME --> marker before it";
  }
  EXPECT_GE(marked, 8);
}

}  // namespace
