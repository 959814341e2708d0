// The bad-input matrix: every invocation here is wrong in one way and must exit 2 (bad
// input) or 1 (a run that failed), with one "hybridsim: error:" line that names the flag or
// the file at fault, and never a library's raw text (std::, vector::, stoi, what(), ...).
#include <sys/stat.h>

#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cli_runner.hpp"

namespace {

struct BadInputCase {
  std::string args;   ///< after `hybridsim`; DIR/ is a scratch directory
  std::string names;  ///< what the error line must name (a flag or a file)
  int code = 2;
};

std::string scratch() {
  static const std::string dir = [] {
    const std::string d = ::testing::TempDir() + "/bad-input-" + std::to_string(::getpid());
    std::system(("rm -rf " + d + " && mkdir -p " + d + "/sub").c_str());
    auto put = [&](const std::string& f, const std::string& text) { std::ofstream(d + "/" + f) << text; };
    put("t.csv", "x,f\n-1,-1\n0,0\n1,1\n");
    put("big.csv", "x,f\n0,1e999\n1,2\n");
    put("huge.csv", "x,f\n0,1e308\n1,-1e308\n");
    put("one.csv", "x,f\n0,0\n");
    put("unsorted.csv", "x,f\n1,0\n0,1\n");
    put("nan.csv", "x,f\n0,nan\n1,1\n");
    put("text.csv", "x,f\n0,zero\n1,1\n");
    put("t.json", R"({"x": [0, 1], "f": [0, 1e999]})");
    put("bad.json", "{\"x\": [0, 1],");
    put("nullname.json", R"({"name": null, "states": []})");
    put("empty.json", "");
    put("loop-array.json", "[1, 2, 3]");
    put("notlog.lcmlog", "this is not an LCM log");
    put("empty.lcmlog", "");
    const std::string loop =
        R"({"states": [{"name": "x", "initial": 1}, {"name": "v"}], "A": [[0, 1], [0, -1]],
      "input": {"v": 1}, "channels": [{"name": "x", "state": "x"}], "functions": [{"dac": {"v": -1}, "table": ")";
    put("loop.json", loop + "t.csv\"}]}");
    put("sub/two.json", loop + "../t.csv\"}]}");
    ::mkdir((d + "/pdir.csv.partial").c_str(), 0755);
    ::mkfifo((d + "/fifo").c_str(), 0600);
    return d;
  }();
  return dir;
}

std::string expand(std::string s) {
  for (std::size_t p; (p = s.find("DIR/")) != std::string::npos;) s.replace(p, 4, scratch() + "/");
  return s;
}

std::vector<BadInputCase> cases() {
  std::vector<BadInputCase> c;
  const std::string run = "run --clock virtual --no-lcm -q --duration 0.1s ";
  // Numbers that are not numbers, or out of their range, on every numeric flag of run.
  for (const char* flag : {"--zeta", "--x0", "--xdot0", "--amplitude", "--adc-range", "--dac-range",
                           "--noise", "--rtol", "--atol", "--aT"})
    for (const char* v : {"abc", "1e999", "nan"}) c.push_back({run + flag + " " + v, flag});
  for (const char* flag : {"--frame", "--duration", "--dac-delay", "--conversion-time"})
    for (const char* v : {"abc", "1parsec", "-1ms", "nan", "1e308s"})
      c.push_back({run + flag + " " + v, flag});
  for (const char* flag : {"--freq", "--a", "--input-freq"})
    for (const char* v : {"abc", "1e308Hz", "-1Hz", "nan"})
      c.push_back(
          {run + (flag == std::string("--input-freq") ? "--input sine " : "") + flag + " " + v, flag});
  for (const char* flag : {"--adc-bits", "--dac-bits", "--seed"})
    for (const char* v : {"-1", "abc", "1e3"}) c.push_back({run + flag + " " + v, flag});
  c.push_back({run + "--zeta 1e308", "--zeta"});
  c.push_back({run + "--zeta -1e308", "--zeta"});
  c.push_back({"run --clock virtual --no-lcm -q --frame 1e-300s", "--duration"});
  c.push_back({"run --clock virtual --no-lcm -q --duration 1e300s", "--duration"});
  // theory runs nothing, so no frame count bounds it; the aT bound does (below 1e-7 a 1e-15
  // frame gave a split pair with zeta_hat 1.49).
  c.push_back({"theory --frame 1e-300s", "--frame"});
  c.push_back({"theory --aT 5e-8", "--frame"});
  c.push_back({"run --clock virtual --no-lcm -q --frame 1e-8s --duration 1ms", "--frame"});
  c.push_back({"sweep --aT 1e-8,0.1", "--aT"});
  // A loop file has no single a: bounded by its dominant ideal root (6.28 rad/s here).
  const std::string paper_loop = std::string(HYBRIDSIM_TEST_DATA) + "/../../docs/examples/paper-loop.json";
  c.push_back({"theory --loop " + paper_loop + " --frame 1e-9s", "--frame"});
  c.push_back({"run --clock virtual --no-lcm -q --loop " + paper_loop + " --frame 1e-9s --duration 1e-5s",
               "--frame"});
  // Past aT 1e4 the frame map loses its precision (aT 1e50 used to print "stable").
  c.push_back({"theory --aT 1e50", "--frame"});
  c.push_back({"theory --aT 2e4 --update", "--frame"});
  c.push_back({"sweep --aT 0.1,1e5", "--aT"});
  // Saturated to 2^64 - 1 by the parser before.
  c.push_back({run + "--seed 99999999999999999999", "--seed"});
  // Real-time flags.
  const std::string rt = "run --no-lcm -q --duration 0.05s ";
  c.push_back({rt + "--frame 100ns", "--frame"});
  c.push_back({rt + "--frame 5us", "--frame"});
  c.push_back({rt + "--compute-load 1e10s", "--compute-load"});
  c.push_back({rt + "--compute-load 11s", "--compute-load"});
  c.push_back({rt + "--compute-load -1ms", "--compute-load"});
  c.push_back({rt + "--compute-load abc", "--compute-load"});
  c.push_back({rt + "--rt-priority 100", "--rt-priority"});
  c.push_back({rt + "--rt-priority -1", "--rt-priority"});
  c.push_back({rt + "--cpu -2", "--cpu"});
  c.push_back({rt + "--startup-grace -1", "--startup-grace"});
  // Clamped silently to 2^63 - 1 by the parser before.
  c.push_back({rt + "--startup-grace 99999999999999999999", "--startup-grace"});
  c.push_back({rt + "--sample-at later", "--sample-at"});
  c.push_back({rt + "--overrun retry", "--overrun"});
  c.push_back({"run --clock virtual --no-lcm -q --duration inf", "--duration"});
  c.push_back({"run --clock virtual --no-lcm -q --compute-load 1ms", "--clock"});
  c.push_back({"run --clock sundial --no-lcm -q", "--clock"});
  // Choices and combinations.
  c.push_back({run + "--input ramp", "--input"});
  c.push_back({run + "--integrator rk4", "--integrator"});
  c.push_back({run + "--solver euler", "--solver"});
  c.push_back({run + "--derivative analog", "--derivative"});
  c.push_back({run + "--measure-channel nosuch", "--measure-channel"});
  c.push_back({run + "--measure-channel 7", "--measure-channel"});
  c.push_back({run + "--mode 9", "--mode"});
  c.push_back({run + "--mode all", "--mode"});
  c.push_back({run + "--frame 1ms --aT 0.1", "--frame"});
  c.push_back({run + "--no-such-flag", "--no-such-flag"});
  // LCM flags.
  const std::string lcm = "run --clock virtual -q --duration 0.1s ";
  c.push_back({lcm + "--lcm-url nosuch://x", "--lcm-url"});
  c.push_back({lcm + "--lcm-url udpm://1.2.3", "--lcm-url"});
  c.push_back({lcm + "--lcm-url file://DIR/r.lcmlog?mode=r", "--lcm-url"});
  c.push_back({lcm + "--lcm-url file://DIR/sub", "--lcm-url"});
  c.push_back({lcm + "--publish-every 0", "--publish-every"});
  c.push_back({lcm + "--lcm-batch -1", "--lcm-batch"});
  c.push_back({lcm + "--lcm-queue 1", "--lcm-queue"});
  c.push_back({lcm + "--lcm-url memq:// --lcm-channel ''", "--lcm-channel"});
  // Issue 26, item 2: bounded before the publisher allocates (100000000 took 12.6 GB; 2147483647
  // threw from std::vector); past a long long CLI11 said "Could not convert".
  for (const char* v : {"10001", "100000000", "2147483647", "99999999999999999999", "1.5", "1e3"})
    c.push_back({lcm + "--lcm-batch " + v, "--lcm-batch: must be a whole number from 0 to 10000"});
  // Issue 26, item 12: values that failed deep inside (a table breakpoint, CVODE, the
  // eigen-solver) without naming the flag, or answered null.
  c.push_back({run + "--x0 1e308", "--x0: 1e308 is too large (at most 1e150"});
  c.push_back({run + "--xdot0 -1e200", "--xdot0: -1e200 is too large"});
  c.push_back({run + "--noise 1e308", "--noise: 1e308 is too large"});
  c.push_back({run + "--input step --amplitude 1e308", "--amplitude: 1e308 is too large"});
  c.push_back({run + "--adc-range 1e308", "--adc-range: 1e308 is too large"});
  c.push_back(
      {run + "--adc-range 1e-320 --adc-bits 12", "--adc-range: 1e-320 is too small (at least 1e-150)"});
  c.push_back({run + "--dac-range 1e-200", "--dac-range: 1e-200 is too small"});
  c.push_back({run + "--update --horizon 1e308s", "--horizon: 1e308s is too large"});
  c.push_back({run + "--freq 1e-320Hz", "--freq: too small (a^2 underflows to 0)"});
  c.push_back({"require --max-error 1% --freq 1e-320Hz", "--freq: too small"});
  c.push_back({"sweep --zeta 1e308 --aT 0.1 --no-measure", "--zeta: too large (2 zeta a overflows)"});
  for (const char* flag : {"--adc-bits", "--dac-bits"})
    c.push_back(
        {run + flag + " 99999999999999999999", std::string(flag) + ": must be a whole number from 0 to 32"});
  // Issue 26, item 12: CLI11's "Value 0 not in range 0.000000 to 1797693..." (309 digits).
  for (const char* v : {"0", "-1", "99999999999999999999", "x"})
    c.push_back({lcm + "--publish-every " + v, "--publish-every: must be a whole number from 1 to"});
  // Outputs: unwritable, a directory, the same as an input or another output.
  c.push_back({run + "--json /nonexistent/dir/f.json", "--json"});
  c.push_back({run + "--csv /nonexistent/dir/f.csv", "--csv"});
  c.push_back({run + "--csv DIR/sub", "--csv"});
  c.push_back({run + "--json DIR/sub", "--json"});
  c.push_back({run + "--csv DIR/o.csv --json DIR/o.csv", "--json"});
  c.push_back({run + "--csv - --json -", "--csv"});
  c.push_back({run + "--table DIR/t.csv --csv DIR/t.csv", "--csv"});
  c.push_back({run + "--table DIR/t.csv --json DIR/./t.csv", "--json"});
  c.push_back(
      {"run --clock virtual -q --duration 0.1s --csv DIR/l.log --lcm-url file://DIR/l.log", "--lcm-url"});
  // The tables a loop file names are inputs too (loop.json names t.csv, sub/two.json ../t.csv).
  c.push_back(
      {run + "--loop DIR/loop.json --csv DIR/t.csv", "--csv: " + scratch() + "/t.csv is also the input"});
  c.push_back({run + "--loop DIR/loop.json --json DIR/sub/../t.csv", "--loop's table"});
  c.push_back({"run --clock virtual -q --duration 0.1s --loop DIR/sub/two.json --lcm-url file://DIR/t.csv",
               "--lcm-url"});
  c.push_back({"theory --loop DIR/loop.json --json DIR/t.csv", "--json"});
  c.push_back({"require --max-error 1% --loop DIR/loop.json --json DIR/t.csv", "--json"});
  c.push_back({"require --max-error 1% --loop DIR/loop.json --json DIR/loop.json", "--json"});
  c.push_back({"sweep --loop DIR/sub/two.json --frame 1ms:4ms:x2 --csv DIR/t.csv", "--csv"});
  // A .partial name that cannot be replaced (a directory).
  c.push_back({run + "--csv DIR/pdir.csv", "pdir.csv.partial is a directory"});
  c.push_back({"theory --json /nonexistent/dir/t.json", "--json"});
  c.push_back({"require --max-error 1% --json /nonexistent/dir/r.json", "--json"});
  // Input files: missing, a directory, a FIFO, a device, damaged.
  for (const char* flag : {"--table", "--loop"})
    for (const char* f : {"DIR/missing.csv", "DIR/sub", "DIR/fifo", "/dev/zero", "/dev/null"})
      c.push_back({run + flag + " " + f, f[0] == '/' ? std::string(f) : expand(f)});
  c.push_back({run + "--table DIR/big.csv", "big.csv"});
  c.push_back({run + "--table DIR/huge.csv", "huge.csv", 1});  // a run failure: the eigen-solver gives up
  c.push_back({run + "--table DIR/one.csv", "one.csv"});
  c.push_back({run + "--table DIR/unsorted.csv", "unsorted.csv"});
  c.push_back({run + "--table DIR/nan.csv", "nan.csv"});
  c.push_back({run + "--table DIR/text.csv", "text.csv"});
  c.push_back({run + "--table DIR/t.json", "t.json"});
  c.push_back({run + "--table DIR/bad.json", "bad.json"});
  c.push_back({run + "--loop DIR/nullname.json", "nullname.json"});
  c.push_back({run + "--loop DIR/empty.json", "empty.json"});
  c.push_back({run + "--loop DIR/loop-array.json", "loop-array.json"});
  c.push_back({run + "--loop DIR/bad.json", "bad.json"});
  // analyze: not a log, a directory, a FIFO, a device, outputs over the recording.
  c.push_back({"analyze DIR/notlog.lcmlog", "notlog.lcmlog"});
  c.push_back({"analyze DIR/empty.lcmlog", "empty.lcmlog"});
  c.push_back({"analyze DIR/missing.lcmlog", "missing.lcmlog"});
  c.push_back({"analyze DIR/sub", "sub"});
  c.push_back({"analyze DIR/fifo", "fifo"});
  c.push_back({"analyze /dev/zero", "/dev/zero"});
  c.push_back({"analyze DIR/notlog.lcmlog --csv DIR/notlog.lcmlog", "--csv"});
  c.push_back({"analyze DIR/notlog.lcmlog --json DIR/notlog.lcmlog", "--json"});
  c.push_back({"analyze DIR/notlog.lcmlog --json /nonexistent/dir/a.json", "--json"});
  // Other subcommands.
  c.push_back({"require --max-error abc", "--max-error"});
  c.push_back({"require --max-error -1%", "--max-error"});
  c.push_back({"require --max-error 1% --mechanisms none,warp", "--mechanisms"});
  c.push_back({"sweep --zeta 0.1:0.9:0 --aT 0.1", "--zeta"});
  c.push_back({"sweep --zeta 0.2 --aT abc", "--aT"});
  c.push_back({"theory --zeta abc", "--zeta"});
  c.push_back({"theory --table DIR/fifo", expand("DIR/fifo")});
  c.push_back({"nosuchcommand", "nosuchcommand"});
  return c;
}

TEST(BadInputMatrix, EveryCaseExitsNonZeroWithOneLineNamingTheFlagOrFile) {
  const auto all = cases();
  ASSERT_GE(all.size(), 100u);
  const char* raw[] = {"std::",        "vector::",     "stoi",      "stod",          "basic_string",
                       "what()",       "terminate",    "Traceback", "_M_",           "bad_alloc",
                       "length_error", "out_of_range", "nlohmann",  "json.exception"};
  int failures = 0;
  for (const BadInputCase& k : all) {
    const std::string args = expand(k.args);
    const CliResult r = run_cli(args + " </dev/null");
    std::vector<std::string> errors;
    for (const auto& l : lines_of(r.err))
      if (l.find("error") != std::string::npos) errors.push_back(l);
    bool ok = r.code == k.code && errors.size() == 1 && errors[0].find(expand(k.names)) != std::string::npos;
    for (const char* w : raw)
      ok = ok && r.err.find(w) == std::string::npos && r.out.find(w) == std::string::npos;
    if (!ok) ++failures;
    EXPECT_TRUE(ok) << "hybridsim " << args << "\n  exit " << r.code << " (want " << k.code
                    << "), want one error line naming '" << expand(k.names) << "'; stderr:\n"
                    << r.err;
  }
  std::printf("  %zu bad invocations, %d not as required\n", all.size(), failures);
}

}  // namespace
