// `hybridsim require`: the frame-rate search against the paper's headline, the bound and
// stability limit it reports, and the CLI.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/theory/theory.hpp"

using namespace hybridsim;

namespace {

const FrameRateAnswer& of(const std::vector<FrameRateAnswer>& v, Mechanism m) {
  for (const auto& a : v)
    if (a.mechanism == m) return a;
  throw std::runtime_error("mechanism missing");
}

FrameRateQuery paper_query(DampingErrorKind kind) {
  FrameRateQuery q;  // 1 Hz, zeta 0.2, 1 %
  q.damping = kind;
  return q;
}

}  // namespace

// The paper (section 5): "approximately 100 frames per radian ... to keep dynamic errors
// below one percent" without updating, "only 5 to 10 samples per radian" with updating
// (Fig. 4.2: the derivative available in analog form). Its errors are those of Figure
// 3.1: the % error of the damped frequency and the damping-ratio error zeta_hat - zeta,
// i.e. the absolute damping bound (at 100 frames per radian the text's own figure is a
// damping error of -0.0064, within 0.01). With it we get (exact theory, zeta = 0.2, 1 %):
//   none      64.2 frames per radian (aT = 0.01557, 404 per cycle, limited by damping)
//   analog     7.34 frames per radian (aT = 0.1363,  46 per cycle, limited by damping)
//   digital    8.81 frames per radian (aT = 0.1135, limited by frequency)
//   filtered  25.1 frames per radian (T_f = 0.5 T: the filter's lag costs a factor 3.4)
// The relative bound |zeta_hat - zeta| / zeta <= 1 % (the reading of the text's "-0.0064
// or 3.2 %") is five times stricter on the damping: none 316, analog 16.4, digital 18.1,
// filtered 110 frames per radian, all limited by damping.
TEST(RequireHeadline, PaperAbsoluteDampingBoundGivesAbout100And5To10FramesPerRadian) {
  const auto ans = required_frame_rate(paper_query(DampingErrorKind::Absolute));
  ASSERT_EQ(ans.size(), 4u);
  for (const auto& a : ans) ASSERT_TRUE(a.found) << to_string(a.mechanism);
  const auto& none = of(ans, Mechanism::None);
  EXPECT_GE(none.frames_per_radian, 50);  // "approximately 100"
  EXPECT_LE(none.frames_per_radian, 150);
  for (Mechanism m : {Mechanism::Analog, Mechanism::Digital}) {
    EXPECT_GE(of(ans, m).frames_per_radian, 5) << to_string(m);  // "5 to 10"
    EXPECT_LE(of(ans, m).frames_per_radian, 10) << to_string(m);
  }
  // The filtered differentiator needs more than the analog derivative, less than none.
  EXPECT_GT(of(ans, Mechanism::Filtered).frames_per_radian, of(ans, Mechanism::Analog).frames_per_radian);
  EXPECT_LT(of(ans, Mechanism::Filtered).frames_per_radian, none.frames_per_radian);
  EXPECT_NEAR(none.frames_per_cycle, 2 * M_PI * none.frames_per_radian, 1e-9 * none.frames_per_cycle);
  EXPECT_NEAR(none.max_frame_s, none.max_aT / (2 * M_PI), 1e-15);
}

TEST(RequireHeadline, RelativeDampingBoundIsStricter) {
  const auto rel = required_frame_rate(paper_query(DampingErrorKind::Relative));
  const auto abs = required_frame_rate(paper_query(DampingErrorKind::Absolute));
  // none: 3.15 aT / 0.2 <= 1 % by series 3.4: about 300 frames per radian.
  EXPECT_GE(of(rel, Mechanism::None).frames_per_radian, 250);
  EXPECT_LE(of(rel, Mechanism::None).frames_per_radian, 400);
  // analog: 2.69 (aT)^2 <= 1 % by series 4.2: about 16.
  EXPECT_GE(of(rel, Mechanism::Analog).frames_per_radian, 12);
  EXPECT_LE(of(rel, Mechanism::Analog).frames_per_radian, 20);
  for (std::size_t i = 0; i < rel.size(); ++i) {
    EXPECT_LT(rel[i].max_aT, abs[i].max_aT) << to_string(rel[i].mechanism);
    EXPECT_EQ(rel[i].limited_by, "damping") << to_string(rel[i].mechanism);
  }
}

