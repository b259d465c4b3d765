/**
 * @file tracker_ros.h
 * @brief The Tracker nodelet's ROS glue (docs/tracker.md, "The Tracker nodelet"): its validated parameters, the
 * camera from a CameraInfo, and the messages built from the tracking core's results (pose, state, map cloud,
 * keyframe markers, debug image). The nodelet itself (src/nodelets/tracker_nodelet.cpp) is wiring and threads.
 */
#pragma once

#include <memory>
#include <string>

#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <opencv2/core/mat.hpp>
#include <ros/node_handle.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/PointCloud2.h>
#include <visualization_msgs/MarkerArray.h>

#include "ardrone_nav/TrackerConfig.h"
#include "ardrone_nav/TrackerState.h"
#include "ardrone_nav/core/tracking/flight_inputs.h"
#include "ardrone_nav/core/tracking/tracker.h"

namespace ardrone_nav {

struct TrackerParameters {
  core::tracking::TrackerConfig core;
  std::string map_frame = "map";          ///< the estimator's metric world frame
  std::string slam_frame = "slam";        ///< frame_id of tracker/pose and tracker/map_points_slam (unscaled)
  double gravity_window = 1.0;            ///< s of navdata attitude averaged for the first keyframe's gravity
  bool use_prior = true;                  ///< the estimator's odometry as the pose prior
  double prior_max_ahead = 0.06;          ///< s an image may be newer than the newest odometry (held)
  double map_rate = 1.0;                  ///< Hz of tracker/map_points and tracker/keyframes (when the map changed)
  Eigen::Isometry3d body_from_camera = Eigen::Isometry3d::Identity();  ///< the front camera's mount (metric)
};

/// Reads and validates the private parameters; throws std::runtime_error listing every bad one.
TrackerParameters readTrackerParameters(const ros::NodeHandle& private_nh);

/// The camera of a CameraInfo (plumb_bob or no distortion); throws std::invalid_argument naming what is wrong
/// (an uncalibrated camera_info with K all zero, another distortion model, a distortion that folds over).
core::tracking::CameraParameters cameraFromInfo(const sensor_msgs::CameraInfo& info);

/// dynamic_reconfigure <-> the tracking core's live thresholds.
TrackerConfig configFromThresholds(const core::tracking::TrackerConfig& c);
core::tracking::TrackerConfig applyConfig(const TrackerConfig& config, core::tracking::TrackerConfig c);

/// geometry_msgs/Pose <-> Eigen (the quaternion normalised on the way in).
geometry_msgs::Pose poseMessage(const Eigen::Isometry3d& T);
Eigen::Isometry3d isometryOf(const geometry_msgs::Pose& p);

/// tracker/pose: the camera in the SLAM frame (the covariance's position part in SLAM units squared).
void toPoseMessage(const core::tracking::TrackResult& r, const ros::Time& stamp, const std::string& slam_frame,
                   geometry_msgs::PoseWithCovarianceStamped& out);
/// tracker/state for a frame; counters from the core and the frames dropped by the nodelet.
void toStateMessage(const core::tracking::TrackResult& r, const core::tracking::TrackerCounters& counters,
                    std::uint32_t frames_dropped, const ros::Time& stamp, double total_ms, TrackerState& out);

/// The map's points as an xyz PointCloud2, in the SLAM frame (placement null) or in the metric world.
void toPointCloud(const core::tracking::MapSnapshot& map, const core::tracking::SlamPlacement* placement,
                  const ros::Time& stamp, const std::string& frame, sensor_msgs::PointCloud2& out);
/// The keyframes' cameras as arrows (optical axis) and the path through them, in the world (placement given).
void toKeyframeMarkers(const core::tracking::MapSnapshot& map, const core::tracking::SlamPlacement& placement,
                       const ros::Time& stamp, const std::string& frame, visualization_msgs::MarkerArray& out);
/// The debug image: the grey frame with inliers (green, size by level), rejected (red) and the state written.
cv::Mat drawDebugImage(const cv::Mat& grey, const core::tracking::TrackResult& r);

}  // namespace ardrone_nav
