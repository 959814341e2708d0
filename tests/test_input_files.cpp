// Input files are read whole, so what cannot be read whole is refused before it is read:
// directories, FIFOs (which would block), devices (/dev/zero never ends) and files over
// each kind's size cap. The message names the file and the reason.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/input_file.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/spec/table_io.hpp"
#include "hybridsim/telemetry/lcm_log.hpp"

namespace {

using namespace hybridsim;

std::string temp_dir() {
  char tmpl[] = "/tmp/hybridsim-input-XXXXXX";
  const char* d = mkdtemp(tmpl);
  return d ? d : "/tmp";
}

/// The InputError message `f` throws ("" if none).
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

/// A sparse file of `bytes` (takes no disk space).
std::string sparse_file(const std::string& dir, const std::string& name, std::uint64_t bytes) {
  const std::string p = dir + "/" + name;
  std::ofstream(p).close();
  std::filesystem::resize_file(p, bytes);
  return p;
}

TEST(InputFiles, ADirectoryIsRefusedByEveryReader) {
  const std::string d = temp_dir();
  EXPECT_EQ(error_of([&] { load_table_file(d); }), d + ": is a directory, not a table file");
  LoopSpec spec;
  EXPECT_EQ(error_of([&] { load_loop_file(d, spec); }), d + ": is a directory, not a loop file");
  EXPECT_EQ(error_of([&] { read_lcm_log(d); }), d + ": is a directory, not a recording");
}

TEST(InputFiles, AFifoIsRefusedWithoutBlocking) {
  const std::string d = temp_dir();
  const std::string fifo = d + "/pipe.csv";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const std::string msg = error_of([&] { load_table_file(fifo); });
  EXPECT_NE(msg.find(fifo + ": is a FIFO"), std::string::npos) << msg;
  EXPECT_NE(error_of([&] { read_lcm_log(fifo); }).find("is a FIFO"), std::string::npos);
  std::filesystem::remove_all(d);
}

TEST(InputFiles, ADeviceIsRefusedInsteadOfReadForever) {
  for (const auto& msg : {error_of([] { load_table_file("/dev/zero"); }),
                          error_of([] { read_lcm_log("/dev/zero"); }), error_of([] {
                            LoopSpec s;
                            load_loop_file("/dev/zero", s);
                          })})
    EXPECT_EQ(msg.rfind("/dev/zero: is a device", 0), 0u) << msg;
}

TEST(InputFiles, AFileOverItsCapIsRefusedNamingTheFileAndTheCap) {
  const std::string d = temp_dir();
  const std::string table = sparse_file(d, "big.csv", InputCaps::kTable + 1);
  EXPECT_EQ(error_of([&] { load_table_file(table); }),
            table + ": table file is 67108865 bytes, over the cap of 64 MiB for a table file");
  const std::string loop = sparse_file(d, "big.json", InputCaps::kLoopFile + 1);
  LoopSpec spec;
  EXPECT_NE(error_of([&] { load_loop_file(loop, spec); }).find("over the cap of 16 MiB for a loop file"),
            std::string::npos);
  const std::string log = sparse_file(d, "big.lcmlog", InputCaps::kRecording + 1);
  EXPECT_EQ(error_of([&] { read_lcm_log(log); }),
            log + ": recording is 2147483648 bytes, over the cap of 2048 MiB - 1 byte for a recording");
  std::filesystem::remove_all(d);
}

TEST(InputFiles, AFileAtItsCapIsStillRead) {
  const std::string d = temp_dir();
  const std::string p = d + "/t.csv";
  std::ofstream(p) << "x,F\n0,0\n1,2\n";
  std::filesystem::resize_file(p, InputCaps::kTable);  // padded with NULs: read, then rejected as text
  const std::string msg = error_of([&] { load_table_file(p); });
  EXPECT_EQ(msg.find("over the cap"), std::string::npos) << msg;
  EXPECT_EQ(msg.rfind(p + ":", 0), 0u) << msg;
  std::filesystem::remove_all(d);
}

TEST(InputFiles, AMissingFileNamesTheFileAndTheReason) {
  EXPECT_EQ(error_of([] { load_table_file("/nonexistent/t.csv"); }),
            "/nonexistent/t.csv: cannot open table file (No such file or directory)");
}

}  // namespace
