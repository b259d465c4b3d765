/**
 * @file physics.h
 * @brief The simulated AR.Drone 2.0's body: a rigid body with four rotors, driven by the firmware's inner loops
 * (attitude, climb rate, yaw rate), with drag, wind and gusts, ground contact and battery drain; and the
 * firmware's outer flight control (take-off, landing, hover on the measured velocity, progressive commands).
 *
 * Every figure is anchored on docs/drone-figures.md (source keys in brackets, e.g. [PPZ-J], defined there); values with
 * no source there are marked ASSUMPTION with what they are anchored on. docs/simulator-physics.md shows the
 * arithmetic and the measured step responses.
 *
 * This model is deliberately NOT the estimator's model (method.md §6, tum's first-order c1..c8 equations): it is
 * a rigid body with thrust along the body z axis, linear (rotor-plane) and quadratic drag, second-order attitude
 * dynamics, rotor lag and saturation, so the filter meets a real model mismatch.
 *
 * Frames and signs are those of sim_types.h (REP 103: x forward, y left, z up; roll > 0 right side down,
 * pitch > 0 nose down, yaw > 0 counter-clockwise). Units SI.
 *
 * Typical use, once per 5 ms simulator tick (the lead's loop):
 * @code
 *   sensors.sample(physics.truth(), t, packet);                       // navdata fields, the firmware's estimate
 *   ControlReference ref = control.update(dt, command, sensors.feedback());
 *   physics.step(dt, ref, wind.step(dt));
 * @endcode
 */
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ardrone_nav/core/sim/sim_types.h"

namespace ardrone_nav {
namespace core {
namespace sim {

/**
 * @brief Height (world z, m) of the highest upward-facing surface below (x, y) at or under `z_from`: the floor,
 * or the top of a box or table under the point; -infinity when nothing is below (the drone then falls freely
 * and the sonar has no echo).
 *
 * The world model provides it (World::floorHeightBelow); wire it as
 * `[&w](double x, double y, double z) { return w.floorHeightBelow(x, y, z).value_or(0.0); }` (outside every
 * surface: the floor plane) or with `value_or(-std::numeric_limits<double>::infinity())`.
 */
using SurfaceHeightFn = std::function<double(double x, double y, double z_from)>;

/// A flat floor at z = 0 everywhere: the default surface.
SurfaceHeightFn flatFloor(double height = 0.0);

/**
 * @brief The configured flight limits, in SI units. Field names follow the SDK keys (and FirmwareConfig).
 * Defaults are the indoor defaults of [SDK] (drone-figures §1.2).
 */
struct FirmwareLimits {
  double euler_angle_max = 0.2094;  ///< rad, control:euler_angle_max, 12000 mdeg [SDK]
  double control_vz_max = 0.7;      ///< m/s, control:control_vz_max, 700 mm/s [SDK]
  double control_yaw = 1.745;       ///< rad/s, control:control_yaw, 100 deg/s [SDK]
  double altitude_max = 3.0;        ///< m, control:altitude_max, 3000 mm [SDK]
  double altitude_min = 0.05;       ///< m, control:altitude_min, 50 mm [SDK]
};

/**
 * @brief Parameters of the rigid body, its rotors, the firmware's inner loops, drag, ground contact, battery.
 *
 * The inner-loop gains are not AR.Drone figures (Parrot's are not published); they are chosen so that the
 * closed-loop responses match the identified ones of drone-figures §1.3 (DevKit [DK] and tum [TA]); the
 * resulting figures are measured in docs/simulator-physics.md and checked by test_sim_physics.
 */
struct PhysicsParams {
  // --- Airframe (drone-figures §1.1) ---
  double mass = 0.42;  ///< kg, indoor hull + battery [SEED] "около 420 грамм"
  /// kg m^2, principal inertia: 0.005 / 0.005 / 0.010 slug ft^2 of the paparazzi JSBSim model [PPZ-J]
  Eigen::Vector3d inertia = Eigen::Vector3d(6.78e-3, 6.78e-3, 1.36e-2);
  /// m, rotor offset along body x and y (X layout, rotors at (+-4.87 in, +-4.87 in) [PPZ-J], 0.175 m to centre)
  double rotor_offset = 0.1237;
  double max_rotor_thrust = 1.56;  ///< N per rotor, 0.35 lbf [PPZ-J] (T/W 1.52 at 0.42 kg)
  double yaw_moment_per_thrust = 0.1;  ///< N m per N of rotor thrust, reaction couple [PPZ-J]
  /// s, first-order lag of each rotor's thrust. ASSUMPTION: no AR.Drone figure; 25 ms is typical of small
  /// brushless inrunners with ~10 cm propellers at ~28000 rpm hover ([BLOG1a], AR.Drone 1).
  double motor_time_constant = 0.025;
  double gravity = 9.80665;  ///< m/s^2, standard gravity (what the accelerometers' g means)

