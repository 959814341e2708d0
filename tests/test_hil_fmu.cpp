// An FMU plant in real time and in the HIL split (docs/fmi.md): `run --loop` on the
// real-time clock, and `plant --loop` with `digital --loop` over udpm:// inside a private
// network namespace (test_lcm_helpers.hpp), the plant lock-step, frame for frame the
// in-process virtual run.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "test_lcm_helpers.hpp"

namespace {

const std::string kUrl = "udpm://239.255.76.72:7672?ttl=0";  // a test-only group, namespace only

// The duffing FMU (tests/fmi) with a perturbed trim, as a loop file in `dir`.
std::string duffing_loop(const std::string& dir) {
  std::ifstream f(std::string(HYBRIDSIM_TEST_FMU_SRC) + "/duffing-equations.json");
  const auto e = nlohmann::json::parse(f);
  const nlohmann::json j = {
      {"name", "duffing-fmu"},
      {"fmu", {{"path", std::string(HYBRIDSIM_TEST_FMU_DIR) + "/duffing3.fmu"}}},
      {"channels", {{{"name", "x"}, {"variable", "x"}}, {{"name", "v"}, {"variable", "v"}}}},
      {"functions", {{{"name", "F"}, {"input", "u"}, {"table", e["functions"][0]["table"]}}}},
      {"input", "f"},
      {"trim", {{"perturb", {{"x", 0.5}}}}}};
  const std::string path = dir + "/duffing-fmu.json";
  std::ofstream(path) << j.dump(2);
  return path;
}

}  // namespace

TEST(RealtimeCli, AnFmuLoopRunsInRealTime) {
  const std::string dir = lcmtest::temp_dir();
  const auto r =
      run_cli("run --loop " + duffing_loop(dir) + " --frame 10ms --duration 0.5s --no-lcm --json - -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["config"]["clock"], "realtime") << j["config"].dump();
  EXPECT_TRUE(j["measured"]["ok"].get<bool>()) << j["measured"].dump();
}

TEST(HilFmu, LockStepPlantWithAnFmuEqualsTheVirtualRun) {
  const std::string dir = lcmtest::temp_dir();
  const std::string loop = "--loop " + duffing_loop(dir) + " --frame 10ms --duration 1s";
  const std::string script =
      "B='" + std::string(HYBRIDSIM_CLI) + "'; U='" + kUrl + "'; D='" + dir + "'\n" + "$B digital " + loop +
      " --lcm $U -q 2>$D/dig.err & DIG=$!\n" + "$B plant " + loop +
      " --lcm $U --clock virtual --csv $D/plant.csv -q 2>$D/plant.err; echo $? > $D/plant.rc\n"
      "wait $DIG; echo $? > $D/dig.rc\n"
      "$B run " +
      loop + " --clock virtual --no-lcm --csv $D/virtual.csv -q\n";
  std::ofstream(dir + "/script.sh") << script;
  const auto ns = lcmtest::run_in_netns([&] {
    const pid_t pid = lcmtest::spawn({"/bin/sh", dir + "/script.sh"});
    int st = 0;
    if (pid < 0 || waitpid(pid, &st, 0) != pid) return 96;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 99;
  });
  if (!ns.permitted) GTEST_SKIP() << ns.why;
  ASSERT_EQ(slurp(dir + "/plant.rc"), "0\n") << slurp(dir + "/plant.err");
  ASSERT_EQ(slurp(dir + "/dig.rc"), "0\n") << slurp(dir + "/dig.err");
  const std::string plant = slurp(dir + "/plant.csv"), virt = slurp(dir + "/virtual.csv");
  EXPECT_EQ(lines_of(virt).size(), 101u);
  EXPECT_TRUE(plant == virt) << "the two-process CSV differs from the virtual run's";
}
