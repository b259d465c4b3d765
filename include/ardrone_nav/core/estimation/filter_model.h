/**
 * @file filter_model.h
 * @brief The state estimator's models (docs/method.md §3, §4, §6) in REP 103: the 10-state prediction
 * model with the constants c1..c8, the navdata observation model and the visual pose observation model, each
 * with its analytic Jacobian. ROS-free, Eigen only; every function is pure (no state), so the tests can check
 * each Jacobian against numeric differentiation and each step against the model equations.
 *
 * State (REP 103, SI units): x = (x, y, z, vx, vy, vz, roll, pitch, yaw, yaw_rate) with position and velocity in
 * the world frame `map` (x forward at initialisation, y left, z up), roll > 0 right side down, pitch > 0 nose
 * down, yaw counter-clockwise in (-pi, pi]. The constants c4 and c6 are kept in degrees, as method.md and tum
 * state them; ModelConstants converts them in one place (tiltGain(), yawRateGain()).
 *
 * Continuous model (method.md §6; R = Rz(yaw) Ry(pitch) Rx(roll), the body-to-world rotation):
 * @code
 *   d vx/dt = c1 (c2 R13 - vx)          d vy/dt = c1 (c2 R23 - vy)          d vz/dt = c7 (vz_target - vz)
 *   d roll/dt = c3 (roll_target - roll) d pitch/dt = c3 (pitch_target - pitch)
 *   d yaw_rate/dt = c5 (yaw_rate_target - yaw_rate)
 *   roll_target  = -c4 clamp(u.linear_y)     (cmd_vel linear.y > 0 tilts left: roll < 0)
 *   pitch_target = +c4 clamp(u.linear_x)     (cmd_vel linear.x > 0 tilts forward: pitch > 0)
 *   yaw_rate_target = c6 u.angular_z         (counter-clockwise)
 *   vz_target = c8 u.linear_z (x descent_factor when u.linear_z < 0)
 * @endcode
 * Discretised per step h (<= max_step): positions x += h v + h^2/2 a, velocities v += h a, first-order states
 * s += h c (target - s), yaw += h r + h^2/2 r_dot. The model is tum_ardrone's (predictInternal) in REP 103 form.
 */
#pragma once

#include <Eigen/Core>

namespace ardrone_nav {
namespace core {
namespace estimation {

/// Number of filter states.
constexpr int kStateSize = 10;

/// Indices into the state vector.
enum StateIndex : int {
  kX = 0,
  kY = 1,
  kZ = 2,
  kVx = 3,
  kVy = 4,
  kVz = 5,
  kRoll = 6,
  kPitch = 7,
  kYaw = 8,
  kYawRate = 9,
};

using StateVector = Eigen::Matrix<double, kStateSize, 1>;
using StateMatrix = Eigen::Matrix<double, kStateSize, kStateSize>;

constexpr double kPiValue = 3.14159265358979323846;
constexpr double kDegToRad = kPiValue / 180.0;
constexpr double kRadToDeg = 180.0 / kPiValue;

/// An angle wrapped to (-pi, pi]; non-finite input is returned unchanged (the caller rejects it).
double wrapAngle(double angle);

/**
 * @brief The constants of the prediction model (method.md §6).
 *
 * Defaults follow from the drone's configured limits (fromLimits()): the steady-state gains c4, c6, c8 are the
 * tilt per unit command (euler_angle_max), the yaw rate per unit command (control_yaw) and the climb rate per
 * unit command (control_vz_max); the rates c1, c3, c5, c7 and the speed gain c2 are tum_ardrone's fitted values,
 * to be re-fitted per drone (ModelCalibration and the calibrate_model tool, docs/calibration.md).
 *
 * | constant | meaning | default | [tum] fitted |
 * |---|---|---|---|
 * | c1 | 1/s, horizontal drag rate | 0.58 | 0.58 |
 * | c2 | m/s, steady horizontal speed per unit of R13 / R23 (c1 c2 ~ g) | 17.5 | 17.5 |
 * | c3 | 1/s, roll/pitch response rate | 7 | 7 |
 * | c4 | deg per unit tilt command (steady-state tilt) | euler_angle_max = 12 | 24 (with a 0.5 clamp) |
 * | c5 | 1/s, yaw-rate response rate | 25 | 25 |
 * | c6 | deg/s per unit yaw command (steady-state yaw rate) | control_yaw = 100 | 90 |
 * | c7 | 1/s, climb-rate response rate | 0.8 | 0.8 |
 * | c8 | m/s per unit gaz (steady-state climb rate) | control_vz_max = 0.7 | 0.6 |
 */
struct ModelConstants {
  double c1 = 0.58;
  double c2 = 17.5;
  double c3 = 7.0;
  double c4 = 12.0;   ///< deg per unit command
  double c5 = 25.0;
  double c6 = 100.0;  ///< deg/s per unit command
  double c7 = 0.8;
  double c8 = 0.7;    ///< m/s per unit command
  /// |tilt command| used by the model is clamped to this ([tum]: 0.5, which with its c4 = 24 gives 12 deg).
  double tilt_command_clamp = 1.0;
  /// Negative gaz is multiplied by this ([tum]: 2, "negative gaz counts double"; the firmware's limit is
  /// symmetric, so 1 by default).
  double descent_factor = 1.0;

  /// The defaults for a drone's configured limits (SI: rad, m/s, rad/s).
  static ModelConstants fromLimits(double euler_angle_max, double control_vz_max, double control_yaw);
  /// tum_ardrone's fitted constants with its command clamp and descent factor (method.md §6), for comparison.
  static ModelConstants tumFitted();

