#include <gtest/gtest.h>

#include <cmath>

#include "ardrone_nav/core/control/position_controller.h"

using namespace ardrone_nav::core;

namespace {

constexpr double kDeg = M_PI / 180.0;

DroneState at(double x, double y, double z, double yaw) {
  DroneState s;
  s.pose = {x, y, z, yaw};
  return s;
}

/// x/y Ki 0.3, target (0, 0, 1), then 1 s of ±1 cm around it: the first zero crossing after the new target has
/// killed the integral (tum_ardrone), so what follows sees the integral's own behaviour. `now` ends at 1.0 s.
PositionController holdingWithTheKillUsed(ControllerGains g, double& now) {
  g.roll_pitch.ki = 0.3;
  PositionController c(g);
  c.setTarget({0.0, 0.0, 1.0, 0.0}, 0.0);
  now = 0.0;
  c.update(at(0.01, 0, 1, 0), now);
  for (int i = 0; i < 100; ++i) c.update(at(i % 2 ? 0.01 : -0.01, 0, 1, 0), now += 0.01);
  return c;
}

}  // namespace

TEST(YawGains, PerDegreeConvertedOnce) {
  const PidGains g = yawGainsPerDegree(0.05, 0.0, 0.0);
  EXPECT_NEAR(g.kp, 0.05 * 180.0 / M_PI, 1e-12);  // ≈ 2.865 per radian
  // 10° of error gives 0.5 of full yaw rate, as in tum_ardrone.
  Pid pid(g);
  EXPECT_NEAR(pid.update(10.0 * kDeg, 0.0, 0.01), 0.5, 1e-12);
  const ControllerGains defaults;
  EXPECT_DOUBLE_EQ(defaults.yaw.kp, g.kp);
  EXPECT_DOUBLE_EQ(defaults.roll_pitch.kp, 0.5);
  EXPECT_DOUBLE_EQ(defaults.roll_pitch.kd, 0.35);
  EXPECT_DOUBLE_EQ(defaults.roll_pitch.ki, 0.0);
  EXPECT_DOUBLE_EQ(defaults.gaz.kp, 0.6);
  EXPECT_DOUBLE_EQ(defaults.gaz.kd, 0.1);
  EXPECT_DOUBLE_EQ(defaults.gaz.ki, 0.001);
}

TEST(PositionController, NoTargetIsFirmwareHover) {
  PositionController c;
  EXPECT_TRUE(c.update(at(1, 2, 3, 0), 0.0).isHover());
  c.setTarget({0, 0, 1, 0}, 0.0);
  EXPECT_FALSE(c.update(at(0, 0, 0, 0), 0.01).isHover());
  c.clearTarget();
  EXPECT_TRUE(c.update(at(0, 0, 0, 0), 0.02).isHover());
}

TEST(PositionController, Rep103SignsFacingForward) {
  PositionController c;
  c.setTarget({1.0, 0.0, 0.0, 0.0}, 0.0);  // 1 m ahead
  ControlCommand u = c.update(at(0, 0, 0, 0), 0.0);
  EXPECT_NEAR(u.linear_x, 0.5, 1e-12);  // tilt forward
  EXPECT_NEAR(u.linear_y, 0.0, 1e-12);
  c.setTarget({0.0, 0.4, 0.0, 0.0}, 0.0);  // 0.4 m to the left
  u = c.update(at(0, 0, 0, 0), 0.0);
  EXPECT_NEAR(u.linear_y, 0.2, 1e-12);  // tilt left
  c.setTarget({0.0, 0.0, 0.5, 0.0}, 0.0);  // 0.5 m up
  u = c.update(at(0, 0, 0, 0), 0.0);
  EXPECT_NEAR(u.linear_z, 0.3, 1e-12);  // climb
  c.setTarget({0.0, 0.0, 0.0, 10 * kDeg}, 0.0);  // 10° counter-clockwise
  u = c.update(at(0, 0, 0, 0), 0.0);
  EXPECT_NEAR(u.angular_z, 0.5, 1e-12);  // turn CCW
}

