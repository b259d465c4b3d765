#include "ardrone_nav/core/sim/physics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ardrone_nav {
namespace core {
namespace sim {

namespace {

// Rotor layout (RotorState): 0 front-left, 1 front-right, 2 rear-right, 3 rear-left. Signs of each rotor's
// contribution to the roll torque (its y position), the pitch torque (minus its x position) and the yaw torque
// (+1 for the clockwise rotors, whose reaction turns the body counter-clockwise).
constexpr std::array<double, 4> kRollSign = {+1.0, -1.0, -1.0, +1.0};
constexpr std::array<double, 4> kPitchSign = {-1.0, -1.0, +1.0, +1.0};
constexpr std::array<double, 4> kYawSign = {+1.0, -1.0, +1.0, -1.0};

Eigen::Quaterniond yawOnly(double yaw) { return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())); }

double clampSym(double v, double limit) { return std::clamp(v, -std::abs(limit), std::abs(limit)); }

}  // namespace

SurfaceHeightFn flatFloor(double height) {
  return [height](double, double, double) { return height; };
}

// ----- DronePhysics ----------------------------------------------------------------------------------------------

DronePhysics::DronePhysics(const PhysicsParams& params) : params_(params), surface_(flatFloor()) {
  reset(DroneTruth{});
}

double DronePhysics::surfaceBelow() const {
  const Eigen::Vector3d& p = truth_.position;
  return surface_(p.x(), p.y(), p.z() - params_.ground_clearance + params_.step_tolerance);
}

void DronePhysics::reset(const DroneTruth& state) {
  truth_ = state;
  truth_.orientation.normalize();
  rotors_ = RotorState{};
  const double surface = surfaceBelow();
  if (truth_.position.z() - params_.ground_clearance <= surface) {
    truth_.on_ground = true;
  }
  if (truth_.on_ground) {
    rest(surface);
  } else if (truth_.motors_on) {
    // Trimmed hover: each rotor carries a quarter of the weight (tilted: the climb loop's share of it).
    const double tilt_factor = std::max(0.5, truth_.orientation.toRotationMatrix()(2, 2));
    rotors_.thrust.fill(hoverRotorThrust() / tilt_factor);
    rotors_.command = rotors_.thrust;
  }
  if (truth_.on_ground) {
    truth_.specific_force = truth_.orientation.conjugate() * Eigen::Vector3d(0, 0, params_.gravity);  // normal force
  } else if (!truth_.motors_on) {
    truth_.specific_force.setZero();  // free fall
  } else {
    truth_.specific_force = Eigen::Vector3d(0, 0, 4.0 * rotors_.thrust[0] / params_.mass);
  }
}

void DronePhysics::rest(double surface) {
  // Resting on a surface: level (keep the heading), no motion. Friction stops the horizontal velocity too.
  truth_.position.z() = surface + params_.ground_clearance;
  truth_.velocity.setZero();
  truth_.angular_velocity.setZero();
  truth_.orientation = yawOnly(truth_.rollPitchYaw().z());
  truth_.on_ground = true;
}

void DronePhysics::step(double dt, const ControlReference& reference, const WindSample& wind,
                       const Eigen::Vector3d& external_force) {
  if (!(dt > 0.0)) return;
  const int n = std::max(1, static_cast<int>(std::ceil(dt / params_.internal_step - 1e-9)));
  const double h = dt / n;
  for (int i = 0; i < n; ++i) substep(h, reference, wind, external_force);
}

void DronePhysics::mix(double collective, const Eigen::Vector3d& torque) {
  // Roll/pitch and collective first; the yaw differential gets what headroom is left (the firmware keeps the
  // drone level before it keeps it turning).
  const double a = params_.rotor_offset;
  const double t_max = params_.max_rotor_thrust;
  std::array<double, 4> base{};
  rotors_.saturated = false;
  double headroom = t_max;
  for (int i = 0; i < 4; ++i) {
    const double b =
        collective / 4.0 + kRollSign[i] * torque.x() / (4.0 * a) + kPitchSign[i] * torque.y() / (4.0 * a);
    base[i] = std::clamp(b, 0.0, t_max);
    if (base[i] != b) rotors_.saturated = true;
    headroom = std::min({headroom, t_max - base[i], base[i]});
  }
  const double yaw_wanted = torque.z() / (4.0 * params_.yaw_moment_per_thrust);
  const double yaw = clampSym(yaw_wanted, headroom);
  if (yaw != yaw_wanted) rotors_.saturated = true;
  for (int i = 0; i < 4; ++i) rotors_.command[i] = base[i] + kYawSign[i] * yaw;
}

