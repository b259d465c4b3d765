#include "ardrone_nav/ros/driver_outputs.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <vector>

#include <boost/make_shared.hpp>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Vector3Stamped.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/image_encodings.h>

#include "ardrone_nav/DroneState.h"
#include "ardrone_nav/LinkStatus.h"
#include "ardrone_nav/Navdata.h"
#include "ardrone_nav/core/protocol/units.h"
#include "ardrone_nav/ros/driver_conversions.h"

namespace ardrone_nav {

namespace {

using diagnostic_msgs::DiagnosticStatus;
constexpr double kDegToRad = core::kPi / 180.0;

std::unique_ptr<camera_info_manager::CameraInfoManager> makeCameraInfo(const ros::NodeHandle& nh,
                                                                       const std::string& name,
                                                                       const std::string& url,
                                                                       const std::string& parameter) {
  auto manager = std::make_unique<camera_info_manager::CameraInfoManager>(nh, name);
  if (url.empty()) return manager;  // uncalibrated: camera_info carries the image size only
  if (!manager->validateURL(url)) {
    throw DriverParameterError("parameter " + parameter + " = '" + url +
                               "' is not a camera_info URL (file:///path.yaml or package://pkg/path.yaml)");
  }
  if (!manager->loadCameraInfo(url) || !manager->isCalibrated()) {
    throw DriverParameterError("parameter " + parameter + " = '" + url + "': the calibration could not be loaded");
  }
  return manager;
}

geometry_msgs::TransformStamped cameraTransform(const std::string& base, const std::string& camera, double x,
                                                double y, double roll, double pitch, double yaw) {
  geometry_msgs::TransformStamped t;
  t.header.stamp = ros::Time::now();
  t.header.frame_id = base;
  t.child_frame_id = camera;
  t.transform.translation.x = x;
  t.transform.translation.y = y;
  t.transform.rotation = quaternionFromRollPitchYaw(roll, pitch, yaw);
  return t;
}

// Wall seconds without ROS time after the first navdata before the driver warns, and between its warnings.
constexpr double kClockGrace = 2.0;
constexpr double kClockReportPeriod = 10.0;

double steadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

DriverOutputs::DriverOutputs(ros::NodeHandle nh, ros::NodeHandle private_nh, const std::string& name,
                             const DriverParameters& params)
    : params_(params), nh_(nh), image_transport_(nh), updater_(nh, private_nh, name) {
  // Publisher queues hold a second of data, so that a subscriber over TCP (rosbag record, a busy tool) that
  // stalls briefly loses nothing; latency-critical subscribers choose queue 1 on their side.
  navdata_pub_ = nh.advertise<Navdata>("ardrone/navdata", 200);
  imu_pub_ = nh.advertise<sensor_msgs::Imu>("ardrone/imu", 200);
  mag_pub_ = nh.advertise<geometry_msgs::Vector3Stamped>("ardrone/mag", 200);
  odometry_pub_ = nh.advertise<nav_msgs::Odometry>("ardrone/odometry", 200);
  state_pub_ = nh.advertise<DroneState>("ardrone/state", 1, true);
  link_status_pub_ = nh.advertise<LinkStatus>("ardrone/link_status", 10);
  image_pub_ = image_transport_.advertiseCamera("ardrone/image_raw", 30);
  front_pub_ = image_transport_.advertiseCamera("ardrone/front/image_raw", 30);
  bottom_pub_ = image_transport_.advertiseCamera("ardrone/bottom/image_raw", 30);
  // The calibrations live under ardrone/front and ardrone/bottom, like ardrone_autonomy's (set_camera_info too).
  front_info_ = makeCameraInfo(ros::NodeHandle(nh, "ardrone/front"), "ardrone_front", params.camera_info_url,
                               private_nh.resolveName("camera_info_url"));
  bottom_info_ = makeCameraInfo(ros::NodeHandle(nh, "ardrone/bottom"), "ardrone_bottom",
                                params.bottom_camera_info_url, private_nh.resolveName("bottom_camera_info_url"));
  if (params.publish_tf) {
    tf_ = std::make_unique<tf2_ros::TransformBroadcaster>();
    static_tf_ = std::make_unique<tf2_ros::StaticTransformBroadcaster>();
    publishStaticTransforms();
  }

  updater_.setHardwareID("ardrone@" + core::ipv4ToString(params.drone.address));
  updater_.add("Link", this, &DriverOutputs::diagnoseLink);
  updater_.add("Navdata", this, &DriverOutputs::diagnoseNavdata);
  updater_.add("Video", this, &DriverOutputs::diagnoseVideo);
  updater_.add("Battery", this, &DriverOutputs::diagnoseBattery);
  updater_.add("Security", this, &DriverOutputs::diagnoseSecurity);
}

void DriverOutputs::publishStaticTransforms() {
  // ardrone_autonomy's mounts: front camera 0.21 m ahead, optical frame (z forward, x right); bottom camera
  // looking down, 2 cm to the right.
  static_tf_->sendTransform(std::vector<geometry_msgs::TransformStamped>{
      cameraTransform(params_.base_frame, params_.front_camera_frame, 0.21, 0.0, -90.0 * kDegToRad, 0.0,
                      -90.0 * kDegToRad),
      cameraTransform(params_.base_frame, params_.bottom_camera_frame, 0.0, -0.02, 180.0 * kDegToRad, 0.0,
                      90.0 * kDegToRad)});
}

void DriverOutputs::publishNavdata(const core::NavdataSample& sample) {
  // Dead reckoning integrates every packet, listened to or not, so that a late subscriber gets the right pose.
  if (!(sample.stamp > 0.0)) {
    // ROS time has not started (use_sim_time before the first /clock): nothing can be stamped yet. Every launch on
    // sim time starts so for a moment (the driver may hear the drone before the simulator's first /clock arrives),
    // so only a wait longer than kClockGrace of wall time is a problem worth a warning: /clock is not coming.
    const double now = steadySeconds();
    if (unstamped_++ == 0) unstamped_since_ = now;
    const double waited = now - unstamped_since_;
    if (waited > kClockGrace && (unstamped_reported_ < 0.0 || now - unstamped_reported_ >= kClockReportPeriod)) {
      unstamped_reported_ = now;
      ROS_WARN("ardrone driver: ROS time is still zero %.1f s (wall) after the first navdata: /use_sim_time is set "
               "but nothing publishes /clock? %llu navdata packets not published so far",
               waited, static_cast<unsigned long long>(unstamped_));
    }
    return;
  }
  if (unstamped_ > 0) {
    if (unstamped_reported_ >= 0.0) {
      ROS_INFO("ardrone driver: ROS time started %.1f s (wall) after the first navdata; %llu navdata packets were "
               "not published before it", steadySeconds() - unstamped_since_,
               static_cast<unsigned long long>(unstamped_));
    }
    unstamped_ = 0;
    unstamped_reported_ = -1.0;
  }
  const core::DeadReckoningOutput dr =
      core::deadReckonNavdata(dead_reckoning_, core::deadReckoningInput(*sample.packet, sample.stamp));

  if (navdata_pub_.getNumSubscribers() > 0) {
    auto msg = boost::make_shared<Navdata>();
    toNavdataMsg(sample, params_.base_frame, *msg);
    navdata_pub_.publish(msg);
  }
  const bool physical = sample.packet->has(core::NavdataTag::PhysMeasures);
  if (physical && imu_pub_.getNumSubscribers() > 0) {
    auto msg = boost::make_shared<sensor_msgs::Imu>();
    toImuMsg(sample, params_.base_frame, params_.imu_orientation_covariance, params_.imu_angular_velocity_covariance,
             params_.imu_linear_acceleration_covariance, *msg);
    imu_pub_.publish(msg);
  }
  if (sample.packet->has(core::NavdataTag::Magneto) && mag_pub_.getNumSubscribers() > 0) {
    auto msg = boost::make_shared<geometry_msgs::Vector3Stamped>();
    if (toMagMsg(sample, params_.base_frame, *msg)) {
      mag_pub_.publish(msg);
    } else if (mag_missing_++ % 2000 == 0) {
      ROS_WARN("ardrone driver: the magnetometer reads zero on all axes: ardrone/mag is not published");
    }
  }
  const bool want_odometry = odometry_pub_.getNumSubscribers() > 0;
  if (want_odometry || tf_) {
    auto msg = boost::make_shared<nav_msgs::Odometry>();
    toOdometryMsg(dr, sample, params_.odom_frame, params_.base_frame, *msg);
    if (tf_) {
      geometry_msgs::TransformStamped t;
      t.header = msg->header;
      t.child_frame_id = params_.base_frame;
      t.transform.translation.x = msg->pose.pose.position.x;
      t.transform.translation.y = msg->pose.pose.position.y;
      t.transform.translation.z = msg->pose.pose.position.z;
      t.transform.rotation = msg->pose.pose.orientation;
      tf_->sendTransform(t);
    }
    if (want_odometry) odometry_pub_.publish(msg);
  }
  if (sample.packet->has(core::NavdataTag::Demo)) {
    const std::uint64_t key = droneStateKey(*sample.packet);
    if (!have_state_key_ || key != state_key_) {
      have_state_key_ = true;
      state_key_ = key;
      auto msg = boost::make_shared<DroneState>();
      toDroneStateMsg(sample, params_.base_frame, *msg);
      state_pub_.publish(msg);
    }
  }
}

cv::Mat DriverOutputs::allocateImage(int width, int height, int cv_type) {
  if (image_pub_.getNumSubscribers() == 0 && front_pub_.getNumSubscribers() == 0 &&
      bottom_pub_.getNumSubscribers() == 0) {
    return cv::Mat();  // decode, but do not copy a picture nobody looks at
  }
  pending_ = boost::make_shared<sensor_msgs::Image>();
  pending_->width = static_cast<std::uint32_t>(width);
  pending_->height = static_cast<std::uint32_t>(height);
  pending_->is_bigendian = false;
  const int channels = cv_type == CV_8UC3 ? 3 : 1;
  pending_->encoding = channels == 3 ? sensor_msgs::image_encodings::BGR8 : sensor_msgs::image_encodings::MONO8;
  pending_->step = static_cast<std::uint32_t>(width * channels);
  pending_->data.resize(static_cast<std::size_t>(pending_->step) * static_cast<std::size_t>(height));
  return cv::Mat(height, width, cv_type, pending_->data.data(), pending_->step);
}

void DriverOutputs::publishImage(const core::VideoFrameInfo& info, const cv::Mat& image) {
  if (!pending_) return;
  sensor_msgs::ImagePtr msg = std::move(pending_);
  pending_.reset();
  if (!(info.stamp > 0.0)) return;  // ROS time has not started: the frame cannot be stamped
  if (image.data != msg->data.data()) {
    // The decoder had to reallocate (it never does for a buffer of the right size and type): copy row by row.
    for (int r = 0; r < image.rows && r < static_cast<int>(msg->height); ++r) {
      std::memcpy(msg->data.data() + static_cast<std::size_t>(r) * msg->step, image.ptr(r),
                  std::min<std::size_t>(msg->step, image.cols * image.elemSize()));
    }
  }
  const bool bottom = info.camera_channel == 1;
  msg->header.stamp = toRosTime(info.stamp);
  msg->header.frame_id = bottom ? params_.bottom_camera_frame : params_.front_camera_frame;
  auto camera_info = boost::make_shared<sensor_msgs::CameraInfo>((bottom ? bottom_info_ : front_info_)->getCameraInfo());
  if (camera_info->width == 0) {
    camera_info->width = msg->width;  // uncalibrated: at least the size
    camera_info->height = msg->height;
  } else if (camera_info->width != msg->width || camera_info->height != msg->height) {
    if (size_mismatch_warnings_++ % 300 == 0) {
      ROS_WARN("ardrone driver: the %s camera's calibration is for %ux%u, the stream is %ux%u (video_codec?)",
               bottom ? "bottom" : "front", camera_info->width, camera_info->height, msg->width, msg->height);
    }
  }
  camera_info->header = msg->header;
  image_pub_.publish(msg, camera_info);
  (bottom ? bottom_pub_ : front_pub_).publish(msg, camera_info);
}

void DriverOutputs::publishStatus(const core::DriverStatus& status, const core::DroneEndpoints& drone) {
  status_ = status;
  auto msg = boost::make_shared<LinkStatus>();
  toLinkStatusMsg(status, drone, ros::Time::now(), *msg);
  link_status_pub_.publish(msg);
  updater_.update();
}

void DriverOutputs::diagnoseLink(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  const core::DriverStatus& s = status_;
  switch (s.link_state) {
    case core::LinkState::Connected: stat.summary(DiagnosticStatus::OK, "connected"); break;
    case core::LinkState::Degraded: stat.summary(DiagnosticStatus::WARN, "degraded: navdata late or thin, or no video"); break;
    case core::LinkState::Connecting: stat.summary(DiagnosticStatus::WARN, "connecting: no navdata yet"); break;
    case core::LinkState::Lost: stat.summary(DiagnosticStatus::ERROR, "lost: no navdata"); break;
  }
  std::size_t failed = 0;
  for (const auto& r : s.config_results) failed += r.outcome == core::ConfigOutcome::NoAck ||
                                                   r.outcome == core::ConfigOutcome::AckNotCleared;
  if (failed > 0 && s.link_state == core::LinkState::Connected) {
    stat.summary(DiagnosticStatus::WARN, std::to_string(failed) + " configuration keys not acknowledged");
  }
  stat.add("state", core::toString(s.link_state));
  stat.add("configured", s.configured);
  stat.add("configuration keys not acknowledged", failed);
  stat.add("round trip (ms)", s.round_trip.valid ? s.round_trip.median * 1e3 : -1.0);
  stat.add("round trip samples", s.round_trip.samples);
  stat.add("navdata gap (s)", s.navdata_gap);
  stat.add("link losses", s.link_losses);
  stat.add("reconfigurations", s.reconfigurations);
  stat.add("AT datagrams", s.at_datagrams);
  stat.add("AT send errors", s.at_send_errors);
  stat.add("sender overruns", s.sender_overruns);
  stat.add("clock offset (s)", s.clock.offset);
  stat.add("clock drift (ppm)", s.clock.drift * 1e6);
}

void DriverOutputs::diagnoseNavdata(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  const core::DriverStatus& s = status_;
  const bool full = s.have_navdata && !hasNavdataState(s.ardrone_state, core::NavdataState::NavdataDemo) &&
                    !hasNavdataState(s.ardrone_state, core::NavdataState::NavdataBootstrap);
  const double expected = full ? 200.0 : 15.0;
  if (!s.have_navdata) {
    stat.summary(DiagnosticStatus::WARN, "no navdata yet");
  } else if (s.navdata_rate < 0.5 * expected) {
    stat.summary(DiagnosticStatus::WARN, "navdata rate below half the expected rate");
  } else {
    stat.summary(DiagnosticStatus::OK, full ? "full mode" : "demo mode");
  }
  stat.add("rate (Hz)", s.navdata_rate);
  stat.add("expected rate (Hz)", expected);
  stat.add("accepted", s.navdata.accepted);
  stat.add("lost (sequence gaps)", s.navdata.lost);
  stat.add("malformed", s.navdata.malformed);
  stat.add("out of order", s.navdata.out_of_order);
  stat.add("truncated", s.navdata.truncated);
  stat.add("stamped at arrival", s.navdata.without_time);
  stat.add("last error", s.navdata.last_error);
}

void DriverOutputs::diagnoseVideo(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  const core::DriverStatus& s = status_;
  if (!params_.core.enable_video) {
    stat.summary(DiagnosticStatus::OK, "video disabled (~enable_video)");
    return;
  }
  if (!s.video_connected) {
    stat.summary(DiagnosticStatus::WARN, "not connected");
  } else if (s.video.decoded == 0) {
    stat.summary(DiagnosticStatus::WARN, "connected, no picture yet");
  } else if (s.video_rate < 5.0) {
    stat.summary(DiagnosticStatus::WARN, "frame rate below 5 fps");
  } else {
    stat.summary(DiagnosticStatus::OK, "streaming");
  }
  stat.add("rate (fps)", s.video_rate);
  stat.add("latency, arrival - stamp (ms)", s.video_latency * 1e3);
  stat.add("frames", s.video.frames);
  stat.add("decoded", s.video.decoded);
  stat.add("published", s.video.delivered);
  stat.add("waiting for IDR", s.video.waiting_for_idr);
  stat.add("decode errors", s.video.decode_errors);
  stat.add("garbage bytes", s.video.garbage_bytes);
  stat.add("stamped through the drone clock", s.video.stamps_drone_clock);
  stat.add("stamped through the PaVE clock", s.video.stamps_video_clock);
  stat.add("connections", s.video_connections);
  stat.add("reconnects", s.video_reconnects);
}

void DriverOutputs::diagnoseBattery(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  const core::DriverStatus& s = status_;
  const double b = s.battery_percent;
  const bool low_bit = hasNavdataState(s.ardrone_state, core::NavdataState::BatteryLow);
  if (!s.have_navdata) {
    stat.summary(DiagnosticStatus::WARN, "unknown (no navdata)");
  } else if (low_bit || b < params_.battery_error) {
    stat.summary(DiagnosticStatus::ERROR, low_bit ? "low: take-off refused, land now" : "critical");
  } else if (b < params_.battery_warning) {
    stat.summary(DiagnosticStatus::WARN, "low");
  } else {
    stat.summary(DiagnosticStatus::OK, "ok");
  }
  stat.add("percent", b);
  stat.add("battery low bit", low_bit);
}

void DriverOutputs::diagnoseSecurity(diagnostic_updater::DiagnosticStatusWrapper& stat) {
  const core::DriverStatus& s = status_;
  const std::uint64_t foreign = s.navdata.spoofed + s.video.spoofed_chunks;
  if (foreign > 0) {
    stat.summary(DiagnosticStatus::WARN, "datagrams from another source than the drone were dropped");
  } else {
    stat.summary(DiagnosticStatus::OK, "only the drone is heard");
  }
  stat.add("navdata from other sources (dropped)", s.navdata.spoofed);
  stat.add("video from other sources (dropped)", s.video.spoofed_chunks);
  stat.add("paired (network:owner_mac)", !params_.core.settings.owner_mac.empty());
}

}  // namespace ardrone_nav
