#include "ardrone_nav/core/plan/autopilot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace ardrone_nav {
namespace core {

namespace {

constexpr std::size_t kStatusQueueLength = 50;

std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[200];
  std::snprintf(buf, sizeof(buf), f, a, b, c, d);
  return buf;
}

bool startsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }

Severity severityOfSafetyEvent(const std::string& e) {
  if (startsWith(e, "geofence_breach") || startsWith(e, "low_battery")) return Severity::Error;
  if (startsWith(e, "state_fresh")) return Severity::Info;
  return Severity::Warning;
}

double clampCommand(double v, double cap) {
  if (!std::isfinite(v)) return 0.0;
  return std::clamp(v, -cap, cap);
}

std::string describe(const Command& c) { return c.where.line > 0 ? c.where.str() + ": " + c.str() : c.str(); }

std::string refused(const std::vector<PlanError>& errors) {
  return "the plan is refused, nothing of it runs (" + std::to_string(errors.size()) + " error" +
         (errors.size() == 1 ? "" : "s") + "):\n" + formatErrors(errors);
}

}  // namespace

const char* toString(AutopilotMode mode) {
  switch (mode) {
    case AutopilotMode::Stopped: return "stopped";
    case AutopilotMode::Running: return "running";
    case AutopilotMode::Holding: return "holding";
    case AutopilotMode::LinkLost: return "link_lost";
  }
  return "?";
}

Autopilot::Autopilot(const AutopilotOptions& options, const TrackerInterface* tracker)
    : options_(options), safety_(options.safety), executor_(options.executor, tracker), controller_(options.gains) {
  executor_.setTargetCheck([this](const Pose4& p) { return safety_.checkTarget(p); });
}

void Autopilot::onState(const DroneState& state, double now) { safety_.onState(state, now); }

void Autopilot::onFlightState(FlightState state) {
  flight_state_ = state;
  safety_.onFlightState(state);
}

void Autopilot::onBattery(double percent, double now) { safety_.onBattery(percent, now); }
void Autopilot::onLink(LinkStatus status) { safety_.onLink(status); }
void Autopilot::onTrackerState(TrackerState state, double now) {
  // Announced when it starts (again), not at every change: good and dodgy may alternate at the frame rate.
  if (tracker_state_stale_) event(Severity::Info, std::string("tracker: tracker/state received (") + toString(state) + ")");
  tracker_state_ = state;
  tracker_state_time_ = now;
  tracker_state_stale_ = false;
}

TrackerState Autopilot::trackerState(double now) const {
  if (tracker_state_stale_ || now - tracker_state_time_ > options_.tracker_state_timeout) return TrackerState::Unknown;
  return tracker_state_;
}
void Autopilot::setGains(const ControllerGains& gains) { controller_.setGains(gains); }

void Autopilot::remember(const PlanEvent& e) {
  recent_events_.push_back(std::string(toString(e.severity)) + ": " + e.text);
  while (recent_events_.size() > options_.max_status_events) recent_events_.pop_front();
}

void Autopilot::event(Severity severity, const std::string& text) {
  PlanEvent e{severity, text};
  remember(e);
  pending_events_.push_back(e);
}

std::optional<Pose4> Autopilot::poseToHold() const {
  if (safety_.hasState() && mayBeAirborne(flight_state_)) return safety_.latestState().pose;
  return std::nullopt;
}

std::string Autopilot::startBlocker(double now) const {
  if (safety_.linkStatus() == LinkStatus::Lost) return "the link to the drone is lost";
  if (!safety_.stateFresh(now)) {
    if (!safety_.hasState()) return "no predicted state received yet (is the estimator publishing estimator/predicted?)";
    return fmt("the predicted state is stale (last one %.0f ms ago, timeout %.0f ms)", 1e3 * safety_.stateAge(now),
               1e3 * safety_.options().state_timeout);
  }
  return {};
}

