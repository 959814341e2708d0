// examples/digital-computer/: the C++ program (generated LCM types + liblcm, no hybridsim
// library) and the Java one (LCM's Java binding) close the loop with `hybridsim plant`,
// lock-step, over udpm inside a private network namespace. Their function is computed
// directly (a^2 x + 2 zeta a xdot), not by the built-in table's interpolation, so the run
// differs from the in-process one by rounding only: the measured damping and frequency
// match the exact theory as closely as an in-process run does.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hybridsim_lcm_paths.hpp"
#include "test_lcm_helpers.hpp"

namespace {

const std::string kExamplesUrl = "udpm://239.255.76.72:7672?ttl=0";
const std::string kLoop = "--freq 1Hz --zeta 0.2 --frame 10ms --duration 3s";

/// Runs `digital` (shell text) against a lock-step plant in a fresh namespace; returns
/// the plant's summary JSON, and its CSV's rows against the in-process virtual run's.
void close_the_loop(const std::string& digital, const std::string& dir) {
  const std::string sh = dir + "/script.sh";
  std::ofstream(sh) << digital << " --lcm '" << kExamplesUrl << "' > " << dir << "/dig.out 2>" << dir
                    << "/dig.err & DIG=$!\n"
                    << HYBRIDSIM_CLI << " plant " << kLoop << " --lcm '" << kExamplesUrl
                    << "' --clock virtual --csv " << dir << "/plant.csv --json " << dir << "/plant.json -q 2>"
                    << dir << "/plant.err\n"
                    << "echo $? > " << dir << "/plant.rc; wait $DIG; echo $? > " << dir << "/dig.rc\n"
                    << HYBRIDSIM_CLI << " run " << kLoop << " --clock virtual --no-lcm --csv " << dir
                    << "/virtual.csv -q\n";
  const auto ns = lcmtest::run_in_netns([&] {
    const int st = std::system(("sh " + sh).c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : 99;
  });
  if (!ns.permitted) GTEST_SKIP() << ns.why;
  ASSERT_EQ(slurp(dir + "/plant.rc"), "0\n") << slurp(dir + "/plant.err");
  ASSERT_EQ(slurp(dir + "/dig.rc"), "0\n") << slurp(dir + "/dig.err");
  EXPECT_NE(slurp(dir + "/dig.out").find(": 300 frames computed, 0 ADC messages lost"), std::string::npos)
      << slurp(dir + "/dig.out");
  const auto j = nlohmann::json::parse(slurp(dir + "/plant.json"));
  EXPECT_EQ(j["link"]["dac_received"], 300);
  EXPECT_EQ(j["link"]["dac_missing"], 0);
  const double fr = j["measured"]["freq_ratio"], zh = j["measured"]["zeta_hat"];
  EXPECT_NEAR(fr, j["theory"]["exact"]["freq_ratio"].get<double>(), 1e-8);
  EXPECT_NEAR(zh, j["theory"]["exact"]["zeta_hat"].get<double>(), 1e-8);
  // Frame by frame, the state x (column 3 of the CSV) against the in-process run.
  const auto plant = lines_of(slurp(dir + "/plant.csv")), virt = lines_of(slurp(dir + "/virtual.csv"));
  ASSERT_EQ(plant.size(), 301u);
  ASSERT_EQ(virt.size(), 301u);
  auto col = [](const std::string& line, int k) {
    std::size_t at = 0;
    for (int i = 0; i < k; ++i) at = line.find(',', at) + 1;
    return std::stod(line.substr(at));
  };
  double worst = 0;
  for (std::size_t i = 1; i < plant.size(); ++i)
    worst = std::max(worst, std::abs(col(plant[i], 2) - col(virt[i], 2)));
  EXPECT_LT(worst, 1e-9) << "largest difference of x from the in-process run";
}

TEST(HilExamples, CppDigitalComputerClosesTheLoop) {
  const std::string dir = lcmtest::temp_dir();
  const std::string ex = std::string(HYBRIDSIM_SOURCE_DIR) + "/examples/digital-computer";
  // Built exactly as its README says: lcm-gen and liblcm, nothing of hybridsim.
  const std::string build = "cd " + dir + " && lcm-gen --cpp --cpp-hpath gen " + HYBRIDSIM_SOURCE_DIR +
                            "/lcm/*.lcm >/dev/null && g++ -std=c++17 -O2 -I gen " + ex +
                            "/digital_computer.cpp $(pkg-config --cflags --libs lcm) -o digital_computer 2>" +
                            dir + "/build.err";
  ASSERT_EQ(std::system(build.c_str()), 0) << slurp(dir + "/build.err");
  close_the_loop(dir + "/digital_computer --a 6.283185307179586 --zeta 0.2", dir);
}

TEST(HilExamples, JavaDigitalComputerClosesTheLoop) {
  if (!*HYBRIDSIM_LCM_JAR || !*HYBRIDSIM_JAVAC || !*HYBRIDSIM_JAVA)
    GTEST_SKIP() << "no JDK or no liblcm-java: the Java types were not built";
  const std::string dir = lcmtest::temp_dir();
  const std::string cp = std::string(HYBRIDSIM_LCM_JAVA_CLASSPATH) + ":" + HYBRIDSIM_LCM_JAR;
  const std::string javac = std::string(HYBRIDSIM_JAVAC) + " -nowarn -cp " + cp + " -d " + dir + " " +
                            HYBRIDSIM_SOURCE_DIR + "/examples/digital-computer/DigitalComputer.java 2>" +
                            dir + "/javac.err";
  ASSERT_EQ(std::system(javac.c_str()), 0) << slurp(dir + "/javac.err");
  close_the_loop(std::string(HYBRIDSIM_JAVA) + " -cp " + cp + ":" + dir +
                     " DigitalComputer --a 6.283185307179586 --zeta 0.2",
                 dir);
}

}  // namespace
