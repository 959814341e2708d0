// The command line's parser-level checks: enumerated values, flags that exclude or need
// each other, out-of-range numbers, and what --help and --version tell a user.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <regex>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"

namespace {

struct Refused {
  std::string args;
  std::vector<std::string> must_mention;
};
void PrintTo(const Refused& c, std::ostream* os) { *os << c.args; }

class CliRefuses : public ::testing::TestWithParam<Refused> {};

TEST_P(CliRefuses, ExitsTwoWithOneLineNamingTheFlagAndWhatIsValid) {
  const auto& c = GetParam();
  const auto r = run_cli(c.args);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(r.err.rfind("hybridsim: error: ", 0), 0u) << r.err;
  for (const auto& m : c.must_mention)
    EXPECT_NE(r.err.find(m), std::string::npos) << "'" << m << "' not in: " << r.err;
}

INSTANTIATE_TEST_SUITE_P(
    EnumValues, CliRefuses,
    ::testing::Values(Refused{"--input ramp", {"--input", "'ramp'", "initial, step, impulse, sine"}},
                      Refused{"--update --derivative magic", {"--derivative", "analog, filtered, digital"}},
                      Refused{"--integrator rk4", {"--integrator", "cvode, exact"}},
                      Refused{"--solver euler", {"--solver", "adams, bdf"}},
                      // The enum's numbers are not names a user can give.
                      Refused{"--solver 1", {"--solver", "'1'", "adams, bdf"}},
                      Refused{"--sample-at later", {"--sample-at", "frame, wake"}},
                      Refused{"--overrun retry", {"--overrun", "hold, stop"}},
                      Refused{"sweep --integrator rk4", {"--integrator", "exact, cvode"}},
                      Refused{"require --damping-error percent", {"--damping-error", "relative, absolute"}}));

INSTANTIATE_TEST_SUITE_P(Relations, CliRefuses,
                         ::testing::Values(Refused{"--freq 1Hz --a 6", {"--freq", "--a"}},
                                           Refused{"--frame 1ms --aT 0.1", {"--frame", "--aT"}},
                                           Refused{"--loop x.json --freq 1Hz", {"--loop", "--freq"}},
                                           Refused{"--loop x.json --table F.csv", {"--loop", "--table"}},
                                           Refused{"--loop x.json --x0 2", {"--loop", "--x0"}},
                                           Refused{"--loop x.json --aT 0.1", {"--loop", "--aT"}},
                                           Refused{"--tf 1ms", {"--tf", "--update"}},
                                           Refused{"--horizon 1ms", {"--horizon", "--update"}},
                                           Refused{"--derivative filtered", {"--derivative", "--update"}},
                                           Refused{"--update --tf 1ms", {"--tf", "filtered"}},
                                           Refused{"sweep --no-measure --freq 1Hz --a 6", {"--freq", "--a"}},
                                           Refused{"require --freq 1Hz --a 6", {"--freq", "--a"}}));

INSTANTIATE_TEST_SUITE_P(Ranges, CliRefuses,
                         ::testing::Values(Refused{"--seed -1", {"--seed", ">= 0"}},
                                           Refused{"--zeta 1e308", {"--zeta", "too large"}},
                                           Refused{"--freq 1e308Hz", {"--freq", "too large"}},
                                           Refused{"--a 1e308", {"--a", "too large"}},
                                           Refused{"sweep --no-measure --freq 1e308Hz",
                                                   {"--freq", "too large"}},
                                           Refused{"require --a 1e200", {"--a", "too large"}}));

// What a user typed wrong, said in one line with what was probably meant.
INSTANTIATE_TEST_SUITE_P(
    Typos, CliRefuses,
    ::testing::Values(
        Refused{"--frmae 1.6ms", {"--frmae: no such flag for hybridsim run", "did you mean --frame?"}},
        Refused{"theory --updaet", {"--updaet: no such flag for hybridsim theory", "--update?"}},
        Refused{"--frame 1ms --durtaion=2s", {"--durtaion", "did you mean --duration?"}},
        Refused{"--zzzzzzzz", {"--zzzzzzzz: no such flag", "hybridsim run --help lists them"}},
        Refused{"thoery --aT 0.1", {"unknown subcommand 'thoery'", "did you mean 'theory'?"}},
        Refused{"sweeep", {"unknown subcommand 'sweeep'", "'sweep'"}},
        Refused{"--frame 1.6 ms",
                {"'ms': not expected after --frame 1.6", "--frame 1.6ms", "--frame '1.6 ms'"}},
        Refused{"--update yes", {"'yes': --update is a switch and takes no value"}},
        Refused{"banana", {"'banana': not expected", "hybridsim run --help"}}));

// An empty value is an error naming the flag, not "not given" (a script's empty variable).
INSTANTIATE_TEST_SUITE_P(EmptyValues, CliRefuses,
                         ::testing::Values(Refused{"--loop ''", {"--loop: empty value"}},
                                           Refused{"--clock virtual --csv ''", {"--csv: empty value"}},
                                           Refused{"--clock virtual --json ''", {"--json: empty value"}},
                                           Refused{"--table ''", {"--table: empty value"}},
                                           Refused{"--frame ''", {"--frame: empty value"}},
                                           Refused{"--frame=", {"--frame", "missing"}},
                                           Refused{"--freq ''", {"--freq: empty value"}},
                                           Refused{"--seed ''", {"--seed: empty value"}},
                                           Refused{"--adc-bits ''", {"--adc-bits: empty value"}},
                                           Refused{"--measure-channel ''",
                                                   {"--measure-channel: empty value"}},
                                           Refused{"sweep --zeta ''", {"--zeta: empty value"}},
                                           Refused{"theory --json ''", {"--json: empty value"}},
                                           Refused{"analyze ''", {"LOG: empty value (give the file)"}}));

TEST(CliOptions, APlainNumberIsNotAskedForAUnit) {
  const auto z = run_cli("--zeta abc");
  EXPECT_EQ(z.code, 2);
  EXPECT_EQ(z.err, "hybridsim: error: --zeta: 'abc' is not a number\n");
  const auto f = run_cli("--frame abc");
  EXPECT_EQ(f.code, 2);
  EXPECT_EQ(f.err, "hybridsim: error: --frame: 'abc' is not a number with a unit\n");
}

TEST(CliOptions, TheoryHelpListsOnlyWhatTheoryUses) {
  const auto h = run_cli("theory --help");
  ASSERT_EQ(h.code, 0) << h.err;
  // An option's own line starts "  --NAME " (its description may mention other flags).
  for (const char* s : {"--frame", "--update", "--loop", "--json"})
    EXPECT_NE(h.out.find(std::string("\n  ") + s + " "), std::string::npos) << s << " not in theory --help";
  for (const char* s : {"--duration", "--noise", "--integrator", "--x0", "--adc-bits"})
    EXPECT_EQ(h.out.find(std::string("\n  ") + s + " "), std::string::npos) << s << " in theory --help:\n"
                                                                            << h.out;
  // Still parsed, and refused with the reason.
  const auto d = run_cli("theory --duration 1s");
  EXPECT_EQ(d.code, 2);
  EXPECT_NE(d.err.find("--duration: not used by theory"), std::string::npos) << d.err;
}

TEST(CliOptions, OneLcmVocabularyInEverySubcommand) {
  // run's --lcm-url/--lcm-channel and plant/digital's --lcm/--channel name the same things:
  // each subcommand takes both spellings.
  const auto r = run_cli("run --clock virtual --duration 0.05s --lcm memq:// --channel VOCAB -q");
  EXPECT_EQ(r.code, 0) << r.err;
  for (const char* sub : {"plant", "digital"}) {
    const auto h = run_cli(std::string(sub) + " --help");
    ASSERT_EQ(h.code, 0) << h.err;
    for (const char* s : {"--lcm-url", "--lcm-channel"})
      EXPECT_NE(h.out.find(s), std::string::npos) << s << " not in " << sub << " --help";
  }
  const auto a = run_cli("analyze --help");
  EXPECT_NE(a.out.find("--channel"), std::string::npos);
}

TEST(CliOptions, EverySubcommandsHelpStatesItsExitCodes) {
  for (const char* sub : {"run", "theory", "analyze", "sweep", "require", "plant", "digital"}) {
    const auto h = run_cli(std::string(sub) + " --help");
    ASSERT_EQ(h.code, 0) << sub << ": " << h.err;
    EXPECT_TRUE(std::regex_search(h.out, std::regex("\nExit codes: 0 [^\n]*2 bad input"))) << sub << ":\n"
                                                                                           << h.out;
  }
}

TEST(CliOptions, AReportThatCannotBeWrittenIsExitOne) {
  // stdout on a full device: the report is lost, so the command failed, and says so.
  char tmpl[] = "/tmp/hybridsim-full-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  for (const char* args : {"theory --aT 0.1", "--help", "--version", "sweep --no-measure --zeta 0.2 --aT 0.1",
                           "require --zeta 0.2"}) {
    const std::string cmd = std::string("LCM_DEFAULT_URL=memq:// ") + HYBRIDSIM_CLI + " " + args +
                            " >/dev/full 2>" + dir + "/err";
    const int st = std::system(cmd.c_str());
    ASSERT_TRUE(WIFEXITED(st)) << args;
    EXPECT_EQ(WEXITSTATUS(st), 1) << args;
    const std::string err = slurp(dir + "/err");
    EXPECT_EQ(err.rfind("hybridsim: error: writing the standard output failed", 0), 0u)
        << args << ": " << err;
  }
  std::remove((dir + "/err").c_str());
  rmdir(dir.c_str());
}