TEST(PositionController, BodyFrameRotationByYaw) {
  PositionController c;
  // Facing +y (yaw 90°): a target 1 m along +y is straight ahead; one along +x is to the right.
  c.setTarget({0.0, 1.0, 0.0, 90 * kDeg}, 0.0);
  ControlCommand u = c.update(at(0, 0, 0, 90 * kDeg), 0.0);
  EXPECT_NEAR(u.linear_x, 0.5, 1e-12);
  EXPECT_NEAR(u.linear_y, 0.0, 1e-12);
  c.setTarget({1.0, 0.0, 0.0, 90 * kDeg}, 0.0);
  u = c.update(at(0, 0, 0, 90 * kDeg), 0.0);
  EXPECT_NEAR(u.linear_x, 0.0, 1e-12);
  EXPECT_NEAR(u.linear_y, -0.5, 1e-12);  // tilt right
  EXPECT_NEAR(c.diagnostics().error_body_y, -1.0, 1e-12);
  // Facing backwards (yaw 180°): a target ahead in the world is behind the drone.
  c.setTarget({1.0, 0.0, 0.0, M_PI}, 0.0);
  u = c.update(at(0, 0, 0, M_PI), 0.0);
  EXPECT_NEAR(u.linear_x, -0.5, 1e-12);
  // yaw 30°: e_body = R_z(−30°)·(1, 0) = (cos 30°, −sin 30°)
  c.setTarget({1.0, 0.0, 0.0, 30 * kDeg}, 0.0);
  u = c.update(at(0, 0, 0, 30 * kDeg), 0.0);
  EXPECT_NEAR(u.linear_x, 0.5 * std::cos(30 * kDeg), 1e-12);
  EXPECT_NEAR(u.linear_y, -0.5 * std::sin(30 * kDeg), 1e-12);
}

TEST(PositionController, DerivativeOnTheEstimatedVelocityInTheBodyFrame) {
  PositionController c;
  c.setTarget({0.0, 0.0, 1.0, 0.0}, 0.0);
  DroneState s = at(0, 0, 1, 90 * kDeg);
  s.vx = 0.0;
  s.vy = 1.0;  // moving along +y world = forward for a drone facing +y
  s.vz = -0.5;
  s.yaw_rate = 0.2;
  c.setTarget({0.0, 0.0, 1.0, 90 * kDeg}, 0.0);
  const ControlCommand u = c.update(s, 0.0);
  EXPECT_NEAR(u.linear_x, -0.35 * 1.0, 1e-12);  // brakes: tilts back
  EXPECT_NEAR(u.linear_y, 0.0, 1e-12);
  EXPECT_NEAR(u.linear_z, 0.1 * 0.5, 1e-12);  // sinking: gaz up
  EXPECT_NEAR(u.angular_z, 0.0, 1e-12);       // Kd yaw is 0 by default
}

TEST(PositionController, YawErrorIsWrapped) {
  PositionController c;
  // Target 179°, drone at −179°: 2° clockwise, not 358° counter-clockwise.
  c.setTarget({0, 0, 0, 179 * kDeg}, 0.0);
  ControlCommand u = c.update(at(0, 0, 0, -179 * kDeg), 0.0);
  EXPECT_NEAR(c.diagnostics().error.yaw, -2 * kDeg, 1e-12);
  EXPECT_NEAR(u.angular_z, -0.1, 1e-12);
  c.setTarget({0, 0, 0, -170 * kDeg}, 0.0);
  u = c.update(at(0, 0, 0, 170 * kDeg), 0.0);
  EXPECT_NEAR(c.diagnostics().error.yaw, 20 * kDeg, 1e-12);
  EXPECT_NEAR(u.angular_z, 1.0, 1e-12);  // 20° × 0.05 = 1: at the limit
}