void DronePhysics::substep(double h, const ControlReference& reference, const WindSample& wind,
                          const Eigen::Vector3d& external_force) {
  const PhysicsParams& p = params_;
  const bool motors = reference.mode == ControlReference::Mode::Attitude && truth_.battery_fraction > 0.0;
  truth_.motors_on = motors;

  const Eigen::Matrix3d r = truth_.orientation.toRotationMatrix();
  const Eigen::Vector3d rpy = truth_.rollPitchYaw();
  const Eigen::Vector3d& w = truth_.angular_velocity;
  const Eigen::Vector3d& inertia = p.inertia;

  // --- Firmware inner loops -> rotor commands ---
  if (motors) {
    const double roll_ref = clampSym(reference.roll, limits_.euler_angle_max);
    const double pitch_ref = clampSym(reference.pitch, limits_.euler_angle_max);
    const double climb_ref = clampSym(reference.climb_rate, limits_.control_vz_max);
    const double yaw_rate_ref = clampSym(reference.yaw_rate, limits_.control_yaw);

    // Attitude: PD on the Euler angles, damping on their rates (not the body rates, which mix in the yaw rate
    // when tilted). Closed loop ~ s^2 + 2 zeta wn s + wn^2 per axis, plus the rotor lag.
    const double sr = std::sin(rpy.x()), cr = std::cos(rpy.x());
    const double roll_rate = w.x() + (w.y() * sr + w.z() * cr) * std::tan(rpy.y());
    const double pitch_rate = w.y() * cr - w.z() * sr;
    const double kp = p.attitude_natural_frequency * p.attitude_natural_frequency;
    const double kd = 2.0 * p.attitude_damping * p.attitude_natural_frequency;
    const Eigen::Vector3d alpha(kp * (roll_ref - rpy.x()) - kd * roll_rate,
                                kp * (pitch_ref - rpy.y()) - kd * pitch_rate,
                                p.yaw_rate_gain * (yaw_rate_ref - w.z()));
    const Eigen::Vector3d torque = inertia.cwiseProduct(alpha) + w.cross(inertia.cwiseProduct(w));

    // Climb rate: P on the vertical speed; thrust tilted by the attitude, so tilting does not sink the drone.
    const double accel_z = p.climb_rate_gain * (climb_ref - truth_.velocity.z());
    const double tilt_factor = std::max(0.5, r(2, 2));
    const double collective = std::max(0.0, p.mass * (p.gravity + accel_z) / tilt_factor);
    mix(collective, torque);
  } else {
    rotors_.command.fill(0.0);
    rotors_.saturated = false;
  }

  // --- Rotors: first-order lag towards the commands ---
  const double lag = 1.0 - std::exp(-h / p.motor_time_constant);
  double thrust = 0.0;
  for (int i = 0; i < 4; ++i) {
    rotors_.thrust[i] += (rotors_.command[i] - rotors_.thrust[i]) * lag;
    thrust += rotors_.thrust[i];
  }
  const std::array<double, 4>& t = rotors_.thrust;
  const Eigen::Vector3d rotor_torque(
      p.rotor_offset * (kRollSign[0] * t[0] + kRollSign[1] * t[1] + kRollSign[2] * t[2] + kRollSign[3] * t[3]),
      p.rotor_offset * (kPitchSign[0] * t[0] + kPitchSign[1] * t[1] + kPitchSign[2] * t[2] + kPitchSign[3] * t[3]),
      p.yaw_moment_per_thrust * (kYawSign[0] * t[0] + kYawSign[1] * t[1] + kYawSign[2] * t[2] + kYawSign[3] * t[3]));

  // --- Forces: thrust along body z; linear drag on the horizontal and vertical air velocity (world frame);
  // quadratic drag on the dynamic pressure ---
  const Eigen::Vector3d air = truth_.velocity - wind.velocity;
  const Eigen::Vector3d linear_drag(-p.mass * p.linear_drag_xy * air.x(), -p.mass * p.linear_drag_xy * air.y(),
                                    -p.mass * p.linear_drag_z * air.z());
  const Eigen::Vector3d force = r.col(2) * thrust + linear_drag -
                                0.5 * p.air_density * p.drag_area * air.norm() * air + external_force;

  // --- Battery: drains while the motors turn, with the rotor power (~ T^1.5) ---
  if (motors) {
    const double load = std::pow(thrust / (4.0 * hoverRotorThrust()), p.drain_thrust_exponent);
    truth_.battery_fraction =
        std::max(0.0, truth_.battery_fraction - h * hoverDrainRate() * std::max(p.idle_drain_fraction, load));
  }
  truth_.time += h;

  // --- On the ground: stay until the thrust lifts the weight ---
  if (truth_.on_ground) {
    if (force.z() <= p.mass * p.gravity) {
      rest(surfaceBelow());
      truth_.specific_force = r.transpose() * Eigen::Vector3d(0, 0, p.gravity);  // the normal force
      return;
    }
    truth_.on_ground = false;
  }

  // --- Semi-implicit Euler: velocities first, then attitude and position from the new velocities ---
  truth_.angular_velocity += h * (rotor_torque - w.cross(inertia.cwiseProduct(w))).cwiseQuotient(inertia);
  const Eigen::Vector3d rotation = truth_.angular_velocity * h;
  const double angle = rotation.norm();
  if (angle > 0.0) {
    truth_.orientation = truth_.orientation * Eigen::Quaterniond(Eigen::AngleAxisd(angle, rotation / angle));
    truth_.orientation.normalize();
  }
  truth_.velocity += h * (force / p.mass - Eigen::Vector3d(0, 0, p.gravity));
  const double previous_bottom = truth_.position.z() - p.ground_clearance;
  truth_.position += h * truth_.velocity;
  truth_.specific_force = r.transpose() * force / p.mass;

  // --- Contact: the surface under the new position, looked up from where the drone was (a box top it was
  // above stops it; one it was beside by more than step_tolerance is not in its way: walls are not modelled) ---
  const double surface =
      surface_(truth_.position.x(), truth_.position.y(), previous_bottom + p.step_tolerance);
  if (truth_.position.z() - p.ground_clearance <= surface) {
    if (truth_.velocity.z() <= 0.0) {
      rest(surface);
      truth_.specific_force = truth_.orientation.conjugate() * Eigen::Vector3d(0, 0, p.gravity);
    } else {
      truth_.position.z() = surface + p.ground_clearance;  // a step up while climbing: slide onto it
    }
  }
}

