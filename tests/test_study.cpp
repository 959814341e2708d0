// The library's one pipeline (study/): a loop file's settings applied by the library itself,
// overridden through the same type, and prepare -> run -> judge as a C++ program calls it.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/linearise.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/spec/loop_settings.hpp"
#include "hybridsim/study/loop_run.hpp"
#include "hybridsim/study/prepared_loop.hpp"
#include "loop_files.hpp"

namespace {

using namespace hybridsim;

std::string write_file(const std::string& name, const nlohmann::json& j) {
  const auto dir = std::filesystem::temp_directory_path() / "hybridsim-study-test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / name).string();
  std::ofstream(path) << j.dump(1);
  return path;
}

nlohmann::json paper_loop_with(const nlohmann::json& sections) {
  nlohmann::json j = test_loops::paper_loop(2 * M_PI, 0.2);
  for (auto it = sections.begin(); it != sections.end(); ++it) j[it.key()] = it.value();
  return j;
}

TEST(LoopSettings, AProgramThatLoadsAFileRunsAtTheFilesFrame) {
  const std::string path = write_file(
      "frame40.json", paper_loop_with({{"timing", {{"frame", "40ms"}, {"duration", "2s"}}},
                                       {"update", {{"enabled", true}, {"derivative", "digital"}}}}));
  const LoopSpec spec = read_loop_file(path);
  EXPECT_DOUBLE_EQ(spec.frame(), 0.04);
  EXPECT_TRUE(spec.update.enabled);
  EXPECT_EQ(spec.update.derivative, Derivative::Digital);
  Emulator em(spec);
  const RunStats r = em.run(nullptr);
  EXPECT_TRUE(r.completed);
  EXPECT_EQ(r.frames, 50);  // 2 s of 40 ms frames
}

TEST(LoopSettings, AnotherSettingOverridesTheFilesThroughTheSameType) {
  const std::string path =
      write_file("frame40b.json", paper_loop_with({{"timing", {{"frame", "40ms"}, {"dac_delay", "10ms"}}}}));
  LoopSettings file;
  LoopSpec spec = read_loop_file(path, &file);
  ASSERT_TRUE(file.frame_s);
  EXPECT_EQ(file.frame_s.origin, path + ": timing.frame");
  LoopSettings mine;
  mine.frame_s.set(0.02, "frame");
  apply_settings(spec, file.overridden_by(mine));
  EXPECT_DOUBLE_EQ(spec.frame(), 0.02);
  EXPECT_DOUBLE_EQ(spec.dac_delay(), 0.01);  // the file's, not overridden
  // aT replaces the frame as a whole (one natural frequency: the built-in loop).
  LoopSpec builtin = make_builtin_loop({});
  LoopSettings f40;
  f40.frame_s.set(0.04, "file");
  LoopSettings aT;
  aT.aT.set(0.1, "aT");
  apply_settings(builtin, f40.overridden_by(aT));
  EXPECT_DOUBLE_EQ(builtin.frame(), 0.1 / (2 * M_PI));
  EXPECT_TRUE(LoopSettings{}.empty());
  EXPECT_FALSE(aT.empty());
}

TEST(LoopSettings, UpdatingTurnedOffTakesTheFilesUpdatingDetailsWithIt) {
  const std::string path = write_file(
      "update-details.json",
      paper_loop_with({{"update", {{"enabled", true}, {"derivative", "filtered"}, {"tf", "1ms"}}}}));
  LoopSettings file;
  LoopSpec spec = read_loop_file(path, &file);
  ASSERT_TRUE(spec.update.enabled);
  LoopSettings off;
  off.update.set(false, "update");
  LoopSpec bare;
  std::vector<LoopFileSetting> none;
  load_loop_file(path, bare, &none);
  apply_settings(bare, file.overridden_by(off));
  EXPECT_FALSE(bare.update.enabled);
  // The flag alone (derivative given with updating off) is still refused.
  LoopSettings wrong = off;
  wrong.derivative.set(Derivative::Digital, "derivative");
  LoopSpec again;
  load_loop_file(path, again, &none);
  EXPECT_THROW(apply_settings(again, file.overridden_by(wrong)), InputError);
  // Also over a spec that already carries the file's settings (read_loop_file, then mine).
  LoopSpec applied = read_loop_file(path);
  EXPECT_THROW(apply_settings(applied, file.overridden_by(wrong)), InputError);
  LoopSpec applied_off = read_loop_file(path);
  apply_settings(applied_off, file.overridden_by(off));
  EXPECT_FALSE(applied_off.update.enabled);
}

TEST(LoopSettings, ABadValueNamesWhereItCameFrom) {
  const std::string path = write_file("tf-no-update.json", paper_loop_with({{"update", {{"tf", "1ms"}}}}));
  try {
    (void)read_loop_file(path);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": update.tf (--tf): needs rate updating on"),
              std::string::npos)
        << e.what();
  }
  // validate()'s own checks are renamed to the origin too.
  LoopSpec spec = make_builtin_loop({});
  LoopSettings s;
  s.dac_delay_s.set(1.0, "dac_delay");
  try {
    apply_settings(spec, s);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("dac_delay (--dac-delay): ", 0), 0u) << e.what();
  }
  LoopSpec file_loop = read_loop_file(write_file("plain.json", test_loops::paper_loop(1, 0.2)));
  LoopSettings at;
  at.aT.set(0.1, "aT");
  EXPECT_THROW(apply_settings(file_loop, at), InputError);  // a loop file has no single a
}

