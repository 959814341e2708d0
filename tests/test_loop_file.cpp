// Loop files: another patch from a description, and the library's nonlinear RHS.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/theory/theory.hpp"

using namespace hybridsim;

namespace {

const std::string examples = std::string(HYBRIDSIM_TEST_DATA) + "/../../docs/examples";

struct Xs final : FrameSink {
  std::vector<double> x;
  void on_frame(const FrameRecord& r) override { x.push_back(r.state[0]); }
};

std::vector<double> run(const LoopSpec& s) {
  Xs xs;
  Emulator em(s);
  const auto r = em.run(&xs);
  EXPECT_TRUE(r.completed) << r.error;
  return xs.x;
}

TEST(LoopFile, ThePaperLoopAsAFileRunsLikeTheBuiltinLoop) {
  LoopSpec builtin = make_builtin_loop({});
  builtin.timing.frame_s = 0.01;
  builtin.timing.duration_s = 3;
  builtin.update.enabled = true;
  LoopSpec file = builtin;
  load_loop_file(examples + "/paper-loop.json", file);
  EXPECT_EQ(file.name, "paper-loop");
  const auto a = run(builtin), b = run(file);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-12) << i;
  const auto ta = analyze(builtin), tb = analyze(file);
  EXPECT_NEAR(ta.figures.zeta_hat, tb.figures.zeta_hat, 1e-12);
}

TEST(LoopFile, SoftSpringLoadsItsCsvTableAndRuns) {
  LoopSpec s = make_builtin_loop({});
  s.timing.frame_s = 0.005;
  s.timing.duration_s = 2;
  load_loop_file(examples + "/soft-spring.json", s);
  EXPECT_TRUE(std::isnan(s.a));
  ASSERT_EQ(s.functions.size(), 1u);
  EXPECT_EQ(s.functions[0].table.name(), "K");
  EXPECT_EQ(s.channels.size(), 1u);
  const auto x = run(s);
  EXPECT_EQ(x.size(), 400u);
  // Linearised at x = 0 the table's slope is that of its cell [0, 0.25]:
  // a^2 (1 - 0.1 * 0.25^2); the analog damping 2 zeta a stays that of a = 2 pi, zeta 0.2.
  const auto t = analyze(s);
  const double a_lin = 2 * M_PI * std::sqrt(1 - 0.1 * 0.0625);
  EXPECT_NEAR(t.a, a_lin, 1e-9);
  EXPECT_NEAR(t.zeta, 0.2 * 2 * M_PI / a_lin, 1e-9);
  // ... and softer at x = 1 (K' = a^2 (1 - 0.3 x^2), from the table's cell slope).
  TheoryOptions op;
  op.operating_point = {1.0};
  EXPECT_LT(analyze(s, op).a, t.a);
}

