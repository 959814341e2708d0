// Every example in README.md and docs/*.md marked `<!-- example: NAME [mode] -->` is run, and
// its output compared with the document's, so the documents cannot drift from the tool. Modes:
//   (none)              run each `$ cmd` line and compare its output line for line;
//   excerpt             the document's `  ...` lines stand for any number of lines;
//   run-only: REASON    run the block's commands (a ```sh block: all its lines) and require
//                       exit 0, without comparing the output (REASON says why not);
//   not-run: REASON     not run at all (the test reports REASON as its skip message);
//   netns               (with the others) run inside tools/netns-run: udpm:// stays private.
// Wall-clock figures are masked on both sides (kMasks).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iterator>
#include <sstream>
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
  std::string doc;  // README.md, docs/NAME.md
  std::string name, mode, reason;
  bool netns = false;
  int line = 0;  // of the marker in the document
  std::vector<Command> commands;
  std::vector<std::string> script;  // a ```sh block's lines (run-only)
};

// The documents whose examples are run: the README and every docs/*.md, so a new document
// is under test without being listed.
std::vector<std::string> documents() {
  std::vector<std::string> docs;
  for (const auto& f : std::filesystem::directory_iterator(kRoot + "/docs"))
    if (f.path().extension() == ".md") docs.push_back("docs/" + f.path().filename().string());
  std::sort(docs.begin(), docs.end());
  docs.insert(docs.begin(), "README.md");
  return docs;
}

std::vector<Example> parse_document(const std::string& doc) {
  const std::vector<std::string> lines = lines_of(slurp(kRoot + "/" + doc));
  const std::regex marker(
      R"(^<!-- example: ([a-z0-9-]+)(?: (netns))?(?: (excerpt|run-only|not-run)(?:: (.*?))?)? -->$)");
  std::vector<Example> out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::smatch m;
    if (lines[i].rfind("<!-- example:", 0) != 0) continue;
    if (!std::regex_match(lines[i], m, marker)) {
      ADD_FAILURE() << doc << ":" << i + 1 << ": unreadable example marker (name: a-z, 0-9, -): " << lines[i];
      continue;
    }
    Example e;
    e.doc = doc;
    e.name = m[1];
    e.netns = m[2].matched;
    e.mode = m[3];
    e.reason = m[4];
    e.line = static_cast<int>(i + 1);
    std::size_t k = i + 1;
    if (k >= lines.size() || lines[k].rfind("```", 0) != 0) {
      ADD_FAILURE() << doc << ":" << e.line << ": example " << e.name << " is not followed by a ``` block";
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

// The output against the document's lines; in an excerpt "  ..." matches any run of lines.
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
      ADD_FAILURE() << where << ": the document shows more output than the tool prints; missing line:\n"
                    << expected[k] << "\n--- the tool printed:\n"
                    << out;
      return;
    }
    if (mask(got[g]) != want) {
      ADD_FAILURE() << where << ": output line " << g + 1 << " differs\n  document: " << expected[k]
                    << "\n  tool:   " << got[g] << "\n--- the tool printed:\n"
                    << out;
      return;
    }
    ++g;
  }
  if (!excerpt && g < got.size())
    ADD_FAILURE() << where << ": the tool prints more than the document shows, from: " << got[g]
                  << "\n--- the tool printed:\n"
                  << out;
}

// gtest prints a failing parameter: its name, not its bytes.
void PrintTo(const Example& e, std::ostream* os) { *os << e.doc << ":" << e.name; }

class ReadmeExample : public ::testing::TestWithParam<Example> {};

TEST_P(ReadmeExample, OutputMatchesTheReadme) {
  const Example& e = GetParam();
  const std::string where = e.doc + ":" + std::to_string(e.line) + " (example " + e.name + ")";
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
  for (const std::string& doc : documents())
    for (Example& e : parse_document(doc))
      if (e.netns == netns) out.push_back(e);
  return out;
}

