/**
 * @file types.h
 * @brief The quantities the autopilot works with, all in REP 103 (`map`: x forward at initialisation, y left,
 * z up; yaw counter-clockwise, radians): a pose with yaw, the estimator's state, and the command that becomes
 * `cmd_vel`.
 */
#pragma once

#include <cmath>

namespace ardrone_nav {
namespace core {

/// Wraps an angle (rad) into (-pi, pi].
inline double wrapAngle(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // [-pi, pi]
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

/// A position with a heading in the `map` frame: metres and radians (REP 103).
struct Pose4 {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double yaw = 0.0;  ///< rad, counter-clockwise seen from above
};

/// The estimator's (predicted) state, in the `map` frame.
struct DroneState {
  double stamp = 0.0;  ///< s, the time the state is valid for
  Pose4 pose;
  double vx = 0.0;  ///< m/s, world frame
  double vy = 0.0;  ///< m/s, world frame
  double vz = 0.0;  ///< m/s
  double yaw_rate = 0.0;  ///< rad/s, counter-clockwise
};

/**
 * @brief One control command in `cmd_vel` terms, which are REP 103 terms (method.md §3): each field a fraction
 * in [-1, 1] of the firmware's limit.
 *
 * All four zero is the firmware hover (PCMD flag 0): the drone holds itself on its bottom camera.
 */
struct ControlCommand {
  double linear_x = 0.0;   ///< > 0 tilts forward (pitch fraction of euler_angle_max)
  double linear_y = 0.0;   ///< > 0 tilts left (roll fraction)
  double linear_z = 0.0;   ///< > 0 climbs (fraction of control_vz_max)
  double angular_z = 0.0;  ///< > 0 turns counter-clockwise (fraction of control_yaw)

  bool isHover() const { return linear_x == 0.0 && linear_y == 0.0 && linear_z == 0.0 && angular_z == 0.0; }
  static ControlCommand hover() { return {}; }
};

/// What the drone's firmware says it is doing (navdata control state), as far as the autopilot cares.
enum class FlightState {
  Unknown,    ///< no navdata (yet)
  Landed,     ///< on the ground, motors off (also: init, default)
  TakingOff,
  Flying,     ///< flying or hovering
  Landing,
  Emergency,  ///< motors cut
};

/// A printable name ("unknown", "landed", ...).
const char* toString(FlightState state);

/// True when the drone may be in the air (anything but landed; unknown counts as airborne, to be safe).
inline bool mayBeAirborne(FlightState s) { return s != FlightState::Landed && s != FlightState::Emergency; }

}  // namespace core
}  // namespace ardrone_nav
