/**
 * @file driver_parameters.h
 * @brief Every private parameter of the Driver nodelet, typed and validated in one readDriverParameters().
 *
 * docs/driver.md lists them all with type, default and range. The drone configuration keys keep
 * ardrone_autonomy's names and units (the SDK's: mm, mm/s, rad, rad/s), so its launch files keep working.
 */
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>

#include <ros/node_handle.h>

#include "ardrone_nav/core/driver/driver.h"
#include "ardrone_nav/core/driver/link.h"

namespace ardrone_nav {

/// Everything the Driver nodelet reads at load.
struct DriverParameters {
  core::DroneEndpoints drone;    ///< ~drone_ip, ~at_port, ~navdata_port, ~video_port
  std::uint16_t navdata_local_port = 0;  ///< ~navdata_local_port (0: ephemeral)
  std::uint16_t at_local_port = 0;       ///< ~at_local_port
  core::DriverOptions core;      ///< drone settings and every timing of the core
  std::string replay_file;       ///< ~replay_file: replay this capture instead of connecting
  double replay_speed = 1.0;     ///< ~replay_speed
  std::string record_file;       ///< ~record_file: record the session to this pcap

  std::string base_frame = "base_link";                   ///< navdata, imu, mag, odometry child frame
  std::string odom_frame = "odom";                        ///< odometry frame
  std::string front_camera_frame = "ardrone_base_frontcam";
  std::string bottom_camera_frame = "ardrone_base_bottomcam";
  bool publish_tf = false;                                ///< ardrone_autonomy-style tf
  std::string camera_info_url;                            ///< front camera calibration
  std::string bottom_camera_info_url;                     ///< bottom camera calibration ("" = uncalibrated)
  std::string image_encoding = "mono8";                   ///< mono8 or bgr8
  double status_rate = 10.0;                              ///< Hz of ardrone/link_status
  double battery_warning = 30.0;                          ///< % below which diagnostics warn
  double battery_error = 15.0;                            ///< % below which diagnostics report an error
  std::array<double, 9> imu_linear_acceleration_covariance{};  ///< ~cov/imu_la (ardrone_autonomy)
  std::array<double, 9> imu_angular_velocity_covariance{};     ///< ~cov/imu_av
  std::array<double, 9> imu_orientation_covariance{};          ///< ~cov/imu_or
};

/// The error of readDriverParameters(): what() lists every bad parameter, one per line.
class DriverParameterError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/**
 * @brief Reads and validates every parameter of `private_nh`.
 * @throws DriverParameterError naming every bad parameter, its value and its valid range
 */
DriverParameters readDriverParameters(const ros::NodeHandle& private_nh);

}  // namespace ardrone_nav
