#include <gtest/gtest.h>

#include <cmath>

#include "ardrone_nav/core/plan/plan_frame.h"

using namespace ardrone_nav::core;

TEST(PlanFrame, TumPlanFrameToRep103Map) {
  // x right → −y, y forward → +x, z up → z, yaw clockwise degrees → counter-clockwise radians.
  Pose4 m = planToMap({1.0, 0.0, 0.0, 0.0});
  EXPECT_DOUBLE_EQ(m.x, 0.0);
  EXPECT_DOUBLE_EQ(m.y, -1.0);
  m = planToMap({0.0, 2.0, 0.5, 0.0});
  EXPECT_DOUBLE_EQ(m.x, 2.0);
  EXPECT_DOUBLE_EQ(m.y, 0.0);
  EXPECT_DOUBLE_EQ(m.z, 0.5);
  m = planToMap({0.0, 0.0, 0.0, 90.0});  // turn right
  EXPECT_NEAR(m.yaw, -M_PI / 2, 1e-15);
  m = planToMap({0.0, 0.0, 0.0, -45.0});  // turn left
  EXPECT_NEAR(m.yaw, M_PI / 4, 1e-15);
  m = planToMap({0.0, 0.0, 0.0, 540.0});
  EXPECT_NEAR(std::fabs(m.yaw), M_PI, 1e-12);
  m = planToMap({0.0, 0.0, 0.0, 370.0});
  EXPECT_NEAR(m.yaw, -10.0 * M_PI / 180.0, 1e-12);
}

TEST(PlanFrame, RoundTrip) {
  for (double x : {-2.5, 0.0, 1.0}) {
    for (double y : {-1.0, 0.3}) {
      for (double yaw : {-179.0, -90.0, 0.0, 45.0, 180.0}) {
        const PlanPose p = mapToPlan(planToMap({x, y, 1.25, yaw}));
        EXPECT_NEAR(p.x, x, 1e-12);
        EXPECT_NEAR(p.y, y, 1e-12);
        EXPECT_NEAR(p.z, 1.25, 1e-12);
        EXPECT_NEAR(p.yaw, yaw, 1e-9);
      }
    }
  }
}

TEST(PlanFrame, MapYawPiIsPlanYaw180) {
  EXPECT_NEAR(mapToPlan({0, 0, 0, M_PI}).yaw, 180.0, 1e-12);
  EXPECT_NEAR(mapToPlan({0, 0, 0, -M_PI}).yaw, 180.0, 1e-12);
  EXPECT_NEAR(mapToPlan({0, 0, 0, M_PI / 2}).yaw, -90.0, 1e-12);
}

TEST(PlanFrame, IsARotationSoOffsetsConvertAlike) {
  // A square drawn clockwise in the plan frame (seen from above) is clockwise in map too: no mirror.
  const Pose4 a = planToMap({1, 1, 0, 0}), b = planToMap({-1, 1, 0, 0}), c = planToMap({-1, -1, 0, 0});
  const double cross = (b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x);
  // In the plan frame, going (1,1) → (−1,1) → (−1,−1) turns left (counter-clockwise): cross > 0 there too.
  EXPECT_GT(cross, 0.0);
}
