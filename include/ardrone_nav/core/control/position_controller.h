/**
 * @file position_controller.h
 * @brief The position controller of method.md §7: four PIDs (x, y, z, yaw) towards a target pose in `map`, on the
 * estimator's predicted state, with the x/y errors rotated into the body frame and the result in `cmd_vel` terms.
 */
#pragma once

#include <array>

#include "ardrone_nav/core/control/pid.h"
#include "ardrone_nav/core/control/types.h"

namespace ardrone_nav {
namespace core {

/**
 * @brief The yaw gains, given per degree as tum_ardrone (and its users) state them, converted to the per-radian
 * gains the controller works with. This is the one place where that conversion happens.
 *
 * tum_ardrone computes its yaw error in degrees, so its Kp 0.05 means "0.05 of full yaw rate per degree of
 * error"; per radian that is 0.05 · 180/π ≈ 2.865.
 */
PidGains yawGainsPerDegree(double kp_per_degree, double ki_per_degree, double kd_per_degree,
                           double integral_limit = 0.0, double output_limit = 1.0);

/// Gains and limits of the four axes. The defaults are tum_ardrone's (method.md §7).
struct ControllerGains {
  /// x and y (body frame), per metre: Kp 0.5, Kd 0.35, Ki 0, output ±1. The integral cap 0.1 is tum_ardrone's.
  PidGains roll_pitch{0.5, 0.0, 0.35, 0.1, -1.0, 1.0};
  /// z, per metre: Kp 0.6, Kd 0.1, Ki 0.001, integral share ≤ 0.2; climbing up to 0.8, sinking up to 0.25 of the
  /// firmware's limits (tum_ardrone's max_gaz_rise / max_gaz_drop: the firmware sinks faster than it climbs).
  PidGains gaz{0.6, 0.001, 0.1, 0.2, -0.25, 0.8};
  /// yaw, per radian (tum_ardrone: Kp 0.05 per degree, Kd 0, Ki 0, output ±1).
  PidGains yaw = yawGainsPerDegree(0.05, 0.0, 0.0);
  /// m: an x/y error beyond this (the drone pushed or blown away) re-arms that axis's kill of its integral at the
  /// next zero crossing, as a new target does, so that what the integral gathered out there does not carry the
  /// drone past the target on its way back. 0: only new targets (tum_ardrone).
  double integral_rearm_distance = 0.0;
  /// m/s: the x/y integrals do not grow while the drone closes on the target along that body axis faster than
  /// this (they may always unwind, and grow at any speed away from the target). The integral is there for what
  /// stays when the drone has settled (a trim bias, a steady wind that holds it off the target); a 2 m leg
  /// otherwise fills it on the way and carries the drone past the target. A gust that blows the drone away is
  /// the wind the integral must learn, so the gate lets it grow then. A gate on the error instead (an integral
  /// zone) would also shut out the wind. 0: any speed (tum_ardrone).
  double integral_speed_gate = 0.0;
};

/// What the controller computed last, for status and tests.
struct ControllerDiagnostics {
  Pose4 error;          ///< target − estimate in `map` (yaw wrapped to (-pi, pi])
  double error_body_x = 0.0;  ///< the x/y error in the body frame: R_z(−yaw) · (ex, ey)
  double error_body_y = 0.0;
  PidTerms x, y, z, yaw;
  ControlCommand command;
};

/**
 * @brief Four PIDs towards one target.
 *
 * Per axis u = Kp·e + Kd·ė + Ki·∫e where ė is minus the estimated velocity (the target is fixed; differencing
 * errors would amplify the estimate's noise). The x/y error, velocity and integral are in the body frame
 * (REP 103: e_body = R_z(−yaw) e_world): the integral exists to cancel a trim bias of the drone, which turns with
 * it. Every output is limited by its gains' limits and by setMaxControl().
 *
 * The mapping to cmd_vel is direct: body x error > 0 → linear.x > 0 (tilt forward), body y error > 0 →
 * linear.y > 0 (tilt left), z error > 0 → linear.z > 0 (climb), yaw error > 0 → angular.z > 0 (turn CCW).
 */
class PositionController {
 public:
  explicit PositionController(const ControllerGains& gains = {});

  void setGains(const ControllerGains& gains);
  const ControllerGains& gains() const { return gains_; }

  /// A new target: integrals restart, and each is killed again when its error first changes sign (after 0.1 s);
  /// an x/y error beyond ControllerGains::integral_rearm_distance re-arms that kill.
  void setTarget(const Pose4& target, double now);
  void clearTarget();
  bool hasTarget() const { return has_target_; }
  const Pose4& target() const { return target_; }

  /// Caps every output to ±f (0 ≤ f ≤ 1): the flight language's setMaxControl.
  void setMaxControl(double f);
  double maxControl() const { return max_control_; }

  /// The command for this state at time `now` (s); the firmware hover when there is no target.
  ControlCommand update(const DroneState& state, double now);

  const ControllerDiagnostics& diagnostics() const { return diagnostics_; }

 private:
  ControllerGains gains_;
  Pid x_, y_, z_, yaw_;
  bool has_target_ = false;
  Pose4 target_;
  double target_set_at_ = 0.0;
  std::array<bool, 4> target_new_{};   // per axis: integral not yet killed at the first zero crossing
  std::array<double, 4> last_error_{};  // per axis (body x, body y, z, yaw)
  double last_update_ = -1.0;
  double max_control_ = 1.0;
  ControllerDiagnostics diagnostics_;
};

}  // namespace core
}  // namespace ardrone_nav
