// The simulated AR.Drone 2.0's rigid body, inner loops, contact, battery, wind and the firmware flight control,
// against the figures of docs/drone-figures.md §1 (see docs/simulator-physics.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <vector>

#include "ardrone_nav/core/sim/physics.h"

namespace ardrone_nav {
namespace core {
namespace sim {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kG = 9.80665;

DroneTruth hoverAt(double z, double yaw = 0.0) {
  DroneTruth t;
  t.position = Eigen::Vector3d(0, 0, z);
  t.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  t.motors_on = true;
  t.on_ground = false;
  return t;
}

ControlReference attitude(double roll = 0, double pitch = 0, double climb = 0, double yaw_rate = 0) {
  ControlReference r;
  r.mode = ControlReference::Mode::Attitude;
  r.roll = roll;
  r.pitch = pitch;
  r.climb_rate = climb;
  r.yaw_rate = yaw_rate;
  return r;
}

/// A recorded step response y(t) towards `target`.
struct Response {
  std::vector<double> t, y;
  double target = 0;

  double crossing(double fraction) const {
    for (size_t i = 0; i < y.size(); ++i) {
      if (y[i] / target >= fraction) return t[i];
    }
    return std::numeric_limits<double>::infinity();
  }
  double rise() const { return crossing(0.9) - crossing(0.1); }
  double settling(double band) const {
    double last = 0;
    for (size_t i = 0; i < y.size(); ++i) {
      if (std::abs(y[i] - target) > band * std::abs(target)) last = t[i];
    }
    return last;
  }
  double overshoot() const { return (*std::max_element(y.begin(), y.end()) - target) / target; }
  double last() const { return y.back(); }
};

template <typename F>
Response record(DronePhysics& physics, const ControlReference& ref, double duration, double target, F value) {
  Response r;
  r.target = target;
  const double dt = 0.001;
  const double t0 = physics.truth().time;
  for (int i = 0; i < static_cast<int>(duration / dt); ++i) {
    physics.step(dt, ref);
    r.t.push_back(physics.truth().time - t0);
    r.y.push_back(value(physics.truth()));
  }
  return r;
}

TEST(DronePhysics, HoverHoldsWithoutNoise) {
  DronePhysics physics;
  physics.reset(hoverAt(1.0));
  const Eigen::Vector3d start = physics.truth().position;
  double worst = 0;
  for (int i = 0; i < 2000; ++i) {  // 10 s at the 5 ms simulator tick
    physics.step(0.005, attitude());
    worst = std::max(worst, (physics.truth().position - start).norm());
  }
  EXPECT_LT(worst, 1e-3) << "position constant to the millimetre over 10 s";
  double thrust = 0;
  for (double t : physics.rotors().thrust) thrust += t;
  EXPECT_NEAR(thrust, physics.params().mass * kG, 1e-6) << "thrust balances gravity";
  EXPECT_NEAR(physics.truth().specific_force.z(), kG, 1e-6);
  EXPECT_NEAR(physics.truth().time, 10.0, 1e-9);
  EXPECT_TRUE(physics.truth().motors_on);
  EXPECT_FALSE(physics.truth().on_ground);
}

TEST(DronePhysics, TiltStepSettlesInAboutAThirdOfASecond) {
  for (int axis = 0; axis < 2; ++axis) {
    DronePhysics physics;
    physics.reset(hoverAt(1.0));
    const double target = 12 * kDeg;
    const ControlReference ref = axis == 0 ? attitude(target, 0) : attitude(0, target);
    const Response r = record(physics, ref, 2.0, target,
                              [axis](const DroneTruth& s) { return s.rollPitchYaw()[axis]; });
    std::printf("[figures] tilt axis %d: rise(10-90%%) %.3f s, settling(5%%) %.3f s, overshoot %.1f %%\n", axis,
                r.rise(), r.settling(0.05), 100 * r.overshoot());
    EXPECT_GT(r.rise(), 0.12);
    EXPECT_LT(r.rise(), 0.25) << "DevKit rise 0.17-0.20 s, tum 0.22-0.31 s";
    EXPECT_LT(r.settling(0.05), 0.35) << "settles in ~0.3 s";
    EXPECT_LT(r.overshoot(), 0.05);
    EXPECT_NEAR(r.last(), target, 1e-4) << "reaches the commanded angle";
  }
}

TEST(DronePhysics, TiltAcceleratesWithRep103Signs) {
  DronePhysics physics;
  physics.reset(hoverAt(1.0));
  for (int i = 0; i < 1000; ++i) physics.step(0.001, attitude(0, 5 * kDeg));
  EXPECT_GT(physics.truth().velocity.x(), 0.1) << "pitch > 0 (nose down) accelerates towards +x";
  physics.reset(hoverAt(1.0));
  for (int i = 0; i < 1000; ++i) physics.step(0.001, attitude(5 * kDeg, 0));
  EXPECT_LT(physics.truth().velocity.y(), -0.1) << "roll > 0 (right side down) accelerates towards -y (right)";
}

TEST(DronePhysics, HorizontalSpeedAndTimeConstant) {
  // Documented: V(12 deg) = 3.638 m/s (tum c2 17.5 sin 12 deg), velocity tau 1.5-2.2 s (DevKit / tum).
  DronePhysics physics;
  physics.reset(hoverAt(1.0));
  const Response r = record(physics, attitude(0, 12 * kDeg), 30.0, 1.0,
                            [](const DroneTruth& s) { return s.velocity.x(); });
  Response v = r;
  v.target = r.last();
  std::printf("[figures] 12 deg: steady speed %.3f m/s, t63 %.3f s, altitude change %.4f m\n", r.last(),
              v.crossing(0.632), physics.truth().position.z() - 1.0);
  EXPECT_NEAR(r.last(), 3.638, 0.02);
  EXPECT_GT(v.crossing(0.632), 1.5);
  EXPECT_LT(v.crossing(0.632), 2.2);
  EXPECT_NEAR(physics.truth().position.z(), 1.0, 0.02) << "the climb loop holds altitude while tilted";

  DronePhysics outdoor;
  outdoor.setEulerAngleMax(20 * kDeg);
  outdoor.reset(hoverAt(1.0));
  const Response r20 = record(outdoor, attitude(0, 20 * kDeg), 40.0, 1.0,
                              [](const DroneTruth& s) { return s.velocity.x(); });
  std::printf("[figures] 20 deg: steady speed %.3f m/s\n", r20.last());
  EXPECT_NEAR(r20.last(), 5.77, 0.05) << "5.77 m/s from the same drag (tum's linear model says 6.0)";
}

TEST(DronePhysics, ClimbRateFollowsWithTheDevKitTimeConstant) {
  for (double target : {0.7, -0.7}) {
    DronePhysics physics;
    physics.reset(hoverAt(2.0));
    const Response r = record(physics, attitude(0, 0, target), 3.0, target,
                              [](const DroneTruth& s) { return s.velocity.z(); });
    std::printf("[figures] climb %.1f m/s: t63 %.3f s, rise %.3f s, final %.4f m/s\n", target, r.crossing(0.632),
                r.rise(), r.last());
    EXPECT_GT(r.crossing(0.632), 0.12);
    EXPECT_LT(r.crossing(0.632), 0.25) << "DevKit 0.17 s";
    EXPECT_NEAR(r.last(), target, 0.01 * std::abs(target));
  }
}

TEST(DronePhysics, YawRateFollows) {
  DronePhysics physics;
  physics.reset(hoverAt(1.0));
  const double target = 1.745;
  const Response r = record(physics, attitude(0, 0, 0, target), 1.0, target,
                            [](const DroneTruth& s) { return s.angular_velocity.z(); });
  std::printf("[figures] yaw rate 100 deg/s: t63 %.3f s, rise %.3f s, final %.4f rad/s\n", r.crossing(0.632), r.rise(),
              r.last());
  EXPECT_GT(r.crossing(0.632), 0.05);
  EXPECT_LT(r.crossing(0.632), 0.15) << "tum tau 0.04-0.10 s";
  EXPECT_NEAR(r.last(), target, 0.005 * target);
  const double yaw_before = physics.truth().rollPitchYaw().z();
  physics.step(0.1, attitude(0, 0, 0, target));
  EXPECT_GT(physics.truth().rollPitchYaw().z(), yaw_before) << "yaw rate > 0 turns counter-clockwise";
}

TEST(DronePhysics, LimitsRespectedBeyondThem) {
  DronePhysics physics;
  physics.reset(hoverAt(2.0));
  double max_roll = 0, max_climb = 0, max_yaw_rate = 0;
  for (int i = 0; i < 3000; ++i) {
    physics.step(0.001, attitude(1.0, 0, 5.0, 10.0));
    max_roll = std::max(max_roll, std::abs(physics.truth().rollPitchYaw().x()));
    max_climb = std::max(max_climb, physics.truth().velocity.z());
    max_yaw_rate = std::max(max_yaw_rate, physics.truth().angular_velocity.z());
  }
  const FirmwareLimits& limits = physics.limits();
  EXPECT_LT(max_roll, limits.euler_angle_max * 1.02);
  EXPECT_GT(max_roll, limits.euler_angle_max * 0.98);
  EXPECT_LT(max_climb, limits.control_vz_max * 1.02);
  EXPECT_LT(max_yaw_rate, limits.control_yaw * 1.02);

  FirmwareLimits outdoor;
  outdoor.euler_angle_max = 20 * kDeg;
  outdoor.control_vz_max = 1.0;
  outdoor.control_yaw = 200 * kDeg;
  physics.setLimits(outdoor);
  physics.reset(hoverAt(2.0));
  max_roll = max_climb = max_yaw_rate = 0;
  for (int i = 0; i < 3000; ++i) {
    physics.step(0.001, attitude(-1.0, 0, 5.0, -10.0));
    max_roll = std::max(max_roll, std::abs(physics.truth().rollPitchYaw().x()));
    max_climb = std::max(max_climb, physics.truth().velocity.z());
    max_yaw_rate = std::max(max_yaw_rate, std::abs(physics.truth().angular_velocity.z()));
  }
  EXPECT_NEAR(max_roll, 20 * kDeg, 0.02 * 20 * kDeg);
  EXPECT_NEAR(max_climb, 1.0, 0.02);
  EXPECT_NEAR(max_yaw_rate, 200 * kDeg, 0.02 * 200 * kDeg);
}

TEST(DronePhysics, FallsAndRestsOnTheFloorWithoutSinking) {
  DronePhysics physics;
  physics.reset(hoverAt(1.0));
  ControlReference off;  // motors off
  double lowest = 1.0;
  for (int i = 0; i < 3000; ++i) {
    physics.step(0.001, off);
    lowest = std::min(lowest, physics.truth().position.z());
  }
  EXPECT_GE(lowest, 0.0) << "never below the floor";
  EXPECT_TRUE(physics.truth().on_ground);
  EXPECT_FALSE(physics.truth().motors_on);
  EXPECT_EQ(physics.truth().position.z(), 0.0);
  EXPECT_EQ(physics.truth().velocity.norm(), 0.0) << "landing zeroes the velocity";
  EXPECT_NEAR(physics.truth().specific_force.z(), kG, 1e-9) << "the accelerometer feels the normal force";
  for (int i = 0; i < 1000; ++i) physics.step(0.005, off);
  EXPECT_EQ(physics.truth().position.z(), 0.0) << "motors off on the ground: stays";
  // Motors on but asked to descend: pressed on the floor, still there.
  for (int i = 0; i < 1000; ++i) physics.step(0.005, attitude(0, 0, -0.7));
  EXPECT_TRUE(physics.truth().on_ground);
  EXPECT_EQ(physics.truth().position.z(), 0.0);
  // And it lifts off when asked to climb.
  for (int i = 0; i < 1000; ++i) physics.step(0.001, attitude(0, 0, 0.5));
  EXPECT_FALSE(physics.truth().on_ground);
  EXPECT_GT(physics.truth().position.z(), 0.2);
}

TEST(DronePhysics, LandsOnABoxTop) {
  // A 0.5 m box under |x|, |y| < 1 m; the floor elsewhere.
  const SurfaceHeightFn box = [](double x, double y, double z_from) {
    return (std::abs(x) < 1.0 && std::abs(y) < 1.0 && z_from >= 0.5) ? 0.5 : 0.0;
  };
  DronePhysics physics;
  physics.setSurfaceHeight(box);
  physics.reset(hoverAt(1.5));
  double lowest = 2.0;
  for (int i = 0; i < 6000; ++i) {
    physics.step(0.001, attitude(0, 0, -0.5));
    lowest = std::min(lowest, physics.truth().position.z());
  }
  EXPECT_TRUE(physics.truth().on_ground);
  EXPECT_DOUBLE_EQ(physics.truth().position.z(), 0.5) << "rests on the box top";
  EXPECT_GE(lowest, 0.5);
  EXPECT_DOUBLE_EQ(physics.surfaceBelow(), 0.5);

  // Beside the box it goes down to the floor.
  DronePhysics beside;
  beside.setSurfaceHeight(box);
  DroneTruth start = hoverAt(1.5);
  start.position.x() = 2.0;
  beside.reset(start);
  for (int i = 0; i < 6000; ++i) beside.step(0.001, attitude(0, 0, -0.5));
  EXPECT_TRUE(beside.truth().on_ground);
  EXPECT_DOUBLE_EQ(beside.truth().position.z(), 0.0);
}

TEST(DronePhysics, BatteryDrainsAtTheDocumentedRateOnlyWithMotorsOn) {
  DronePhysics physics;
  const double rate = physics.hoverDrainRate();
  EXPECT_NEAR(rate, 0.8 / 660.0, 1e-12) << "full to the 20 % threshold in 660 s (10-12 min)";

  physics.reset(hoverAt(1.0));
  for (int i = 0; i < 600; ++i) physics.step(0.1, attitude());
  EXPECT_NEAR(1.0 - physics.truth().battery_fraction, 60.0 * rate, 1e-3 * 60.0 * rate);

  // Hover until low: ~660 s.
  physics.reset(hoverAt(1.0));
  double t_low = 0;
  while (!physics.batteryLow() && t_low < 2000) {
    physics.step(0.1, attitude());
    t_low += 0.1;
  }
  std::printf("[figures] hover flight time to the low-battery threshold: %.1f s\n", t_low);
  EXPECT_NEAR(t_low, 660.0, 1.0);

  // Motors off (landed): no drain.
  DroneTruth landed;
  landed.battery_fraction = 0.7;
  physics.reset(landed);
  for (int i = 0; i < 600; ++i) physics.step(0.1, ControlReference{});
  EXPECT_DOUBLE_EQ(physics.truth().battery_fraction, 0.7);
}

TEST(DronePhysics, WindPushesAHoveringDroneDownwind) {
  DronePhysics physics;
  physics.reset(hoverAt(1.0));
  WindSample wind;
  wind.velocity = Eigen::Vector3d(2.0, 0, 0);
  for (int i = 0; i < 10000; ++i) physics.step(0.001, attitude(), wind);
  EXPECT_GT(physics.truth().position.x(), 5.0);
  EXPECT_GT(physics.truth().velocity.x(), 1.8) << "drifts towards the wind's speed (tau ~2 s)";
  EXPECT_LT(physics.truth().velocity.x(), 2.0 + 1e-9);
  EXPECT_NEAR(physics.truth().position.y(), 0.0, 1e-6);
  EXPECT_NEAR(physics.truth().position.z(), 1.0, 0.01);
}

TEST(DronePhysics, AnExternalForceIsFeltByTheAccelerometersAndMovesTheDrone) {
  DronePhysics physics;
  physics.reset(hoverAt(1.0));
  const double m = physics.params().mass;
  const Eigen::Vector3d push(0.0, m * 1.0, 0.0);  // 1 m/s^2 to the left, held for 0.5 s
  for (int i = 0; i < 500; ++i) physics.step(0.001, attitude(), WindSample{}, push);
  EXPECT_NEAR(physics.truth().specific_force.y(), 1.0 - physics.params().linear_drag_xy * physics.truth().velocity.y(),
              0.05)
      << "a contact force is measured, as the thrust is (minus the drag it meets)";
  EXPECT_GT(physics.truth().velocity.y(), 0.4);
  EXPECT_LT(physics.truth().velocity.y(), 0.5 + 1e-9) << "drag slows it below the free body's 0.5 m/s";
  EXPECT_NEAR(physics.truth().position.x(), 0.0, 1e-6);
  EXPECT_NEAR(physics.truth().position.z(), 1.0, 0.01);
}

TEST(HandPush, TheProfileCarriesAFreeBodyExactlyTheDisplacementAndLeavesItAtRest) {
  const double mass = 0.42, duration = 1.2;
  const Eigen::Vector3d d(0.0, 1.0, 0.0);
  Eigen::Vector3d v = Eigen::Vector3d::Zero(), x = Eigen::Vector3d::Zero();
  const double h = 1e-4;
  for (double t = 0.0; t < duration + 0.5; t += h) {
    v += h * handPushForce(mass, d, duration, t + 0.5 * h) / mass;
    x += h * v;
  }
  EXPECT_NEAR(x.y(), 1.0, 1e-3);
  EXPECT_NEAR(v.norm(), 0.0, 1e-6) << "at rest after one period";
  EXPECT_NEAR(handPushForce(mass, d, duration, 0.25 * duration).y(), mass * 2.0 * M_PI / (duration * duration), 1e-9)
      << "the peak, a quarter period in";
  EXPECT_EQ(handPushForce(mass, d, duration, -0.1), Eigen::Vector3d::Zero());
  EXPECT_EQ(handPushForce(mass, d, duration, duration + 0.1), Eigen::Vector3d::Zero());
  EXPECT_EQ(handPushForce(mass, d, 0.0, 0.0), Eigen::Vector3d::Zero());
}

TEST(WindModel, GustStatisticsAndDeterminism) {
  WindParams params;
  params.mean = Eigen::Vector3d(1.0, 0, 0);
  params.gust_sigma = Eigen::Vector3d(0.5, 0.3, 0.1);
  params.gust_time_constant = 2.0;
  params.seed = 42;
  WindModel wind(params);
  const int n = 400000;  // 4000 s at 10 ms: ~2000 correlation times
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d v = wind.step(0.01).velocity - params.mean;
    sum += v;
    sum2 += v.cwiseProduct(v);
  }
  const Eigen::Vector3d mean = sum / n;
  const Eigen::Vector3d sd = (sum2 / n - mean.cwiseProduct(mean)).cwiseSqrt();
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(sd[i], params.gust_sigma[i], 0.06 * params.gust_sigma[i]) << "axis " << i;
    EXPECT_NEAR(mean[i], 0.0, 0.1 * params.gust_sigma[i]) << "axis " << i;
  }
  WindModel a(params), b(params);
  params.seed = 43;
  WindModel c(params);
  bool differs = false;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d va = a.step(0.01).velocity;
    EXPECT_EQ(va, b.step(0.01).velocity);
    differs = differs || va != c.step(0.01).velocity;
  }
  EXPECT_TRUE(differs);
  EXPECT_EQ(WindModel().step(0.01).velocity, Eigen::Vector3d::Zero()) << "still air by default";
}

