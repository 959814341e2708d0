// An FMU as the analog plant (docs/fmi.md): the project's own test FMUs (tests/fmi, FMI 2.0
// and 3.0) run frame by frame as the same plant written as "A" or as equations, their
// theory is the same, and bad FMUs or names are one-line errors with exit 2.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/study/prepared_loop.hpp"

namespace {

using hybridsim::Derivative;
using hybridsim::Emulator;
using hybridsim::FrameRecord;
using hybridsim::FrameSink;
using hybridsim::InputSpec;
using hybridsim::LoopSpec;
using nlohmann::json;

const std::string kFmus = HYBRIDSIM_TEST_FMU_DIR;
const std::string kSrc = HYBRIDSIM_TEST_FMU_SRC;
const std::string kPaperA = std::string(HYBRIDSIM_TEST_DATA) + "/../../docs/examples/paper-loop.json";

json read_json(const std::string& path) {
  std::ifstream f(path);
  return json::parse(f);
}

// The paper loop with its plant the FMU `fmu` (FMI 2 names the states x, xdot; FMI 3 has
// them as the array x).
json paper_fmu_loop(const std::string& fmu, bool v3) {
  const json a = read_json(kPaperA);
  json j = {{"name", "paper-fmu"},
            {"fmu", {{"path", kFmus + "/" + fmu}}},
            {"channels",
             {{{"name", "x"}, {"variable", v3 ? "x[1]" : "x"}},
              {{"name", "xdot"}, {"variable", v3 ? "x[2]" : "xdot"}}}},
            {"functions", {{{"input", "u"}, {"table", a["functions"][0]["table"]}}}},
            {"input", "f"}};
  return j;
}

json duffing_fmu_loop(const std::string& fmu, double c) {
  const json e = read_json(kSrc + "/duffing-equations.json");
  return {{"name", "duffing-fmu"},
          {"fmu", {{"path", kFmus + "/" + fmu}, {"parameters", {{"c", c}}}}},
          {"channels", {{{"name", "x"}, {"variable", "x"}}, {{"name", "v"}, {"variable", "v"}}}},
          {"functions", {{{"name", "F"}, {"input", "u"}, {"table", e["functions"][0]["table"]}}}},
          {"input", "f"}};
}

LoopSpec from_json(const json& j, const LoopSpec& base = LoopSpec{}) {
  LoopSpec s = base;
  hybridsim::loop_from_json(j, "loop.json", ".", s);
  return s;
}

struct States final : FrameSink {
  std::vector<double> x;
  std::size_t n = 0;
  void on_frame(const FrameRecord& r) override { x.insert(x.end(), r.state, r.state + n); }
};

void settings(LoopSpec& s, double frame, bool update, Derivative d) {
  s.timing.frame_s = frame;
  s.timing.duration_s = 1000 * frame;
  s.update.enabled = update;
  s.update.derivative = d;
  if (d == Derivative::Filtered) s.update.tf_s = frame / 4;
  s.input.kind = InputSpec::Kind::Step;
  s.input.amplitude = 0.3;
}

// Largest difference of the augmented states over every frame.
double worst_difference(const LoopSpec& a, const LoopSpec& b) {
  States sa, sb;
  sa.n = Emulator(a).spec().patch.n();
  Emulator ea(a), eb(b);
  sa.n = hybridsim::AnalogModel(a).states();
  sb.n = hybridsim::AnalogModel(b).states();
  EXPECT_EQ(sa.n, sb.n);
  EXPECT_TRUE(ea.run(&sa).completed);
  EXPECT_TRUE(eb.run(&sb).completed);
  EXPECT_EQ(sa.x.size(), sb.x.size());
  EXPECT_EQ(sa.x.size(), 1000 * sa.n);
  double worst = 0;
  for (std::size_t i = 0; i < std::min(sa.x.size(), sb.x.size()); ++i)
    worst = std::max(worst, std::abs(sa.x[i] - sb.x[i]));
  return worst;
}

void expect_same_theory(const hybridsim::TheoryResult& a, const hybridsim::TheoryResult& b) {
  ASSERT_EQ(a.roots.size(), b.roots.size());
  for (std::size_t i = 0; i < a.roots.size(); ++i)
    EXPECT_LE(std::abs(a.roots[i].z - b.roots[i].z), 1e-10) << i;
  EXPECT_NEAR(a.max_abs_root, b.max_abs_root, 1e-10);
  EXPECT_EQ(a.stable, b.stable);
}

}  // namespace

