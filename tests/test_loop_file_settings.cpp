// A loop file's "timing", "update", "adc", "dac" and "solver" sections: the same loop as
// the flags they stand for, the command line overriding them, and each bad value named
// by its file and key.
#include <unistd.h>

#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "loop_files.hpp"

namespace {

using nlohmann::json;

std::string write_loop(const std::string& stem, const json& j) {
  const std::string path = "/tmp/hybridsim-settings-" + std::to_string(getpid()) + "-" + stem + ".json";
  std::ofstream(path) << j.dump(1);
  return path;
}

json with(json j, const json& sections) {
  for (auto it = sections.begin(); it != sections.end(); ++it) j[it.key()] = it.value();
  return j;
}

json parsed(const CliResult& r) {
  EXPECT_EQ(r.code, 0) << r.err;
  return json::parse(r.out);
}

TEST(LoopFileSettings, TheorySectionsAreTheFlagsTheyStandFor) {
  const json plain = test_loops::paper_loop(6.283185307179586, 0.2);
  const std::string bare = write_loop("bare", plain);
  const std::string set = write_loop(
      "set", with(plain, {{"timing", {{"frame", "40ms"}, {"dac_delay", 0.03}}},
                          {"update", {{"enabled", true}, {"derivative", "filtered"}, {"tf", "5ms"}}}}));
  const json want = parsed(run_cli("theory --loop " + bare +
                                   " --frame 40ms --dac-delay 30ms --update --derivative filtered "
                                   "--tf 5ms --json -"));
  const json got = parsed(run_cli("theory --loop " + set + " --json -"));
  EXPECT_EQ(got, want);
  EXPECT_DOUBLE_EQ(got["config"]["frame_s"].get<double>(), 0.04) << got["config"].dump();
}

TEST(LoopFileSettings, TheCommandLineOverridesTheFile) {
  const json plain = test_loops::paper_loop(6.283185307179586, 0.2);
  const std::string bare = write_loop("bare2", plain);
  const std::string set = write_loop(
      "set2", with(plain, {{"timing", {{"frame", "40ms"}}}, {"update", {{"enabled", true}, {"tf", "5ms"}}}}));
  // --frame given: the file's 40 ms gives way; --derivative and --tf without --update: the
  // file turns updating on.
  const json want = parsed(
      run_cli("theory --loop " + bare + " --frame 20ms --update --derivative filtered --tf 2ms --json -"));
  const json got =
      parsed(run_cli("theory --loop " + set + " --frame 20ms --derivative filtered --tf 2ms --json -"));
  EXPECT_EQ(got, want);
}

TEST(LoopFileSettings, RunSectionsGiveABitIdenticalRun) {
  const json plain = test_loops::paper_loop(6.283185307179586, 0.2);
  const std::string bare = write_loop("bare3", plain);
  const std::string set = write_loop(
      "set3", with(plain, {{"timing", {{"frame", "20ms"}, {"duration", "3s"}}},
                           {"adc",
                            {{"bits", 12},
                             {"range", 8},
                             {"noise", 0.001},
                             {"seed", 7},
                             {"conversion_time", "1ms"},
                             {"sample_hold", false}}},
                           {"dac", {{"bits", 14}, {"range", 200}}},
                           {"solver", {{"integrator", "cvode"}, {"method", "bdf"}, {"rtol", 1e-11}}}}));
  const std::string common = " --clock virtual --no-lcm -q --json - --csv ";
  const CliResult a =
      run_cli("run --loop " + bare +
              " --frame 20ms --duration 3s --adc-bits 12 --adc-range 8 --noise 0.001 --seed 7 "
              "--conversion-time 1ms --no-sample-hold --dac-bits 14 --dac-range 200 --solver bdf "
              "--rtol 1e-11" +
              common + bare + ".a.csv");
  const CliResult b = run_cli("run --loop " + set + common + set + ".b.csv");
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  json ja = json::parse(a.out), jb = json::parse(b.out);
  EXPECT_EQ(slurp(bare + ".a.csv"), slurp(set + ".b.csv"));
  EXPECT_EQ(ja["measured"], jb["measured"]);
  EXPECT_EQ(ja["config"], jb["config"]);
  EXPECT_EQ(ja["run"]["frames"].get<long long>(), 150);
}

struct Bad {
  json sections;
  std::string extra_flags, says;
};

TEST(LoopFileSettings, BadSettingsAreNamedByFileAndKey) {
  const json plain = test_loops::paper_loop(6.283185307179586, 0.2);
  const std::vector<Bad> cases = {
      {{{"timing", {{"frme", "4ms"}}}}, "", "timing.frme: unknown key (did you mean 'frame'?)"},
      {{{"timing", {{"frame", "40"}}}}, "", "timing.frame: \"40\" has no unit"},
      {{{"timing", {{"frame", true}}}}, "", "timing.frame: expected a duration"},
      {{{"timing", {{"frame", "4 parsecs"}}}}, "", "timing.frame"},
      {{{"timing", {{"duration", "inf"}}}},
       "",
       "timing.duration: an endless run is asked for on the command line"},
      {{{"timing", {{"frame", "10ms"}, {"dac_delay", "20ms"}}}}, "", "timing.dac_delay (--dac-delay): "},
      {{{"timing", "10ms"}}, "", "timing: expected an object"},
      {{{"update", {{"derivative", "filterd"}}}},
       "",
       "update.derivative: 'filterd' is not one of analog, filtered, digital (did you mean 'filtered'?)"},
      {{{"update", {{"tf", "1ms"}}}}, "", "update.tf (--tf): needs rate updating on"},
      {{{"update", {{"enabled", "yes"}}}}, "", "update.enabled: expected true or false"},
      {{{"adc", {{"bits", 65}}}}, "", "adc.bits (--adc-bits): must be 1..32 (0 = off), got 65"},
      {{{"adc", {{"bits", 1.5}}}}, "", "adc.bits: expected an integer >= 0"},
      {{{"adc", {{"seed", -1}}}}, "", "adc.seed: expected an integer >= 0"},
      {{{"adc", {{"range", "10"}}}}, "", "adc.range: expected a number"},
      {{{"dac", {{"bitz", 8}}}}, "", "dac.bitz: unknown key (did you mean 'bits'?)"},
      {{{"solver", {{"method", "rk4"}}}}, "", "solver.method: 'rk4' is not one of adams, bdf"},
      {{{"tyming", {{"frame", "4ms"}}}}, "", "tyming: unknown key (did you mean 'timing'?)"},
  };
  int i = 0;
  for (const Bad& c : cases) {
    const std::string path = write_loop("bad" + std::to_string(i++), with(plain, c.sections));
    SCOPED_TRACE(c.sections.dump());
    const CliResult r = run_cli("theory --loop " + path + c.extra_flags);
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_NE(r.err.find(path + ": " + c.says), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

TEST(LoopFileSettings, UpdatingFlagsWithoutUpdatingAreStillRefused) {
  const CliResult r = run_cli("theory --tf 1ms --derivative filtered");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--derivative: needs rate updating on (--update)"), std::string::npos) << r.err;
}

}  // namespace