Reply Autopilot::submit(const PlanResult& parsed, bool replace, double now) {
  if (!parsed.ok()) return {false, refused(parsed.error())};
  const Plan& plan = parsed.value();
  // What cannot run now, in plan order: the same "line:column: message" form as the parser's errors.
  std::vector<PlanError> errors;
  const auto takeoff_blocker = safety_.checkTakeoff();
  for (const Command& c : plan.commands) {
    if (auto why = executor_.checkRunnable(c)) errors.push_back({c.where, *why});
    if (takeoff_blocker && (c.type == CommandType::Takeoff || c.type == CommandType::AutoInit)) {
      errors.push_back({c.where, std::string(commandName(c.type)) + " refused: " + *takeoff_blocker});
    }
    if (c.type == CommandType::Start && mode_ != AutopilotMode::Running) {
      const std::string why = startBlocker(now);
      if (!why.empty()) errors.push_back({c.where, "start refused: " + why});
    }
  }
  if (!errors.empty()) return {false, refused(errors)};

  if (replace) executor_.clear(poseToHold(), now);
  std::size_t queued = 0;
  std::string notes;
  for (const Command& c : plan.commands) {
    switch (c.type) {
      case CommandType::ClearCommands:
        executor_.clear(poseToHold(), now);
        notes += "; cleared at " + c.where.str();
        break;
      case CommandType::Start:
        if (mode_ != AutopilotMode::Running) notes += "; started";
        mode_ = AutopilotMode::Running;
        break;
      case CommandType::Stop:
        if (mode_ != AutopilotMode::Stopped) hover_once_ = true;
        mode_ = AutopilotMode::Stopped;
        notes += "; stopped";
        break;
      default:
        executor_.enqueue(c);
        ++queued;
    }
  }
  std::string msg = "queued " + std::to_string(queued) + " command(s)" + (replace ? " (queue replaced)" : "") + notes;
  if (queued > 0 && mode_ == AutopilotMode::Stopped) msg += "; the autopilot is stopped: call start to run them";
  if (queued > 0 && mode_ == AutopilotMode::Holding) msg += "; holding after a link loss: call start to run them";
  event(Severity::Info, msg);
  return {true, msg};
}

Reply Autopilot::command(const std::string& text, double now) {
  ParseOptions po;
  po.base_directory = options_.plan_directory;
  return submit(parsePlan(text, po), false, now);
}

Reply Autopilot::loadPlanText(const std::string& text, bool append, double now) {
  ParseOptions po;
  po.base_directory = options_.plan_directory;
  return submit(parsePlan(text, po), !append, now);
}

std::string Autopilot::planPath(const std::string& path) const {
  std::filesystem::path p(path);
  if (p.is_relative() && !options_.plan_directory.empty()) p = std::filesystem::path(options_.plan_directory) / p;
  return p.lexically_normal().string();
}

Reply Autopilot::loadPlanFile(const std::string& path, bool append, double now) {
  return submit(parsePlanFile(planPath(path)), !append, now);
}

Reply Autopilot::gotoMap(const Pose4& target, bool append, double now) {
  if (auto why = safety_.checkTarget(target)) return {false, "goto refused: " + *why};
  Command c;
  c.type = CommandType::GotoMap;
  c.args = {target.x, target.y, target.z, wrapAngle(target.yaw)};
  if (!append) executor_.clear(poseToHold(), now);
  executor_.enqueue(c);
  std::string msg = "queued " + c.str() + (append ? "" : " (queue replaced)");
  if (mode_ == AutopilotMode::Stopped) msg += "; the autopilot is stopped: call start to fly there";
  if (mode_ == AutopilotMode::Holding) msg += "; holding after a link loss: call start to fly there";
  event(Severity::Info, msg);
  return {true, msg};
}

Reply Autopilot::start(double now) {
  if (mode_ == AutopilotMode::Running) return {true, "already running"};
  const std::string why = startBlocker(now);
  if (!why.empty()) return {false, "start refused: " + why};
  mode_ = AutopilotMode::Running;
  const std::string msg = "running (" + std::to_string(executor_.queue().size()) + " command(s) queued)";
  event(Severity::Info, msg);
  return {true, msg};
}

Reply Autopilot::stop(double /*now*/) {
  if (mode_ == AutopilotMode::Stopped) return {true, "already stopped"};
  mode_ = AutopilotMode::Stopped;
  hover_once_ = true;
  const std::string msg = "stopped: the plan is paused and cmd_vel is no longer published (one firmware hover sent)";
  event(Severity::Info, msg);
  return {true, msg};
}