TEST(FmuLoop, ThePaperPlantAsAnFmuRunsAsTheLinearPatchFrameByFrame) {
  LoopSpec lin;
  hybridsim::load_loop_file(kPaperA, lin);
  for (const bool v3 : {false, true}) {
    const LoopSpec fmu = from_json(paper_fmu_loop(v3 ? "paper3.fmu" : "paper2.fmu", v3));
    ASSERT_EQ(fmu.patch.n(), 2u);
    EXPECT_EQ(fmu.patch.states[0].initial, 1.0);  // the FMU's own start value
    for (const bool update : {false, true})
      for (const Derivative d : {Derivative::Analog, Derivative::Filtered, Derivative::Digital}) {
        if (!update && d != Derivative::Analog) continue;
        LoopSpec a = lin, b = fmu;
        settings(a, 0.01 / (2 * M_PI), update, d);
        settings(b, 0.01 / (2 * M_PI), update, d);
        EXPECT_LE(worst_difference(a, b), 1e-9)
            << "FMI " << (v3 ? 3 : 2) << " update " << update << " " << hybridsim::to_string(d);
      }
  }
}

TEST(FmuLoop, TheDuffingFmuRunsAsItsEquationsAndHasTheirTheory) {
  for (const bool v3 : {false, true})
    for (const double c : {0.5, 1.5}) {
      LoopSpec eq;
      json e = read_json(kSrc + "/duffing-equations.json");
      e["parameters"]["c"] = c;
      hybridsim::loop_from_json(e, "duffing-equations.json", kSrc, eq);
      const LoopSpec fmu = from_json(duffing_fmu_loop(v3 ? "duffing3.fmu" : "duffing2.fmu", c));
      for (const bool update : {false, true}) {
        LoopSpec a = eq, b = fmu;
        settings(a, 0.02, update, Derivative::Analog);
        settings(b, 0.02, update, Derivative::Analog);
        EXPECT_LE(worst_difference(a, b), 1e-9)
            << "FMI " << (v3 ? 3 : 2) << " c " << c << " update " << update;
        // Trim (x' = 0 at the origin, from x = 1), linearisation and theory alike.
        const hybridsim::PreparedLoop pa = hybridsim::prepare(a), pb = hybridsim::prepare(b);
        ASSERT_TRUE(pa.op && pb.op);
        for (std::size_t i = 0; i < 2; ++i) EXPECT_NEAR(pa.op->x[i], pb.op->x[i], 1e-12);
        EXPECT_LE((pa.linear.patch.A - pb.linear.patch.A).cwiseAbs().maxCoeff(), 1e-10);
        EXPECT_LE((pa.linear.patch.B - pb.linear.patch.B).cwiseAbs().maxCoeff(), 1e-10);
        EXPECT_LE((pa.linear.patch.E - pb.linear.patch.E).cwiseAbs().maxCoeff(), 1e-10);
        expect_same_theory(pa.full_theory, pb.full_theory);
      }
    }
}

