/**
 * @file executor.h
 * @brief Runs a validated plan on a stream of states: turns each command into guidance (a target to hold, the
 * firmware hover, or a direct command) and actions (take off, land, the tracker's map initialisation steps), with
 * tum_ardrone's "reached" semantics, its yaw check wrapped.
 *
 * ROS-free and clock-free: time is the `now` of each update, so a synthetic state stream drives it in tests.
 */
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ardrone_nav/core/control/types.h"
#include "ardrone_nav/core/plan/command.h"
#include "ardrone_nav/core/plan/plan_frame.h"

namespace ardrone_nav {
namespace core {

/// The visual tracker's state (the values of ardrone_nav/TrackerState).
enum class TrackerState {
  Unknown,       ///< nothing heard from a tracker
  Initializing,  ///< first keyframe taken, waiting for the second
  Good,
  Dodgy,
  Lost,
};
const char* toString(TrackerState state);

/// Whether a visual tracker is there to be driven (the nodelet checks that its services exist).
class TrackerInterface {
 public:
  virtual ~TrackerInterface() = default;
  virtual bool trackerAvailable() const = 0;
};

/// What the executor asks the outside world to do.
enum class ActionType {
  Takeoff,            ///< publish ardrone/takeoff
  Land,               ///< publish ardrone/land
  TrackerStartInit,   ///< tracker/start_init: take the first keyframe of the map
  TrackerFinishInit,  ///< tracker/finish_init: take the second keyframe
  TrackerReset,       ///< tracker/reset: drop a failed initialisation
  LockScaleFixpoint,  ///< estimator/lock_scale_fixpoint (lockScaleFP)
};
const char* toString(ActionType action);

/// The settings a plan changes as it runs, with tum_ardrone's defaults.
struct PlanSettings {
  PlanPose reference;               ///< setReference (plan frame)
  double max_control = 1.0;         ///< setMaxControl
  double initial_reach_dist = 0.2;  ///< setInitialReachDist, m
  double stay_within_dist = 0.5;    ///< setStayWithinDist, m
  double stay_time = 2.0;           ///< setStayTime, s
};

struct ExecutorOptions {
  double reach_yaw_tolerance = 5.0 * M_PI / 180.0;  ///< rad: "yaw within 5°", both for reaching and staying
  double takeoff_hover_time = 5.0;   ///< s of firmware hover after a takeoff before the pose is held (tum: 5 s)
  double takeoff_timeout = 15.0;     ///< s after which a takeoff that has not left the ground fails
  double land_timeout = 15.0;        ///< s after which land counts as done even if the drone never says landed
  double init_first_delay = 1.0;     ///< s of hover before autoInit's first keyframe (tum: 1 s)
  /// autoInit on the ground: the first attempt takes the first keyframe before the takeoff and the second at the
  /// hover after it (the takeoff's ~0.9 m climb: 10-15 deg of parallax where tum's 0.5 s climb gives 1-3), and the
  /// map's frame is then anchored where the navdata has not drifted yet. Later attempts are tum_ardrone's.
  bool init_on_ground = true;
  double init_ground_delay = 0.5;    ///< s between the first keyframe on the ground and the takeoff
  double init_good_timeout = 2.5;    ///< s for the tracker to report good tracking after the second keyframe
  int init_max_attempts = 5;         ///< map initialisations tried before autoInit fails (tum: forever)
  double init_climb_gaz = 0.6;       ///< gaz of autoInit's climb, times its speed (tum: 0.6)
  double init_descend_gaz = 0.3;     ///< gaz of autoInit's descent (on alternate tries), times its speed (tum: 0.3)
  PlanSettings settings;             ///< the initial settings
};

/// What the controller should do.
enum class GuidanceMode {
  FirmwareHover,  ///< send all zeros: the drone holds itself on its bottom camera
  Hold,           ///< fly to / hold `target` with the PID
  Direct,         ///< send `direct` as it is (autoInit's climb)
};

struct Guidance {
  GuidanceMode mode = GuidanceMode::FirmwareHover;
  Pose4 target;                    ///< map, when mode is Hold
  std::uint64_t target_serial = 0;  ///< changes whenever a new target is set (the controller restarts its integrals)
  ControlCommand direct;           ///< when mode is Direct
};

enum class Severity { Info, Warning, Error };
const char* toString(Severity severity);

/// Something worth a log line and a place in the status.
struct PlanEvent {
  Severity severity = Severity::Info;
  std::string text;
};

/// What the executor sees of the world at each update.
struct ExecutorInput {
  double now = 0.0;  ///< s
  DroneState state;  ///< the latest (fresh) predicted state
  FlightState flight_state = FlightState::Unknown;
  TrackerState tracker_state = TrackerState::Unknown;
};

struct ExecutorOutput {
  Guidance guidance;
  std::vector<ActionType> actions;
  std::vector<PlanEvent> events;
};

/**
 * @brief The command queue and the command being executed.
 *
 * Commands are taken from the queue in order; macros are replaced when a command is taken. Settings commands
 * complete at once; goto/moveBy/moveByRel complete when reached (within the initial reach distance with the yaw
 * within 5°, then within the stay distance and 5° for the stay time; leaving the stay distance restarts the
 * reach); takeoff, land, hover, wait, autoInit and autoTakeover when their manoeuvre is over. When the queue
 * runs empty, the last target keeps being held. A command that cannot be carried out (a target outside the
 * geofence, autoInit without a tracker, a takeoff that does not leave the ground) fails: the rest of the plan is
 * dropped, and the drone holds its position (or, on the ground, nothing is commanded).
 */
class Executor {
 public:
  /// Says why a target may not be flown to, or nothing (the geofence).
  using TargetCheck = std::function<std::optional<std::string>(const Pose4&)>;

