// What the theory says about a loop beyond its figures: a pair split into real roots
// (one representation in the library, the text and the JSON), the stability verdict with
// its marginal band, and the roots' condition numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/theory/theory.hpp"

using namespace hybridsim;

namespace {

// No updating at zeta 0.95, aT 0.1: the hybrid loop's principal pair has split.
const char* kSplit = "theory --zeta 0.95 --aT 0.1";

}  // namespace

TEST(TheorySplit, LibraryListsBothRealRootsSlowerFirst) {
  const TheoryResult t = analyze(make_mechanism_loop(2 * M_PI, 0.95, 0.1, Mechanism::None));
  ASSERT_TRUE(t.split);
  EXPECT_FALSE(t.oscillatory);
  ASSERT_EQ(t.real_roots.size(), 2u);
  const auto &z1 = t.roots[static_cast<std::size_t>(t.real_roots[0])],
             &z2 = t.roots[static_cast<std::size_t>(t.real_roots[1])];
  EXPECT_EQ(z1.z.imag(), 0.0);
  EXPECT_EQ(z2.z.imag(), 0.0);
  EXPECT_GT(z1.abs, z2.abs);
  EXPECT_EQ(t.principal, t.real_roots[0]);
  // zeta_hat = -sigma/a of the slower root; neither split root is extraneous.
  EXPECT_NEAR(t.figures.zeta_hat, -z1.sigma / (2 * M_PI), 1e-14);
  for (int i : t.extraneous) EXPECT_TRUE(i != t.real_roots[0] && i != t.real_roots[1]);
  // The same loop with analog updating keeps its pair.
  const TheoryResult u = analyze(make_mechanism_loop(2 * M_PI, 0.95, 0.1, Mechanism::Analog));
  EXPECT_TRUE(u.oscillatory);
  EXPECT_FALSE(u.split);
  EXPECT_TRUE(u.real_roots.empty());
}

TEST(TheorySplit, JsonSaysNotOscillatoryFreqRatioNullAndListsTheRealRoots) {
  const auto r = run_cli(std::string(kSplit) + " --json - -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto e = nlohmann::json::parse(r.out)["theory"]["exact"];
  EXPECT_EQ(e["oscillatory"], false);
  EXPECT_TRUE(e["freq_ratio"].is_null());
  ASSERT_TRUE(e["zeta_hat"].is_number());
  ASSERT_EQ(e["real_roots"].size(), 2u);
  const double z1 = e["real_roots"][0]["z"], z2 = e["real_roots"][1]["z"];
  EXPECT_GT(std::abs(z1), std::abs(z2));
  EXPECT_NEAR(e["real_roots"][0]["sigma"].get<double>(), std::log(std::abs(z1)) / (0.1 / (2 * M_PI)), 1e-9);
  EXPECT_NEAR(e["zeta_hat"].get<double>(), -e["real_roots"][0]["sigma"].get<double>() / (2 * M_PI), 1e-12);
  int principal = 0;
  for (const auto& root : e["roots"]) principal += root["kind"] == "principal";
  EXPECT_EQ(principal, 2);  // both real roots of the split pair
}

TEST(TheorySplit, TextPrintsADashAndTheRealRoots) {
  const auto r = run_cli(kSplit);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("freq ratio: - (split into real roots z = "), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("0.0000000000"), std::string::npos) << r.out;
}

// At the stability limit (bisected to ~1e-12) max|z| is within 1e-9 of 1: no verdict.
// Just off it, the verdict is right on both sides.
TEST(TheoryVerdict, MarginalAtTheStabilityLimitDecidedOffIt) {
  for (Mechanism m : all_mechanisms()) {
    SCOPED_TRACE(to_string(m));
    const double lim = stability_limit_aT(0.2, m, 0.5, 1e-3, 20, 48, nullptr);
    ASSERT_TRUE(std::isfinite(lim));
    const TheoryResult at = analyze(make_mechanism_loop(1e4, 0.2, lim, m));
    EXPECT_LT(std::abs(at.max_abs_root - 1), kMarginalBand);
    EXPECT_TRUE(at.marginal);
    EXPECT_FALSE(at.stable);
    EXPECT_STREQ(stability_verdict(at), "marginal");
    const TheoryResult below = analyze(make_mechanism_loop(1e4, 0.2, lim * (1 - 1e-6), m));
    const TheoryResult above = analyze(make_mechanism_loop(1e4, 0.2, lim * (1 + 1e-6), m));
    EXPECT_STREQ(stability_verdict(below), "stable") << below.max_abs_root;
    EXPECT_STREQ(stability_verdict(above), "unstable") << above.max_abs_root;
  }
}

TEST(TheoryVerdict, MarginalInTextAndJson) {
  const double lim = stability_limit_aT(0.2, Mechanism::Digital, 0.5, 1e-3, 20, 48, nullptr);
  char args[200];
  std::snprintf(args, sizeof args, "theory --zeta 0.2 --aT %.17g --update --derivative digital", lim);
  const auto text = run_cli(args);
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("(marginal)"), std::string::npos) << text.out;
  const auto js = run_cli(std::string(args) + " --json - -q");
  const auto e = nlohmann::json::parse(js.out)["theory"]["exact"];
  EXPECT_EQ(e["stability"], "marginal");
  EXPECT_EQ(e["stable"], false);
  EXPECT_GE(e["marginal_band"].get<double>(), kMarginalBand);
}

TEST(TheoryCondition, EveryRootCarriesItsConditionNumber) {
  const auto r = run_cli("theory --zeta 0.2 --aT 0.1 --update --derivative filtered --tf 8ms --json - -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto e = nlohmann::json::parse(r.out)["theory"]["exact"];
  ASSERT_FALSE(e["roots"].empty());
  for (const auto& root : e["roots"]) {
    ASSERT_TRUE(root["condition"].is_number()) << root.dump();
    EXPECT_GE(root["condition"].get<double>(), 1.0);
    EXPECT_LT(root["condition"].get<double>(), 1e6);  // a well-separated, well-conditioned loop
  }
  EXPECT_EQ(e["stability"], "stable");
}

// Near a double root (the pair just about to split) the condition number is large and
// the text says how far to trust the figures.
TEST(TheoryCondition, NearlyDoubleRootIsFlaggedIllConditioned) {
  // Bisect the zeta at which the no-update pair splits at aT 0.1.
  double lo = 0.5, hi = 0.95;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (analyze(make_mechanism_loop(1, mid, 0.1, Mechanism::None)).split ? hi : lo) = mid;
  }
  const TheoryResult t = analyze(make_mechanism_loop(1, lo, 0.1, Mechanism::None));
  ASSERT_GE(t.principal, 0);
  EXPECT_GT(root_conditions(t)[static_cast<std::size_t>(t.principal)], 1e6);
  char args[200];
  std::snprintf(args, sizeof args, "theory --a 1 --zeta %.17g --aT 0.1", lo);
  const auto r = run_cli(args);
  EXPECT_NE(r.out.find("ill-conditioned"), std::string::npos) << r.out;
}