TEST(RequireBound, StricterBoundGivesASmallerFrame) {
  auto q = paper_query(DampingErrorKind::Relative);
  const auto loose = required_frame_rate(q);
  q.max_error = 0.002;
  const auto strict = required_frame_rate(q);
  for (std::size_t i = 0; i < loose.size(); ++i) {
    EXPECT_LT(strict[i].max_frame_s, loose[i].max_frame_s) << to_string(loose[i].mechanism);
    EXPECT_GT(strict[i].frames_per_radian, loose[i].frames_per_radian);
  }
  // First order without updating: 5x stricter, about 5x the frame rate; second order
  // with analog updating: about sqrt(5).
  EXPECT_NEAR(strict[0].frames_per_radian / loose[0].frames_per_radian, 5, 0.5);
  EXPECT_NEAR(strict[1].frames_per_radian / loose[1].frames_per_radian, std::sqrt(5.0), 0.3);
}

TEST(RequireBound, BothErrorsWithinTheBoundUpToTheFrameAndOneOutsideJustPast) {
  for (auto kind : {DampingErrorKind::Relative, DampingErrorKind::Absolute}) {
    const auto q = paper_query(kind);
    for (const auto& a : required_frame_rate(q)) {
      const std::string what = std::string(to_string(a.mechanism)) + " " + to_string(kind);
      // Every aT up to the answer (a finer grid than the search's) is within the bound.
      for (int i = 0; i <= 60; ++i) {
        const double aT = a.max_aT * std::pow(10.0, -3.0 * i / 60) * (1 - 1e-9);
        const LoopErrors e = loop_errors(q.zeta, aT, a.mechanism, q.tf_ratio, kind);
        EXPECT_TRUE(e.stable && e.freq_error <= q.max_error && e.damping_error <= q.max_error)
            << what << " aT " << aT;
      }
      const LoopErrors past = loop_errors(q.zeta, a.max_aT * (1 + 1e-6), a.mechanism, q.tf_ratio, kind);
      EXPECT_TRUE(past.freq_error > q.max_error || past.damping_error > q.max_error) << what;
      const double limiting = a.limited_by == "frequency" ? a.freq_error : a.damping_error;
      EXPECT_NEAR(limiting, q.max_error, 1e-8) << what;
    }
  }
}

TEST(RequireStability, LimitIsWhereMaxAbsRootCrossesOne) {
  const auto q = paper_query(DampingErrorKind::Relative);
  for (const auto& a : required_frame_rate(q)) {
    const std::string what = to_string(a.mechanism);
    ASSERT_TRUE(std::isfinite(a.stability_limit_aT)) << what << ": " << a.stability_note;
    EXPECT_GT(a.stability_limit_aT, a.max_aT) << what;
    auto max_z = [&](double aT) {
      return analyze(make_mechanism_loop(q.a, q.zeta, aT, a.mechanism, q.tf_ratio)).max_abs_root;
    };
    EXPECT_NEAR(max_z(a.stability_limit_aT), 1.0, 1e-6) << what;
    EXPECT_LT(max_z(a.stability_limit_aT * (1 - 1e-6)), 1.0) << what;
    EXPECT_GT(max_z(a.stability_limit_aT * (1 + 1e-6)), 1.0) << what;
    EXPECT_NEAR(a.stability_limit_frame_s, a.stability_limit_aT / q.a, 1e-15);
  }
}

TEST(RequireStability, UndampedLoopWithoutUpdatingIsUnstableFromTheStart) {
  FrameRateQuery q = paper_query(DampingErrorKind::Absolute);
  q.zeta = 0;
  q.mechanisms = {Mechanism::None};
  const auto ans = required_frame_rate(q);
  EXPECT_FALSE(ans[0].found);
  EXPECT_TRUE(std::isnan(ans[0].stability_limit_aT));
  EXPECT_NE(ans[0].stability_note.find("unstable already"), std::string::npos);
}

TEST(RequireInput, BadQueriesThrowInputError) {
  FrameRateQuery q;
  q.zeta = 0;  // relative needs zeta > 0
  EXPECT_THROW(required_frame_rate(q), InputError);
  q.zeta = 1.2;
  EXPECT_THROW(required_frame_rate(q), InputError);
  q.zeta = 0.2;
  q.max_error = 0;
  EXPECT_THROW(required_frame_rate(q), InputError);
  q.max_error = 1.5;
  EXPECT_THROW(required_frame_rate(q), InputError);
}

TEST(RequireJson, StableKeys) {
  FrameRateQuery q;
  q.mechanisms = {Mechanism::None, Mechanism::Analog};
  const auto j = frame_rate_json(q, required_frame_rate(q));
  EXPECT_EQ(j["bound"]["damping_error"], "relative");
  EXPECT_DOUBLE_EQ(j["bound"]["max_error"].get<double>(), 0.01);
  ASSERT_EQ(j["mechanisms"].size(), 2u);
  EXPECT_EQ(j["mechanisms"][0]["name"], "none");
  for (const char* k :
       {"name", "max_frame_s", "frames_per_radian", "frames_per_cycle", "stability_limit_aT", "limited_by"})
    EXPECT_TRUE(j["mechanisms"][1].contains(k)) << k;
}

