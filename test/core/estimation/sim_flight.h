// The simulated AR.Drone 2.0's core classes flown directly, without sockets or ROS: the firmware's flight
// control, the rigid-body physics and the sensors, stepped at the navboard's 5 ms as sim::Simulator::tick()
// does. For the estimator's tests on the simulator's motion (scale experiments, model calibration).
#pragma once

#include <cmath>

#include "ardrone_nav/core/driver/dead_reckoning.h"
#include "ardrone_nav/core/estimation/state_estimator.h"
#include "ardrone_nav/core/protocol/navdata.h"
#include "ardrone_nav/core/sim/camera_renderer.h"
#include "ardrone_nav/core/sim/physics.h"
#include "ardrone_nav/core/sim/sensors.h"

namespace ardrone_nav {
namespace core {
namespace estimation {
namespace testing {

class SimFlight {
 public:
  static constexpr double kTick = 0.005;

  explicit SimFlight(std::uint64_t seed) : sensors_(sensorParams(seed)) {
    physics_.setLimits(sim::FirmwareLimits{});
    control_.setLimits(sim::FirmwareLimits{});
  }

  /// One 5 ms tick with the flight demand `command`.
  void step(const sim::FlightCommand& command) {
    const sim::ControlReference ref = control_.update(kTick, command, sensors_.feedback());
    const sim::WindSample wind = wind_.step(kTick);
    physics_.step(kTick, ref, wind);
    t_ += kTick;
    sensors_.sample(physics_.truth(), t_, sim::makeSampleContext(physics_, ref, wind), packet_);
  }

  /// Takes off and hovers until `hover` s after the take-off completed.
  void takeOff(double hover, StateEstimator* est) {
    sim::FlightCommand cmd;
    cmd.mode = sim::FlightMode::TakeOff;
    for (int i = 0; i < 4000 && !control_.takeOffComplete(); ++i) {
      step(cmd);
      if (est) est->addNavdata(navdata());
    }
    cmd.mode = sim::FlightMode::Hover;
    for (int i = 0; i < static_cast<int>(hover / kTick); ++i) {
      step(cmd);
      if (est) est->addNavdata(navdata());
    }
  }

  /// The navdata of the last tick as the driver publishes it (wire units through units.h, ardrone_autonomy
  /// signs), stamped at its sample time.
  NavdataMeasurement navdata() const {
    const DeadReckoningInput in = deadReckoningInput(packet_, t_);
    NavdataMeasurement m;
    m.stamp = t_;
    m.roll = in.roll;
    m.pitch = in.pitch;
    m.yaw = in.yaw;
    m.vx = in.vx;
    m.vy = in.vy;
    m.vz = in.vz;
    m.altitude = in.altitude;
    m.velocity_from_vision = sensors_.readings().vision_valid;
    return m;
  }

  /// world <- camera optical frame of the front camera now.
  Eigen::Isometry3d cameraPose() const {
    Eigen::Isometry3d world_body = Eigen::Isometry3d::Identity();
    world_body.linear() = physics_.truth().orientation.toRotationMatrix();
    world_body.translation() = physics_.truth().position;
    return world_body * sim::CameraRendererConfig::ardroneFront().body_from_camera;
  }

  double time() const { return t_; }
  const sim::DroneTruth& truth() const { return physics_.truth(); }
  const sim::SensorModel& sensors() const { return sensors_; }

  /// A PCMD demand (the SDK's fractions) from cmd_vel terms (method.md §3: roll = -linear.y, pitch =
  /// -linear.x, gaz = linear.z, yaw = -angular.z); all zero is the firmware's hover, as the driver sends it.
  static sim::FlightCommand fromCmdVel(const ControlInput& u) {
    sim::FlightCommand c;
    const bool hover = u.linear_x == 0.0 && u.linear_y == 0.0 && u.linear_z == 0.0 && u.angular_z == 0.0;
    c.mode = hover ? sim::FlightMode::Hover : sim::FlightMode::Move;
    c.roll = -u.linear_y;
    c.pitch = -u.linear_x;
    c.gaz = u.linear_z;
    c.yaw = -u.angular_z;
    return c;
  }

 private:
  static sim::SensorParams sensorParams(std::uint64_t seed) {
    sim::SensorParams p;
    p.seed = seed;
    return p;
  }

  sim::DronePhysics physics_;
  sim::FirmwareFlightControl control_;
  sim::SensorModel sensors_;
  sim::WindModel wind_;
  NavdataPacket packet_;
  double t_ = 0.0;
};

}  // namespace testing
}  // namespace estimation
}  // namespace core
}  // namespace ardrone_nav
