/**
 * @file driver_outputs.h
 * @brief Everything the Driver nodelet publishes: navdata, imu, mag, odometry, drone state, images with camera
 * info, link status, diagnostics and (optionally) tf. It turns the core's samples into messages; the nodelet
 * only wires it to the core Driver's sinks.
 *
 * Threads: publishNavdata() runs on the driver's navdata thread, allocateImage()/publishImage() on its video
 * thread, publishStatus() on the nodelet's status timer. Each touches its own members only (the parameters are
 * read-only), which is why there is no lock here; roscpp publishers may be used from any thread.
 *
 * Messages are built only when someone listens (the dead reckoning integrates every packet regardless), and
 * published as shared pointers that are never touched again, so subscribers in the same nodelet manager get
 * them without a copy (images in particular: decoded once, straight into the published message's buffer).
 */
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include <camera_info_manager/camera_info_manager.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <image_transport/image_transport.h>
#include <opencv2/core/mat.hpp>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include "ardrone_nav/core/driver/dead_reckoning.h"
#include "ardrone_nav/core/driver/driver.h"
#include "ardrone_nav/ros/driver_parameters.h"

namespace ardrone_nav {

class DriverOutputs {
 public:
  /**
   * Advertises every topic relative to `nh` (the nodelet's namespace), loads the camera calibrations.
   * @param name the nodelet's name, which names its diagnostics ("ardrone_driver: Link"), as in the other nodelets
   * @throws DriverParameterError when ~camera_info_url (or ~bottom_camera_info_url) is given but cannot be loaded
   */
  DriverOutputs(ros::NodeHandle nh, ros::NodeHandle private_nh, const std::string& name, const DriverParameters& params);

  /// ardrone/navdata, imu, mag, odometry, state (on change) and tf: one navdata sample (navdata thread).
  void publishNavdata(const core::NavdataSample& sample);
  /// A buffer for the next decoded picture: the data of the Image about to be published, or an empty Mat when
  /// nobody subscribes to any image topic (video thread).
  cv::Mat allocateImage(int width, int height, int cv_type);
  /// Publishes the picture allocateImage() handed out, stamped at its capture (video thread).
  void publishImage(const core::VideoFrameInfo& info, const cv::Mat& image);
  /// ardrone/link_status and diagnostics from a status snapshot (status timer).
  void publishStatus(const core::DriverStatus& status, const core::DroneEndpoints& drone);

 private:
  void diagnoseLink(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void diagnoseNavdata(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void diagnoseVideo(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void diagnoseBattery(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void diagnoseSecurity(diagnostic_updater::DiagnosticStatusWrapper& stat);
  void publishStaticTransforms();

  DriverParameters params_;
  ros::NodeHandle nh_;

  // Navdata thread.
  ros::Publisher navdata_pub_, imu_pub_, mag_pub_, odometry_pub_, state_pub_;
  core::DeadReckoningState dead_reckoning_;
  bool have_state_key_ = false;
  std::uint64_t state_key_ = 0;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_;
  std::uint64_t mag_missing_ = 0;
  // Navdata that came while ROS time was still zero (use_sim_time before the first /clock): how many, since when
  // (steady clock), and whether that was reported. A launch under sim time always starts so for a moment.
  std::uint64_t unstamped_ = 0;
  double unstamped_since_ = 0.0;
  double unstamped_reported_ = -1.0;

  // Video thread.
  image_transport::ImageTransport image_transport_;
  image_transport::CameraPublisher image_pub_, front_pub_, bottom_pub_;
  std::unique_ptr<camera_info_manager::CameraInfoManager> front_info_, bottom_info_;
  sensor_msgs::ImagePtr pending_;
  std::uint64_t size_mismatch_warnings_ = 0;

  // Status timer.
  ros::Publisher link_status_pub_;
  diagnostic_updater::Updater updater_;
  core::DriverStatus status_;
  std::unique_ptr<tf2_ros::StaticTransformBroadcaster> static_tf_;
};

}  // namespace ardrone_nav
