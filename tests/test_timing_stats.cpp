// The latency histogram behind the real-time timing report.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <nlohmann/json.hpp>

#include "hybridsim/realtime/timing_stats.hpp"

using namespace hybridsim;

TEST(TimingStats, PercentilesAreWithinTwoPercentOfTheOrderStatistics) {
  std::mt19937_64 rng(7);
  std::lognormal_distribution<double> d(std::log(50.0), 0.8);
  std::vector<double> v(20000);
  LatencyHistogram h;
  for (auto& x : v) {
    x = d(rng);
    h.add(x);
  }
  std::sort(v.begin(), v.end());
  for (double q : {0.5, 0.99, 0.999}) {
    const double exact = v[static_cast<std::size_t>(std::ceil(q * v.size())) - 1];
    EXPECT_NEAR(h.percentile(q) / exact, 1.0, 0.021) << q;
  }
  const auto s = h.summary();
  EXPECT_EQ(s.count, v.size());
  EXPECT_EQ(s.max, v.back());
  EXPECT_EQ(s.min, v.front());
  std::uint64_t total = 0;
  for (const auto& [edge, c] : s.histogram) total += c;
  EXPECT_EQ(total, v.size());
}

TEST(TimingStats, EmptyAndDegenerateInputs) {
  LatencyHistogram h;
  EXPECT_EQ(h.summary().count, 0u);
  EXPECT_EQ(h.percentile(0.99), 0.0);
  h.add(-3.0);  // an analog thread ahead of the clock: negative lag
  h.add(0.0);
  h.add(1e12);  // beyond the last bin: kept, max exact
  const auto s = h.summary();
  EXPECT_EQ(s.count, 3u);
  EXPECT_EQ(s.min, -3.0);
  EXPECT_EQ(s.max, 1e12);
  EXPECT_EQ(h.percentile(1.0), 1e12);
}

TEST(TimingStats, JsonHasTheDocumentedKeys) {
  TimingReport t;
  t.overruns = 3;
  const auto j = timing_json(t);
  for (const char* k : {"wake_latency_us", "compute_us", "sample_to_dac_us", "analog_lag_us"})
    for (const char* q : {"p50", "p99", "p999", "max", "histogram"}) EXPECT_TRUE(j[k].contains(q)) << k << q;
  EXPECT_EQ(j["overruns"], 3);
  EXPECT_TRUE(j.contains("slips"));
  EXPECT_NE(timing_text(t).find("3 overruns"), std::string::npos);
}
