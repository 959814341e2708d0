// A loop file is read strictly (issue 22, item 7): a repeated key, an expression past
// muparser's limit, a bad table file, an overridden bad value, a failed or out-of-table
// trim, each said with the file and the key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/spec/table_io.hpp"

namespace strict_loop_files {

using namespace hybridsim;

std::string dir() {
  const auto d = std::filesystem::temp_directory_path() / "hybridsim-strictness-test";
  std::filesystem::create_directories(d);
  return d.string();
}

std::string write_text(const std::string& name, const std::string& text) {
  const std::string path = dir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string message_of(const std::string& path) {
  try {
    LoopSpec s;
    load_loop_file(path, s);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

// A pendulum with a table of the velocity; `extra` is spliced in after "parameters".
std::string pendulum(const std::string& params, const std::string& equation_w = "-c*w - g*sin(th) + K",
                     const std::string& extra = "") {
  return R"({"name": "pendulum", "states": [{"name": "th", "initial": 0.9}, {"name": "w"}],
  "parameters": {)" +
         params + R"(},)" + extra + R"(
  "equations": {"th": "w", "w": ")" +
         equation_w + R"("},
  "channels": [{"name": "thdeg", "reads": "180/_pi*th"}, {"name": "w", "state": "w"}],
  "functions": [{"name": "K", "table": {"name": "K", "inputs": ["thdeg", "w"],
     "breakpoints": [[-180, 0, 180], [-20, 0, 20]],
     "values": [[1, 0, -1], [1, 0, -1], [1, 0, -1]], "extrapolation": "linear"}}]})";
}

TEST(LoopFileStrictness, ADuplicateKeyIsRefusedNamingTheKeyAndTheFile) {
  const std::string path = write_text("dup.json", pendulum(R"("c": 0.4, "c": 0.9, "g": 9.81)"));
  EXPECT_EQ(message_of(path),
            path + ": parameters.c: duplicate key 'c' (a key may appear once in an object)");
  // Inside an array element, and at the top level.
  const std::string deep =
      write_text("dup2.json", pendulum(R"("c": 0.4, "g": 9.81)").insert(1, R"("name": "a", )"));
  EXPECT_EQ(message_of(deep), deep + ": name: duplicate key 'name' (a key may appear once in an object)");
  std::string in_table = pendulum(R"("c": 0.4, "g": 9.81)");
  in_table.replace(in_table.find(R"("name": "K", "inputs")"), 11, R"("name": "K", "name": "L")");
  const std::string t = write_text("dup3.json", in_table);
  EXPECT_EQ(message_of(t),
            t + ": functions[0].table.name: duplicate key 'name' (a key may appear once in an object)");
  // Equal keys in different objects are fine.
  EXPECT_EQ(message_of(write_text("nodup.json", pendulum(R"("c": 0.4, "g": 9.81)"))), "(accepted)");
  // A JSON table file alike.
  const std::string table = write_text(
      "duptable.json",
      R"({"name": "T", "inputs": ["x"], "inputs": ["y"], "breakpoints": [[0, 1]], "values": [0, 1]})");
  try {
    (void)load_table_file(table);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              table + ": inputs: duplicate key 'inputs' (a key may appear once in an object)");
  }
}

TEST(LoopFileStrictness, AnExpressionPastMuparsersLimitIsRefusedNamingTheKeyWithoutEchoingIt) {
  // Padded with "+0" to an exact length: kMaxExpressionChars is accepted, one more is not.
  const std::string base = "-c*w - g*sin(th) + K";
  auto padded = [&](std::size_t len) {
    std::string e = base;
    while (e.size() + 2 <= len) e += "+0";
    if (e.size() < len) e += " ";
    return e;
  };
  ASSERT_EQ(padded(kMaxExpressionChars).size(), kMaxExpressionChars);
  EXPECT_EQ(
      message_of(write_text("long-ok.json", pendulum(R"("c": 0.4, "g": 9.81)", padded(kMaxExpressionChars)))),
      "(accepted)");
  const std::string path = write_text("long.json", pendulum(R"("c": 0.4, "g": 9.81)", padded(24000)));
  EXPECT_EQ(message_of(path),
            path + ": equations.w: the expression is 24000 characters long; an expression has at most " +
                std::to_string(kMaxExpressionChars) + " (muparser's limit)");
}

TEST(LoopFileStrictness, ATableFilesErrorNamesTheLoopFilesKey) {
  write_text("bad-table.csv", "x,F\n0,1\n0,2\n");
  std::string text = pendulum(R"("c": 0.4, "g": 9.81)");
  const auto at = text.find(R"({"name": "K", "inputs")");
  text = text.substr(0, at) + R"("bad-table.csv"}]})";
  const std::string path = write_text("table-key.json", text);
  const std::string m = message_of(path);
  EXPECT_EQ(m.rfind(path + ": functions[0].table: " + dir() + "/bad-table.csv:", 0), 0u) << m;
}

TEST(LoopFileStrictness, AFileValueOverriddenByAFlagIsStillChecked) {
  std::string text =
      pendulum(R"("c": 0.4, "g": 9.81)", "-c*w - g*sin(th) + K", R"( "timing": {"frame": "0ms"},)");
  const std::string path = write_text("frame0.json", text);
  const auto r = run_cli("run --clock virtual --no-lcm -q --loop " + path + " --frame 10ms --duration 1s");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.err,
            "hybridsim: error: " + path + ": timing.frame (--frame): must be a positive duration, got 0\n");
  const std::string rt = write_text(
      "rtol.json", pendulum(R"("c": 0.4, "g": 9.81)", "-c*w - g*sin(th) + K", R"( "solver": {"rtol": 2},)"));
  const auto r2 = run_cli("run --clock virtual --no-lcm -q --loop " + rt + " --rtol 1e-9 --duration 1s");
  EXPECT_EQ(r2.code, 2) << r2.err;
  EXPECT_EQ(r2.err, "hybridsim: error: " + rt + ": solver.rtol (--rtol): must be in (0, 1), got 2\n");
}

