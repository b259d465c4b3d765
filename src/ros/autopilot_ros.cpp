#include "ardrone_nav/ros/autopilot_ros.h"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include <ros/service.h>
#include <std_srvs/Trigger.h>

#include "ardrone_nav/TrackerState.h"
#include "ardrone_nav/ros/parameters.h"

namespace ardrone_nav {

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr std::uint32_t kEmergencyBit = 1u << 31;  // ardrone_state bit 31: motors cut

void readBox(ParameterReader& r, core::Geofence* g) {
  constexpr double kFar = 1e4;  // m: beyond any room or field, yet finite
  g->enabled = r.boolean("geofence/enabled", g->enabled);
  g->min_x = r.number("geofence/min_x", g->min_x, -kFar, kFar);
  g->max_x = r.number("geofence/max_x", g->max_x, -kFar, kFar);
  g->min_y = r.number("geofence/min_y", g->min_y, -kFar, kFar);
  g->max_y = r.number("geofence/max_y", g->max_y, -kFar, kFar);
  g->min_z = r.number("geofence/min_z", g->min_z, -kFar, kFar);
  g->max_z = r.number("geofence/max_z", g->max_z, -kFar, kFar);
  g->breach_margin = r.number("geofence/breach_margin", g->breach_margin, 0.0, 100.0);
  const std::string why = g->validate();
  if (!why.empty()) r.fail("geofence", why);
}

}  // namespace

AutopilotParameters readAutopilotParameters(const ros::NodeHandle& pnh) {
  ParameterReader r(pnh);
  AutopilotParameters p;
  p.rate = r.number("rate", p.rate, 10.0, 1000.0);
  p.status_rate = r.number("status_rate", p.status_rate, 0.1, 100.0);
  p.map_frame = r.text("map_frame", p.map_frame);
  if (p.map_frame.empty()) r.fail("map_frame", "must not be empty");
  p.plan = r.text("plan", p.plan);
  p.core.plan_directory = r.text("plan_directory", p.core.plan_directory);
  p.service_check_period = r.number("service_check_period", p.service_check_period, 0.1, 60.0);
  p.core.tracker_state_timeout = r.number("tracker_state_timeout", p.core.tracker_state_timeout, 0.05, 10.0);

  core::SafetyOptions& s = p.core.safety;
  s.state_timeout = r.number("state_timeout", s.state_timeout, 0.01, 5.0);
  s.low_battery_percent = r.number("low_battery_percent", s.low_battery_percent, 0.0, 100.0);
  s.low_battery_hold = r.number("low_battery_hold", s.low_battery_hold, 0.0, 60.0);
  readBox(r, &s.geofence);

  core::ExecutorOptions& e = p.core.executor;
  e.reach_yaw_tolerance = kDeg * r.number("reach_yaw_tolerance_deg", e.reach_yaw_tolerance / kDeg, 0.1, 90.0);
  e.takeoff_hover_time = r.number("takeoff_hover_time", e.takeoff_hover_time, 0.0, 60.0);
  e.takeoff_timeout = r.number("takeoff_timeout", e.takeoff_timeout, 1.0, 120.0);
  e.land_timeout = r.number("land_timeout", e.land_timeout, 1.0, 120.0);
  e.init_max_attempts = r.integer("init_max_attempts", e.init_max_attempts, 1, 100);
  if (e.takeoff_timeout < e.takeoff_hover_time) {
    r.fail("takeoff_timeout", "must not be shorter than takeoff_hover_time");
  }
  if (!r.ok()) throw std::runtime_error("invalid parameters:\n" + r.report());
  return p;
}