TEST(FmuLoop, ThePaperFmuHasTheLinearPatchsTheory) {
  LoopSpec lin;
  hybridsim::load_loop_file(kPaperA, lin);
  for (const bool v3 : {false, true}) {
    LoopSpec a = lin, b = from_json(paper_fmu_loop(v3 ? "paper3.fmu" : "paper2.fmu", v3));
    settings(a, 0.1 / (2 * M_PI), true, Derivative::Analog);
    settings(b, 0.1 / (2 * M_PI), true, Derivative::Analog);
    const hybridsim::PreparedLoop pa = hybridsim::prepare(a), pb = hybridsim::prepare(b);
    // The FMU's linearisation at its trim (the origin) is the file's A, B, E.
    EXPECT_LE((pb.linear.patch.A - a.patch.A).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_LE((pb.linear.patch.B - a.patch.B).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_LE((pb.linear.patch.E - a.patch.E).cwiseAbs().maxCoeff(), 1e-10);
    expect_same_theory(pa.full_theory, pb.full_theory);
  }
}

TEST(FmuLoop, ParametersAndInitialStatesReachTheFmu) {
  // k = 2 doubles the DAC's gain: the same loop as the linear patch with B = -2.
  json j = paper_fmu_loop("paper3.fmu", true);
  j["fmu"]["parameters"] = {{"k", 2.0}, {"w", {0.5, 0.25}}};
  j["fmu"]["initial_states"] = {{"x[1]", 0.5}, {"x[2]", -1.0}};
  const LoopSpec b = from_json(j);
  EXPECT_EQ(b.patch.states[0].initial, 0.5);
  EXPECT_EQ(b.patch.states[1].initial, -1.0);
  LoopSpec a;
  hybridsim::load_loop_file(kPaperA, a);
  a.patch.B *= 2.0;
  a.patch.states[0].initial = 0.5;
  a.patch.states[1].initial = -1.0;
  LoopSpec sa = a, sb = b;
  settings(sa, 0.005, false, Derivative::Analog);
  settings(sb, 0.005, false, Derivative::Analog);
  EXPECT_LE(worst_difference(sa, sb), 1e-9);
}

namespace {

// A scratch directory with a loop file `j` in it.
struct Scratch {
  std::filesystem::path dir;
  Scratch() {
    char t[] = "/tmp/hybridsim-fmu-test-XXXXXX";
    dir = mkdtemp(t);
  }
  ~Scratch() { std::filesystem::remove_all(dir); }
  std::string write(const std::string& name, const json& j) const {
    std::ofstream(dir / name) << j.dump(2);
    return (dir / name).string();
  }
};

// `hybridsim run --loop FILE`: exit 2 with one line holding every `needles`.
void expect_one_line_error(const std::string& loop, const std::vector<std::string>& needles,
                           const std::string& extra = "") {
  const auto r = run_cli("run --loop " + loop + " --clock virtual --no-lcm --duration 1s -q " + extra);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(lines_of(r.err).size(), 1u) << r.err;
  for (const auto& n : needles)
    EXPECT_NE(r.err.find(n), std::string::npos) << "'" << n << "' not in: " << r.err;
}

}  // namespace

TEST(FmuLoop, BadFmusAndNamesAreOneLineErrors) {
  Scratch s;
  auto with = [&](const std::string& fmu) {
    json j = paper_fmu_loop(fmu, false);
    return j;
  };
  // The archive and its description.
  expect_one_line_error(s.write("nobin.json", with("nobinary2.fmu")),
                        {"nobin.json: fmu.path", "nobinary2.fmu", "no binary for this platform",
                         "binaries/linux64/HsPaper2.so"});
  expect_one_line_error(s.write("badxml.json", with("badxml2.fmu")),
                        {"badxml.json: fmu.path", "badxml2.fmu", "modelDescription.xml: malformed XML"});
  expect_one_line_error(s.write("events.json", with("events2.fmu")), {"events2.fmu", "1 event indicators"});
  {
    json j = paper_fmu_loop("cosim3.fmu", true);
    expect_one_line_error(s.write("cosim.json", j), {"cosim3.fmu", "no Model Exchange interface"});
  }
  {
    // Truncated archives: every cut of the good one is refused (the central directory is
    // at the end, so any cut loses it).
    const std::string good = slurp(kFmus + "/paper2.fmu");
    for (const double part : {0.1, 0.5, 0.9, 0.999}) {
      const auto cut = static_cast<std::size_t>(part * static_cast<double>(good.size()));
      std::ofstream(s.dir / "cut.fmu", std::ios::binary)
          .write(good.data(), static_cast<std::streamsize>(cut));
      json j = paper_fmu_loop("paper2.fmu", false);
      j["fmu"]["path"] = (s.dir / "cut.fmu").string();
      expect_one_line_error(s.write("cut.json", j),
                            {"cut.json: fmu.path", "cut.fmu", "not a readable FMU archive"});
    }
    std::ofstream(s.dir / "notzip.fmu") << "not a zip";
    json j = paper_fmu_loop("paper2.fmu", false);
    j["fmu"]["path"] = "notzip.fmu";  // relative to the loop file
    expect_one_line_error(s.write("notzip.json", j),
                          {"notzip.json: fmu.path", "notzip.fmu", "not a readable FMU archive"});
    j["fmu"]["path"] = "missing.fmu";
    expect_one_line_error(s.write("missing.json", j),
                          {"missing.json: fmu.path", "missing.fmu", "no such FMU file"});
  }
  // Names.
  json j = paper_fmu_loop("paper2.fmu", false);
  j["channels"][1]["variable"] = "xdott";
  expect_one_line_error(s.write("typo.json", j),
                        {"typo.json: channels[1].variable", "no variable 'xdott'", "did you mean 'xdot'"});
  j = paper_fmu_loop("paper2.fmu", false);
  j["functions"][0]["input"] = "y";
  expect_one_line_error(s.write("notinput.json", j),
                        {"notinput.json: functions[0].input", "'y' is not an input", "causality is output"});
  j = paper_fmu_loop("paper2.fmu", false);
  j["input"] = "k";
  expect_one_line_error(s.write("forcing.json", j), {"forcing.json: input", "'k' is not an input"});
  j = paper_fmu_loop("paper3.fmu", true);
  j["fmu"]["parameters"] = {{"w", {1, 2, 3}}};
  expect_one_line_error(s.write("size.json", j), {"size.json: fmu.parameters.w", "expected 2 numbers"});
  j["fmu"]["parameters"] = {{"k", {1, 2}}};
  expect_one_line_error(s.write("scalar.json", j), {"scalar.json: fmu.parameters.k", "is a scalar"});
  j["fmu"]["parameters"] = {{"y", 1}};
  expect_one_line_error(s.write("notparam.json", j),
                        {"notparam.json: fmu.parameters.y", "'y' is not a parameter"});
  j = paper_fmu_loop("paper3.fmu", true);
  j["channels"][0]["variable"] = "x[3]";
  expect_one_line_error(s.write("range.json", j),
                        {"range.json: channels[0].variable", "x[3]", "out of range 1..2"});
  j = paper_fmu_loop("paper3.fmu", true);
  j["fmu"]["initial_states"] = {{"x", 1}};
  expect_one_line_error(s.write("state.json", j),
                        {"state.json: fmu.initial_states.x", "not a continuous state", "x[1], x[2]"});
  j = paper_fmu_loop("paper2.fmu", false);
  j["channels"][0]["variable"] = "yf";
  expect_one_line_error(s.write("feedthrough.json", j), {"feedthrough.json: channels[0].variable",
                                                         "'yf' depends directly on the FMU input 'u'"});
  j = paper_fmu_loop("paper2.fmu", false);
  j["states"] = json::array();
  expect_one_line_error(s.write("both.json", j), {"both.json: states", "give \"fmu\" or \"states\""});
  j = paper_fmu_loop("paper2.fmu", false);
  expect_one_line_error(s.write("exact.json", j), {"--integrator: exact", "an FMU"}, "--integrator exact");
}

TEST(FmuLoop, TheCliRunsTheoryAndRequireOnAnFmuLoop) {
  Scratch s, tmp;
  // The FMU's unpack directories go under TMPDIR and are gone when each command ends.
  setenv("TMPDIR", tmp.dir.c_str(), 1);
  const std::string loop = s.write("duffing.json", duffing_fmu_loop("duffing3.fmu", 0.5));
  const std::string eq = kSrc + "/duffing-equations.json";
  const auto run_fmu =
      run_cli("run --loop " + loop + " --frame 20ms --duration 10s --clock virtual --no-lcm --json - -q");
  const auto run_eq =
      run_cli("run --loop " + eq + " --frame 20ms --duration 10s --clock virtual --no-lcm --json - -q");
  ASSERT_EQ(run_fmu.code, 0) << run_fmu.err;
  ASSERT_EQ(run_eq.code, 0) << run_eq.err;
  const json a = json::parse(run_fmu.out), b = json::parse(run_eq.out);
  EXPECT_NEAR(a["theory"]["exact"]["max_abs_root"].get<double>(),
              b["theory"]["exact"]["max_abs_root"].get<double>(), 1e-10);
  const auto req_fmu = run_cli("require --loop " + loop + " --mechanisms none --json - -q");
  const auto req_eq = run_cli("require --loop " + eq + " --mechanisms none --json - -q");
  ASSERT_EQ(req_fmu.code, 0) << req_fmu.err;
  ASSERT_EQ(req_eq.code, 0) << req_eq.err;
  const json ra = json::parse(req_fmu.out), rb = json::parse(req_eq.out);
  const double ta = ra["modes"].at(0)["mechanisms"].at(0)["max_frame_s"].get<double>();
  const double tb = rb["modes"].at(0)["mechanisms"].at(0)["max_frame_s"].get<double>();
  EXPECT_NEAR(ta / tb, 1.0, 1e-9);
  const auto sw = run_cli("sweep --loop " + loop + " --frame 10ms,20ms --json - -q");
  EXPECT_EQ(sw.code, 0) << sw.err;
  const auto bad = run_cli("run --loop " + loop + " --integrator exact --clock virtual --no-lcm -q");
  EXPECT_EQ(bad.code, 2);
  unsetenv("TMPDIR");
  EXPECT_TRUE(std::filesystem::is_empty(tmp.dir)) << "an unpack directory was left in " << tmp.dir;
}

TEST(FmuLoop, TheFmuCommandShowsTheDescription) {
  const auto r = run_cli("fmu " + kFmus + "/paper3.fmu --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["fmi_version"], "3.0");
  EXPECT_EQ(j["model_name"], "PaperPlant");
  EXPECT_EQ(j["states"], json({"x[1]", "x[2]"}));
  EXPECT_EQ(j["event_indicators"], 0);
  bool saw_w = false;
  for (const auto& v : j["variables"])
    if (v["name"] == "w") {
      saw_w = true;
      EXPECT_EQ(v["causality"], "parameter");
      EXPECT_EQ(v["dims"], json({2}));
      EXPECT_EQ(v["start"], json({"0", "0"}));
    }
  EXPECT_TRUE(saw_w);
  const auto t = run_cli("fmu " + kFmus + "/paper2.fmu");
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("FMI 2.0, model PaperPlant"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("xdot"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("m/s"), std::string::npos) << t.out;
  const auto e = run_cli("fmu " + kFmus + "/events2.fmu");
  EXPECT_NE(e.out.find("event indicators: 1"), std::string::npos) << e.out;
  const auto bad = run_cli("fmu " + kFmus + "/badxml2.fmu");
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(lines_of(bad.err).size(), 1u) << bad.err;
}

namespace {

// docs/fmi.md's blocks marked `<!-- fmi-example: NAME -->`: each `$ ` line runs with sh in
// one scratch directory (docs/ and tests/ linked from the repository, hybridsim first in
// PATH), its output compared line for line with the lines the document shows after it.
struct DocCommand {
  std::string text;
  std::vector<std::string> expected;
};

std::vector<std::pair<std::string, std::vector<DocCommand>>> fmi_doc_examples() {
  const std::string root = std::string(HYBRIDSIM_TEST_DATA) + "/../..";
  const auto lines = lines_of(slurp(root + "/docs/fmi.md"));
  std::vector<std::pair<std::string, std::vector<DocCommand>>> out;
  for (std::size_t i = 0; i + 1 < lines.size(); ++i) {
    if (lines[i].rfind("<!-- fmi-example: ", 0) != 0) continue;
    std::vector<DocCommand> cmds;
    for (std::size_t k = i + 2; k < lines.size() && lines[k] != "```"; ++k) {
      if (lines[k].rfind("$ ", 0) == 0)
        cmds.push_back({lines[k].substr(2), {}});
      else if (!cmds.empty())
        cmds.back().expected.push_back(lines[k]);
    }
    out.emplace_back(lines[i], std::move(cmds));
  }
  return out;
}

}  // namespace

TEST(FmuLoop, TheFmiDocExamplesRunAsWritten) {
  const auto examples = fmi_doc_examples();
  ASSERT_GE(examples.size(), 2u);
  Scratch s;
  const std::string root = std::filesystem::canonical(std::string(HYBRIDSIM_TEST_DATA) + "/../..").string();
  for (const char* d : {"docs", "tests"})
    std::filesystem::create_directory_symlink(root + "/" + d, s.dir / d);
  const std::string cli = HYBRIDSIM_CLI;
  const std::string bin = cli.substr(0, cli.rfind('/'));
  for (const auto& [marker, cmds] : examples)
    for (const auto& c : cmds) {
      const std::string out = (s.dir / "out").string();
      std::ofstream(s.dir / "cmd.sh") << c.text << "\n";
      const std::string sh = "cd '" + s.dir.string() + "' && PATH='" + bin +
                             "':\"$PATH\" LCM_DEFAULT_URL=memq:// sh cmd.sh >'" + out + "' 2>&1";
      const int st = std::system(sh.c_str());
      EXPECT_EQ(st, 0) << marker << " " << c.text << "\n" << slurp(out);
      EXPECT_EQ(lines_of(slurp(out)), c.expected) << marker << " " << c.text;
    }
}