  // --- Drag (drone-figures §1.1, §1.3) ---
  double drag_area = 0.0151;  ///< m^2, CD*A of the body on dynamic pressure, quadratic drag [PPZ-J]
  /// kg/m^3. ASSUMPTION: indoor air at about 20 degC and 100 m elevation (ISA sea level is 1.225).
  double air_density = 1.2;
  /**
   * 1/s, linear drag per unit mass on the horizontal air velocity: F = -m k v_air,xy (the rotor drag, H-force,
   * that makes a quadrotor's velocity settle at a tilt). Derived [D]: with the climb loop holding altitude the
   * steady speed V at tilt theta solves m g tan(theta) = m k V + 1/2 rho CdA V^2. Choosing
   * V(12 deg) = c2 sin(12 deg) = 17.5 * 0.2079 = 3.638 m/s (tum's effective c2 [TA]) gives
   * k = (0.8755 - 0.1199) / (0.42 * 3.638) = 0.4944 1/s; the velocity time constant is then 1/k = 2.02 s near
   * hover and 1/(k + rho CdA V / m) = 1.54 s at 3.6 m/s: within DevKit's 1.50-2.18 s [DK], around tum's
   * 1.72 s [TA]. Applied in the world's horizontal plane rather than the rotor plane: the rotor-plane form has a
   * vertical component (k V sin(theta)) that the firmware's altitude hold cancels anyway, and the horizontal
   * balance is the same. ASSUMPTION on the form; the value is derived as above.
   */
  double linear_drag_xy = 0.4944;
  /// 1/s, linear drag on the vertical air velocity. 0: vertical damping comes from the quadratic term and the
  /// climb loop. ASSUMPTION (no figure).
  double linear_drag_z = 0.0;

  // --- Firmware inner loops (drone-figures §1.3) ---
  /**
   * rad/s, natural frequency of the attitude loop (PD on roll/pitch to torque). With attitude_damping 0.8 and
   * the rotor lag, a tilt step rises 10-90 % in 0.20 s and settles within 5 % in 0.30 s with < 1 % overshoot:
   * DevKit's identified roll rise 0.20 s (pitch 0.17 s) [DK]; tum's first-order tilt tau 0.10-0.14 s gives a
   * rise of 2.2 tau = 0.22-0.31 s and 5 % settling of 3 tau = 0.30-0.42 s [TA]. DevKit's 35-49 % overshoot
   * and 1.2-1.8 s settling come with a numerator zero and DC gains that disagree with the default limits
   * (drone-figures §1.3 caveats); ASSUMPTION: the firmware's tilt response is well damped, as tum's fit says.
   */
  double attitude_natural_frequency = 10.0;
  double attitude_damping = 0.8;  ///< 1, damping ratio of the attitude PD (see attitude_natural_frequency)
  /// 1/s, yaw-rate loop gain (torque = Izz k (r_ref - r)): time constant ~0.1 s with the rotor lag, as tum's
  /// code constructor c5 = 10 [TA]; DevKit identifies a near-integrator (no visible lag) [DK].
  double yaw_rate_gain = 12.0;
  /// 1/s, climb-rate loop gain (vertical acceleration per m/s of climb-rate error): vertical speed time constant
  /// ~0.19 s with the rotor lag, DevKit's identified 0.17 s [DK]. tum's fitted 0.71-1.25 s [TA] is a filter
  /// prediction constant (fitted on sonar-derived speeds, which lag); set 0.8 to reproduce it instead.
  double climb_rate_gain = 6.0;

