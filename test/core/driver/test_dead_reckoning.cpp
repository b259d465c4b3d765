// Dead reckoning: straight lines, a turn integrated against the analytic circle, gaps, old and non-finite
// samples, and the navdata conversion (ardrone_autonomy's signs, SI units).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ardrone_nav/core/driver/dead_reckoning.h"
#include "ardrone_nav/core/protocol/units.h"

using namespace ardrone_nav::core;

namespace {

DeadReckoningInput sample(double t, double yaw, double vx, double vy, double alt = 1.0) {
  DeadReckoningInput in;
  in.stamp = t;
  in.yaw = yaw;
  in.vx = vx;
  in.vy = vy;
  in.altitude = alt;
  return in;
}

}  // namespace

TEST(DeadReckoning, StraightLineInTheHeadingFrame) {
  DeadReckoningState st;
  DeadReckoningOutput out;
  // Heading +90 deg (facing +y), flying forward at 1 m/s and left at 0.5 m/s: +y at 1 m/s, -x at 0.5 m/s.
  for (int i = 0; i <= 200; ++i) out = deadReckonNavdata(st, sample(i * 0.005, kPi / 2, 1.0, 0.5, 1.2));
  EXPECT_NEAR(out.x, -0.5, 1e-9);
  EXPECT_NEAR(out.y, 1.0, 1e-9);
  EXPECT_NEAR(out.z, 1.2, 1e-12);
  EXPECT_NEAR(out.vx_odom, -0.5, 1e-12);
  EXPECT_NEAR(out.vy_odom, 1.0, 1e-12);
  EXPECT_EQ(st.samples, 200u);
}

TEST(DeadReckoning, TurningAtConstantSpeedFollowsTheCircle) {
  // Forward at v while yawing at w: a circle of radius v / w, centre (0, v / w).
  const double v = 1.0, w = 0.5;
  DeadReckoningState st;
  DeadReckoningOutput out;
  const double dt = 0.005, duration = 6.0;
  for (int i = 0; i * dt <= duration + 1e-9; ++i) {
    const double t = i * dt;
    out = deadReckonNavdata(st, sample(t, w * t, v, 0.0));
  }
  const double r = v / w, a = w * duration;
  EXPECT_NEAR(out.x, r * std::sin(a), 2e-4);
  EXPECT_NEAR(out.y, r * (1.0 - std::cos(a)), 2e-4);
}

TEST(DeadReckoning, GapHoldsThePositionAndRestarts) {
  DeadReckoningOptions o;
  o.max_step = 0.5;
  DeadReckoningState st;
  deadReckonNavdata(st, sample(0.0, 0.0, 1.0, 0.0), o);
  auto out = deadReckonNavdata(st, sample(0.1, 0.0, 1.0, 0.0), o);
  EXPECT_NEAR(out.x, 0.1, 1e-12);
  out = deadReckonNavdata(st, sample(2.0, 0.0, 1.0, 0.0), o);  // 1.9 s without navdata
  EXPECT_FALSE(out.integrated);
  EXPECT_NEAR(out.x, 0.1, 1e-12);
  EXPECT_EQ(st.gaps, 1u);
  out = deadReckonNavdata(st, sample(2.1, 0.0, 1.0, 0.0), o);
  EXPECT_TRUE(out.integrated);
  EXPECT_NEAR(out.x, 0.2, 1e-12);
}

TEST(DeadReckoning, OldAndNonFiniteSamplesChangeNothing) {
  DeadReckoningState st;
  deadReckonNavdata(st, sample(1.0, 0.0, 1.0, 0.0));
  deadReckonNavdata(st, sample(1.1, 0.0, 1.0, 0.0));
  auto out = deadReckonNavdata(st, sample(1.05, 0.0, 5.0, 0.0));
  EXPECT_NEAR(out.x, 0.1, 1e-12);
  out = deadReckonNavdata(st, sample(1.1, 0.0, 5.0, 0.0));  // same stamp: a duplicate
  EXPECT_NEAR(out.x, 0.1, 1e-12);
  out = deadReckonNavdata(st, sample(1.2, std::numeric_limits<double>::quiet_NaN(), 1.0, 0.0));
  EXPECT_NEAR(out.x, 0.1, 1e-12);
  EXPECT_EQ(st.rejected, 3u);
  out = deadReckonNavdata(st, sample(1.2, 0.0, 1.0, 0.0));
  EXPECT_NEAR(out.x, 0.2, 1e-12);
}

TEST(DeadReckoning, InputFromNavdataUsesArdroneAutonomySigns) {
  NavdataPacket p;
  p.demo.phi = 10000.f;     // roll 10 deg
  p.demo.theta = 5000.f;    // pitch 5 deg (drone frame): ROS pitch -5 deg
  p.demo.psi = 90000.f;     // yaw 90 deg clockwise: ROS yaw -90 deg
  p.demo.vx = 1000.f;       // mm/s
  p.demo.vy = 500.f;        // drone frame right: ROS -0.5 m/s
  p.demo.vz = -200.f;       // drone frame down is +: ROS +0.2 m/s
  p.demo.altitude = 1500;   // mm
  const DeadReckoningInput in = deadReckoningInput(p, 3.0);
  EXPECT_DOUBLE_EQ(in.stamp, 3.0);
  EXPECT_NEAR(in.roll, 10.0 * kPi / 180.0, 1e-9);
  EXPECT_NEAR(in.pitch, -5.0 * kPi / 180.0, 1e-9);
  EXPECT_NEAR(in.yaw, -kPi / 2, 1e-9);
  EXPECT_NEAR(in.vx, 1.0, 1e-9);
  EXPECT_NEAR(in.vy, -0.5, 1e-9);
  EXPECT_NEAR(in.vz, 0.2, 1e-9);
  EXPECT_NEAR(in.altitude, 1.5, 1e-12);
  // Facing -y (yaw -90 deg) and flying forward: the odometry moves towards -y.
  DeadReckoningState st;
  deadReckonNavdata(st, in);
  const auto out = deadReckonNavdata(st, deadReckoningInput(p, 4.0 - 0.6));
  EXPECT_LT(out.y, 0.0);
}