Eigen::Vector3d handPushForce(double mass, const Eigen::Vector3d& displacement, double duration, double elapsed) {
  if (!(duration > 0.0) || elapsed < 0.0 || elapsed > duration) return Eigen::Vector3d::Zero();
  // a(t) = A sin(2 pi t / T) integrates twice over one period to A T^2 / (2 pi): A = 2 pi d / T^2.
  const double two_pi = 2.0 * M_PI;
  return mass * (two_pi / (duration * duration)) * std::sin(two_pi * elapsed / duration) * displacement;
}

// ----- WindModel -------------------------------------------------------------------------------------------------

WindModel::WindModel(const WindParams& params) : params_(params) { reset(); }

void WindModel::reset() {
  rng_.seed(params_.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i < 3; ++i) gust_[i] = params_.gust_sigma[i] * normal(rng_);
  current_.velocity = params_.mean + gust_;
}

const WindSample& WindModel::step(double dt) {
  if (dt > 0.0 && params_.gust_time_constant > 0.0) {
    std::normal_distribution<double> normal(0.0, 1.0);
    const double decay = std::exp(-dt / params_.gust_time_constant);
    const double spread = std::sqrt(1.0 - decay * decay);
    for (int i = 0; i < 3; ++i) gust_[i] = decay * gust_[i] + params_.gust_sigma[i] * spread * normal(rng_);
  }
  current_.velocity = params_.mean + gust_;
  return current_;
}

