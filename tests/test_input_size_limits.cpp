// Issue 26, item 2 (the telemetry and CLI parts): a small input never costs unbounded
// time or memory. Each limit is checked before the work it bounds (docs/robustness.md).
#include <chrono>
#include <string>

#include <gtest/gtest.h>

#include "cli_runner.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/table_io.hpp"

namespace {

using namespace hybridsim;

std::string header_of(std::size_t columns) {
  std::string h;
  for (std::size_t k = 0; k < columns; ++k) h += (k ? ",c" : "c") + std::to_string(k);
  return h;
}

// A header of 300k columns took 52.6 s before "at most 4 are supported": every name was
// compared with every other before the count was looked at.
TEST(InputSizeLimits, ACsvHeaderOfManyColumnsIsRefusedByItsCountFirst) {
  const std::string text = header_of(300000) + "\n" + "0,1\n";
  const auto t0 = std::chrono::steady_clock::now();
  std::string what;
  try {
    table_from_csv(text, "wide.csv");
  } catch (const InputError& e) {
    what = e.what();
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_NE(what.find("wide.csv"), std::string::npos) << what;
  EXPECT_NE(what.find("header has 299999 input columns (at most 4 are supported)"), std::string::npos)
      << what;
  // A behaviour bound, not a benchmark: the quadratic check took 52 s, a linear one takes
  // milliseconds; 5 s leaves room for any load.
  EXPECT_LT(s, 5.0);
  // Duplicates are still found among a valid count.
  std::string dup;
  try {
    table_from_csv("x,y,x\n0,0,0\n", "dup.csv");
  } catch (const InputError& e) {
    dup = e.what();
  }
  EXPECT_NE(dup.find("duplicate column name"), std::string::npos) << dup;
}

}  // namespace