void expect_rejected(const std::string& text, const std::string& what) {
  const std::string path = ::testing::TempDir() + "/bad-loop.json";
  std::ofstream(path) << text;
  LoopSpec s;
  try {
    load_loop_file(path, s);
    ADD_FAILURE() << "accepted: " << text;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(LoopFile, BadFilesNameTheKeyAndProblem) {
  const std::string table =
      R"("table": {"name": "F", "inputs": ["x"], "breakpoints": [[-1, 1]], "values": [-1, 1]})";
  expect_rejected("", "empty loop file");
  expect_rejected("[1, 2]", "expected an object");
  expect_rejected(R"({"A": [[0]]})", "missing \"states\"");
  expect_rejected(R"({"states": [{"name": "x"}], "A": [[0, 1]]})", "A[0]");
  expect_rejected(R"({"states": [{"name": "x"}, {"name": "x"}], "A": [[0]]})", "duplicate state");
  expect_rejected(R"({"states": [{"name": "x"}], "A": [[0]], "channels": [{"name": "x", "state": "y"}]})",
                  "channels[0].state");
  expect_rejected(R"({"states": [{"name": "x"}], "A": [[0]], "channels": [{"name": "x", "state": "x"}],
                      "functions": [{"dac": {"y": 1}, )" +
                      table + "}]}",
                  "functions[0].dac.y: no such state");
  expect_rejected(R"({"states": [{"name": "x"}], "A": [[0]], "channels": [{"name": "v", "state": "x"}],
                      "functions": [{"dac": {"x": 1}, )" +
                      table + "}]}",
                  "input 'x' is not a channel");
  expect_rejected(R"({"states": [{"name": "x", "initial": "one"}], "A": [[0]]})", "states[0].initial");
}

TEST(LoopFile, ANumberTooLargeForADoubleIsAMessageNotAnException) {
  // Found by fuzz_loop_file: nlohmann throws out_of_range (not parse_error) for 6e6666,
  // which escaped as "terminate called after throwing ...".
  expect_rejected(R"({"states": [{"name": "x", "initial": 6e6666}]})",
                  "bad-loop.json: malformed JSON (number overflow parsing '6e6666')");
}

TEST(LoopFile, ANameThatIsNotAStringIsRejectedNamingTheKey) {
  // Was nlohmann's raw "[json.exception.type_error.302] type must be string, but is null".
  for (const char* name : {"null", "3", "\"\"", "[\"a\"]"})
    expect_rejected(std::string(R"({"name": )") + name + R"(, "states": [{"name": "x"}], "A": [[0]]})",
                    "bad-loop.json: name: expected a non-empty string");
}

TEST(NonlinearRhs, LinearRhsThroughTheCallbackMatchesThePatch) {
  LoopSpec s = make_builtin_loop({});
  s.timing.frame_s = 0.01;
  s.timing.duration_s = 2;
  const auto linear = run(s);
  s.patch.rhs = [](double, const double* x, const double* u, double f, double* xdot) {
    xdot[0] = x[1];
    xdot[1] = -u[0] + f;
  };
  const auto callback = run(s);
  for (std::size_t i = 0; i < linear.size(); ++i) EXPECT_NEAR(linear[i], callback[i], 1e-12);
  s.solver.integrator = SolverSpec::Integrator::Exact;
  EXPECT_THROW(validate(s), InputError);
}

TEST(NonlinearRhs, ANonlinearDampingTermChangesTheResponse) {
  LoopSpec s = make_builtin_loop({});
  s.timing.frame_s = 0.01;
  s.timing.duration_s = 2;
  const auto linear = run(s);
  s.patch.rhs = [](double, const double* x, const double* u, double f, double* xdot) {
    xdot[0] = x[1];
    xdot[1] = -u[0] + f - 0.5 * x[1] * x[1] * x[1];
  };
  const auto cubic = run(s);
  EXPECT_GT(std::abs(cubic.back() - linear.back()), 1e-3);
}

}  // namespace

// The table files a loop file names, resolved as the loader resolves them: the inputs an
// output must not overwrite (issue 26, item 1).
TEST(LoopFileTables, NamesEachTableFileResolvedBesideTheLoopFile) {
  const auto t = loop_file_tables(examples + "/soft-spring.json");
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0].path, examples + "/soft-spring-table.csv");
  EXPECT_EQ(t[0].where, "functions[0].table");
  // Inline tables name no file; an absolute name stays as it is; a bare loop file name's
  // tables are in ".".
  const auto j =
      nlohmann::json::parse(R"({"functions": [{"table": {"inputs": ["x"]}}, {"table": "/abs/t.csv"},
                                          {"table": "sub/t.csv"}, {"table": 3}, "junk"]})");
  const auto u = loop_file_tables(j, ".");
  ASSERT_EQ(u.size(), 2u);
  EXPECT_EQ(u[0].path, "/abs/t.csv");
  EXPECT_EQ(u[0].where, "functions[1].table");
  EXPECT_EQ(u[1].path, "./sub/t.csv");
  EXPECT_EQ(u[1].where, "functions[2].table");
  // Not a loop file (missing, not JSON): none; the loader says why.
  EXPECT_TRUE(loop_file_tables("/nonexistent/loop.json").empty());
  EXPECT_TRUE(loop_file_tables(examples + "/soft-spring-table.csv").empty());
}
