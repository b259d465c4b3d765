#include "ardrone_nav/core/control/position_controller.h"

#include <algorithm>
#include <cmath>

namespace ardrone_nav {
namespace core {

namespace {
constexpr double kRadiansPerDegree = M_PI / 180.0;
// A longer gap between updates is a pause (stale state, link loss), not a control period: integrating over it
// would dump the whole pause into the integral at once.
constexpr double kMaxIntegrationStep = 0.1;
// tum_ardrone kills an integral at the first zero crossing only once the target is 0.1 s old, so that the
// crossing is a real one and not the noise of the first sample.
constexpr double kIntegralKillDelay = 0.1;
}  // namespace

PidGains yawGainsPerDegree(double kp_per_degree, double ki_per_degree, double kd_per_degree, double integral_limit,
                           double output_limit) {
  // u = K_deg · e_deg = K_deg · (e_rad / kRadiansPerDegree): the per-radian gain is K_deg / (π/180).
  PidGains g;
  g.kp = kp_per_degree / kRadiansPerDegree;
  g.ki = ki_per_degree / kRadiansPerDegree;
  g.kd = kd_per_degree / kRadiansPerDegree;
  g.integral_limit = integral_limit;
  g.output_min = -output_limit;
  g.output_max = output_limit;
  return g;
}

PositionController::PositionController(const ControllerGains& gains) { setGains(gains); }

void PositionController::setGains(const ControllerGains& gains) {
  gains_ = gains;
  x_.setGains(gains.roll_pitch);
  y_.setGains(gains.roll_pitch);
  z_.setGains(gains.gaz);
  yaw_.setGains(gains.yaw);
}

void PositionController::setTarget(const Pose4& target, double now) {
  target_ = target;
  target_.yaw = wrapAngle(target.yaw);
  has_target_ = true;
  target_set_at_ = now;
  target_new_.fill(true);
  last_error_.fill(0.0);
  x_.resetIntegral();
  y_.resetIntegral();
  z_.resetIntegral();
  yaw_.resetIntegral();
}

void PositionController::clearTarget() { has_target_ = false; }

void PositionController::setMaxControl(double f) { max_control_ = std::isfinite(f) ? std::clamp(f, 0.0, 1.0) : 0.0; }

ControlCommand PositionController::update(const DroneState& state, double now) {
  ControllerDiagnostics& d = diagnostics_;
  if (!has_target_) {
    last_update_ = -1.0;
    d = ControllerDiagnostics{};
    return ControlCommand::hover();
  }
  const double dt = last_update_ < 0.0 ? 0.0 : std::clamp(now - last_update_, 0.0, kMaxIntegrationStep);
  last_update_ = now;

  const Pose4& p = state.pose;
  d.error.x = target_.x - p.x;
  d.error.y = target_.y - p.y;
  d.error.z = target_.z - p.z;
  d.error.yaw = wrapAngle(target_.yaw - p.yaw);

  // e_body = R_z(−yaw) e_world; the velocity likewise.
  const double c = std::cos(p.yaw);
  const double s = std::sin(p.yaw);
  d.error_body_x = c * d.error.x + s * d.error.y;
  d.error_body_y = -s * d.error.x + c * d.error.y;
  const double vbx = c * state.vx + s * state.vy;
  const double vby = -s * state.vx + c * state.vy;

  const std::array<double, 4> error{d.error_body_x, d.error_body_y, d.error.z, d.error.yaw};
  std::array<Pid*, 4> axes{&x_, &y_, &z_, &yaw_};
  for (std::size_t i = 0; i < 4; ++i) {
    if (i < 2 && gains_.integral_rearm_distance > 0.0 && std::abs(error[i]) > gains_.integral_rearm_distance) {
      target_new_[i] = true;
    }
    if (target_new_[i] && now - target_set_at_ > kIntegralKillDelay && last_error_[i] * error[i] < 0.0) {
      axes[i]->resetIntegral();
      target_new_[i] = false;
    }
    last_error_[i] = error[i];
  }

  // The gate stops the integral growing only while the drone closes on the target faster than the gate (a leg);
  // blown away from it (a gust), the integral grows at any speed, since that is the wind it has to hold against.
  const auto mayGrow = [&](double e, double v) {
    return gains_.integral_speed_gate <= 0.0 || e * v <= 0.0 || std::abs(v) <= gains_.integral_speed_gate;
  };
  ControlCommand& u = d.command;
  u.linear_x = x_.update(error[0], -vbx, dt, max_control_, mayGrow(error[0], vbx));
  u.linear_y = y_.update(error[1], -vby, dt, max_control_, mayGrow(error[1], vby));
  u.linear_z = z_.update(error[2], -state.vz, dt, max_control_);
  u.angular_z = yaw_.update(error[3], -state.yaw_rate, dt, max_control_);
  d.x = x_.terms();
  d.y = y_.terms();
  d.z = z_.terms();
  d.yaw = yaw_.terms();
  return u;
}

}  // namespace core
}  // namespace ardrone_nav