TEST(CliOptions, VersionHasAShortFlag) {
  const auto r = run_cli("-V");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, run_cli("--version").out);
}

TEST(CliOptions, EnumNamesReachTheRun) {
  const auto r = run_cli(
      "--clock virtual --duration 0.2s --solver bdf --input step --update --derivative digital --json - -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["config"]["solver"], "bdf");
  EXPECT_EQ(j["config"]["derivative"], "digital");
  EXPECT_EQ(j["config"]["update"], true);
}

TEST(CliOptions, SeedIsAccepted) {
  const auto a = run_cli("--clock virtual --duration 0.2s --noise 0.01 --seed 7 --csv - -q");
  const auto b = run_cli("--clock virtual --duration 0.2s --noise 0.01 --seed 8 --csv - -q");
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_NE(a.out, b.out);  // the seed is the noise's
}

TEST(CliOptions, VersionIsTheProjectVersion) {
  const auto r = run_cli("--version");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::regex_match(r.out, std::regex("hybridsim [0-9]+\\.[0-9]+\\.[0-9]+\n"))) << r.out;
}

TEST(CliOptions, HelpNamesWhatEachValueIs) {
  const auto r = run_cli("run --help");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* s : {"--frame DURATION", "--duration DURATION", "--tf DURATION", "--freq FREQUENCY",
                        "--input-freq FREQUENCY", "--loop FILE", "--table FILE", "--csv FILE", "--json FILE",
                        "--solver adams|bdf", "--derivative analog|filtered|digital"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
  for (const char* s : {"--frame TEXT", "--freq TEXT", "--loop TEXT", "--csv TEXT"})
    EXPECT_EQ(r.out.find(s), std::string::npos) << s;
  // No CLI11 validator text glued to a value's name, no "Excludes:" beside a flag: the
  // exclusions are said in words after the description.
  for (const char* s : {"INT:", "UINT", "POSITIVE", "Excludes:", "Needs:"})
    EXPECT_EQ(r.out.find(s), std::string::npos) << s << " in:\n" << r.out;
  EXPECT_NE(r.out.find("--publish-every N "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(not with --table, --freq, --a, --x0, --aT)"), std::string::npos) << r.out;
}

// `hybridsim --help` is an overview (subcommands first), `help all` adds every
// subcommand's options (the man page is made from it), a wrong `help NAME` is refused.
TEST(CliOptions, TopLevelHelpIsAnOverviewAndHelpAllHasEveryFlag) {
  const auto r = run_cli("--help");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_LT(r.out.find("Subcommands:"), r.out.find("Examples:")) << r.out;
  EXPECT_LT(std::count(r.out.begin(), r.out.end(), '\n'), 40) << r.out;
  const auto all = run_cli("help all");
  ASSERT_EQ(all.code, 0) << all.err;
  for (const char* s : {"--frame DURATION", "--mechanisms", "--max-error", "--lcm-url"})
    EXPECT_NE(all.out.find(s), std::string::npos) << s;
  const auto bad = run_cli("help thoery");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("help: no subcommand 'thoery'"), std::string::npos) << bad.err;
}

TEST(CliOptions, TopLevelHelpListsEverySubcommandOnALine) {
  const auto r = run_cli("--help");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* name : {"run", "theory", "analyze", "sweep", "require"}) {
    const std::regex line(std::string("\n  ") + name + " +[A-Z][^\n]+\n");
    EXPECT_TRUE(std::regex_search(r.out, line)) << name << " not listed in:\n" << r.out;
  }
  EXPECT_EQ(run_cli("help").out, r.out);
}

TEST(CliOptions, HelpNameShowsThatSubcommand) {
  const auto r = run_cli("help sweep");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("--mechanisms"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("--dac-bits"), std::string::npos) << r.out;
}

}  // namespace