core::DroneState droneStateFromOdometry(const nav_msgs::Odometry& o) {
  core::DroneState s;
  s.stamp = o.header.stamp.toSec();
  const auto& pos = o.pose.pose.position;
  double qw = o.pose.pose.orientation.w, qx = o.pose.pose.orientation.x;
  double qy = o.pose.pose.orientation.y, qz = o.pose.pose.orientation.z;
  const double n = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  if (n > 1e-9) {
    qw /= n, qx /= n, qy /= n, qz /= n;
  } else {
    qw = 1.0, qx = qy = qz = 0.0;
  }
  s.pose = {pos.x, pos.y, pos.z, std::atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))};

  // v' = v + 2w (q × v) + 2 q × (q × v): the body-frame twist rotated into the world.
  const auto rotate = [&](double vx, double vy, double vz, double* out) {
    const double tx = 2.0 * (qy * vz - qz * vy), ty = 2.0 * (qz * vx - qx * vz), tz = 2.0 * (qx * vy - qy * vx);
    out[0] = vx + qw * tx + (qy * tz - qz * ty);
    out[1] = vy + qw * ty + (qz * tx - qx * tz);
    out[2] = vz + qw * tz + (qx * ty - qy * tx);
  };
  const auto& l = o.twist.twist.linear;
  const auto& a = o.twist.twist.angular;
  const bool body = !o.child_frame_id.empty() && o.child_frame_id != o.header.frame_id;
  double v[3] = {l.x, l.y, l.z}, w[3] = {a.x, a.y, a.z};
  if (body) {
    rotate(l.x, l.y, l.z, v);
    rotate(a.x, a.y, a.z, w);
  }
  s.vx = v[0];
  s.vy = v[1];
  s.vz = v[2];
  s.yaw_rate = w[2];
  return s;
}

core::FlightState flightStateFromNavdata(const Navdata& n) {
  if (n.ardrone_state & kEmergencyBit) return core::FlightState::Emergency;
  switch (n.state) {
    case 1:  // init
    case 2:  // landed
    case 5:  // test (on the ground)
      return core::FlightState::Landed;
    case 3:  // flying
    case 4:  // hovering
    case 7:  // goto fix point
    case 9:  // looping
      return core::FlightState::Flying;
    case 6: return core::FlightState::TakingOff;
    case 8: return core::FlightState::Landing;
    default: return core::FlightState::Unknown;
  }
}

core::LinkStatus linkStatusFromMessage(const LinkStatus& link) {
  return link.state == LinkStatus::LOST ? core::LinkStatus::Lost : core::LinkStatus::Up;
}

core::TrackerState trackerStateFromMessage(std::uint8_t state) {
  switch (state) {
    case TrackerState::INITIALIZING: return core::TrackerState::Initializing;
    case TrackerState::GOOD: return core::TrackerState::Good;
    case TrackerState::DODGY: return core::TrackerState::Dodgy;
    default: return core::TrackerState::Lost;
  }
}

core::ControllerGains gainsFromConfig(const AutopilotConfig& c) {
  core::ControllerGains g;
  g.roll_pitch = {c.rp_kp, c.rp_ki, c.rp_kd, c.rp_integral_limit, -c.rp_max, c.rp_max};
  g.gaz = {c.gaz_kp, c.gaz_ki, c.gaz_kd, c.gaz_integral_limit, -c.gaz_max_drop, c.gaz_max_rise};
  g.yaw = core::yawGainsPerDegree(c.yaw_kp_per_deg, c.yaw_ki_per_deg, c.yaw_kd_per_deg, c.yaw_integral_limit,
                                  c.yaw_max);
  g.integral_rearm_distance = c.rp_integral_rearm_distance;
  g.integral_speed_gate = c.rp_integral_speed_gate;
  return g;
}

AutopilotConfig configFromGains(const core::ControllerGains& g) {
  AutopilotConfig c = AutopilotConfig::__getDefault__();
  c.rp_kp = g.roll_pitch.kp;
  c.rp_ki = g.roll_pitch.ki;
  c.rp_kd = g.roll_pitch.kd;
  c.rp_integral_limit = g.roll_pitch.integral_limit;
  c.rp_integral_rearm_distance = g.integral_rearm_distance;
  c.rp_integral_speed_gate = g.integral_speed_gate;
  c.rp_max = g.roll_pitch.output_max;
  c.gaz_kp = g.gaz.kp;
  c.gaz_ki = g.gaz.ki;
  c.gaz_kd = g.gaz.kd;
  c.gaz_integral_limit = g.gaz.integral_limit;
  c.gaz_max_rise = g.gaz.output_max;
  c.gaz_max_drop = -g.gaz.output_min;
  c.yaw_kp_per_deg = g.yaw.kp * kDeg;
  c.yaw_ki_per_deg = g.yaw.ki * kDeg;
  c.yaw_kd_per_deg = g.yaw.kd * kDeg;
  c.yaw_integral_limit = g.yaw.integral_limit;
  c.yaw_max = g.yaw.output_max;
  return c;
}