// ----- FirmwareFlightControl -----------------------------------------------------------------------------------

FlightFeedback perfectFeedback(const DroneTruth& truth) {
  FlightFeedback f;
  const double yaw = truth.rollPitchYaw().z();
  const Eigen::Vector3d& v = truth.velocity;
  f.horizontal_velocity = Eigen::Vector2d(std::cos(yaw) * v.x() + std::sin(yaw) * v.y(),
                                          -std::sin(yaw) * v.x() + std::cos(yaw) * v.y());
  f.altitude = truth.on_ground ? 0.0 : truth.position.z();
  return f;
}

FlightCommand move(double roll, double pitch, double gaz, double yaw) {
  FlightCommand c;
  c.mode = FlightMode::Move;
  c.roll = roll;
  c.pitch = pitch;
  c.gaz = gaz;
  c.yaw = yaw;
  return c;
}

TEST(FirmwareFlightControl, MoveMapsPcmdFractionsWithTheSdkSigns) {
  FirmwareFlightControl control;
  FlightFeedback at_one_metre;
  at_one_metre.altitude = 1.0;
  const FirmwareLimits& l = control.limits();
  ControlReference r = control.update(0.005, move(0.5, -1.0, 0.5, 1.0), at_one_metre);
  EXPECT_EQ(r.mode, ControlReference::Mode::Attitude);
  EXPECT_DOUBLE_EQ(r.roll, 0.5 * l.euler_angle_max) << "roll > 0 banks right: REP 103 roll > 0";
  EXPECT_DOUBLE_EQ(r.pitch, l.euler_angle_max) << "pitch < 0 nose down: REP 103 pitch > 0";
  EXPECT_DOUBLE_EQ(r.climb_rate, 0.5 * l.control_vz_max);
  EXPECT_DOUBLE_EQ(r.yaw_rate, -l.control_yaw) << "yaw > 0 clockwise: REP 103 yaw rate < 0";
  r = control.update(0.005, move(3.0, 2.0, -7.0, std::nan("")), at_one_metre);
  EXPECT_DOUBLE_EQ(r.roll, l.euler_angle_max) << "fractions clamped to [-1, 1]";
  EXPECT_DOUBLE_EQ(r.pitch, -l.euler_angle_max);
  EXPECT_DOUBLE_EQ(r.climb_rate, -l.control_vz_max);
  EXPECT_DOUBLE_EQ(r.yaw_rate, 0.0);
  FlightCommand off;
  EXPECT_EQ(control.update(0.005, off, at_one_metre).mode, ControlReference::Mode::MotorsOff);
}