  // --- Ground contact ---
  /// m, height of the body origin above the surface when resting. 0: the body origin is the hull's bottom (the
  /// sonar's plane), so truth z over a flat floor equals the sonar altitude. ASSUMPTION.
  double ground_clearance = 0.0;
  /// m, a surface that rises by more than this under the drone between two steps is a wall (the drone is
  /// stopped horizontally); a smaller rise lifts it onto the surface.
  double step_tolerance = 0.05;

  // --- Battery (drone-figures §1.1) ---
  double battery_capacity_mah = 1000.0;  ///< mAh, 3S LiPo 11.1 V [REV] (informational: drain is time based)
  /// s of hover from full to the low-battery threshold: the "10-12 min" flight time of [REV], middle value.
  double hover_flight_time = 660.0;
  /// Fraction of full charge below which the battery is low (state bit 15, take-off refused). ASSUMPTION: 20 %,
  /// the usual LiPo reserve (Parrot's vbat_min 9.0 V [CAT] and paparazzi's low 9.7 V [PPZ-A] are voltages).
  double low_battery_fraction = 0.2;
  /// Drain scales as (total thrust / hover thrust)^this: momentum theory, rotor power ~ T^1.5. [D]
  double drain_thrust_exponent = 1.5;
  /// Fraction of the hover drain while the motors turn with little thrust (idle on the ground). ASSUMPTION.
  double idle_drain_fraction = 0.2;

  // --- Integration ---
  double internal_step = 1e-3;  ///< s, fixed internal step (semi-implicit Euler)
};

/// Thrust and torques of one physics step, for navdata's pwm option and for tests.
struct RotorState {
  /// N, thrust of each rotor: 0 front-left (CW), 1 front-right (CCW), 2 rear-right (CW), 3 rear-left (CCW).
  /// Front-right/rear-left turn counter-clockwise as [PPZ-J]'s NE/SW.
  std::array<double, 4> thrust{};
  std::array<double, 4> command{};  ///< N, what the mixer asked (after saturation, before the rotor lag)
  bool saturated = false;           ///< the mixer clipped a rotor this step
};

/**
 * @brief The rigid body of an AR.Drone 2.0 and its firmware's inner loops.
 *
 * step() integrates with a fixed internal step (PhysicsParams::internal_step, semi-implicit Euler: angular and
 * linear velocity first, then attitude and position from the new velocities), splitting dt into equal substeps.
 * The references are clamped to the limits set with setLimits() (the firmware never exceeds its configured
 * tilt, climb rate or yaw rate). Deterministic: no randomness in here (gusts come from WindModel).
 */
class DronePhysics {
 public:
  explicit DronePhysics(const PhysicsParams& params = PhysicsParams{});

  /// Advances by dt seconds with the references, the wind and an external force held constant over dt.
  /// `external_force` (N, world frame) is a contact force on the airframe (a hand's push): the accelerometers
  /// feel it, as they feel the thrust.
  void step(double dt, const ControlReference& reference, const WindSample& wind = WindSample{},
            const Eigen::Vector3d& external_force = Eigen::Vector3d::Zero());

  /// The true state after the last step.
  const DroneTruth& truth() const { return truth_; }

  /**
   * @brief Restarts from `state`. A state with motors on and off the ground starts in trimmed hover: rotor
   * thrusts balance gravity, the loops' memory is cleared. A state below the surface is lifted onto it.
   */
  void reset(const DroneTruth& state);

  /// Limits the references (tilt, climb rate, yaw rate; the altitude limits are FirmwareFlightControl's).
  void setLimits(const FirmwareLimits& limits) { limits_ = limits; }
  const FirmwareLimits& limits() const { return limits_; }
  void setEulerAngleMax(double rad) { limits_.euler_angle_max = rad; }
  void setClimbRateMax(double m_per_s) { limits_.control_vz_max = m_per_s; }
  void setYawRateMax(double rad_per_s) { limits_.control_yaw = rad_per_s; }

  /// The surface below the drone (default: flatFloor()).
  void setSurfaceHeight(SurfaceHeightFn surface) { surface_ = std::move(surface); }
  /// World z of the surface below the drone now (through the surface function).
  double surfaceBelow() const;

