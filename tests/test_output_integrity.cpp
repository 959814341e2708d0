// Outputs: checked before the first frame, written under a temporary name and renamed into
// place when whole, a full disk on one output does not discard the others, and what was
// lost is counted, reported and makes the exit code 1.
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"

namespace {

std::string fresh_dir(const std::string& name) {
  const std::string d = ::testing::TempDir() + "/outputs-" + name + "-" + std::to_string(::getpid());
  std::system(("rm -rf " + d + " && mkdir -p " + d).c_str());
  return d;
}

bool exists(const std::string& p) {
  struct stat st {};
  return ::lstat(p.c_str(), &st) == 0;
}

std::size_t fields(const std::string& line) {
  return static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
}

// Runs `inner` (shell text) in a private mount namespace with a 64 KiB tmpfs on MNT; false
// (and why) where that is not permitted.
bool run_with_small_disk(const std::string& mnt, const std::string& inner, std::string& why) {
  const std::string probe = "unshare -m sh -c 'mount -t tmpfs -o size=64k tmpfs " + mnt + "' 2>/dev/null";
  if (std::system(probe.c_str()) != 0) {
    why = "cannot mount a small tmpfs in a private mount namespace (unshare -m needs root or CAP_SYS_ADMIN)";
    return false;
  }
  const std::string cmd = "unshare -m sh -c 'mount -t tmpfs -o size=64k tmpfs " + mnt + " && " + inner + "'";
  std::system(cmd.c_str());
  return true;
}

TEST(OutputIntegrity, CsvOnAFullDiskKeepsItsWholeRowsAndTheJsonSaysWhatWasLost) {
  const std::string d = fresh_dir("full-csv"), mnt = d + "/small";
  ASSERT_EQ(::mkdir(mnt.c_str(), 0755), 0);
  const std::string inner = "LCM_DEFAULT_URL=memq:// " + std::string(HYBRIDSIM_CLI) +
                            " run --clock virtual --no-lcm -q --duration 10s --csv " + mnt +
                            "/f.csv --json " + d + "/f.json 2>" + d + "/err; echo $? >" + d + "/code; cp " +
                            mnt + "/f.csv.partial " + d + "/kept.csv; ls " + mnt + " >" + d + "/ls";
  std::string why;
  if (!run_with_small_disk(mnt, inner, why)) GTEST_SKIP() << why;
  EXPECT_EQ(std::stoi(slurp(d + "/code")), 1) << slurp(d + "/err");
  EXPECT_EQ(slurp(d + "/ls"), "f.csv.partial\n");  // never renamed into place
  const auto j = nlohmann::json::parse(slurp(d + "/f.json"));
  const auto& c = j["outputs"]["csv"];
  EXPECT_FALSE(c["complete"].get<bool>());
  const std::int64_t rows = c["rows"], lost = c["rows_lost"], frames = j["run"]["frames"];
  EXPECT_EQ(frames, 6250);
  EXPECT_GT(rows, 0);
  EXPECT_EQ(rows + lost, frames);
  // The kept file: the header and exactly `rows` whole rows, frames 0..rows-1 in order.
  const auto lines = lines_of(slurp(d + "/kept.csv"));
  ASSERT_EQ(static_cast<std::int64_t>(lines.size()), rows + 1);
  for (std::size_t k = 1; k < lines.size(); ++k) {
    ASSERT_EQ(fields(lines[k]), fields(lines[0])) << "row " << k;
    ASSERT_EQ(lines[k].substr(0, lines[k].find(',')), std::to_string(k - 1));
  }
  const std::string err = slurp(d + "/err");
  EXPECT_NE(err.find("--csv: " + mnt + "/f.csv: write failed (No space left on device)"), std::string::npos)
      << err;
  EXPECT_NE(err.find(std::to_string(lost) + " frames lost"), std::string::npos) << err;
}

TEST(OutputIntegrity, LcmFileLogOnAFullDiskIsCountedAndExitsOne) {
  const std::string d = fresh_dir("full-lcm"), mnt = d + "/small";
  ASSERT_EQ(::mkdir(mnt.c_str(), 0755), 0);
  const std::string inner = std::string(HYBRIDSIM_CLI) +
                            " run --clock virtual -q --duration 10s --lcm-url file://" + mnt +
                            "/r.lcmlog --json " + d + "/f.json 2>" + d + "/err; echo $? >" + d +
                            "/code; ls " + mnt + " >" + d + "/ls";
  std::string why;
  if (!run_with_small_disk(mnt, inner, why)) GTEST_SKIP() << why;
  EXPECT_EQ(std::stoi(slurp(d + "/code")), 1) << slurp(d + "/err");
  EXPECT_EQ(slurp(d + "/ls"), "r.lcmlog.partial\n");
  const auto j = nlohmann::json::parse(slurp(d + "/f.json"));
  const auto& log = j["lcm"]["log"];
  EXPECT_LE(log["bytes_in_file"].get<std::int64_t>(), 64 * 1024);
  EXPECT_GT(log["bytes_sent"].get<std::int64_t>(), log["bytes_in_file"].get<std::int64_t>());
  EXPECT_TRUE(log["error"].is_string());
  EXPECT_NE(slurp(d + "/err").find("--lcm-url: " + mnt + "/r.lcmlog"), std::string::npos)
      << slurp(d + "/err");
}

TEST(OutputIntegrity, AWholeLcmLogIsRenamedIntoPlaceWithEveryByteCounted) {
  const std::string d = fresh_dir("lcm-ok");
  const auto r = run_cli("run --clock virtual -q --duration 1s --lcm-url file://" + d + "/r.lcmlog --json " +
                         d + "/f.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(exists(d + "/r.lcmlog.partial"));
  struct stat st {};
  ASSERT_EQ(::stat((d + "/r.lcmlog").c_str(), &st), 0);
  const auto j = nlohmann::json::parse(slurp(d + "/f.json"));
  EXPECT_EQ(j["lcm"]["log"]["bytes_sent"].get<std::int64_t>(), static_cast<std::int64_t>(st.st_size));
  EXPECT_TRUE(j["lcm"]["log"]["error"].is_null());
  const auto a = run_cli("analyze " + d + "/r.lcmlog -q");
  EXPECT_EQ(a.code, 0) << a.err;
}

TEST(OutputIntegrity, AKilledRunLeavesOnlyThePartialCsv) {
  const std::string d = fresh_dir("killed");
  const std::string cmd =
      "LCM_DEFAULT_URL=memq:// " + std::string(HYBRIDSIM_CLI) +
      " run --no-lcm -q --frame 1ms --duration 60s --csv " + d + "/f.csv --json " + d +
      "/f.json >/dev/null 2>&1 & pid=$!; i=0; while [ \"$(stat -c %s " + d +
      "/f.csv.partial 2>/dev/null || echo 0)\" -lt 1000 ] && [ $i -lt 600 ]; do sleep 0.05; "
      "i=$((i+1)); done; kill -KILL $pid; wait $pid; true";
  ASSERT_EQ(std::system(("sh -c '" + cmd + "'").c_str()), 0);
  EXPECT_TRUE(exists(d + "/f.csv.partial"));
  EXPECT_FALSE(exists(d + "/f.csv")) << "a killed run's CSV must not look finished";
  EXPECT_FALSE(exists(d + "/f.json"));
  // The JSON is written at the end: the killed run has none (its partial file, opened to
  // check the path before the first frame, is empty).
  EXPECT_TRUE(!exists(d + "/f.json.partial") || slurp(d + "/f.json.partial").empty());
}

TEST(OutputIntegrity, ABadJsonPathFailsBeforeTheFirstFrame) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = run_cli("run --clock virtual --no-lcm -q --duration 100000s --json /nonexistent/dir/f.json");
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--json: /nonexistent/dir/f.json: cannot open for writing"), std::string::npos)
      << r.err;
  EXPECT_LT(s, 5.0) << "the 100000 s run must not have started";
}

TEST(OutputIntegrity, ASymlinkedOutputKeepsItsLinkAndADeviceIsWrittenInPlace) {
  const std::string d = fresh_dir("links");
  ASSERT_EQ(::symlink((d + "/target.csv").c_str(), (d + "/link.csv").c_str()), 0);
  const auto r =
      run_cli("run --clock virtual --no-lcm -q --duration 0.1s --csv " + d + "/link.csv --json /dev/null");
  ASSERT_EQ(r.code, 0) << r.err;
  struct stat st {};
  ASSERT_EQ(::lstat((d + "/link.csv").c_str(), &st), 0);
  EXPECT_TRUE(S_ISLNK(st.st_mode));
  EXPECT_EQ(lines_of(slurp(d + "/target.csv")).size(), 63u);  // header + 62 frames of 1.6 ms in 0.1 s
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode)) << "/dev/null was replaced";
}

}  // namespace