namespace {

TEST(CliOptions, CvodeFailureIsOneLineNamingCvodesFlag) {
  // 2 zeta a = 1.3e151 per second: far too stiff for Adams with functional iteration.
  const auto r = run_cli("--clock virtual --duration 0.1s --zeta 1e150 -q");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("(CV_"), std::string::npos) << r.err;  // CVODE's flag name, not its number
  EXPECT_NE(r.err.find("--solver bdf"), std::string::npos) << r.err;
}

}  // namespace

namespace {

TEST(CliOptions, TheoryRefusesFlagsTheoryDoesNotUse) {
  for (const char* flag :
       {"--adc-bits 8", "--noise 0.1", "--duration 5s", "--solver bdf", "--input step", "--x0 2"}) {
    const auto r = run_cli(std::string("theory --aT 0.1 ") + flag);
    EXPECT_EQ(r.code, 2) << flag << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    const std::string name = std::string(flag).substr(0, std::string(flag).find(' '));
    EXPECT_EQ(r.err.rfind("hybridsim: error: " + name + ": not used by theory", 0), 0u) << r.err;
  }
  // What the prediction does depend on stays accepted.
  const auto ok = run_cli(
      "theory --frame 10ms --update --derivative filtered --tf 2ms --dac-delay 5ms --no-sample-hold "
      "--conversion-time 1ms -q");
  EXPECT_EQ(ok.code, 0) << ok.err;
}

TEST(CliOptions, LcmSummarySaysWhichFramesWerePublishedInWords) {
  const auto all = run_cli("--clock virtual --duration 0.2s --lcm-url memq://");
  ASSERT_EQ(all.code, 0) << all.err;
  EXPECT_NE(all.out.find("every frame)"), std::string::npos) << all.out;
  for (const auto& [n, words] : {std::pair{2, "every 2nd frame"},
                                 {3, "every 3rd frame"},
                                 {11, "every 11th frame"},
                                 {21, "every 21st frame"}}) {
    const auto r =
        run_cli("--clock virtual --duration 0.2s --lcm-url memq:// --publish-every " + std::to_string(n));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find(words), std::string::npos) << r.out;
  }
}

}  // namespace