  const PhysicsParams& params() const { return params_; }
  const RotorState& rotors() const { return rotors_; }
  /// N, thrust of one rotor in trimmed level hover: m g / 4.
  double hoverRotorThrust() const { return params_.mass * params_.gravity / 4.0; }
  /// Battery below PhysicsParams::low_battery_fraction.
  bool batteryLow() const { return truth_.battery_fraction < params_.low_battery_fraction; }
  /// Fraction per second the battery drains in trimmed hover.
  double hoverDrainRate() const { return (1.0 - params_.low_battery_fraction) / params_.hover_flight_time; }

 private:
  void substep(double h, const ControlReference& reference, const WindSample& wind,
               const Eigen::Vector3d& external_force);
  void mix(double collective, const Eigen::Vector3d& torque);
  void rest(double surface);

  PhysicsParams params_;
  FirmwareLimits limits_;
  SurfaceHeightFn surface_;
  DroneTruth truth_;
  RotorState rotors_;
};

/**
 * @brief The force of a hand's push, `elapsed` s into it (N, world frame): one sine period over `duration`,
 * F = mass (2 pi |d| / T^2) sin(2 pi elapsed / T) d/|d|, which would carry a free body of that mass exactly
 * `displacement` and leave it at rest (zero outside 0..duration).
 */
Eigen::Vector3d handPushForce(double mass, const Eigen::Vector3d& displacement, double duration, double elapsed);

/// Mean wind and Gauss-Markov (first-order, Dryden-like) gusts, world frame.
struct WindParams {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();        ///< m/s. Default: still air indoors.
  /// m/s, stationary standard deviation of the gusts per world axis. ASSUMPTION when used (no AR.Drone
  /// figure; the seed's outdoor test was in "light wind", method.md §8).
  Eigen::Vector3d gust_sigma = Eigen::Vector3d::Zero();
  /// s, correlation time of the gusts (Dryden's L/V, e.g. 10 m / 5 m/s = 2 s). ASSUMPTION.
  double gust_time_constant = 2.0;
  std::uint64_t seed = 1;  ///< the gusts are a deterministic function of the seed and the step sequence
};

/**
 * @brief Wind at the drone: mean + per-axis Gauss-Markov gusts, discretised exactly
 * (g <- e^{-dt/tau} g + sigma sqrt(1 - e^{-2 dt/tau}) N(0,1)), so the statistics do not depend on the step.
 */
class WindModel {
 public:
  explicit WindModel(const WindParams& params = WindParams{});
  /// Advances by dt and returns the new wind.
  const WindSample& step(double dt);
  const WindSample& current() const { return current_; }
  /// Back to the initial state for the same seed (gusts drawn from their stationary distribution).
  void reset();
  const WindParams& params() const { return params_; }