TEST(Study, PrepareStartsALoopWithEquationsAtItsTrimAndAnalysesItsLinearisation) {
  const LoopSpec spec =
      read_loop_file(std::string(HYBRIDSIM_TEST_DATA) + "/../../docs/examples/f16-pitch.json");
  const PreparedLoop p = prepare(spec);
  ASSERT_TRUE(p.op);
  const OperatingPoint op = default_operating_point(spec);
  ASSERT_EQ(p.op->x.size(), op.x.size());
  for (std::size_t i = 0; i < op.x.size(); ++i) EXPECT_EQ(p.op->x[i], op.x[i]);
  EXPECT_TRUE(p.run.patch.equations);
  EXPECT_FALSE(p.linear.patch.equations);
  // The trim plus the file's trim.perturb, as at_operating_point starts it.
  const LoopSpec started = at_operating_point(spec, op);
  for (std::size_t i = 0; i < op.x.size(); ++i) {
    EXPECT_EQ(p.run.patch.states[i].initial, started.patch.states[i].initial) << i;
    EXPECT_NEAR(p.run.patch.states[i].initial, op.x[i], 0.02) << i;
  }
  EXPECT_EQ(p.channel_offset, op.channels[0]);
  const TheoryResult t = analyze(linearise(spec, op));
  EXPECT_EQ(p.full_theory.max_abs_root, t.max_abs_root);
  EXPECT_GE(p.modes.size(), 2u);
  // A run of the prepared loop rests at the trim: the measured channel barely moves.
  PreparedLoop q = p;
  q.run.timing.duration_s = 1.0;
  LoopRun run(q);
  const RunStats r = run.run(nullptr);
  EXPECT_TRUE(r.completed);
  const RunVerdict v = run.judge(r);
  EXPECT_FALSE(v.failed);
}

TEST(Study, AJudgedRunOfTheBuiltInLoopMeetsItsTheory) {
  LoopSpec spec = make_builtin_loop({});
  LoopSettings s;
  s.frame_s.set(1.6e-3, "frame");
  s.update.set(true, "update");
  s.integrator.set(SolverSpec::Integrator::Exact, "integrator");
  apply_settings(spec, s);
  const PreparedLoop p = prepare(spec);
  LoopRun run(p);
  const RunVerdict v = run.judge(run.run(nullptr));
  ASSERT_TRUE(v.ok());
  ASSERT_TRUE(v.measured.ok);
  EXPECT_NEAR(v.measured.figures.freq_ratio, p.theory.figures.freq_ratio, 1e-9);
  EXPECT_NEAR(v.measured.figures.zeta_hat, p.theory.figures.zeta_hat, 1e-9);
}

TEST(Study, AJudgedRunPastTheStabilityLimitHasDiverged) {
  LoopSpec spec = make_builtin_loop({});
  LoopSettings s;
  s.aT.set(0.8, "aT");  // beyond the loop's limit without updating (aT ~ 0.4 at zeta 0.2)
  s.duration_s.set(60, "duration");
  apply_settings(spec, s);
  const PreparedLoop p = prepare(spec);
  ASSERT_GT(p.theory.max_abs_root, 1);
  LoopRun run(p);
  const RunVerdict v = run.judge(run.run(nullptr));
  EXPECT_FALSE(v.ok());
  EXPECT_FALSE(v.diverged.empty() && !v.failed);
}

TEST(Study, PrepareNamesABadModeOrChannel) {
  const LoopSpec spec = make_builtin_loop({});
  PrepareOptions o;
  o.channel = "nope";
  o.channel_origin = "channel";
  EXPECT_THROW(prepare(spec, o), InputError);
  o = {};
  o.mode = "7";
  try {
    prepare(spec, o);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--mode", 0), 0u) << e.what();
  }
}

}  // namespace