Reply Autopilot::clear(double now) {
  const auto hold = poseToHold();
  executor_.clear(hold, now);
  const std::string msg = hold ? fmt("cleared: holding (%.2f, %.2f, %.2f) m", hold->x, hold->y, hold->z)
                               : std::string("cleared: nothing to hold (on the ground or no state)");
  event(Severity::Info, msg);
  return {true, msg};
}

Reply Autopilot::takeoff(double now) {
  std::string why = startBlocker(now);
  if (why.empty()) {
    if (auto b = safety_.checkTakeoff()) why = *b;
  }
  if (!why.empty()) return {false, "takeoff refused: " + why};
  executor_.clear(std::nullopt, now);
  Command c;
  c.type = CommandType::Takeoff;
  executor_.enqueue(c);
  mode_ = AutopilotMode::Running;
  const std::string msg = "taking off (the queue was dropped), then holding the pose";
  event(Severity::Info, msg);
  return {true, msg};
}

Reply Autopilot::land(double now) {
  // Landing is never refused: it is what every fallback ends in.
  executor_.landNow(now);
  if (mode_ != AutopilotMode::LinkLost) mode_ = AutopilotMode::Running;
  const std::string msg = "landing now (the queue was dropped)";
  event(Severity::Info, msg);
  return {true, msg};
}

Reply Autopilot::hover(double now) {
  const std::string why = startBlocker(now);
  if (!why.empty()) return {false, "hover refused: " + why};
  const Pose4 p = safety_.latestState().pose;
  executor_.clear(p, now);
  mode_ = AutopilotMode::Running;
  const std::string msg = fmt("holding (%.2f, %.2f, %.2f) m, yaw %.1f deg (the queue was dropped)", p.x, p.y, p.z,
                              p.yaw * 180.0 / M_PI);
  event(Severity::Info, msg);
  return {true, msg};
}