 private:
  WindParams params_;
  std::mt19937_64 rng_;
  Eigen::Vector3d gust_ = Eigen::Vector3d::Zero();
  WindSample current_;
};

/// What the firmware's flight control is asked to do (one-to-one with the firmware's flight demand).
enum class FlightMode {
  MotorsOff,  ///< landed or emergency: no thrust
  TakeOff,    ///< the autonomous take-off manoeuvre
  Land,       ///< the autonomous landing: descend at a fixed rate until contact
  Hover,      ///< PCMD flag 0 (or the lost-com hover): hold position on the measured velocity
  Move,       ///< progressive PCMD: the fractions below
};

/// A flight demand: mode plus, for Move, the PCMD fractions in [-1, 1] (clamped here) with the SDK's signs.
struct FlightCommand {
  FlightMode mode = FlightMode::MotorsOff;
  double roll = 0.0;   ///< > 0 banks right (REP 103 roll > 0), fraction of euler_angle_max
  double pitch = 0.0;  ///< < 0 nose down = forward (REP 103 pitch > 0), fraction of euler_angle_max
  double gaz = 0.0;    ///< > 0 climbs, fraction of control_vz_max
  double yaw = 0.0;    ///< > 0 turns clockwise (REP 103 yaw rate < 0), fraction of control_yaw
};

/// What the firmware's controllers see: its own (measured, noisy, biased) estimate, from SensorModel.
struct FlightFeedback {
  /// m/s, horizontal velocity in the heading frame (REP 103: x forward, y left), from the bottom camera
  Eigen::Vector2d horizontal_velocity = Eigen::Vector2d::Zero();
  double altitude = 0.0;  ///< m, the firmware's altitude (sonar; barometer out of sonar range)
};

/// Parameters of the firmware's outer flight control. Parrot's are not published: all ASSUMPTION, anchored as noted.
struct FlightControlParams {
  /**
   * rad per m/s: hover tilt per unit of measured velocity. With the velocity dynamics v' = g theta - k v
   * (k = 0.494), g * 0.15 + k = 1.97 1/s: the hover loop damps drift with tau ~0.5 s. ASSUMPTION.
   */
  double hover_velocity_gain = 0.15;
  /// rad per m: hover tilt per metre of integrated measured velocity (position hold on the bottom camera,
  /// so it drifts with the velocity bias). omega_n = sqrt(g * 0.2) = 1.4 rad/s, damping ~0.7. ASSUMPTION.
  double hover_position_gain = 0.2;
  /// m, clamp of the integrated velocity (anti-windup); the SDK's control:hovering_range is 1000 [SDK].
  double hovering_range = 1.0;
  /// m, height of the hover the take-off ends in: "hovers at ~0.8-1 m after ~3-5 s" (drone-figures §1.4,
  /// [U]: no source read). ASSUMPTION.
  double takeoff_height = 0.9;
  double takeoff_spinup_time = 0.5;    ///< s, motors spin up on the ground before the climb. ASSUMPTION.
  double takeoff_climb_rate = 0.5;     ///< m/s, climb rate of the take-off. ASSUMPTION.
  double takeoff_height_gain = 1.5;    ///< 1/s, climb rate per metre short of takeoff_height near the end
  double takeoff_tolerance = 0.05;     ///< m, the take-off is complete within this of takeoff_height
  double takeoff_settle_time = 0.5;    ///< s, held within tolerance before reporting completion
  /// m/s, descent rate of the landing manoeuvre; 1 m takes ~2.5 s. ASSUMPTION (no landing profile found,
  /// drone-figures §6.4; tum_simulator lands on thrust x0.8 [TS]).
  double landing_rate = 0.4;
  /// 1/s, climb rate per metre beyond altitude_max / altitude_min (the firmware will not leave the band).
  double altitude_limit_gain = 2.0;
};

/**
 * @brief The firmware's outer flight control: turns a flight demand and the firmware's measured state into the
 * inner loops' references.
 *
 * - Move: roll = +roll euler_angle_max, pitch = -pitch euler_angle_max, climb = gaz control_vz_max,
 *   yaw rate = -yaw control_yaw (method.md §3), PCMD fractions clamped to [-1, 1].
 * - Hover: a velocity-and-position hold on the MEASURED velocity (bottom camera, or the drag model when the
 *   texture is too poor): it drifts as the measurement's bias integrates, like the real drone. Climb 0, yaw 0.
 * - TakeOff: spin up, climb to takeoff_height on the measured altitude while holding horizontally; then
 *   takeOffComplete() (the firmware then switches to Hover).
 * - Land: descend at landing_rate holding horizontally until contact (the firmware then cuts the motors).
 * - In Move and Hover the firmware will not climb above altitude_max nor descend below altitude_min (measured).
 */
class FirmwareFlightControl {
 public:
  explicit FirmwareFlightControl(const FlightControlParams& params = FlightControlParams{});

  /// The references for the next dt seconds.
  ControlReference update(double dt, const FlightCommand& command, const FlightFeedback& measured);

  void setLimits(const FirmwareLimits& limits) { limits_ = limits; }
  const FirmwareLimits& limits() const { return limits_; }
  const FlightControlParams& params() const { return params_; }

  /// The take-off manoeuvre reached its hover (stays true until the mode leaves TakeOff).
  bool takeOffComplete() const { return takeoff_complete_; }
  /// m, the hover loop's integrated measured velocity (heading frame): what it believes it has drifted.
  const Eigen::Vector2d& hoverDisplacement() const { return hover_integral_; }
  void reset();

 private:
  void holdPosition(double dt, const FlightFeedback& measured, ControlReference& ref);
  double limitClimb(double climb, double altitude) const;

  FlightControlParams params_;
  FirmwareLimits limits_;
  FlightMode last_mode_ = FlightMode::MotorsOff;
  double mode_time_ = 0.0;  // s in the current mode
  bool takeoff_complete_ = false;
  double takeoff_settled_ = 0.0;  // s within tolerance of the take-off height
  Eigen::Vector2d hover_integral_ = Eigen::Vector2d::Zero();
};

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
