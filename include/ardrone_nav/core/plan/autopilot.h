/**
 * @file autopilot.h
 * @brief The whole autopilot without ROS: the plan executor, the position controller and the safety state
 * machine, behind the requests of the autopilot's services and one tick per control period.
 *
 * The nodelet (src/nodelets/autopilot_nodelet.cpp) only converts messages, calls these methods under a lock,
 * and publishes what tick() returns. docs/autopilot.md describes the behaviour; the modes are:
 *
 * | mode      | cmd_vel                               | plan                           | leaves by                  |
 * |-----------|---------------------------------------|--------------------------------|----------------------------|
 * | stopped   | not published (one hover on entry)    | paused                         | start, takeoff, hover, land |
 * | running   | PID / direct / firmware hover         | runs                           | stop, link loss            |
 * | holding   | PID on the pose held at link return   | paused, waits for start        | start, stop, land, hover   |
 * | link_lost | firmware hover                        | paused                         | link back → holding        |
 *
 * Over running and holding: a state older than the timeout gives the firmware hover (the plan's timers freeze),
 * a geofence breach or a low battery lands and clears the plan.
 */
#pragma once

#include <deque>
#include <string>
#include <vector>

#include "ardrone_nav/core/control/position_controller.h"
#include "ardrone_nav/core/control/safety.h"
#include "ardrone_nav/core/plan/executor.h"
#include "ardrone_nav/core/plan/parser.h"

namespace ardrone_nav {
namespace core {

struct AutopilotOptions {
  ControllerGains gains;
  SafetyOptions safety;
  ExecutorOptions executor;
  /// Where relative plan paths (load_plan) and `include`s of plans given as text are looked up.
  std::string plan_directory;
  std::size_t max_status_events = 20;  ///< events kept for the status
  /// s: a tracker state older than this is forgotten (Unknown): the tracker publishes one per processed image, so
  /// silence means it stopped (or gets no images), and an old "good" must not complete autoInit.
  double tracker_state_timeout = 0.5;
};

enum class AutopilotMode { Stopped, Running, Holding, LinkLost };
const char* toString(AutopilotMode mode);

/// The answer to a request: a bad request is refused with a message naming the problem, and changes nothing.
struct Reply {
  bool success = false;
  std::string message;
};

/// What one tick asks the nodelet to do.
struct AutopilotOutput {
  bool publish = false;  ///< publish `command` on cmd_vel
  ControlCommand command;
  std::vector<ActionType> actions;
  std::vector<PlanEvent> events;  ///< to log, in order
};

/// Everything autopilot/status shows.
struct AutopilotStatus {
  AutopilotMode mode = AutopilotMode::Stopped;
  std::string current_command;      ///< "12:1: goto 1 1 1 0" ("" when idle)
  std::vector<std::string> queue;   ///< the next commands, first first (at most 50)
  std::size_t queue_length = 0;
  bool has_target = false;
  Pose4 target;                     ///< map
  double distance_to_target = 0.0;  ///< m (when has_target and a state exists)
  double yaw_error = 0.0;           ///< rad, wrapped
  bool reached = false;             ///< the current goto has reached and is counting its stay time
  bool holding = false;             ///< holding a position with nothing else to do
  std::vector<std::string> fallbacks;  ///< in force now
  std::vector<std::string> events;     ///< the latest, oldest first
  double state_age = -1.0;          ///< s since the latest predicted state (< 0: none yet)
  FlightState flight_state = FlightState::Unknown;
  TrackerState tracker_state = TrackerState::Unknown;  ///< trackerState(now)
  double battery_percent = -1.0;
  ControlCommand last_command;
  PlanSettings settings;
};

class Autopilot {
 public:
  explicit Autopilot(const AutopilotOptions& options = {}, const TrackerInterface* tracker = nullptr);
  // The executor's target check refers to this object's safety supervisor.
  Autopilot(const Autopilot&) = delete;
  Autopilot& operator=(const Autopilot&) = delete;

  // ---- inputs (now: the clock tick() runs on, seconds) ----
  void onState(const DroneState& state, double now);
  void onFlightState(FlightState state);
  void onBattery(double percent, double now);
  void onLink(LinkStatus status);
  /// The tracker's state (tracker/state), received at `now`.
  void onTrackerState(TrackerState state, double now);
  /// The latest tracker state, or Unknown when none came within tracker_state_timeout.
  TrackerState trackerState(double now) const;
  void setGains(const ControllerGains& gains);
  const ControllerGains& gains() const { return controller_.gains(); }
  /// Records something that happened outside (a tracker service that failed): logged by the next tick, shown in
  /// the status.
  void report(Severity severity, const std::string& text) { event(severity, text); }

  // ---- requests (the services) ----
  /// Lines of the flight language: queued commands are appended, clearCommands/start/stop act in their order.
  Reply command(const std::string& text, double now);
  /// A plan as text (`append` false: the queue is replaced).
  Reply loadPlanText(const std::string& text, bool append, double now);
  /// A plan file, relative to plan_directory unless absolute.
  Reply loadPlanFile(const std::string& path, bool append, double now);
  /// The file loadPlanFile(path) reads.
  std::string planPath(const std::string& path) const;
  /// A target in `map` (m, rad); `append` false: the queue is dropped and the drone flies there next.
  Reply gotoMap(const Pose4& target, bool append, double now);
  Reply start(double now);
  Reply stop(double now);
  Reply clear(double now);
  Reply takeoff(double now);
  Reply land(double now);
  Reply hover(double now);

  /// One control period.
  AutopilotOutput tick(double now);
  AutopilotStatus status(double now) const;
  AutopilotMode mode() const { return mode_; }
  const Executor& executor() const { return executor_; }
  const SafetySupervisor& safety() const { return safety_; }

 private:
  Reply submit(const PlanResult& parsed, bool replace, double now);
  /// Why start is not possible now, or "" when it is.
  std::string startBlocker(double now) const;
  std::optional<Pose4> poseToHold() const;
  void event(Severity severity, const std::string& text);
  void remember(const PlanEvent& e);

  AutopilotOptions options_;
  SafetySupervisor safety_;
  Executor executor_;
  PositionController controller_;
  AutopilotMode mode_ = AutopilotMode::Stopped;
  FlightState flight_state_ = FlightState::Unknown;
  TrackerState tracker_state_ = TrackerState::Unknown;
  double tracker_state_time_ = 0.0;  // when tracker_state_ arrived
  bool tracker_state_stale_ = true;  // reported as Unknown (announced once when it becomes so)
  bool hover_once_ = false;         // stopped: send one firmware hover so the last tilt does not persist
  bool hold_pending_ = false;       // holding: take the hold pose at the next fresh state
  Pose4 hold_target_;
  std::uint64_t applied_serial_ = 0;  // the executor target the controller has (0: the hold target or none)
  ControlCommand last_command_;
  std::vector<PlanEvent> pending_events_;
  std::deque<std::string> recent_events_;
};

}  // namespace core
}  // namespace ardrone_nav
