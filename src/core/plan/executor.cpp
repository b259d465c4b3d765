#include "ardrone_nav/core/plan/executor.h"

#include <cmath>
#include <cstdio>

namespace ardrone_nav {
namespace core {

namespace {

// Phases of autoInit / autoTakeover (tum_ardrone's KIAutoInit stages).
enum InitPhase { kRise = 1, kWaitFirst, kMove, kWaitGood, kGroundFirst };

std::string noTrackerMessage(CommandType t) {
  return std::string(commandName(t)) +
         " needs the visual tracker, but no tracker is running (the services tracker/start_init and "
         "tracker/finish_init do not exist): use takeoff for a navdata-only flight";
}

double distance(const Pose4& a, const Pose4& b) {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
}

std::string fmt(const char* f, double a, double b = 0, double c = 0, double d = 0) {
  char buf[200];
  std::snprintf(buf, sizeof(buf), f, a, b, c, d);
  return buf;
}

}  // namespace

const char* toString(TrackerState state) {
  switch (state) {
    case TrackerState::Unknown: return "unknown";
    case TrackerState::Initializing: return "initializing";
    case TrackerState::Good: return "good";
    case TrackerState::Dodgy: return "dodgy";
    case TrackerState::Lost: return "lost";
  }
  return "?";
}

const char* toString(ActionType action) {
  switch (action) {
    case ActionType::Takeoff: return "takeoff";
    case ActionType::Land: return "land";
    case ActionType::TrackerStartInit: return "tracker_start_init";
    case ActionType::TrackerFinishInit: return "tracker_finish_init";
    case ActionType::TrackerReset: return "tracker_reset";
    case ActionType::LockScaleFixpoint: return "lock_scale_fixpoint";
  }
  return "?";
}

const char* toString(Severity severity) {
  switch (severity) {
    case Severity::Info: return "info";
    case Severity::Warning: return "warning";
    case Severity::Error: return "error";
  }
  return "?";
}

Executor::Executor(const ExecutorOptions& options, const TrackerInterface* tracker)
    : options_(options), tracker_(tracker), settings_(options.settings) {}

std::optional<std::string> Executor::checkRunnable(const Command& c) const {
  if (needsTracker(c.type) && (tracker_ == nullptr || !tracker_->trackerAvailable())) return noTrackerMessage(c.type);
  return std::nullopt;
}

std::vector<PlanError> Executor::checkRunnable(const Plan& plan) const {
  std::vector<PlanError> errors;
  for (const Command& c : plan.commands) {
    if (auto why = checkRunnable(c)) errors.push_back({c.where, *why});
  }
  return errors;
}

void Executor::enqueue(const Command& command) { queue_.push_back(command); }

void Executor::clear(const std::optional<Pose4>& hold, double /*now*/) {
  const std::size_t dropped = queue_.size() + (active_ ? 1 : 0);
  queue_.clear();
  active_.reset();
  landing_ = false;
  if (hold) {
    setHold(*hold);
  } else {
    setFirmwareHover();
  }
  if (dropped == 0 && !hold) return;  // nothing dropped, nothing to hold: not worth a line
  pending_events_.push_back({Severity::Info, "cleared " + std::to_string(dropped) + " command(s)" +
                                                 (hold ? fmt(": holding (%.2f, %.2f, %.2f) m", hold->x, hold->y,
                                                             hold->z)
                                                       : std::string(": nothing to hold (on the ground)"))});
}

void Executor::landNow(double now) {
  queue_.clear();
  active_.reset();
  Active a;
  a.command.type = CommandType::Land;
  a.begun = true;
  a.started = a.phase_start = now;
  if (suspended_) suspended_since_ = now;
  active_ = a;
  pending_actions_.push_back(ActionType::Land);
  setFirmwareHover();
  landing_ = true;
  pending_events_.push_back({Severity::Info, "landing now"});
}

void Executor::reissueLand() {
  if (landing_) pending_actions_.push_back(ActionType::Land);
}

void Executor::suspend(double now) {
  if (suspended_) return;
  suspended_ = true;
  suspended_since_ = now;
}

void Executor::resume(double now) {
  if (!suspended_) return;
  suspended_ = false;
  if (active_) {
    // A pause does not count towards a command's timers (hover 5, wait 3, the stay time, autoInit's phases).
    const double paused = std::max(0.0, now - suspended_since_);
    active_->phase_start += paused;
    active_->started += paused;
    active_->reached_at += paused;
  }
}

void Executor::takePending(std::vector<ActionType>* actions, std::vector<PlanEvent>* events) {
  actions->insert(actions->end(), pending_actions_.begin(), pending_actions_.end());
  events->insert(events->end(), pending_events_.begin(), pending_events_.end());
  pending_actions_.clear();
  pending_events_.clear();
}

std::optional<Command> Executor::currentCommand() const {
  if (!active_) return std::nullopt;
  return active_->command;
}

bool Executor::reached() const {
  return active_ && isPoseCommand(active_->command.type) && active_->command.type != CommandType::SetReference &&
         active_->reached;
}

void Executor::setHold(const Pose4& target) {
  guidance_.mode = GuidanceMode::Hold;
  guidance_.target = target;
  guidance_.target.yaw = wrapAngle(target.yaw);
  guidance_.target_serial = ++serial_;
  guidance_.direct = {};
  landing_ = false;
}

void Executor::setFirmwareHover() {
  guidance_.mode = GuidanceMode::FirmwareHover;
  guidance_.direct = {};
}

std::string Executor::describe(const Command& c) const {
  return c.where.line > 0 ? c.where.str() + ": " + c.str() : c.str();
}

void Executor::expandMacros(Active& a, const DroneState& state) const {
  Command& c = a.command;
  if (c.macro == Macro::None) return;
  PlanPose p = c.macro == Macro::Pose ? mapToPlan(state.pose) : settings_.reference;
  c.args = {p.x, p.y, p.z, p.yaw};
  c.macro = Macro::None;
}

void Executor::fail(const Active& a, const std::string& why, const ExecutorInput& in,
                    std::vector<PlanEvent>& events) {
  const std::size_t dropped = queue_.size();
  queue_.clear();
  std::string text = describe(a.command) + ": " + why + "; the plan is aborted (" + std::to_string(dropped) +
                     " queued command(s) dropped)";
  if (mayBeAirborne(in.flight_state)) {
    setHold(in.state.pose);
    text += ", holding position";
  } else {
    setFirmwareHover();
  }
  events.push_back({Severity::Error, text});
}

ExecutorOutput Executor::update(const ExecutorInput& in) {
  ExecutorOutput out;
  if (!suspended_) {
    // Bounded by the queue: every pass either keeps the current command running or removes one.
    while (true) {
      if (!active_) {
        if (queue_.empty()) break;
        Active a;
        a.command = queue_.front();
        queue_.pop_front();
        a.written_macro = a.command.macro;
        expandMacros(a, in.state);
        active_ = a;
      }
      const StepResult r = step(*active_, in, out.events);
      if (r == StepResult::Running) break;
      active_.reset();
      if (r == StepResult::Failed) break;
    }
  }
  out.guidance = guidance_;
  takePending(&out.actions, &out.events);
  return out;
}

Executor::StepResult Executor::step(Active& a, const ExecutorInput& in, std::vector<PlanEvent>& events) {
  const Command& c = a.command;
  const bool first = !a.begun;
  if (first) {
    a.begun = true;
    a.started = a.phase_start = in.now;
    std::string text = describe(c);
    if (a.written_macro != Macro::None) text += std::string(" (from ") + macroName(a.written_macro) + ")";
    events.push_back({Severity::Info, "executing " + text});
  }
  const double t = in.now - a.phase_start;
  switch (c.type) {
    case CommandType::AutoInit:
    case CommandType::AutoTakeover:
      return stepInit(a, in, events);

    case CommandType::Takeoff:
      if (in.flight_state == FlightState::Emergency) {
        fail(a, "the drone is in emergency (motors cut): reset it before taking off", in, events);
        return StepResult::Failed;
      }
      if (first) {
        if (in.flight_state == FlightState::Flying) {
          setHold(in.state.pose);
          events.push_back({Severity::Info, describe(c) + ": already flying, holding the current pose"});
          return StepResult::Done;
        }
        pending_actions_.push_back(ActionType::Takeoff);
        setFirmwareHover();
        landing_ = false;
        return StepResult::Running;
      }
      if (t >= options_.takeoff_hover_time &&
          (in.flight_state == FlightState::Flying || in.flight_state == FlightState::Unknown)) {
        setHold(in.state.pose);
        events.push_back({Severity::Info, describe(c) + fmt(": airborne, holding (%.2f, %.2f, %.2f) m",
                                                             in.state.pose.x, in.state.pose.y, in.state.pose.z)});
        return StepResult::Done;
      }
      if (t >= options_.takeoff_timeout) {
        fail(a,
             std::string("the drone is still ") + toString(in.flight_state) +
                 fmt(" %.0f s after the takeoff command (battery low? emergency?)", options_.takeoff_timeout),
             in, events);
        return StepResult::Failed;
      }
      return StepResult::Running;

    case CommandType::Land:
      if (first) {
        pending_actions_.push_back(ActionType::Land);
        setFirmwareHover();
        landing_ = true;
      }
      if (in.flight_state == FlightState::Landed || in.flight_state == FlightState::Emergency) {
        return StepResult::Done;
      }
      // Without a flight state (no navdata) nothing confirms the landing: the next command waits the timeout
      // rather than, say, taking off again while the drone is still coming down.
      if (t >= options_.land_timeout) {
        events.push_back({Severity::Warning,
                          describe(c) + fmt(": the drone does not report landed after %.0f s; going on",
                                            options_.land_timeout) +
                              (in.flight_state == FlightState::Unknown ? " (no flight state from ardrone/navdata)"
                                                                       : "")});
        return StepResult::Done;
      }
      return StepResult::Running;

    case CommandType::SetReference:
      settings_.reference = {c.args[0], c.args[1], c.args[2], c.args[3]};
      return StepResult::Done;
    case CommandType::SetMaxControl:
      settings_.max_control = c.args[0];
      return StepResult::Done;
    case CommandType::SetInitialReachDist:
      settings_.initial_reach_dist = c.args[0];
      return StepResult::Done;
    case CommandType::SetStayWithinDist:
      settings_.stay_within_dist = c.args[0];
      return StepResult::Done;
    case CommandType::SetStayTime:
      settings_.stay_time = c.args[0];
      return StepResult::Done;

    case CommandType::Goto:
    case CommandType::MoveBy:
    case CommandType::MoveByRel:
    case CommandType::GotoMap:
      return stepFlyTo(a, in, events);

    case CommandType::LockScaleFP:
      pending_actions_.push_back(ActionType::LockScaleFixpoint);
      return StepResult::Done;

    case CommandType::Hover:
      if (first) setHold(in.state.pose);
      return t >= c.args[0] ? StepResult::Done : StepResult::Running;
    case CommandType::Wait:
      return t >= c.args[0] ? StepResult::Done : StepResult::Running;

    case CommandType::ClearCommands:
    case CommandType::Start:
    case CommandType::Stop:
      return StepResult::Done;  // immediate commands are the caller's; queued by mistake they do nothing
  }
  return StepResult::Done;
}

Executor::StepResult Executor::stepFlyTo(Active& a, const ExecutorInput& in, std::vector<PlanEvent>& events) {
  const Command& c = a.command;
  if (a.phase == 0) {
    Pose4 goal;
    if (c.type == CommandType::GotoMap) {
      goal = {c.args[0], c.args[1], c.args[2], c.args[3]};
    } else if (c.type == CommandType::Goto) {
      const PlanPose& r = settings_.reference;
      goal = planToMap({r.x + c.args[0], r.y + c.args[1], r.z + c.args[2], r.yaw + c.args[3]});
    } else {
      // The offset is converted like a pose: the frame change is a rotation, so differences convert alike.
      const Pose4 d = planToMap({c.args[0], c.args[1], c.args[2], c.args[3]});
      const Pose4 base = c.type == CommandType::MoveBy && hasTarget() ? guidance_.target : in.state.pose;
      goal = {base.x + d.x, base.y + d.y, base.z + d.z, wrapAngle(base.yaw + d.yaw)};
    }
    goal.yaw = wrapAngle(goal.yaw);
    if (target_check_) {
      if (auto why = target_check_(goal)) {
        fail(a, *why, in, events);
        return StepResult::Failed;
      }
    }
    a.goal = goal;
    a.phase = 1;
    setHold(goal);
  }

  const double dist = distance(in.state.pose, a.goal);
  // Wrapped: a target at 179° reached from −179° is 2° away, not 358° (tum_ardrone's defect 4).
  const double yaw_error = std::fabs(wrapAngle(a.goal.yaw - in.state.pose.yaw));
  const double tol = options_.reach_yaw_tolerance;
  if (!a.reached && dist < settings_.initial_reach_dist && yaw_error < tol) {
    a.reached = true;
    a.reached_at = in.now;
  } else if (a.reached && (dist > settings_.stay_within_dist || yaw_error > tol)) {
    a.reached = false;
    events.push_back({Severity::Info, describe(c) + fmt(": left the stay distance (%.2f m, yaw error %.1f deg); "
                                                         "reaching again",
                                                         dist, yaw_error * 180.0 / M_PI)});
  }
  if (a.reached && in.now - a.reached_at >= settings_.stay_time) {
    events.push_back({Severity::Info, describe(c) + fmt(": reached (%.2f m, yaw error %.1f deg, stayed %.1f s) "
                                                         "after %.1f s",
                                                         dist, yaw_error * 180.0 / M_PI, settings_.stay_time,
                                                         in.now - a.started)});
    return StepResult::Done;
  }
  return StepResult::Running;
}

Executor::StepResult Executor::secondKeyframe(Active& a, const ExecutorInput& in, const std::string& where,
                                              const std::string& when, std::vector<PlanEvent>& events) {
  if (in.tracker_state == TrackerState::Initializing) {
    pending_actions_.push_back(ActionType::TrackerFinishInit);
    a.phase = kWaitGood;
    a.phase_start = in.now;
    return StepResult::Running;
  }
  return retryInit(a, in,
                   in.tracker_state == TrackerState::Unknown
                       ? "no tracker/state from the tracker after the first keyframe" +
                             (where.empty() ? std::string() : " " + where) +
                             " (is it running, and does it get images?)"
                       : std::string("the tracker is ") + toString(in.tracker_state) + " instead of initializing " +
                             when,
                   events);
}

Executor::StepResult Executor::retryInit(Active& a, const ExecutorInput& in, const std::string& why,
                                         std::vector<PlanEvent>& events) {
  ++a.attempts;
  if (a.attempts >= options_.init_max_attempts) {
    fail(a, "the map initialisation failed " + std::to_string(a.attempts) + " times (last: " + why + ")", in,
         events);
    return StepResult::Failed;
  }
  a.up = !a.up;  // tum_ardrone alternates: if climbing gave no parallax, descending may
  pending_actions_.push_back(ActionType::TrackerReset);
  events.push_back({Severity::Warning, describe(a.command) + ": map initialisation failed (" + why +
                                           "), retrying " + (a.up ? "climbing" : "descending") + " (attempt " +
                                           std::to_string(a.attempts + 1) + " of " +
                                           std::to_string(options_.init_max_attempts) + ")"});
  a.phase = kWaitFirst;
  a.phase_start = in.now;
  setFirmwareHover();
  return StepResult::Running;
}

Executor::StepResult Executor::stepInit(Active& a, const ExecutorInput& in, std::vector<PlanEvent>& events) {
  const Command& c = a.command;
  const double move_s = c.args[0] / 1000.0;
  const double wait_s = c.args[1] / 1000.0;
  const double rise_s = c.args[2] / 1000.0;
  const double speed = c.args[3];
  const bool have_tracker = tracker_ != nullptr && tracker_->trackerAvailable();

  if (a.phase == 0) {
    if (!have_tracker) {
      fail(a, noTrackerMessage(c.type), in, events);
      return StepResult::Failed;
    }
    landing_ = false;
    setFirmwareHover();
    if (c.type == CommandType::AutoTakeover) {
      if (in.flight_state == FlightState::Landed || in.flight_state == FlightState::Emergency) {
        fail(a, std::string("the drone is ") + toString(in.flight_state) +
                    ": autoTakeover is for a drone that is already flying (use autoInit)",
             in, events);
        return StepResult::Failed;
      }
      a.phase = kWaitFirst;
    } else if (options_.init_on_ground && in.flight_state == FlightState::Landed) {
      // The first keyframe on the ground, then the takeoff (see ExecutorOptions::init_on_ground).
      pending_actions_.push_back(ActionType::TrackerStartInit);
      a.ground_first = true;
      a.phase = kGroundFirst;
    } else {
      pending_actions_.push_back(ActionType::Takeoff);
      a.phase = kRise;
    }
    a.phase_start = in.now;
    return StepResult::Running;
  }
  if (in.flight_state == FlightState::Emergency) {
    fail(a, "the drone went into emergency (motors cut)", in, events);
    return StepResult::Failed;
  }
  const double t = in.now - a.phase_start;
  switch (a.phase) {
    case kGroundFirst:
      setFirmwareHover();
      if (t >= options_.init_ground_delay) {
        pending_actions_.push_back(ActionType::Takeoff);
        a.phase = kRise;
        a.phase_start = in.now;
      }
      return StepResult::Running;
    case kRise: {
      setFirmwareHover();
      const bool up = in.flight_state == FlightState::Flying || in.flight_state == FlightState::Unknown;
      if (t >= rise_s && up && a.ground_first) {
        // The second keyframe at the hover, if the tracker kept the first one through the takeoff. A retry
        // alternates from here: the next attempt climbs, as tum_ardrone's first one does.
        a.ground_first = false;
        a.up = false;
        return secondKeyframe(a, in, "on the ground", "after the takeoff", events);
      } else if (t >= rise_s && up) {
        a.phase = kWaitFirst;
        a.phase_start = in.now;
      } else if (t >= std::max(rise_s, options_.takeoff_timeout)) {
        fail(a, std::string("the drone is still ") + toString(in.flight_state) + " after the takeoff command", in,
             events);
        return StepResult::Failed;
      }
      return StepResult::Running;
    }
    case kWaitFirst:
      setFirmwareHover();
      if (t >= options_.init_first_delay) {
        if (!have_tracker) {
          fail(a, noTrackerMessage(c.type), in, events);
          return StepResult::Failed;
        }
        pending_actions_.push_back(ActionType::TrackerStartInit);
        a.phase = kMove;
        a.phase_start = in.now;
      }
      return StepResult::Running;
    case kMove:
      if (t < move_s) {
        guidance_.mode = GuidanceMode::Direct;
        guidance_.direct = {};
        guidance_.direct.linear_z = (a.up ? options_.init_climb_gaz : -options_.init_descend_gaz) * speed;
      } else if (t < move_s + wait_s) {
        setFirmwareHover();
      } else {
        setFirmwareHover();
        return secondKeyframe(a, in, "", "after the first keyframe", events);
      }
      return StepResult::Running;
    case kWaitGood:
      setFirmwareHover();
      if (in.tracker_state == TrackerState::Good) {
        setHold(in.state.pose);
        events.push_back({Severity::Info, describe(c) + ": map initialised (attempt " +
                                              std::to_string(a.attempts + 1) + "), holding position"});
        return StepResult::Done;
      }
      if (t >= options_.init_good_timeout) {
        return retryInit(a, in,
                         std::string("the tracker is ") + toString(in.tracker_state) +
                             fmt(" %.1f s after the second keyframe", options_.init_good_timeout),
                         events);
      }
      return StepResult::Running;
    default:
      return StepResult::Running;
  }
}

}  // namespace core
}  // namespace ardrone_nav