// Closed loop: physics + flight control on perfect feedback, or feedback with a velocity bias.
struct Loop {
  DronePhysics physics;
  FirmwareFlightControl control;
  Eigen::Vector2d velocity_bias = Eigen::Vector2d::Zero();

  void run(const FlightCommand& command, double duration, const std::function<void()>& each = nullptr) {
    for (int i = 0; i < static_cast<int>(duration / 0.005 + 0.5); ++i) {
      FlightFeedback f = perfectFeedback(physics.truth());
      f.horizontal_velocity += velocity_bias;
      physics.step(0.005, control.update(0.005, command, f));
      if (each) each();
    }
  }
};

TEST(FirmwareFlightControl, TakeOffReachesTheHoverHeightInThreeToFiveSeconds) {
  Loop loop;
  FlightCommand takeoff;
  takeoff.mode = FlightMode::TakeOff;
  double t = 0, t_complete = -1;
  loop.run(takeoff, 8.0, [&] {
    t += 0.005;
    if (t_complete < 0 && loop.control.takeOffComplete()) t_complete = t;
  });
  std::printf("[figures] take-off complete after %.2f s at %.3f m\n", t_complete, loop.physics.truth().position.z());
  EXPECT_GE(t_complete, 3.0);
  EXPECT_LE(t_complete, 5.0);
  EXPECT_NEAR(loop.physics.truth().position.z(), loop.control.params().takeoff_height, 0.05);
  EXPECT_LT(loop.physics.truth().position.head<2>().norm(), 0.01);
}