AutopilotOutput Autopilot::tick(double now) {
  AutopilotOutput out;
  if (!tracker_state_stale_ && now - tracker_state_time_ > options_.tracker_state_timeout) {
    tracker_state_stale_ = true;
    event(Severity::Warning, fmt("tracker: no tracker/state for %.1f s: the tracker's state is unknown",
                                 options_.tracker_state_timeout));
  }
  const SafetyVerdict v = safety_.evaluate(now, mode_ != AutopilotMode::Stopped);
  for (const auto& e : v.events) event(severityOfSafetyEvent(e), e);
  if (v.land) {
    executor_.landNow(now);
    if (mode_ != AutopilotMode::LinkLost) mode_ = AutopilotMode::Running;
  }
  if (v.link_lost && (mode_ == AutopilotMode::Running || mode_ == AutopilotMode::Holding)) {
    mode_ = AutopilotMode::LinkLost;
  } else if (mode_ == AutopilotMode::LinkLost && !v.link_lost) {
    if (executor_.landing()) {
      // The land command may have been lost with the link: land again rather than hold.
      mode_ = AutopilotMode::Running;
      executor_.reissueLand();
      event(Severity::Warning, "link back while landing: land sent again");
    } else {
      mode_ = AutopilotMode::Holding;
      hold_pending_ = true;
    }
  }

  // The plan runs only while running on a fresh state; any pause freezes its timers.
  if (mode_ == AutopilotMode::Running && v.state_fresh) {
    executor_.resume(now);
  } else {
    executor_.suspend(now);
  }
  const DroneState& s = safety_.latestState();
  ControlCommand cmd = ControlCommand::hover();
  bool publish = true;
  bool direct = false;
  switch (mode_) {
    case AutopilotMode::Stopped:
      publish = hover_once_;
      hover_once_ = false;
      break;
    case AutopilotMode::LinkLost:
      break;
    case AutopilotMode::Holding:
      if (!v.state_fresh) break;
      if (hold_pending_) {
        hold_pending_ = false;
        hold_target_ = s.pose;
        controller_.setTarget(hold_target_, now);
        applied_serial_ = 0;
        event(Severity::Info, fmt("holding (%.2f, %.2f, %.2f) m after the link loss; call start to resume the plan",
                                  s.pose.x, s.pose.y, s.pose.z));
      }
      controller_.setMaxControl(executor_.settings().max_control);
      cmd = controller_.update(s, now);
      break;
    case AutopilotMode::Running: {
      if (!v.state_fresh) break;
      ExecutorInput in;
      in.now = now;
      in.state = s;
      in.flight_state = flight_state_;
      in.tracker_state = trackerState(now);
      ExecutorOutput eo = executor_.update(in);
      out.actions = std::move(eo.actions);
      for (const auto& e : eo.events) {
        remember(e);
        pending_events_.push_back(e);
      }
      switch (eo.guidance.mode) {
        case GuidanceMode::Hold:
          if (eo.guidance.target_serial != applied_serial_) {
            controller_.setTarget(eo.guidance.target, now);
            applied_serial_ = eo.guidance.target_serial;
          }
          // After the update: a setMaxControl executed in this very step applies to this command already.
          controller_.setMaxControl(executor_.settings().max_control);
          cmd = controller_.update(s, now);
          break;
        case GuidanceMode::Direct:
          cmd = eo.guidance.direct;
          direct = true;
          break;
        case GuidanceMode::FirmwareHover:
          break;
      }
      break;
    }
  }
  // landNow (a request, a fallback) and clear act even while the plan is frozen.
  std::vector<PlanEvent> late_events;
  executor_.takePending(&out.actions, &late_events);
  for (const auto& e : late_events) {
    remember(e);
    pending_events_.push_back(e);
  }

  // Whatever produced it, nothing outside [-1, 1] (or beyond setMaxControl) leaves the autopilot.
  const double cap = direct ? std::clamp(executor_.settings().max_control, 0.0, 1.0) : 1.0;
  cmd.linear_x = clampCommand(cmd.linear_x, cap);
  cmd.linear_y = clampCommand(cmd.linear_y, cap);
  cmd.linear_z = clampCommand(cmd.linear_z, cap);
  cmd.angular_z = clampCommand(cmd.angular_z, cap);

  out.publish = publish;
  out.command = cmd;
  if (publish) last_command_ = cmd;
  out.events = std::move(pending_events_);
  pending_events_.clear();
  return out;
}

AutopilotStatus Autopilot::status(double now) const {
  AutopilotStatus st;
  st.mode = mode_;
  if (auto c = executor_.currentCommand()) st.current_command = describe(*c);
  const auto& q = executor_.queue();
  st.queue_length = q.size();
  for (std::size_t i = 0; i < q.size() && i < kStatusQueueLength; ++i) st.queue.push_back(describe(q[i]));
  if (mode_ == AutopilotMode::Holding && !hold_pending_) {
    st.has_target = true;
    st.target = hold_target_;
  } else if (executor_.hasTarget()) {
    st.has_target = true;
    st.target = executor_.guidance().target;
  }
  if (st.has_target && safety_.hasState()) {
    const Pose4& p = safety_.latestState().pose;
    st.distance_to_target = std::sqrt((p.x - st.target.x) * (p.x - st.target.x) +
                                      (p.y - st.target.y) * (p.y - st.target.y) +
                                      (p.z - st.target.z) * (p.z - st.target.z));
    st.yaw_error = wrapAngle(st.target.yaw - p.yaw);
  }
  st.reached = executor_.reached();
  st.holding = mode_ == AutopilotMode::Holding || executor_.holding();
  st.fallbacks = safety_.activeFallbacks();
  if (mode_ == AutopilotMode::Holding) st.fallbacks.push_back("holding_after_link_loss: the plan waits for start");
  st.events.assign(recent_events_.begin(), recent_events_.end());
  st.state_age = safety_.stateAge(now);
  st.flight_state = flight_state_;
  st.tracker_state = trackerState(now);
  st.battery_percent = safety_.batteryPercent();
  st.last_command = last_command_;
  st.settings = executor_.settings();
  return st;
}

}  // namespace core
}  // namespace ardrone_nav