geometry_msgs::Twist toTwist(const core::ControlCommand& u) {
  geometry_msgs::Twist t;
  t.linear.x = u.linear_x;
  t.linear.y = u.linear_y;
  t.linear.z = u.linear_z;
  t.angular.z = u.angular_z;
  return t;  // angular.x/y stay 0: non-zero would mean "no auto-hover" to ardrone_autonomy-style drivers
}

void toMessage(const core::AutopilotStatus& s, AutopilotStatus* m) {
  m->mode = core::toString(s.mode);
  m->current_command = s.current_command;
  m->queue = s.queue;
  m->queue_length = static_cast<std::uint32_t>(s.queue_length);
  m->has_target = s.has_target;
  m->target.x = s.target.x;
  m->target.y = s.target.y;
  m->target.z = s.target.z;
  m->target_yaw = s.target.yaw;
  m->distance_to_target = s.distance_to_target;
  m->yaw_error = s.yaw_error;
  m->reached = s.reached;
  m->holding = s.holding;
  m->fallbacks = s.fallbacks;
  m->events = s.events;
  m->state_age = s.state_age;
  m->flight_state = core::toString(s.flight_state);
  m->tracker_state = core::toString(s.tracker_state);
  m->battery_percent = static_cast<float>(s.battery_percent);
  m->last_command = toTwist(s.last_command);
  m->max_control = s.settings.max_control;
  m->initial_reach_dist = s.settings.initial_reach_dist;
  m->stay_within_dist = s.settings.stay_within_dist;
  m->stay_time = s.settings.stay_time;
  m->reference = {s.settings.reference.x, s.settings.reference.y, s.settings.reference.z, s.settings.reference.yaw};
}

std::vector<visualization_msgs::Marker> targetMarkers(const core::AutopilotStatus& s, const std::string& frame,
                                                      const ros::Time& stamp) {
  std::vector<visualization_msgs::Marker> markers(2);
  for (int id = 0; id < 2; ++id) {
    visualization_msgs::Marker& m = markers[id];
    m.header.frame_id = frame;
    m.header.stamp = stamp;
    m.ns = "autopilot_target";
    m.id = id;
    m.action = s.has_target ? visualization_msgs::Marker::ADD : visualization_msgs::Marker::DELETE;
    m.pose.position.x = s.target.x;
    m.pose.position.y = s.target.y;
    m.pose.position.z = s.target.z;
    m.pose.orientation.w = std::cos(s.target.yaw / 2.0);
    m.pose.orientation.z = std::sin(s.target.yaw / 2.0);
    // White once reached, orange on the way: colours none of the paths in rviz/ardrone_nav.rviz has.
    m.color.r = s.reached ? 0.95f : 1.0f;
    m.color.g = s.reached ? 0.95f : 0.55f;
    m.color.b = s.reached ? 0.95f : 0.1f;
  }
  markers[0].type = visualization_msgs::Marker::ARROW;  // the target heading
  markers[0].scale.x = 0.4;
  markers[0].scale.y = markers[0].scale.z = 0.05;
  markers[0].color.a = 1.0f;
  markers[1].type = visualization_msgs::Marker::SPHERE;  // the initial reach distance around it
  markers[1].scale.x = markers[1].scale.y = markers[1].scale.z = 2.0 * s.settings.initial_reach_dist;
  markers[1].color.a = 0.25f;
  return markers;
}

// ---- ServiceWorker --------------------------------------------------------------------------------------------

