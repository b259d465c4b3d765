/**
 * @file autopilot_ros.h
 * @brief The Autopilot nodelet's glue: its typed, validated parameters, the conversions between its messages and
 * the core's types, and the worker that calls the tracker's and the estimator's services off the callbacks.
 */
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <ros/node_handle.h>
#include <visualization_msgs/Marker.h>

#include "ardrone_nav/AutopilotConfig.h"
#include "ardrone_nav/AutopilotStatus.h"
#include "ardrone_nav/LinkStatus.h"
#include "ardrone_nav/Navdata.h"
#include "ardrone_nav/core/plan/autopilot.h"

namespace ardrone_nav {

/// Everything the nodelet reads from its private parameters (docs/autopilot.md lists them).
struct AutopilotParameters {
  core::AutopilotOptions core;
  double rate = 100.0;          ///< Hz, control ticks (cmd_vel while active)
  double status_rate = 10.0;    ///< Hz, autopilot/status and autopilot/target
  std::string map_frame = "map";
  std::string plan;             ///< a plan file loaded (not started) at start-up; "" for none
  double service_check_period = 1.0;  ///< s between checks that the tracker's services exist
};

/// Reads and validates every parameter; throws std::runtime_error listing all bad ones.
AutopilotParameters readAutopilotParameters(const ros::NodeHandle& pnh);

/// The predicted state. Position and yaw from the pose (header.frame_id, `map`); the twist is in child_frame_id
/// as nav_msgs/Odometry defines it (the body frame), or in header.frame_id when child_frame_id is empty or equal.
core::DroneState droneStateFromOdometry(const nav_msgs::Odometry& odometry);

/// ardrone_autonomy's state numbering (Navdata.state), with the emergency bit of ardrone_state.
core::FlightState flightStateFromNavdata(const Navdata& navdata);

core::LinkStatus linkStatusFromMessage(const LinkStatus& link);

/// TrackerState.state (msg/TrackerState.msg) as the core's; an unknown value is Lost (nothing to trust).
core::TrackerState trackerStateFromMessage(std::uint8_t state);

/// The dynamic_reconfigure gains as the controller's (the yaw gains converted from per degree).
core::ControllerGains gainsFromConfig(const AutopilotConfig& config);
/// The inverse, for the server's initial values.
AutopilotConfig configFromGains(const core::ControllerGains& gains);

geometry_msgs::Twist toTwist(const core::ControlCommand& command);

void toMessage(const core::AutopilotStatus& status, AutopilotStatus* message);

/// The diagnostics status from an autopilot/status message: WARN, naming them, while fallbacks are in force
/// (stale state, link lost, ...), OK otherwise, with the mode, the command, the target distance and the inputs.
void diagnoseAutopilot(const AutopilotStatus& status, diagnostic_updater::DiagnosticStatusWrapper& stat);

/// The target as an arrow (id 0) and the initial reach distance as a sphere (id 1) in map_frame; DELETEALL-style
/// deletions (action DELETE) when there is no target.
std::vector<visualization_msgs::Marker> targetMarkers(const core::AutopilotStatus& status, const std::string& frame,
                                                      const ros::Time& stamp);

/**
 * @brief Calls std_srvs/Trigger services on a thread of its own, so that no callback waits for another node, and
 * keeps checking whether the tracker's services exist (TrackerInterface).
 *
 * The thread is owned and joined here. Results are handed to `report` (severity, text) from that thread.
 */
class ServiceWorker : public core::TrackerInterface {
 public:
  using Report = std::function<void(core::Severity, const std::string&)>;

  ServiceWorker(const ros::NodeHandle& nh, double check_period, Report report);
  ~ServiceWorker() override;
  ServiceWorker(const ServiceWorker&) = delete;
  ServiceWorker& operator=(const ServiceWorker&) = delete;

  /// Queues the service call of an action (the takeoff and land actions are topics, not for this worker).
  void call(core::ActionType action);
  bool trackerAvailable() const override { return tracker_available_.load(); }

  /// The service an action calls ("tracker/start_init", ...); "" for takeoff and land.
  static const char* serviceOf(core::ActionType action);

 private:
  void run();

  ros::NodeHandle nh_;
  double check_period_;
  Report report_;
  std::atomic<bool> tracker_available_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<core::ActionType> queue_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace ardrone_nav
