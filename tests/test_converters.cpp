#include <gtest/gtest.h>

#include <cmath>

#include "hybridsim/digital/converters.hpp"

using namespace hybridsim;

TEST(Quantizer, OffIsAPassThrough) {
  Quantizer q(0, 10);
  EXPECT_EQ(q(0.123456789), 0.123456789);
  EXPECT_FALSE(q.enabled());
}

TEST(Quantizer, RoundsToTheNearestCode) {
  Quantizer q(8, 1.0);  // lsb = 2/256
  const double lsb = 2.0 / 256;
  EXPECT_DOUBLE_EQ(q.lsb(), lsb);
  EXPECT_DOUBLE_EQ(q(0.3), lsb * std::nearbyint(0.3 / lsb));
  EXPECT_DOUBLE_EQ(q(-0.3), -lsb * std::nearbyint(0.3 / lsb));
  EXPECT_EQ(q(0.0), 0.0);
  EXPECT_LE(std::abs(q(0.123) - 0.123), lsb / 2);
  EXPECT_EQ(q.saturations(), 0u);
}

TEST(Quantizer, SaturatesAtTheCodeRangeAndCounts) {
  Quantizer q(4, 1.0);  // codes -8..7, lsb 0.125
  EXPECT_DOUBLE_EQ(q(5.0), 7 * 0.125);
  EXPECT_DOUBLE_EQ(q(-5.0), -1.0);
  EXPECT_DOUBLE_EQ(q(0.99), 7 * 0.125);  // above the top code
  EXPECT_EQ(q.saturations(), 3u);
  EXPECT_DOUBLE_EQ(q(-1.0), -1.0);  // the bottom code is not a saturation
  EXPECT_EQ(q.saturations(), 3u);
}

TEST(Quantizer, NanPassesThroughForTheDigitalComputerToReport) {
  Quantizer q(12, 1.0);
  EXPECT_TRUE(std::isnan(q(std::nan(""))));
}

TEST(Adc, NoiseIsGaussianWithTheGivenRmsAndReproducibleBySeed) {
  Adc a(0, 10, 0.01, 42), b(0, 10, 0.01, 42);
  double s = 0, s2 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double v = a.convert(1.0);
    EXPECT_EQ(v, b.convert(1.0));
    s += v - 1.0;
    s2 += (v - 1.0) * (v - 1.0);
  }
  EXPECT_NEAR(s / n, 0.0, 5 * 0.01 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(s2 / n), 0.01, 0.0005);
}

TEST(Adc, WithoutNoiseConversionIsQuantizationOnly) {
  Adc a(10, 2.0, 0.0, 1);
  const double lsb = 4.0 / 1024;
  EXPECT_DOUBLE_EQ(a.convert(0.7), lsb * std::nearbyint(0.7 / lsb));
  a.convert(3.0);
  EXPECT_EQ(a.quantizer().saturations(), 1u);
}
