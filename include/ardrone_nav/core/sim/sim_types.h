/**
 * @file sim_types.h
 * @brief The vocabulary shared by the simulated AR.Drone 2.0's parts: true state, firmware references, wind.
 *
 * Frames (REP 103 / REP 105): the world frame `map` has x forward (at the start heading), y left, z up, origin on
 * the floor below the start point; the body frame has x forward, y left, z up. Roll > 0 lowers the right side,
 * pitch > 0 lowers the nose, yaw > 0 turns counter-clockwise seen from above. Units are SI (m, s, rad).
 * Time is simulated time in seconds (double).
 */
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace ardrone_nav {
namespace core {
namespace sim {

/// The simulated drone's true physical state (what ground truth reports).
struct DroneTruth {
  double time = 0.0;                                       ///< s, simulated
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      ///< m, body origin in the world frame
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      ///< m/s, world frame
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< body -> world
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();       ///< rad/s, body frame
  Eigen::Vector3d specific_force = Eigen::Vector3d(0, 0, 9.80665);  ///< m/s^2, body frame (what an accelerometer feels)
  bool motors_on = false;
  bool on_ground = true;
  double battery_fraction = 1.0;                           ///< 0..1 of a full charge

  /// Roll, pitch, yaw (rad) of `orientation`, ZYX convention: R = Rz(yaw) Ry(pitch) Rx(roll).
  Eigen::Vector3d rollPitchYaw() const;
};

/**
 * @brief What the firmware's outer logic asks of its inner loops for one physics step.
 *
 * The real firmware runs attitude, climb-rate and yaw-rate loops on the navboard; these references are their
 * inputs, already scaled from the PCMD fractions by the configured limits (control:euler_angle_max,
 * control_vz_max, control_yaw).
 */
struct ControlReference {
  enum class Mode {
    MotorsOff,  ///< landed or emergency: no thrust
    Attitude,   ///< fly on the references below
  };
  Mode mode = Mode::MotorsOff;
  double roll = 0.0;        ///< rad, target roll (REP 103 sign)
  double pitch = 0.0;       ///< rad, target pitch (REP 103 sign: > 0 nose down, accelerates towards +x)
  double climb_rate = 0.0;  ///< m/s, target vertical speed (> 0 up)
  double yaw_rate = 0.0;    ///< rad/s, target yaw rate (> 0 counter-clockwise)
};

/// Air motion at the drone, world frame.
struct WindSample {
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< m/s
};

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