// README examples keep their names; a document's are prefixed with its (docs_loop_file_...).
std::string test_name(const ::testing::TestParamInfo<Example>& i) {
  std::string n = i.param.name;
  if (i.param.doc != "README.md") n = "docs_" + std::filesystem::path(i.param.doc).stem().string() + "_" + n;
  for (char& c : n)
    if (c == '-') c = '_';
  return n;
}

INSTANTIATE_TEST_SUITE_P(Readme, ReadmeExample, ::testing::ValuesIn(examples(false)), test_name);
INSTANTIATE_TEST_SUITE_P(HilReadmeRealtime, ReadmeExample, ::testing::ValuesIn(examples(true)), test_name);

// Every ``` block that shows a command (a `$ ` line, a ```sh block, or a line that starts
// with `hybridsim `) is marked, in the README and in every document: an unmarked one would
// drift unseen. The README has examples.
TEST(Readme, EveryConsoleExampleIsMarked) {
  for (const std::string& doc : documents()) {
    const std::vector<std::string> lines = lines_of(slurp(kRoot + "/" + doc));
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
      for (std::size_t k = start + 1; k < i; ++k)
        has_command |= lines[k].rfind("$ ", 0) == 0 || lines[k].rfind("hybridsim ", 0) == 0;
      // docs/fmi.md's `<!-- fmi-example: -->` blocks share one scratch directory (an FMU built
      // by one command, read by the next): FmuLoop.TheFmiDocExamplesRunAsWritten runs them.
      const bool is_marked = start > 0 && (lines[start - 1].rfind("<!-- example: ", 0) == 0 ||
                                           lines[start - 1].rfind("<!-- fmi-example: ", 0) == 0);
      EXPECT_TRUE(!has_command || is_marked)
          << doc << ":" << start + 1 << ": a command example with no <!-- example: NAME --> marker before it";
    }
    if (doc == "README.md") EXPECT_GE(marked, 8);
  }
}

// Example names are unique within a document (they name the tests).
TEST(Readme, ExampleNamesAreUnique) {
  for (const std::string& doc : documents()) {
    std::vector<std::string> names;
    for (const Example& e : parse_document(doc)) names.push_back(e.name);
    std::sort(names.begin(), names.end());
    const auto dup = std::adjacent_find(names.begin(), names.end());
    EXPECT_TRUE(dup == names.end()) << doc << ": example name " << *dup << " used twice";
  }
}

// Every `Examples:` line of every subcommand's --help is run as shown, from the repository's
// top (through the scratch directory's links) and must exit 0: the help cannot name a file
// that is not there or a flag that is refused. An example line is "  hybridsim ARGS", then two
// or more spaces and its description; a later part that starts with `hybridsim ` (after `&` or
// `;`) belongs to the command. A `plant` example without its digital side gets one, given the
// plant's loop flags, so that it can run (in a private network namespace: udpm).
struct HelpCase {
  std::string command;  // "" for `hybridsim --help`, the overview
  bool netns = false;
  std::string setup;  // run first in the scratch directory (the files an example names)
};
void PrintTo(const HelpCase& c, std::ostream* os) { *os << (c.command.empty() ? "overview" : c.command); }

const std::vector<HelpCase> kHelpCases = {
    {""},
    {"run"},
    {"theory"},
    {"sweep"},
    {"require"},
    {"analyze"},
    {"plant", true},
    {"digital", true},
    // fmu's examples name Plant.fmu: the paper's plant, built as docs/fmi.md builds it.
    {"fmu", false, "sh docs/examples/fmu/build-paper-fmu.sh Plant.fmu"}};

std::vector<std::string> help_examples(const std::string& help) {
  std::vector<std::string> out;
  bool in = false;
  for (const std::string& l : lines_of(help)) {
    if (l.find("Examples:") != std::string::npos) {
      in = true;
      continue;
    }
    if (!in) continue;
    if (l.rfind("Exit codes:", 0) == 0 || l.empty()) break;
    if (l.rfind("  hybridsim ", 0) != 0) continue;  // a description's continuation
    const std::regex gap(" {2,}");
    std::string cmd;
    std::sregex_token_iterator it(l.begin() + 2, l.end(), gap, -1), end;
    for (bool first = true; it != end; ++it, first = false) {
      const std::string part = *it;
      if (first) {
        cmd = part;
      } else if (part.rfind("hybridsim ", 0) == 0) {
        cmd += " " + part;
      } else {
        break;
      }
    }
    out.push_back(cmd);
  }
  return out;
}