  explicit Executor(const ExecutorOptions& options = {}, const TrackerInterface* tracker = nullptr);

  void setTargetCheck(TargetCheck check) { target_check_ = std::move(check); }

  /// The errors that forbid running this plan now (autoInit without a tracker), as `line:column: message`.
  std::vector<PlanError> checkRunnable(const Plan& plan) const;
  /// Why this command cannot run now, or nothing.
  std::optional<std::string> checkRunnable(const Command& command) const;

  /// Appends a queued command (not clearCommands/start/stop: those are the caller's).
  void enqueue(const Command& command);
  /// Drops the queue and the current command; holds `hold` when given, else guidance becomes firmware hover.
  void clear(const std::optional<Pose4>& hold, double now);
  /// Drops the queue and lands now (the Land action is emitted by the next update or takePendingActions()).
  void landNow(double now);
  /// Emits the Land action again (the link came back while landing: the first one may have been lost).
  void reissueLand();

  /// Freezes the plan (timers stop) until resume(); updates are not expected meanwhile.
  void suspend(double now);
  void resume(double now);
  bool suspended() const { return suspended_; }

  /// One step: takes commands from the queue as needed and advances the current one.
  ExecutorOutput update(const ExecutorInput& input);
  /// Actions and events produced outside update() (by landNow, clear), drained.
  void takePending(std::vector<ActionType>* actions, std::vector<PlanEvent>* events);

  const PlanSettings& settings() const { return settings_; }
  const Guidance& guidance() const { return guidance_; }
  bool hasTarget() const { return guidance_.mode == GuidanceMode::Hold; }
  /// The command being executed, macros replaced (nothing when idle).
  std::optional<Command> currentCommand() const;
  const std::deque<Command>& queue() const { return queue_; }
  /// The current goto-like command has reached its target and is counting its stay time.
  bool reached() const;
  /// A target is held with nothing left to do.
  bool holding() const { return !active_ && queue_.empty() && hasTarget(); }
  /// The current command is land (or it was the last one and nothing followed).
  bool landing() const { return landing_; }

 private:
  enum class StepResult { Running, Done, Failed };
  struct Active {
    Command command;        // macros replaced
    Macro written_macro = Macro::None;
    bool begun = false;
    int phase = 0;
    double phase_start = 0.0;
    double started = 0.0;
    Pose4 goal;
    bool reached = false;
    double reached_at = 0.0;
    bool up = true;  // autoInit: climb (true) or descend on this attempt
    bool ground_first = false;  // autoInit: this attempt's first keyframe was taken on the ground
    int attempts = 0;
  };

  StepResult step(Active& a, const ExecutorInput& in, std::vector<PlanEvent>& events);
  StepResult stepFlyTo(Active& a, const ExecutorInput& in, std::vector<PlanEvent>& events);
  StepResult stepInit(Active& a, const ExecutorInput& in, std::vector<PlanEvent>& events);
  StepResult retryInit(Active& a, const ExecutorInput& in, const std::string& why, std::vector<PlanEvent>& events);
  /// autoInit's second keyframe: tracker/finish_init when the tracker is initialising, else a retry saying why
  /// (the first keyframe was taken `where`; the tracker is in another state `when`).
  StepResult secondKeyframe(Active& a, const ExecutorInput& in, const std::string& where, const std::string& when,
                            std::vector<PlanEvent>& events);
  void expandMacros(Active& a, const DroneState& state) const;
  void setHold(const Pose4& target);
  void setFirmwareHover();
  void fail(const Active& a, const std::string& why, const ExecutorInput& in, std::vector<PlanEvent>& events);
  std::string describe(const Command& c) const;

  ExecutorOptions options_;
  const TrackerInterface* tracker_;
  TargetCheck target_check_;
  PlanSettings settings_;
  std::deque<Command> queue_;
  std::optional<Active> active_;
  Guidance guidance_;
  std::uint64_t serial_ = 0;
  bool suspended_ = false;
  double suspended_since_ = 0.0;
  bool landing_ = false;
  std::vector<ActionType> pending_actions_;
  std::vector<PlanEvent> pending_events_;
};

}  // namespace core
}  // namespace ardrone_nav