TEST(PositionController, SaturationAndMaxControl) {
  PositionController c;
  c.setTarget({10.0, -10.0, 10.0, 0.0}, 0.0);
  ControlCommand u = c.update(at(0, 0, 0, 0), 0.0);
  EXPECT_DOUBLE_EQ(u.linear_x, 1.0);
  EXPECT_DOUBLE_EQ(u.linear_y, -1.0);
  EXPECT_DOUBLE_EQ(u.linear_z, 0.8);  // tum_ardrone's max_gaz_rise
  c.setTarget({0.0, 0.0, -10.0, 0.0}, 0.0);
  u = c.update(at(0, 0, 0, 0), 0.0);
  EXPECT_DOUBLE_EQ(u.linear_z, -0.25);  // max_gaz_drop
  c.setMaxControl(0.3);
  c.setTarget({10.0, -10.0, 10.0, M_PI / 2}, 0.0);
  u = c.update(at(0, 0, 0, 0), 0.0);
  EXPECT_DOUBLE_EQ(u.linear_x, 0.3);
  EXPECT_DOUBLE_EQ(u.linear_y, -0.3);
  EXPECT_DOUBLE_EQ(u.linear_z, 0.3);
  EXPECT_DOUBLE_EQ(u.angular_z, 0.3);
  c.setMaxControl(7.0);  // clamped to 1
  EXPECT_DOUBLE_EQ(c.maxControl(), 1.0);
}

TEST(PositionController, GazIntegralDoesNotWindUpWhileSaturated) {
  PositionController c;
  c.setTarget({0.0, 0.0, 5.0, 0.0}, 0.0);
  double now = 0.0;
  for (int i = 0; i < 2000; ++i, now += 0.01) c.update(at(0, 0, 0, 0), now);  // 20 s pinned at the rise limit
  EXPECT_DOUBLE_EQ(c.diagnostics().z.i, 0.0);
  // Near the target the output is unsaturated and the integral works.
  for (int i = 0; i < 100; ++i, now += 0.01) c.update(at(0, 0, 4.9, 0), now);
  EXPECT_GT(c.diagnostics().z.i, 0.0);
  EXPECT_NEAR(c.diagnostics().z.i, 0.001 * 0.1 * 1.0, 1e-6);
}

TEST(PositionController, IntegralKilledAtTheFirstZeroCrossing) {
  ControllerGains g;
  g.roll_pitch.ki = 0.1;
  PositionController c(g);
  c.setTarget({1.0, 0.0, 0.0, 0.0}, 0.0);
  double now = 0.0;
  for (int i = 0; i < 50; ++i, now += 0.01) c.update(at(0.9, 0, 0, 0), now);
  EXPECT_GT(c.diagnostics().x.i, 0.0);
  c.update(at(1.05, 0, 0, 0), now);  // overshoot: the error changes sign, the integral is dropped
  EXPECT_NEAR(c.diagnostics().x.i, 0.1 * -0.05 * 0.01, 1e-12);  // only this step's share is left
}

TEST(PositionController, LongGapsAreNotIntegrated) {
  ControllerGains g;
  g.gaz.ki = 0.01;
  PositionController c(g);
  c.setTarget({0.0, 0.0, 1.1, 0.0}, 0.0);
  c.update(at(0, 0, 1, 0), 0.0);
  c.update(at(0, 0, 1, 0), 60.0);  // a minute of stale state: at most 0.1 s counts
  EXPECT_NEAR(c.diagnostics().z.i, 0.01 * 0.1 * 0.1, 1e-12);
}

TEST(PositionController, AFarExcursionReArmsTheIntegralKill) {
  // Holding at the target for 1 s (the first crossing has been used up), then pushed 0.5 m away for 2 s: the
  // integral gathers, and with the re-arm distance it is dropped when the drone comes back across the target;
  // without it (tum_ardrone) it carries on past the target.
  for (const double rearm : {0.0, 0.3}) {
    ControllerGains g;
    g.integral_rearm_distance = rearm;
    double now;
    PositionController c = holdingWithTheKillUsed(g, now);
    for (int i = 0; i < 200; ++i) c.update(at(-0.5, 0, 1, 0), now += 0.01);                  // pushed back 0.5 m
    EXPECT_GT(c.diagnostics().x.i, 0.05) << "rearm " << rearm;
    c.update(at(0.02, 0, 1, 0), now += 0.01);  // back across the target
    if (rearm > 0.0) {
      EXPECT_NEAR(c.diagnostics().x.i, 0.3 * -0.02 * 0.01, 1e-12) << "dropped at the crossing";
    } else {
      EXPECT_GT(c.diagnostics().x.i, 0.05) << "tum_ardrone: kept";
    }
  }
  // Small errors (a trim bias) never re-arm it: the integral that holds the drone is kept across crossings.
  ControllerGains g;
  g.roll_pitch.ki = 0.3;
  g.integral_rearm_distance = 0.3;
  PositionController c(g);
  c.setTarget({0.0, 0.0, 1.0, 0.0}, 0.0);
  double now = 0.0;
  for (int i = 0; i < 50; ++i) c.update(at(-0.05, 0, 1, 0), now += 0.01);
  c.update(at(0.01, 0, 1, 0), now += 0.01);  // the first crossing after the target: killed (tum_ardrone)
  for (int i = 0; i < 300; ++i) c.update(at(-0.05, 0, 1, 0), now += 0.01);
  const double held = c.diagnostics().x.i;
  EXPECT_GT(held, 0.0);
  c.update(at(0.01, 0, 1, 0), now += 0.01);
  EXPECT_GT(c.diagnostics().x.i, 0.5 * held) << "a crossing within the re-arm distance keeps it (it unwinds)";
}