TEST(LoopFileStrictness, ASingularTrimNamesTheFile) {
  // w' does not depend on the free parameter d: the Jacobian of x' = 0 by (th, d) is singular.
  const std::string path =
      write_text("singular.json", pendulum(R"("c": 0.4, "g": 9.81, "d": 1)", "-c*w - g*sin(th) + K",
                                           R"( "trim": {"zero": ["th", "w"], "free": ["th", "d"]},)"));
  const auto r = run_cli("theory --loop " + path + " --frame 10ms");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.err.rfind("hybridsim: error: " + path + ": trim: the Jacobian of x' = 0 is singular", 0), 0u)
      << r.err;
}

TEST(LoopFileStrictness, ATrimOutsideATablesRangeIsWarned) {
  // Newton from th = -6.2 lands on the equilibrium th = -2 pi (-360 deg), outside the
  // +-180 deg table: a warning with the value and the range.
  std::string text = pendulum(R"("c": 0.4, "g": 9.81)");
  text.replace(text.find(R"("initial": 0.9)"), 14, R"("initial": -6.2)");
  const std::string path = write_text("outside.json", text);
  const auto r = run_cli("theory --loop " + path + " --frame 10ms");
  ASSERT_EQ(r.code, 0) << r.err;
  const double th = -2 * M_PI, deg = th * 180 / M_PI;
  char expect[200];
  std::snprintf(expect, sizeof expect, "thdeg = %.6g is outside the table's range [-180, 180]", deg);
  EXPECT_NE(r.out.find("warning: functions[0] (table K): the operating point's " + std::string(expect)),
            std::string::npos)
      << r.out;
}

// A linear loop of `states` states and `functions` one-input functions of channel x0.
std::string big_loop(std::size_t states, std::size_t functions) {
  nlohmann::json j;
  j["states"] = nlohmann::json::array();
  j["A"] = nlohmann::json::array();
  for (std::size_t i = 0; i < states; ++i) {
    j["states"].push_back({{"name", "x" + std::to_string(i)}});
    nlohmann::json row = nlohmann::json::array();
    for (std::size_t k = 0; k < states; ++k) row.push_back(i == k ? -1.0 : 0.0);
    j["A"].push_back(row);
  }
  j["channels"] = {{{"name", "c"}, {"state", "x0"}}};
  j["functions"] = nlohmann::json::array();
  for (std::size_t f = 0; f < functions; ++f) {
    nlohmann::json table = {{"name", "F" + std::to_string(f)}, {"inputs", {"c"}}};
    table["breakpoints"] = nlohmann::json::array({nlohmann::json::array({-1, 1})});
    table["values"] = nlohmann::json::array({-1, 1});
    j["functions"].push_back({{"dac", {{"x0", -0.1}}}, {"table", table}});
  }
  return j.dump();
}

TEST(LoopFileStrictness, ALoopPastTheSizeLimitsIsRefusedBeforeItIsBuilt) {
  const std::string ok = write_text("order-ok.json", big_loop(2, kMaxLoopOrder - 2));
  EXPECT_EQ(message_of(ok), "(accepted)");
  const std::string over = write_text("order-over.json", big_loop(2, kMaxLoopOrder - 1));
  EXPECT_EQ(message_of(over), over + ": functions: 2 states and " + std::to_string(kMaxLoopOrder - 1) +
                                  " functions: a loop has at most " + std::to_string(kMaxLoopOrder) +
                                  " states and functions together");
}

TEST(LoopFileStrictness, ANaNStopIsNotCalledADivergence) {
  // sqrt(th + 0.5) is NaN once th < -0.5 (the swing from 0.9 gets there): the run stops with the equation's
  // message, and the summary says the run stopped, not that the response diverged.
  const std::string path =
      write_text("nan.json", pendulum(R"("c": 0.4, "g": 9.81)", "-c*w - g*sin(th) + K + 0*sqrt(th + 0.5)"));
  const auto r = run_cli("run --clock virtual --no-lcm --loop " + path + " --frame 10ms --duration 5s");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.out.find("diverged"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("not measured: the run stopped at frame"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("equations.w = -nan at t = "), std::string::npos) << r.err;
}

}  // namespace strict_loop_files