// ---- End to end through the binary.

TEST(RequireCli, PaperQuestionJson) {
  const auto r = run_cli("require --freq 1Hz --zeta 0.2 --max-error 1% --damping-error absolute --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["bound"]["damping_error"], "absolute");
  EXPECT_DOUBLE_EQ(j["bound"]["max_error_pct"].get<double>(), 1.0);
  ASSERT_EQ(j["mechanisms"].size(), 4u);
  const auto& none = j["mechanisms"][0];
  EXPECT_EQ(none["name"], "none");
  EXPECT_GT(none["frames_per_radian"].get<double>(), 50);
  EXPECT_LT(none["frames_per_radian"].get<double>(), 150);
  EXPECT_NEAR(none["max_frame_s"].get<double>(), 1 / (2 * M_PI * none["frames_per_radian"].get<double>()),
              1e-12);
  EXPECT_GT(none["stability_limit_aT"].get<double>(), 0.1);
  EXPECT_NE(r.err.find("ABSOLUTE"), std::string::npos) << r.err;  // the text says which bound
}

TEST(RequireCli, FrequencyScalesTheFrameNotTheFramesPerRadian) {
  const auto one = nlohmann::json::parse(run_cli("require --freq 1Hz --mechanisms analog --json - -q").out);
  const auto two = nlohmann::json::parse(run_cli("require --freq 2Hz --mechanisms analog --json - -q").out);
  const auto &a = one["mechanisms"][0], &b = two["mechanisms"][0];
  EXPECT_NEAR(a["frames_per_radian"].get<double>(), b["frames_per_radian"].get<double>(), 1e-9);
  EXPECT_NEAR(a["max_frame_s"].get<double>(), 2 * b["max_frame_s"].get<double>(), 1e-12);
}

TEST(RequireCli, TextSaysRelativeByDefault) {
  const auto r = run_cli("require --mechanisms none");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("RELATIVE"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frames/rad"), std::string::npos) << r.out;
}

TEST(RequireCli, BadInputExitsTwoWithOneLineNamingTheFlag) {
  struct Case {
    const char* args;
    const char* flag;
  };
  for (const Case& c :
       {Case{"--max-error 0", "--max-error"}, Case{"--max-error 150%", "--max-error"},
        Case{"--max-error abc", "--max-error"}, Case{"--max-error=-1%", "--max-error"},
        Case{"--damping-error percent", "--damping-error"}, Case{"--mechanisms digital,foo", "--mechanisms"},
        Case{"--zeta=-0.2", "--zeta"}, Case{"--zeta 0 --damping-error relative", "--zeta"},
        Case{"--freq 1", "--freq"}, Case{"--tf-ratio 0", "--tf-ratio"}}) {
    const auto r = run_cli(std::string("require ") + c.args);
    EXPECT_EQ(r.code, 2) << c.args << ": " << r.err;
    EXPECT_EQ(lines_of(r.err).size(), 1u) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.flag), std::string::npos) << c.args << ": " << r.err;
  }
}

// Like the sweep, the requirement is dimensionless: at 50 Hz and 1 kHz the frames per
// radian and the stability limit are those at 1 Hz, the frame scales as 1/f.
TEST(RequireCli, FiftyHertzAndOneKilohertzGiveTheSameFramesPerRadian) {
  const auto one = nlohmann::json::parse(run_cli("require --freq 1Hz --json - -q").out);
  for (const char* f : {"50Hz", "1kHz"}) {
    const double ratio = std::string(f) == "50Hz" ? 50 : 1000;
    const auto other =
        nlohmann::json::parse(run_cli(std::string("require --freq ") + f + " --json - -q").out);
    ASSERT_EQ(one["mechanisms"].size(), other["mechanisms"].size());
    for (std::size_t i = 0; i < one["mechanisms"].size(); ++i) {
      const auto &a = one["mechanisms"][i], &b = other["mechanisms"][i];
      SCOPED_TRACE(std::string(f) + " " + a["name"].get<std::string>());
      for (const char* key : {"frames_per_radian", "max_aT", "stability_limit_aT"}) {
        if (a[key].is_null()) {
          EXPECT_TRUE(b[key].is_null()) << key;
          continue;
        }
        EXPECT_NEAR(b[key].get<double>(), a[key].get<double>(), 1e-10 * a[key].get<double>()) << key;
      }
      if (!a["max_frame_s"].is_null())
        EXPECT_NEAR(b["max_frame_s"].get<double>() * ratio, a["max_frame_s"].get<double>(),
                    1e-10 * a["max_frame_s"].get<double>());
    }
  }
}