// The digital side for a lone plant example: its loop flags, without the plant's own.
std::string digital_side(const std::string& plant) {
  static const std::vector<std::string> kPlantOnly = {"--csv", "--json", "--clock", "--dac-apply",
                                                      "--duration"};
  std::istringstream in(plant.substr(std::string("hybridsim plant").size()));
  std::vector<std::string> words{std::istream_iterator<std::string>(in), {}};
  std::string out = "hybridsim digital";
  for (std::size_t k = 0; k < words.size(); ++k) {
    if (std::find(kPlantOnly.begin(), kPlantOnly.end(), words[k]) != kPlantOnly.end()) {
      ++k;  // and its value
      continue;
    }
    out += " " + words[k];
  }
  return out;
}

class HelpExample : public ::testing::TestWithParam<HelpCase> {};

TEST_P(HelpExample, RunsAsShown) {
  const HelpCase& c = GetParam();
  const CliResult help = run_cli(c.command + " --help");
  ASSERT_EQ(help.code, 0) << help.err;
  const std::vector<std::string> examples = help_examples(help.out);
  ASSERT_FALSE(examples.empty()) << "hybridsim " << c.command << " --help has no Examples: lines:\n"
                                 << help.out;
  for (const std::string& e : examples) {
    ASSERT_EQ(e.rfind("hybridsim ", 0), 0u) << e;
    std::string script = e;
    if (e.find('&') != std::string::npos) script += "; wait";
    if (e.rfind("hybridsim plant", 0) == 0 && e.find('&') == std::string::npos)
      script = digital_side(e) + " & " + e + "; wait";
    const CliResult r = run_script("set -e; " + (c.setup.empty() ? "" : c.setup + "; ") + script, c.netns);
    EXPECT_EQ(r.code, 0) << "hybridsim " << c.command << " --help example failed (exit " << r.code
                         << "): " << e << "\n"
                         << r.out;
  }
}

std::string help_name(const ::testing::TestParamInfo<HelpCase>& i) {
  return i.param.command.empty() ? "overview" : i.param.command;
}

std::vector<HelpCase> help_cases(bool netns) {
  std::vector<HelpCase> out;
  for (const HelpCase& c : kHelpCases)
    if (c.netns == netns) out.push_back(c);
  return out;
}

INSTANTIATE_TEST_SUITE_P(Help, HelpExample, ::testing::ValuesIn(help_cases(false)), help_name);
// udpm examples: named Hil* so that ctest runs them alone, as the other real-time ones.
INSTANTIATE_TEST_SUITE_P(HilHelp, HelpExample, ::testing::ValuesIn(help_cases(true)), help_name);

// kHelpCases names every subcommand `hybridsim --help` lists: a new one's examples are run too.
TEST(Help, EverySubcommandsExamplesAreRun) {
  const CliResult help = run_cli("--help");
  ASSERT_EQ(help.code, 0) << help.err;
  const std::regex sub(R"(^  ([a-z]+)  )");
  bool in = false;
  int listed = 0;
  for (const std::string& l : lines_of(help.out)) {
    if (l.rfind("Subcommands", 0) == 0) {
      in = true;
      continue;
    }
    std::smatch m;
    if (!in || !std::regex_search(l, m, sub)) continue;
    ++listed;
    const bool known = std::any_of(kHelpCases.begin(), kHelpCases.end(),
                                   [&](const HelpCase& c) { return c.command == m[1].str(); });
    EXPECT_TRUE(known) << "subcommand " << m[1] << " is not in kHelpCases";
  }
  EXPECT_GE(listed, 6) << help.out;
}

}  // namespace