  /// rad of steady-state tilt per unit command.
  double tiltGain() const { return c4 * kDegToRad; }
  /// rad/s of steady-state yaw rate per unit command.
  double yawRateGain() const { return c6 * kDegToRad; }
  /// A message naming the first constant that is not finite or out of its range, empty when all are valid.
  const char* invalidReason() const;
};

/// A command as the model takes it: cmd_vel in REP 103 terms (method.md §3), each in [-1, 1].
struct ControlInput {
  double linear_x = 0.0;   ///< > 0 tilts forward (pitch > 0)
  double linear_y = 0.0;   ///< > 0 tilts left (roll < 0)
  double linear_z = 0.0;   ///< > 0 climbs
  double angular_z = 0.0;  ///< > 0 turns counter-clockwise
};

/// The model's targets for a command: what the first-order states tend to.
struct ControlTargets {
  double roll = 0.0;       ///< rad
  double pitch = 0.0;      ///< rad
  double yaw_rate = 0.0;   ///< rad/s
  double climb_rate = 0.0; ///< m/s
};
ControlTargets controlTargets(const ControlInput& u, const ModelConstants& c);

/// The horizontal components (R13, R23) of the body z axis in the world frame, and their partial derivatives
/// with respect to roll, pitch and yaw.
struct ThrustDirection {
  double r13 = 0.0, r23 = 0.0;
  double dr13_droll = 0.0, dr13_dpitch = 0.0, dr13_dyaw = 0.0;
  double dr23_droll = 0.0, dr23_dpitch = 0.0, dr23_dyaw = 0.0;
};
ThrustDirection thrustDirection(double roll, double pitch, double yaw);

/**
 * @brief Process noise as continuous white-noise spectral densities, so that the covariance growth does not
 * depend on the step: acceleration noise on x/y and z (m^2/s^3), roll/pitch rate noise (rad^2/s), yaw
 * acceleration noise (rad^2/s^3). A double integrator with density q gets Q = q [h^3/3, h^2/2; h^2/2, h].
 */
struct ProcessNoise {
  double acceleration_xy = 0.5;   ///< m^2/s^3
  double acceleration_z = 0.5;    ///< m^2/s^3
  double attitude_rate = 0.05;    ///< rad^2/s (roll and pitch)
  double yaw_acceleration = 1.0;  ///< rad^2/s^3
};

/// One prediction step of length h (s, >= 0) with the command u: the discretised model above. Yaw is wrapped.
StateVector predictStep(const StateVector& x, const ControlInput& u, double h, const ModelConstants& c);
/// The Jacobian of predictStep() with respect to the state (u and h fixed).
StateMatrix predictJacobian(const StateVector& x, const ControlInput& u, double h, const ModelConstants& c);
/// The process noise covariance of one step of length h.
StateMatrix processNoiseCovariance(double h, const ProcessNoise& q);
/// Adds processNoiseCovariance(h, q) to P without forming the dense matrix (the filter's hot path).
void addProcessNoise(StateMatrix& P, double h, const ProcessNoise& q);
/// P <- F P F^T for the sparse F of predictJacobian(), the filter's hot path (same result as the dense product
/// up to rounding).
void propagateCovariance(StateMatrix& P, const StateMatrix& F);

/// Number of navdata observation components.
constexpr int kNavdataObservationSize = 7;
/// Components of the navdata observation h_I.
enum NavdataComponent : int {
  kObsVxBody = 0,   ///< m/s, heading-frame forward velocity:  vx cos(yaw) + vy sin(yaw)
  kObsVyBody = 1,   ///< m/s, heading-frame left velocity:    -vx sin(yaw) + vy cos(yaw)
  kObsVz = 2,       ///< m/s, vertical velocity
  kObsRoll = 3,     ///< rad
  kObsPitch = 4,    ///< rad
  kObsHeight = 5,   ///< m, z (the sonar altitude against its baseline)
  kObsYaw = 6,      ///< rad, yaw (the navdata yaw against its baseline)
};
using NavdataObservation = Eigen::Matrix<double, kNavdataObservationSize, 1>;
using NavdataJacobian = Eigen::Matrix<double, kNavdataObservationSize, kStateSize>;

/// h_I(x) of method.md §4, repaired (altitude and yaw as positions).
NavdataObservation navdataObservation(const StateVector& x);
/// dh_I/dx.
NavdataJacobian navdataJacobian(const StateVector& x);

/// Number of visual observation components: position then roll, pitch, yaw of the body in the world frame.
constexpr int kVisualObservationSize = 6;
using VisualObservation = Eigen::Matrix<double, kVisualObservationSize, 1>;
using VisualJacobian = Eigen::Matrix<double, kVisualObservationSize, kStateSize>;
/// h_P(x) = (x, y, z, roll, pitch, yaw).
VisualObservation visualObservation(const StateVector& x);
/// dh_P/dx (a selection).
VisualJacobian visualJacobian(const StateVector& x);

/**
 * @brief The quantile of the chi-square distribution with `dof` degrees of freedom at probability p (0 < p < 1):
 * the Mahalanobis gate's threshold. Accurate to ~1e-10 (bisection on the regularised incomplete gamma function).
 */
double chiSquareQuantile(double p, int dof);

}  // namespace estimation
}  // namespace core
}  // namespace ardrone_nav
