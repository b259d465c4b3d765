#include <gtest/gtest.h>

#include <cmath>

#include "ardrone_nav/core/control/pid.h"

using namespace ardrone_nav::core;

TEST(Pid, ProportionalAndDerivativeOnTheSuppliedRate) {
  Pid pid({0.5, 0.0, 0.35, 0.0, -1.0, 1.0});
  // Derivative on the estimated velocity: the caller passes −v, and an error jump does not kick the output.
  EXPECT_DOUBLE_EQ(pid.update(1.0, 0.0, 0.01), 0.5);
  EXPECT_DOUBLE_EQ(pid.update(1.0, -0.5, 0.01), 0.5 - 0.35 * 0.5);
  EXPECT_DOUBLE_EQ(pid.update(-0.4, 0.0, 0.01), -0.2);
  EXPECT_DOUBLE_EQ(pid.terms().p, -0.2);
  EXPECT_DOUBLE_EQ(pid.terms().d, 0.0);
}

TEST(Pid, SaturatesAtTheLimitsAndAtTheExtraCap) {
  Pid pid({0.5, 0.0, 0.0, 0.0, -0.25, 0.8});
  EXPECT_DOUBLE_EQ(pid.update(10.0, 0.0, 0.01), 0.8);
  EXPECT_TRUE(pid.terms().saturated);
  EXPECT_DOUBLE_EQ(pid.update(-10.0, 0.0, 0.01), -0.25);
  EXPECT_DOUBLE_EQ(pid.update(10.0, 0.0, 0.01, 0.3), 0.3);  // setMaxControl 0.3
  EXPECT_DOUBLE_EQ(pid.update(-10.0, 0.0, 0.01, 0.1), -0.1);
  EXPECT_DOUBLE_EQ(pid.update(10.0, 0.0, 0.01, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(pid.update(0.2, 0.0, 0.01), 0.1);
  EXPECT_FALSE(pid.terms().saturated);
}

TEST(Pid, IntegralAccumulatesWhenNotSaturated) {
  Pid pid({0.0, 0.1, 0.0, 1.0, -1.0, 1.0});
  for (int i = 0; i < 100; ++i) pid.update(0.5, 0.0, 0.01);  // 1 s of 0.5
  EXPECT_NEAR(pid.integral(), 0.5, 1e-12);
  EXPECT_NEAR(pid.terms().i, 0.05, 1e-12);
  EXPECT_NEAR(pid.terms().output, 0.05, 1e-12);
}

TEST(Pid, AntiWindupStopsTheIntegralWhileSaturated) {
  // Kp alone saturates: the integral must not grow, so that nothing is stored up for an overshoot.
  Pid pid({2.0, 0.5, 0.0, 10.0, -1.0, 1.0});
  for (int i = 0; i < 1000; ++i) pid.update(1.0, 0.0, 0.01);  // 10 s at the limit
  EXPECT_DOUBLE_EQ(pid.integral(), 0.0);
  EXPECT_DOUBLE_EQ(pid.terms().output, 1.0);
  // Once the error is small enough for the output to leave the limit, integration resumes.
  pid.update(0.1, 0.0, 0.01);
  EXPECT_NEAR(pid.integral(), 0.001, 1e-12);
}

TEST(Pid, AntiWindupCapsTheIntegralShare) {
  Pid pid({0.0, 0.001, 0.0, 0.2, -1.0, 1.0});  // tum_ardrone's gaz: Ki 0.001, share ≤ 0.2
  for (int i = 0; i < 100000; ++i) pid.update(1.0, 0.0, 0.01);  // 1000 s of 1 m error
  EXPECT_NEAR(pid.terms().i, 0.2, 1e-12);
  EXPECT_NEAR(pid.integral(), 200.0, 1e-9);
}

TEST(Pid, IntegralUnwindsFasterAndStopsAtZero) {
  Pid pid({0.0, 0.1, 0.0, 1.0, -1.0, 1.0});
  for (int i = 0; i < 100; ++i) pid.update(1.0, 0.0, 0.01);
  EXPECT_NEAR(pid.integral(), 1.0, 1e-12);
  pid.update(-1.0, 0.0, 0.1);  // unwinding: 2.5 × (−0.1)
  EXPECT_NEAR(pid.integral(), 0.75, 1e-12);
  pid.update(-1.0, 0.0, 1.0);  // would cross zero: stops at it
  EXPECT_DOUBLE_EQ(pid.integral(), 0.0);
  pid.update(-1.0, 0.0, 0.1);  // then grows normally with the new sign
  EXPECT_NEAR(pid.integral(), -0.1, 1e-12);
}

TEST(Pid, ZeroDtDoesNotIntegrateAndNonFiniteGivesZero) {
  Pid pid({1.0, 1.0, 0.0, 1.0, -1.0, 1.0});
  pid.update(0.3, 0.0, 0.0);
  EXPECT_DOUBLE_EQ(pid.integral(), 0.0);
  EXPECT_DOUBLE_EQ(pid.update(std::nan(""), 0.0, 0.01), 0.0);
  EXPECT_DOUBLE_EQ(pid.integral(), 0.0);
}
