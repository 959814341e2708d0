// Outputs never destroy what a command reads or what a stale temporary name points at:
// an output naming a table that a loop file names is refused like one naming --loop or
// --table (issue 26, item 1), and a PATH.partial left behind (a symlink, a hard link, a
// file) is replaced, never written through (item 6).
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_runner.hpp"

namespace {

std::string fresh_dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/protect-" + name + "-" + std::to_string(::getpid());
  std::system(("rm -rf " + d + " && mkdir -p " + d + "/sub").c_str());
  return d;
}

bool exists(const std::string& p) {
  struct stat st {};
  return ::lstat(p.c_str(), &st) == 0;
}

const std::string kExamples = std::string(HYBRIDSIM_TEST_DATA) + "/../../docs/examples";

/// soft-spring.json and the table it names, copied into `d`; returns the table's text.
std::string copy_soft_spring(const std::string& d) {
  std::system(("cp " + kExamples + "/soft-spring.json " + kExamples + "/soft-spring-table.csv " + d).c_str());
  return slurp(d + "/soft-spring-table.csv");
}

std::vector<std::string> error_lines(const CliResult& r) {
  std::vector<std::string> out;
  for (const auto& l : lines_of(r.err))
    if (l.find("error") != std::string::npos) out.push_back(l);
  return out;
}

// Item 1: `run --loop soft-spring.json --csv soft-spring-table.csv` exited 0 and the table
// held frames; the same for every output flag of every command that reads a loop file.
TEST(OutputProtection, NoOutputOverwritesATableTheLoopFileNames) {
  const std::string d = fresh_dir("tables");
  const std::string table_text = copy_soft_spring(d);
  ASSERT_FALSE(table_text.empty());
  const std::string loop = " --loop " + d + "/soft-spring.json ";
  const std::string table = d + "/soft-spring-table.csv";
  const std::string run = "run --clock virtual --no-lcm -q --duration 0.1s" + loop;
  struct Case {
    std::string args, flag, path;
  };
  const std::vector<Case> cases = {
      {run + "--csv " + table, "--csv", table},
      {run + "--json " + table, "--json", table},
      {run + "--csv " + d + "/./soft-spring-table.csv", "--csv", d + "/./soft-spring-table.csv"},
      {run + "--csv " + d + "/sub/../soft-spring-table.csv", "--csv", d + "/sub/../soft-spring-table.csv"},
      {"run --clock virtual -q --duration 0.1s" + loop + "--lcm-url file://" + table, "--lcm-url", table},
      {"theory" + loop + "--json " + table, "--json", table},
      {"require" + loop + "--max-error 1% --json " + table, "--json", table},
      {"sweep" + loop + "--frame 1ms:20ms:x2 --csv " + table, "--csv", table},
      {"sweep" + loop + "--frame 1ms:20ms:x2 --json " + table, "--json", table},
      {"plant --lcm memq:// --connect-timeout 1s -q" + loop + "--csv " + table, "--csv", table},
      {"plant --lcm memq:// --connect-timeout 1s -q" + loop + "--json " + table, "--json", table},
      // The loop file itself, for the commands that did not protect it.
      {"require" + loop + "--max-error 1% --json " + d + "/soft-spring.json", "--json",
       d + "/soft-spring.json"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    std::ofstream(table) << table_text;  // whole again after a case that destroyed it
    const CliResult r = run_cli(c.args + " </dev/null");
    EXPECT_EQ(r.code, 2) << r.err;
    const auto errors = error_lines(r);
    EXPECT_EQ(errors.size(), 1u) << r.err;
    if (errors.size() == 1)
      EXPECT_NE(errors[0].find(c.flag + ": " + c.path + " is also the input"), std::string::npos)
          << errors[0];
    if (errors.size() == 1 && c.path.find("soft-spring-table") != std::string::npos) {
      EXPECT_NE(errors[0].find("--loop's table (" + d + "/soft-spring.json: functions[0].table)"),
                std::string::npos)
          << errors[0];
    }
    EXPECT_TRUE(slurp(table) == table_text) << "the table was overwritten";
    EXPECT_FALSE(exists(table + ".partial"));
  }
}

TEST(OutputProtection, TablesNamedAbsolutelyOrSecondOrThroughALinkAreProtectedToo) {
  const std::string d = fresh_dir("tables2");
  const std::string table_text = copy_soft_spring(d);
  // Two functions, the second naming the table by its absolute path.
  std::ofstream(d + "/sub/two.json") << R"({"states": [{"name": "x", "initial": 1}, {"name": "v"}],
    "A": [[0, 1], [0, -1]], "channels": [{"name": "x", "state": "x"}],
    "functions": [{"dac": {"v": -1}, "table": {"inputs": ["x"], "breakpoints": [[-1, 1]],
                                                     "values": [-1, 1]}},
                  {"dac": {"v": -1}, "table": ")"
                                     << d << R"(/soft-spring-table.csv"}]})";
  ASSERT_EQ(::symlink((d + "/soft-spring-table.csv").c_str(), (d + "/link.csv").c_str()), 0);
  const std::string run = "run --clock virtual --no-lcm -q --duration 0.1s --loop " + d + "/sub/two.json ";
  for (const std::string out : {d + "/soft-spring-table.csv", d + "/link.csv"}) {
    SCOPED_TRACE(out);
    const CliResult r = run_cli(run + "--csv " + out);
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("--csv: " + out + " is also the input --loop's table (" + d +
                         "/sub/two.json: functions[1].table)"),
              std::string::npos)
        << r.err;
    EXPECT_TRUE(slurp(d + "/soft-spring-table.csv") == table_text) << "the table was overwritten";
    std::ofstream(d + "/soft-spring-table.csv") << table_text;
  }
  // Any other name is written as before.
  const CliResult ok = run_cli(run + "--csv " + d + "/frames.csv");
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_TRUE(exists(d + "/frames.csv"));
}

