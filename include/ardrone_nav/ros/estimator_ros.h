/**
 * @file estimator_ros.h
 * @brief The StateEstimator nodelet's ROS side: its typed, validated parameters (readEstimatorParameters()), the
 * dynamic_reconfigure mapping, and the conversions between messages and the core's types
 * (core/estimation/state_estimator.h). docs/estimator.md lists every parameter.
 */
#pragma once

#include <stdexcept>
#include <string>

#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <ros/node_handle.h>

#include "ardrone_nav/FilterState.h"
#include "ardrone_nav/Navdata.h"
#include "ardrone_nav/StateEstimatorConfig.h"
#include "ardrone_nav/TrackerState.h"
#include "ardrone_nav/core/estimation/state_estimator.h"

namespace ardrone_nav {

/// Everything the StateEstimator nodelet reads at load.
struct EstimatorParameters {
  core::estimation::EstimatorOptions core;
  std::string map_frame = "map";
  std::string odom_frame = "odom";
  std::string base_frame = "base_link";
  std::string camera_frame = "ardrone_base_frontcam";
  bool publish_tf = true;          ///< map -> odom -> base_link
  bool publish_camera_tf = true;   ///< the static base_link -> camera_frame
  double publish_rate = 100.0;     ///< Hz of estimator/predicted (the autopilot's 100 Hz)
  double state_rate = 50.0;        ///< Hz of estimator/state, estimator/odometry and tf
  double path_rate = 5.0;          ///< Hz at which a pose is appended to the paths
  int path_length = 3000;          ///< poses kept per path
  double warn_period = 5.0;        ///< s between warnings about rejected input
  /// s without a navdata message after which estimator/predicted stops (the estimate would be a blind prediction
  /// from the commands): the autopilot's stale-state timeout then sends firmware hover.
  double navdata_timeout = 0.25;
  /// false: no delay compensation, for comparison (scripts/experiments' link-delay experiment): every navdata
  /// packet and visual pose is fused at its arrival here instead of its stamp, every delay is 0, and
  /// estimator/predicted is the estimate at now, not predicted to when the next command acts.
  bool delay_compensation = true;
};

/// The error of readEstimatorParameters(): what() lists every bad parameter, one per line.
class EstimatorParameterError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/**
 * @brief Reads and validates every private parameter.
 *
 * c4, c6 and c8 default to the drone's configured limits ~euler_angle_max (rad), ~control_yaw (rad/s) and
 * ~control_vz_max (mm/s), the driver's parameter names and units (method.md §6); set them to override.
 * @throws EstimatorParameterError naming every bad parameter, its value and what is allowed
 */
EstimatorParameters readEstimatorParameters(const ros::NodeHandle& private_nh);

class ParameterReader;
/// The front camera's mount, body <- camera optical frame (metric): ~camera_x, _y, _z (m) and ~camera_roll, _pitch,
/// _yaw (rad), by default the AR.Drone 2.0's (ardroneFrontCameraMount). The StateEstimator and the Tracker read it
/// with the same names, so that one setting serves both.
Eigen::Isometry3d readCameraMount(ParameterReader& p);

/// The dynamic_reconfigure values of `options` (the server's initial configuration).
StateEstimatorConfig configFromOptions(const core::estimation::EstimatorOptions& options);
/// `options` with the dynamic_reconfigure values applied.
core::estimation::EstimatorOptions applyConfig(const StateEstimatorConfig& config,
                                               const core::estimation::EstimatorOptions& options);

/// A navdata message (ardrone_autonomy's fields and signs) in SI units: the conversions of core/protocol/units.h.
core::estimation::NavdataMeasurement toMeasurement(const Navdata& navdata);
/// A cmd_vel (already REP 103 terms) as the model's input, stamped `stamp`.
core::estimation::CommandSample toCommand(const geometry_msgs::Twist& twist, double stamp);
/// A tracker pose (SLAM <- camera optical, unscaled).
core::estimation::VisualPose toVisualPose(const geometry_msgs::PoseWithCovarianceStamped& pose);
/// The tracker state (an unknown value is LOST: the pose is not trusted).
core::estimation::TrackerStatus toTrackerStatus(std::uint8_t state);

/// An estimate as nav_msgs/Odometry: pose in `map_frame` with its covariance, twist in `base_frame` (REP 105).
void toOdometry(const core::estimation::EstimateSnapshot& estimate, const std::string& map_frame,
                const std::string& base_frame, nav_msgs::Odometry& out);
/// The pose of an estimate.
geometry_msgs::PoseStamped toPose(const core::estimation::EstimateSnapshot& estimate, const std::string& map_frame);
/// The filter's state, scale, delays and counters.
void toFilterState(const core::estimation::StateEstimator& estimator, const std::string& map_frame, FilterState& out);

/**
 * @brief The diagnostics status of the estimator from its latest FilterState (null: none yet).
 *
 * WARN while there is no estimate yet or navdata is stale (estimator/predicted stopped, the autopilot hovers),
 * OK otherwise, with the source of the position (navdata only, or vision), the scale, the delays, and the input
 * that was rejected, each counter by name.
 */
void diagnoseEstimator(const FilterState* state, diagnostic_updater::DiagnosticStatusWrapper& stat);

}  // namespace ardrone_nav