// ----- FirmwareFlightControl -------------------------------------------------------------------------------------

FirmwareFlightControl::FirmwareFlightControl(const FlightControlParams& params) : params_(params) {}

void FirmwareFlightControl::reset() {
  last_mode_ = FlightMode::MotorsOff;
  mode_time_ = 0.0;
  takeoff_complete_ = false;
  takeoff_settled_ = 0.0;
  hover_integral_.setZero();
}

double FirmwareFlightControl::limitClimb(double climb, double altitude) const {
  // A soft ceiling and floor: approach the limit exponentially, come back if beyond it.
  climb = std::min(climb, params_.altitude_limit_gain * (limits_.altitude_max - altitude));
  climb = std::max(climb, params_.altitude_limit_gain * (limits_.altitude_min - altitude));
  return clampSym(climb, limits_.control_vz_max);
}

void FirmwareFlightControl::holdPosition(double dt, const FlightFeedback& measured, ControlReference& ref) {
  // Velocity and position hold in the heading frame on the measured velocity: to stop moving forward (+x) the
  // drone pitches nose up (pitch < 0); to stop moving left (+y) it rolls right (roll > 0).
  const Eigen::Vector2d& v = measured.horizontal_velocity;
  hover_integral_ += v * dt;
  const double norm = hover_integral_.norm();
  if (norm > params_.hovering_range) hover_integral_ *= params_.hovering_range / norm;
  ref.pitch = clampSym(-(params_.hover_velocity_gain * v.x() + params_.hover_position_gain * hover_integral_.x()),
                       limits_.euler_angle_max);
  ref.roll = clampSym(params_.hover_velocity_gain * v.y() + params_.hover_position_gain * hover_integral_.y(),
                      limits_.euler_angle_max);
  ref.yaw_rate = 0.0;
}

ControlReference FirmwareFlightControl::update(double dt, const FlightCommand& command,
                                               const FlightFeedback& measured) {
  if (command.mode != last_mode_) {
    mode_time_ = 0.0;
    hover_integral_.setZero();  // a new hold starts where the drone is
    takeoff_complete_ = false;
    takeoff_settled_ = 0.0;
    last_mode_ = command.mode;
  }
  mode_time_ += dt;

  ControlReference ref;
  ref.mode = ControlReference::Mode::Attitude;
  switch (command.mode) {
    case FlightMode::MotorsOff:
      ref.mode = ControlReference::Mode::MotorsOff;
      break;
    case FlightMode::TakeOff: {
      if (mode_time_ < params_.takeoff_spinup_time) break;  // spinning up on the ground, level, no climb
      const double error = params_.takeoff_height - measured.altitude;
      ref.climb_rate = clampSym(params_.takeoff_height_gain * error, params_.takeoff_climb_rate);
      holdPosition(dt, measured, ref);
      takeoff_settled_ = std::abs(error) < params_.takeoff_tolerance ? takeoff_settled_ + dt : 0.0;
      if (takeoff_settled_ >= params_.takeoff_settle_time) takeoff_complete_ = true;
      break;
    }
    case FlightMode::Land:
      ref.climb_rate = -params_.landing_rate;
      holdPosition(dt, measured, ref);
      break;
    case FlightMode::Hover:
      holdPosition(dt, measured, ref);
      ref.climb_rate = limitClimb(0.0, measured.altitude);
      break;
    case FlightMode::Move: {
      const auto fraction = [](double u) { return std::isfinite(u) ? std::clamp(u, -1.0, 1.0) : 0.0; };
      ref.roll = fraction(command.roll) * limits_.euler_angle_max;
      ref.pitch = -fraction(command.pitch) * limits_.euler_angle_max;
      ref.climb_rate = limitClimb(fraction(command.gaz) * limits_.control_vz_max, measured.altitude);
      ref.yaw_rate = -fraction(command.yaw) * limits_.control_yaw;
      break;
    }
  }
  return ref;
}

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