// Item 6: a symlink o.lcmlog.partial -> victim got the log (and was renamed into place); a
// hard-linked y.csv.partial / z.json.partial overwrote the other name's data.
TEST(OutputProtection, AStalePartialFileIsReplacedNeverWrittenThrough) {
  const std::string d = fresh_dir("partial");
  const std::string precious = "precious data\n";
  for (const char* v : {"victim-log", "victim-csv", "victim-json", "other-csv", "other-json"})
    std::ofstream(d + "/" + v) << precious;
  ASSERT_EQ(::symlink((d + "/victim-log").c_str(), (d + "/o.lcmlog.partial").c_str()), 0);
  ASSERT_EQ(::symlink((d + "/victim-csv").c_str(), (d + "/s.csv.partial").c_str()), 0);
  ASSERT_EQ(::symlink((d + "/victim-json").c_str(), (d + "/s.json.partial").c_str()), 0);
  ASSERT_EQ(::link((d + "/other-csv").c_str(), (d + "/y.csv.partial").c_str()), 0);
  ASSERT_EQ(::link((d + "/other-json").c_str(), (d + "/z.json.partial").c_str()), 0);
  std::ofstream(d + "/stale.csv.partial") << "rows of a crashed run\n";
  ASSERT_EQ(::symlink("nowhere/at/all", (d + "/dangling.json.partial").c_str()), 0);

  const CliResult r = run_cli("run --clock virtual -q --duration 0.1s --lcm-url file://" + d +
                              "/o.lcmlog --csv " + d + "/y.csv --json " + d + "/z.json");
  EXPECT_EQ(r.code, 0) << r.err;
  const CliResult s = run_cli("run --clock virtual --no-lcm -q --duration 0.1s --csv " + d +
                              "/s.csv --json " + d + "/s.json");
  EXPECT_EQ(s.code, 0) << s.err;
  const CliResult t = run_cli("theory --json " + d + "/dangling.json");
  EXPECT_EQ(t.code, 0) << t.err;
  const CliResult u = run_cli("run --clock virtual --no-lcm -q --duration 0.1s --csv " + d + "/stale.csv");
  EXPECT_EQ(u.code, 0) << u.err;

  for (const char* v : {"victim-log", "victim-csv", "victim-json", "other-csv", "other-json"})
    EXPECT_EQ(slurp(d + "/" + v), precious) << v << " was written through a stale .partial";
  EXPECT_FALSE(exists(d + "/nowhere"));
  for (const char* out : {"o.lcmlog", "y.csv", "z.json", "s.csv", "s.json", "dangling.json", "stale.csv"}) {
    struct stat st {};
    EXPECT_EQ(::lstat((d + "/" + out).c_str(), &st), 0) << out;
    EXPECT_TRUE(S_ISREG(st.st_mode)) << out << " is not a regular file of its own";
    EXPECT_EQ(st.st_nlink, 1u) << out;
    EXPECT_GT(st.st_size, 0) << out;
    EXPECT_FALSE(exists(d + "/" + out + ".partial")) << out;
  }
  EXPECT_EQ(lines_of(slurp(d + "/y.csv")).size(), 63u);  // header + 62 frames of 1.6 ms
  EXPECT_EQ(lines_of(slurp(d + "/stale.csv")).size(), 63u);
  EXPECT_EQ(run_cli("analyze -q " + d + "/o.lcmlog").code, 0);
}

// A .partial that is a directory cannot be replaced: a clear error naming the flag.
TEST(OutputProtection, APartialNameThatIsADirectoryIsAClearError) {
  const std::string d = fresh_dir("partial-dir");
  ASSERT_EQ(::mkdir((d + "/f.csv.partial").c_str(), 0755), 0);
  const CliResult r = run_cli("run --clock virtual --no-lcm -q --duration 0.1s --csv " + d + "/f.csv");
  EXPECT_EQ(r.code, 2) << r.err;
  const auto errors = error_lines(r);
  ASSERT_EQ(errors.size(), 1u) << r.err;
  EXPECT_NE(errors[0].find("--csv: " + d + "/f.csv: cannot open for writing"), std::string::npos)
      << errors[0];
  EXPECT_FALSE(exists(d + "/f.csv"));
}

}  // namespace