TEST(PositionController, TheSpeedGateKeepsALegOutOfTheIntegral) {
  // A leg towards a target 1 m ahead at 0.35 m/s, the error falling from 1 m to 0.3 m over 2 s with the output
  // below its limit: without a gate the integral fills on the way and reaches the target at its cap; with a
  // 0.1 m/s gate it stays empty. Settled 5 cm short (a trim bias, a wind), it grows in both.
  for (const double gate : {0.0, 0.1}) {
    ControllerGains g;
    g.roll_pitch.ki = 0.3;
    g.integral_speed_gate = gate;
    PositionController c(g);
    c.setTarget({1.0, 0.0, 1.0, 0.0}, 0.0);
    double now = 0.0;
    for (int i = 0; i <= 200; ++i) {
      DroneState s = at(0.0035 * i, 0, 1, 0);
      s.vx = 0.35;
      c.update(s, now += 0.01);
    }
    if (gate > 0.0) {
      EXPECT_EQ(c.diagnostics().x.i, 0.0) << "the leg stays out of the integral";
    } else {
      EXPECT_NEAR(c.diagnostics().x.i, 0.1, 1e-9) << "tum_ardrone: at its cap on arrival";
    }
    for (int i = 0; i < 100; ++i) c.update(at(0.95, 0, 1, 0), now += 0.01);
    EXPECT_GT(c.diagnostics().x.i, 0.0) << "gate " << gate;
  }
  // Moving fast, an integral of the wrong sign still unwinds; one of the right sign is frozen while the drone
  // closes on the target, and grows while it is blown away from it. The gate is on the body axis: flying
  // sideways (body y) does not stop the x integral.
  ControllerGains g;
  g.integral_speed_gate = 0.1;
  double now;
  PositionController c = holdingWithTheKillUsed(g, now);
  for (int i = 0; i < 100; ++i) c.update(at(-0.1, 0, 1, 0), now += 0.01);  // 0.1 m short, still: grows
  const double held = c.diagnostics().x.i;
  ASSERT_GT(held, 0.0);
  DroneState past = at(0.1, 0, 1, 0);
  past.vx = 0.5;
  c.update(past, now += 0.01);  // past the target, fast: unwinding
  EXPECT_LT(c.diagnostics().x.i, held);
  EXPECT_GT(c.diagnostics().x.i, 0.5 * held) << "unwound by one step, not killed";
  DroneState closing = at(-0.1, 0, 1, 0);
  closing.vx = 0.5;
  c.update(closing, now += 0.01);  // short of it, closing fast: frozen
  const double frozen = c.diagnostics().x.i;
  c.update(closing, now += 0.01);
  EXPECT_EQ(c.diagnostics().x.i, frozen);
  DroneState blown = at(-0.1, 0, 1, 0);
  blown.vx = -0.5;
  c.update(blown, now += 0.01);  // short of it, blown away fast: grows
  EXPECT_GT(c.diagnostics().x.i, frozen) << "a gust away from the target fills the integral";
  c = holdingWithTheKillUsed(g, now);
  for (int i = 0; i < 100; ++i) c.update(at(-0.1, 0, 1, 0), now += 0.01);
  c.update(closing, now += 0.01);
  const double frozen_again = c.diagnostics().x.i;
  DroneState sideways = at(-0.1, 0, 1, 0);
  sideways.vy = 0.5;
  c.update(sideways, now += 0.01);
  EXPECT_GT(c.diagnostics().x.i, frozen_again) << "a sideways speed does not gate x";
}
