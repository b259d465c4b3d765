// The round-trip estimate: the navdata-period correction, a median that resists outliers, the window.
#include <gtest/gtest.h>

#include "ardrone_nav/core/driver/round_trip.h"

using namespace ardrone_nav::core;

TEST(RoundTrip, SubtractsHalfTheNavdataPeriod) {
  RoundTripEstimator e;
  EXPECT_FALSE(e.estimate().valid);
  e.add(0.0325, 10.0, 0.005);
  ASSERT_TRUE(e.estimate().valid);
  EXPECT_NEAR(e.estimate().last, 0.030, 1e-12);
  EXPECT_NEAR(e.estimate().last_raw, 0.0325, 1e-12);
  EXPECT_DOUBLE_EQ(e.estimate().stamp, 10.0);
  // Without a known period (or an absurd one) nothing is subtracted.
  e.add(0.05, 11.0, 0.0);
  EXPECT_NEAR(e.estimate().last, 0.05, 1e-12);
  e.add(0.05, 12.0, 3.0);
  EXPECT_NEAR(e.estimate().last, 0.05, 1e-12);
}

TEST(RoundTrip, MedianResistsOutliersAndTheWindowSlides) {
  RoundTripEstimator e(5);
  for (double rtt : {0.030, 0.031, 0.029, 0.400, 0.030}) e.add(rtt, 0.0, 0.0);
  EXPECT_NEAR(e.estimate().median, 0.030, 1e-12);
  EXPECT_NEAR(e.estimate().min, 0.029, 1e-12);
  EXPECT_NEAR(e.estimate().max, 0.400, 1e-12);
  EXPECT_EQ(e.estimate().window_samples, 5u);
  // The link got slower: after a window of new samples the median follows.
  for (int i = 0; i < 5; ++i) e.add(0.080, 0.0, 0.0);
  EXPECT_NEAR(e.estimate().median, 0.080, 1e-12);
  EXPECT_EQ(e.estimate().samples, 10u);
  e.reset();
  EXPECT_FALSE(e.estimate().valid);
}

TEST(RoundTrip, EvenWindowAveragesTheMiddleTwo) {
  RoundTripEstimator e(4);
  for (double rtt : {0.01, 0.02, 0.03, 0.04}) e.add(rtt, 0.0, 0.0);
  EXPECT_NEAR(e.estimate().median, 0.025, 1e-12);
}

TEST(RoundTrip, NeverNegative) {
  RoundTripEstimator e;
  e.add(0.001, 0.0, 0.005);
  EXPECT_GE(e.estimate().last, 0.0);
}
