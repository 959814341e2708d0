// The generated Java types (hybridsim-lcm.jar, what tools/hybridsim-spy gives lcm-spy)
// decode what hybridsim published exactly as the C++ types do.
#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hybridsim_lcm_paths.hpp"
#include "hybridsim/telemetry/lcm_log.hpp"
#include "test_lcm_helpers.hpp"

namespace {

void java_decodes(const std::string& extra, std::size_t frames_expected) {
  if (!*HYBRIDSIM_LCM_JAR || !*HYBRIDSIM_JAVAC || !*HYBRIDSIM_JAVA)
    GTEST_SKIP() << "no JDK or no liblcm-java: the Java types were not built";
  const std::string dir = lcmtest::temp_dir();
  const std::string log = dir + "/run.lcmlog";
  const auto c = run_cli("--clock virtual --duration 0.5s --lcm-url file://" + log + " -q " + extra);
  ASSERT_EQ(c.code, 0) << c.err;
  const std::string cp = std::string(HYBRIDSIM_LCM_JAVA_CLASSPATH) + ":" + HYBRIDSIM_LCM_JAR;
  const std::string javac = std::string(HYBRIDSIM_JAVAC) + " -nowarn -cp " + cp + " -d " + dir + " " +
                            HYBRIDSIM_SOURCE_DIR + "/tests/java/DecodeHybridsim.java 2>" + dir + "/javac.err";
  ASSERT_EQ(std::system(javac.c_str()), 0) << slurp(dir + "/javac.err");
  const std::string java = std::string(HYBRIDSIM_JAVA) + " -cp " + cp + ":" + dir + " DecodeHybridsim " +
                           log + " >" + dir + "/java.out 2>" + dir + "/java.err";
  ASSERT_EQ(std::system(java.c_str()), 0) << slurp(dir + "/java.err");

  const auto L = hybridsim::read_lcm_log(log);
  ASSERT_EQ(L.frames.size(), frames_expected);
  std::istringstream in(slurp(dir + "/java.out"));
  std::string word;
  std::size_t i = 0, runs = 0;
  while (in >> word) {
    if (word == "frame") {
      long long seq, frame;
      std::string t, raw, adc, upd, f, dac, x;
      in >> seq >> frame >> t >> raw >> adc >> upd >> f >> dac >> x;
      ASSERT_LT(i, L.frames.size());
      const double* row = L.frames.row(i);
      const auto& F = L.frames;
      EXPECT_EQ(seq, F.seq[i]);
      EXPECT_EQ(frame, F.frame[i]);
      EXPECT_EQ(std::stod(t), F.t[i]);
      EXPECT_EQ(std::stod(x), row[0]);
      EXPECT_EQ(std::stod(raw), row[F.nstates]);
      EXPECT_EQ(std::stod(adc), row[F.nstates + F.nchannels]);
      EXPECT_EQ(std::stod(upd), row[F.nstates + 2 * F.nchannels]);
      EXPECT_EQ(std::stod(f), row[F.nstates + 3 * F.nchannels]);
      EXPECT_EQ(std::stod(dac), row[F.nstates + 3 * F.nchannels + F.nfunctions]);
      ++i;
    } else if (word == "run") {
      long long seq, published;
      std::string status, zh, fr;
      in >> seq >> status >> published >> zh >> fr;
      ++runs;
      if (status == "end") {
        EXPECT_EQ(published, static_cast<long long>(frames_expected));
        EXPECT_EQ(std::stod(zh), L.last_run->zeta_hat);
        EXPECT_EQ(std::stod(fr), L.last_run->freq_ratio);
      }
    } else if (word == "total") {
      std::size_t frames, nruns;
      in >> frames >> nruns;
      EXPECT_EQ(frames, frames_expected);
      EXPECT_EQ(nruns, runs);
    }
  }
  EXPECT_EQ(i, frames_expected);
  EXPECT_GE(runs, 2u);
}

TEST(LcmJava, TheJavaTypesDecodeSingleFrameMessages) { java_decodes("--lcm-batch 1", 312); }
TEST(LcmJava, TheJavaTypesDecodeBatchMessages) { java_decodes("--lcm-batch 16 --publish-every 2", 156); }

}  // namespace