TEST(FirmwareFlightControl, LandingDescendsAtAFixedRateUntilContact) {
  Loop loop;
  loop.physics.reset(hoverAt(1.0));
  FlightCommand land;
  land.mode = FlightMode::Land;
  loop.run(land, 1.5);
  EXPECT_NEAR(loop.physics.truth().velocity.z(), -loop.control.params().landing_rate, 0.01);
  loop.run(land, 2.0);
  EXPECT_TRUE(loop.physics.truth().on_ground);
  EXPECT_EQ(loop.physics.truth().position.z(), 0.0);
}

TEST(FirmwareFlightControl, WillNotClimbAboveAltitudeMax) {
  Loop loop;
  loop.physics.reset(hoverAt(2.0));
  double highest = 0;
  loop.run(move(0, 0, 1.0, 0), 10.0, [&] { highest = std::max(highest, loop.physics.truth().position.z()); });
  EXPECT_LT(highest, loop.control.limits().altitude_max + 0.02);
  EXPECT_NEAR(loop.physics.truth().position.z(), loop.control.limits().altitude_max, 0.02);
}

TEST(FirmwareFlightControl, HoverStopsOnTrueVelocityAndDriftsOnABiasedOne) {
  Loop loop;
  DroneTruth pushed = hoverAt(1.0);
  pushed.velocity = Eigen::Vector3d(0.5, -0.3, 0);
  loop.physics.reset(pushed);
  FlightCommand hover;
  hover.mode = FlightMode::Hover;
  loop.run(hover, 10.0);
  EXPECT_LT(loop.physics.truth().velocity.norm(), 0.01) << "hover stops the drone";
  EXPECT_LT(loop.physics.truth().position.head<2>().norm(), 0.05) << "and comes back (position hold)";

  // A measured velocity biased by +5 cm/s forward: the drone holds the measurement, so it creeps backwards.
  Loop biased;
  biased.physics.reset(hoverAt(1.0));
  biased.velocity_bias = Eigen::Vector2d(0.05, 0.0);
  biased.run(hover, 20.0);
  std::printf("[figures] hover on a +0.05 m/s biased velocity: drift %.3f m in 20 s\n",
              biased.physics.truth().position.x());
  EXPECT_NEAR(biased.physics.truth().velocity.x(), -0.05, 0.005);
  EXPECT_LT(biased.physics.truth().position.x(), -0.7);
  EXPECT_GT(biased.physics.truth().position.x(), -1.1);
}

}  // namespace
}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