const char* ServiceWorker::serviceOf(core::ActionType action) {
  switch (action) {
    case core::ActionType::TrackerStartInit: return "tracker/start_init";
    case core::ActionType::TrackerFinishInit: return "tracker/finish_init";
    case core::ActionType::TrackerReset: return "tracker/reset";
    case core::ActionType::LockScaleFixpoint: return "estimator/lock_scale_fixpoint";
    case core::ActionType::Takeoff:
    case core::ActionType::Land: return "";
  }
  return "";
}

ServiceWorker::ServiceWorker(const ros::NodeHandle& nh, double check_period, Report report)
    : nh_(nh), check_period_(check_period), report_(std::move(report)), thread_([this] { run(); }) {}

ServiceWorker::~ServiceWorker() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void ServiceWorker::call(core::ActionType action) {
  if (*serviceOf(action) == '\0') return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(action);
  }
  wake_.notify_all();
}

void ServiceWorker::run() {
  using Clock = std::chrono::steady_clock;
  auto next_check = Clock::now();
  bool reported_once = false;
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    wake_.wait_until(lock, next_check, [this] { return stop_ || !queue_.empty(); });
    if (stop_) break;
    if (!queue_.empty()) {
      const core::ActionType action = queue_.front();
      queue_.pop_front();
      lock.unlock();
      const std::string name = serviceOf(action);
      const std::string resolved = nh_.resolveName(name);
      std_srvs::Trigger srv;
      if (!ros::service::exists(resolved, false)) {
        report_(core::Severity::Warning, std::string(core::toString(action)) + ": " + resolved +
                                             " does not exist, nothing done");
      } else if (!ros::service::call(resolved, srv)) {
        report_(core::Severity::Error, std::string(core::toString(action)) + ": calling " + resolved +
                                           " failed (is it a std_srvs/Trigger service?)");
      } else {
        report_(srv.response.success ? core::Severity::Info : core::Severity::Warning,
                std::string(core::toString(action)) + ": " + resolved + (srv.response.success ? " ok" : " refused") +
                    (srv.response.message.empty() ? "" : ": " + srv.response.message));
      }
      lock.lock();
      continue;
    }
    if (Clock::now() >= next_check) {
      lock.unlock();
      // Asking the master can take a while: never on a callback, and never holding the lock.
      const bool available = ros::service::exists(nh_.resolveName("tracker/start_init"), false) &&
                             ros::service::exists(nh_.resolveName("tracker/finish_init"), false);
      if (available != tracker_available_.load() || !reported_once) {
        report_(core::Severity::Info, available ? "the visual tracker's services are available: autoInit can run"
                                                : "no visual tracker (tracker/start_init, tracker/finish_init): "
                                                  "autoInit and autoTakeover are refused");
        reported_once = true;
      }
      tracker_available_.store(available);
      lock.lock();
      next_check = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(check_period_));
    }
  }
}

void diagnoseAutopilot(const AutopilotStatus& status, diagnostic_updater::DiagnosticStatusWrapper& stat) {
  using diagnostic_msgs::DiagnosticStatus;
  if (!status.fallbacks.empty()) {
    std::string all;
    for (const std::string& f : status.fallbacks) all += (all.empty() ? "" : "; ") + f;
    stat.summary(DiagnosticStatus::WARN, all);
  } else if (!status.current_command.empty()) {
    stat.summary(DiagnosticStatus::OK, status.mode + ": " + status.current_command);
  } else {
    stat.summary(DiagnosticStatus::OK, status.mode + (status.holding ? ", holding" : ""));
  }
  stat.add("mode", status.mode);
  stat.add("current command", status.current_command);
  stat.add("queued commands", status.queue_length);
  if (status.has_target) {
    stat.add("distance to target (m)", status.distance_to_target);
    stat.add("yaw error (deg)", status.yaw_error / kDeg);
  }
  stat.add("state age (ms)", status.state_age >= 0.0 ? 1e3 * status.state_age : -1.0);
  stat.add("flight state", status.flight_state);
  stat.add("tracker state", status.tracker_state);
  stat.add("battery (%)", status.battery_percent);
  for (std::size_t i = 0; i < status.fallbacks.size(); ++i) stat.add("fallback " + std::to_string(i + 1), status.fallbacks[i]);
}

}  // namespace ardrone_nav
