// Frame-rate requirements for any loop (require --loop): the paper's loop as a loop file
// gives the built-in search's answers; a 4-state loop's two modes against a hybrid
// transition built here (Eigen's matrix exponential, not analyse()).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>

#include "cli_runner.hpp"
#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/analysis/loop_frame_rate.hpp"
#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "loop_files.hpp"

using namespace hybridsim;

namespace {

LoopSpec load(const nlohmann::json& j, const std::string& name) {
  LoopSpec s = make_builtin_loop({});
  load_loop_file(test_loops::write(j, name), s);
  return s;
}

const LoopModeAnswer& answer(const LoopFrameRate& r, int mode, Mechanism m) {
  for (const auto& a : r.answers)
    if (a.mode == mode && a.mechanism == m) return a;
  throw std::runtime_error("answer missing");
}

}  // namespace

// The generic path (continuous modes from an eigen solve, roots tracked by continuation,
// T in seconds) against the built-in one (a and zeta named, principal root nearest e^{sT},
// aT): the same first crossing, the same limiting error, the same stability limit.
TEST(LoopRequire, PaperLoopAsAFileGivesTheBuiltinAnswers) {
  const double a = 2 * M_PI;
  for (double zeta : {0.05, 0.2, 0.5, 0.8}) {
    for (auto kind : {DampingErrorKind::Relative, DampingErrorKind::Absolute}) {
      FrameRateQuery bq;
      bq.a = a;
      bq.zeta = zeta;
      bq.damping = kind;
      const auto builtin = required_frame_rate(bq);
      LoopFrameRateQuery lq;
      lq.damping = kind;
      const LoopFrameRate loop = required_frame_rate(load(test_loops::paper_loop(a, zeta), "paper.json"), lq);
      ASSERT_EQ(loop.modes.size(), 1u);
      EXPECT_EQ(loop.modes[0].kind, LoopMode::Kind::Pair);
      EXPECT_NEAR(loop.modes[0].a, a, 1e-12 * a);
      EXPECT_NEAR(loop.modes[0].zeta, zeta, 1e-12);
      for (const auto& b : builtin) {
        const auto& l = answer(loop, 1, b.mechanism);
        SCOPED_TRACE(std::string(to_string(b.mechanism)) + " zeta " + std::to_string(zeta) + " " +
                     to_string(kind));
        ASSERT_EQ(l.found, b.found);
        EXPECT_EQ(l.unbounded, b.unbounded);
        EXPECT_EQ(l.limited_by, b.limited_by);
        if (b.found) {
          EXPECT_NEAR(l.max_aT, b.max_aT, 1e-9 * b.max_aT);
          EXPECT_NEAR(l.max_frame_s, b.max_frame_s, 1e-9 * b.max_frame_s);
          EXPECT_NEAR(l.frames_per_radian, b.frames_per_radian, 1e-9 * b.frames_per_radian);
          EXPECT_NEAR(l.freq_error, b.freq_error, 1e-9);
          EXPECT_NEAR(l.damping_error, b.damping_error, 1e-9);
        }
        if (std::isfinite(b.stability_limit_aT))
          EXPECT_NEAR(l.stability_limit_frame_s, b.stability_limit_frame_s, 1e-9 * b.stability_limit_frame_s);
        else
          EXPECT_TRUE(std::isnan(l.stability_limit_frame_s));
      }
    }
  }
}
