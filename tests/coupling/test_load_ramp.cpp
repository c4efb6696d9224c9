// The load ramp of the one-way stage (coupling::halfCosineRamp): lambda(t) = (1 - cos(pi t/T))/2.
#include <gtest/gtest.h>

#include <cmath>

#include "armorflow/coupling/LoadRamp.hpp"

using armorflow::coupling::halfCosineRamp;

TEST(LoadRamp, HalfCosineValuesAtKnownPoints) {
  const double T = 2.0;
  EXPECT_EQ(halfCosineRamp(-0.1, T), 0.0);
  EXPECT_EQ(halfCosineRamp(0.0, T), 0.0);
  EXPECT_NEAR(halfCosineRamp(T / 4, T), 0.5 * (1 - std::sqrt(0.5)), 1e-15);  // 0.1464...
  EXPECT_NEAR(halfCosineRamp(T / 2, T), 0.5, 1e-15);
  EXPECT_NEAR(halfCosineRamp(3 * T / 4, T), 0.5 * (1 + std::sqrt(0.5)), 1e-15);
  EXPECT_EQ(halfCosineRamp(T, T), 1.0);
  EXPECT_EQ(halfCosineRamp(5 * T, T), 1.0);
}

TEST(LoadRamp, MonotoneWithZeroSlopeAtBothEnds) {
  const double T = 0.5, h = 1e-6;
  double last = -1;
  for (int i = 0; i <= 1000; ++i) {
    const double v = halfCosineRamp(T * i / 1000.0, T);
    EXPECT_GE(v, last) << "at t = " << T * i / 1000.0;
    last = v;
  }
  // Slope pi/(2T) sin(pi t/T): 0 at both ends (no jump in the load rate), pi/(2T) in the middle.
  EXPECT_LT(halfCosineRamp(h, T) / h, 1e-5);
  EXPECT_LT((1.0 - halfCosineRamp(T - h, T)) / h, 1e-5);
  EXPECT_NEAR((halfCosineRamp(T / 2 + h, T) - halfCosineRamp(T / 2 - h, T)) / (2 * h),
              M_PI / (2 * T), 1e-6);
}

TEST(LoadRamp, NoDurationIsAStep) {
  EXPECT_EQ(halfCosineRamp(0.0, 0.0), 1.0);
  EXPECT_EQ(halfCosineRamp(1.0, 0.0), 1.0);
  EXPECT_EQ(halfCosineRamp(-1.0, 0.0), 0.0);
}