namespace {

TEST(CliOptions, BadJsonPathFailsBeforeTheRun) {
  const std::string csv = ::testing::TempDir() + "/early-json-" + std::to_string(::getpid()) + ".csv";
  std::remove(csv.c_str());
  const auto r =
      run_cli("--clock virtual --duration 100s --csv " + csv + " --json /nonexistent/dir/s.json -q");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("--json: /nonexistent/dir/s.json"), std::string::npos) << r.err;
  EXPECT_FALSE(std::ifstream(csv).good()) << "the run started: " << csv << " was written";
}

TEST(CliOptions, BareNumberFrameThatMakesAnUnstableLoopIsRefused) {
  const auto r = run_cli("--clock virtual --frame 1.6 -q");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("--frame: 1.6 is read as seconds"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("1.6ms"), std::string::npos) << r.err;
  // A bare number that is a plausible frame time in seconds stays accepted.
  EXPECT_EQ(run_cli("theory --frame 0.01 -q").code, 0);
}

}  // namespace

namespace {

// A file with known content in the test's temporary directory.
std::string precious_file(const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + std::to_string(::getpid()) + "-" + name;
  std::ofstream(path) << "precious\n";
  return path;
}

TEST(CliOptions, AnOutputThatIsAnInputOrAnotherOutputIsRefusedAndNothingIsWritten) {
  const std::string table = precious_file("F.csv");
  const std::string loop = precious_file("loop.json");
  const std::string log = precious_file("run.lcmlog");
  const std::string out = precious_file("out");
  const std::string link = table + ".link";
  std::remove(link.c_str());
  ASSERT_EQ(::symlink(table.c_str(), link.c_str()), 0);
  struct Case {
    std::string args, flag, other;
  };
  for (const Case& c : {Case{"--table " + table + " --csv " + table, "--csv", "--table"},
                        Case{"--loop " + loop + " --json " + loop, "--json", "--loop"},
                        Case{"theory --table " + table + " --json " + table, "--json", "--table"},
                        Case{"analyze " + log + " --csv " + log, "--csv", "LOG"},
                        Case{"--clock virtual --csv " + out + " --json " + out, "--json", "--csv"},
                        Case{"sweep --no-measure --csv " + out + " --json " + out, "--json", "--csv"},
                        // The same file by another name: not yet created, and through a symlink.
                        Case{"--clock virtual --csv new.csv --json ./new.csv", "--json", "--csv"},
                        Case{"--table " + table + " --csv " + link, "--csv", "--table"}}) {
    const auto r = run_cli(c.args + " -q");
    EXPECT_EQ(r.code, 2) << c.args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("hybridsim: error: " + c.flag + ": ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(c.other), std::string::npos) << r.err;
  }
  for (const auto& p : {table, loop, log, out}) EXPECT_EQ(slurp(p), "precious\n") << p;
}

}  // namespace
