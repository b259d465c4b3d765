#include "ardrone_nav/ros/driver_parameters.h"

#include <cmath>

#include <xmlrpcpp/XmlRpcValue.h>

#include "ardrone_nav/core/driver/drone_settings.h"
#include "ardrone_nav/core/net/endpoint.h"
#include "ardrone_nav/ros/parameters.h"

namespace ardrone_nav {

namespace {

// A 3x3 covariance given as a list of 9 numbers (ardrone_autonomy's ~cov/* parameters); absent: zeros.
std::array<double, 9> readCovariance(const ros::NodeHandle& nh, ParameterReader& p, const std::string& name) {
  std::array<double, 9> out{};
  XmlRpc::XmlRpcValue v;
  if (!nh.getParam(name, v)) return out;
  if (v.getType() != XmlRpc::XmlRpcValue::TypeArray || v.size() != 9) {
    p.fail(name, "must be a list of 9 numbers (a row-major 3x3 covariance)");
    return out;
  }
  for (int i = 0; i < 9; ++i) {
    XmlRpc::XmlRpcValue& e = v[i];
    if (e.getType() == XmlRpc::XmlRpcValue::TypeDouble) {
      out[static_cast<std::size_t>(i)] = static_cast<double>(e);
    } else if (e.getType() == XmlRpc::XmlRpcValue::TypeInt) {
      out[static_cast<std::size_t>(i)] = static_cast<int>(e);
    } else {
      p.fail(name, "element " + std::to_string(i) + " is not a number");
      return out;
    }
  }
  for (int i : {0, 4, 8}) {
    if (!(out[static_cast<std::size_t>(i)] >= 0.0)) p.fail(name, "has a negative variance on its diagonal");
  }
  return out;
}

std::uint16_t port(ParameterReader& p, const std::string& name, int fallback, int lo) {
  return static_cast<std::uint16_t>(p.integer(name, fallback, lo, 65535));
}

double number(ParameterReader& p, const std::string& name, double fallback, const core::SettingRange& r) {
  return p.number(name, fallback, r.min, r.max);
}

}  // namespace

DriverParameters readDriverParameters(const ros::NodeHandle& pnh) {
  ParameterReader p(pnh);
  DriverParameters out;

  // Where the drone is (the port names are the simulator's).
  const std::string ip = p.text("drone_ip", "192.168.1.1");
  if (auto address = core::Endpoint::parseAddress(ip)) {
    out.drone.address = address.value();
  } else {
    p.fail("drone_ip", "'" + ip + "' is not an IPv4 address like 192.168.1.1");
  }
  out.drone.at_port = port(p, "at_port", 5556, 1);
  out.drone.navdata_port = port(p, "navdata_port", 5554, 1);
  out.drone.video_port = port(p, "video_port", 5555, 1);
  out.navdata_local_port = port(p, "navdata_local_port", 0, 0);
  out.at_local_port = port(p, "at_local_port", 0, 0);
  out.replay_file = p.text("replay_file", "");
  out.replay_speed = p.number("replay_speed", 1.0, 0.0, 100.0);
  out.record_file = p.text("record_file", "");
  if (!out.replay_file.empty() && !out.record_file.empty() && out.replay_file == out.record_file) {
    p.fail("record_file", "is the file being replayed (~replay_file)");
  }

  // The drone's configuration: ardrone_autonomy's parameter names and units (the SDK keys').
  core::DriverOptions& o = out.core;
  core::DroneSettings& s = o.settings;
  o.configure = p.boolean("configure", true);
  s.navdata_demo = p.boolean("navdata_demo", false);
  s.navdata_options = static_cast<std::uint32_t>(
      p.integer("navdata_options", static_cast<int>(core::kDefaultDemoNavdataOptions), 0, (1 << 28) - 1));
  s.euler_angle_max = number(p, "euler_angle_max", s.euler_angle_max, core::kEulerAngleMaxRange);
  s.control_vz_max = number(p, "control_vz_max", s.control_vz_max, core::kControlVzMaxRange);
  s.control_yaw = number(p, "control_yaw", s.control_yaw, core::kControlYawRange);
  s.altitude_max = number(p, "altitude_max", s.altitude_max, core::kAltitudeMaxRange);
  s.altitude_min = number(p, "altitude_min", s.altitude_min, core::kAltitudeMinRange);
  s.outdoor = p.boolean("outdoor", false);
  s.flight_without_shell = p.boolean("flight_without_shell", false);
  s.video_codec = p.integer("video_codec", core::kVideoCodecH264_360p, core::kVideoCodecH264_360p,
                            core::kVideoCodecH264_720p);
  s.codec_fps = p.integer("codec_fps", 30, static_cast<int>(core::kCodecFpsRange.min),
                          static_cast<int>(core::kCodecFpsRange.max));
  s.bitrate = p.integer("bitrate", 0, 0, static_cast<int>(core::kBitrateRange.max));
  s.video_channel = p.integer("video_channel", 0, 0, 1);
  s.owner_mac = p.text("owner_mac", "");
  s.session_id = p.text("session_id", "00000000");
  s.profile_id = p.text("profile_id", "00000000");
  s.application_id = p.text("application_id", "00000000");
  if (p.ok()) {
    // The checks that involve the values together (altitude_min < altitude_max, MAC and id formats, ...).
    if (auto e = core::validate(s)) p.fail(e->name, e->message);
  }

  // Command side.
  o.commands.cmd_vel_timeout = p.number("cmd_vel_timeout", 0.5, 0.0, 10.0);
  o.land_on_shutdown = p.boolean("land_on_shutdown", true);

  // Handshake and round trip.
  o.sequencer.ack_timeout = p.number("config_ack_timeout", 0.5, 0.05, 5.0);
  o.sequencer.max_attempts = p.integer("config_attempts", 3, 1, 10);
  o.sequencer.probe_period = p.number("round_trip_period", 2.0, 0.0, 60.0);
  o.round_trip_window = static_cast<std::size_t>(p.integer("round_trip_window", 15, 1, 1000));

  // Link supervision.
  o.supervisor.degraded_gap = p.number("link_degraded_gap", 0.25, 0.02, 10.0);
  o.supervisor.lost_timeout = p.number("link_lost_timeout", 1.0, 0.1, 60.0);
  if (o.supervisor.lost_timeout <= o.supervisor.degraded_gap) {
    p.fail("link_lost_timeout", "must be longer than ~link_degraded_gap");
  }
  o.supervisor.min_rate_fraction = p.number("navdata_min_rate_fraction", 0.5, 0.0, 1.0);
  o.supervisor.trigger_interval = p.number("navdata_trigger_interval", 0.25, 0.05, 10.0);
  o.supervisor.video_degraded_gap = p.number("video_degraded_gap", 1.0, 0.1, 60.0);
  o.supervisor.video_reconnect_gap = p.number("video_reconnect_gap", 2.0, 0.2, 60.0);

  // Video.
  o.enable_video = p.boolean("enable_video", true);
  o.video_connect_timeout = p.number("video_connect_timeout", 0.5, 0.05, 10.0);
  o.video_retry_interval = p.number("video_retry_interval", 0.5, 0.05, 60.0);
  o.video.timestamp_offset = p.number("video_timestamp_offset", 0.0, -1.0, 1.0);
  o.video.video_latency = p.number("video_latency", 0.06, 0.0, 2.0);
  o.video.max_latency = p.number("video_max_latency", 2.0, 0.1, 10.0);
  out.image_encoding = p.text("image_encoding", "mono8", {"mono8", "bgr8"});
  o.video.format = out.image_encoding == "bgr8" ? core::VideoPixelFormat::Bgr8 : core::VideoPixelFormat::Mono8;
  out.camera_info_url = p.text("camera_info_url", "package://ardrone_nav/config/ardrone_front.yaml");
  out.bottom_camera_info_url = p.text("bottom_camera_info_url", "");

  // Frames and outputs.
  out.base_frame = p.text("base_frame", "base_link");
  out.odom_frame = p.text("odom_frame", "odom");
  out.front_camera_frame = p.text("front_camera_frame", "ardrone_base_frontcam");
  out.bottom_camera_frame = p.text("bottom_camera_frame", "ardrone_base_bottomcam");
  for (const auto& [name, value] : {std::pair<const char*, const std::string*>{"base_frame", &out.base_frame},
                                    {"odom_frame", &out.odom_frame},
                                    {"front_camera_frame", &out.front_camera_frame},
                                    {"bottom_camera_frame", &out.bottom_camera_frame}}) {
    if (value->empty()) p.fail(name, "must not be empty");
  }
  out.publish_tf = p.boolean("publish_tf", false);
  out.status_rate = p.number("status_rate", 10.0, 0.1, 100.0);
  out.battery_warning = p.number("battery_warning", 30.0, 0.0, 100.0);
  out.battery_error = p.number("battery_error", 15.0, 0.0, 100.0);
  if (out.battery_error > out.battery_warning) p.fail("battery_error", "must not be above ~battery_warning");
  out.imu_linear_acceleration_covariance = readCovariance(pnh, p, "cov/imu_la");
  out.imu_angular_velocity_covariance = readCovariance(pnh, p, "cov/imu_av");
  out.imu_orientation_covariance = readCovariance(pnh, p, "cov/imu_or");

  if (!p.ok()) throw DriverParameterError("invalid parameters:\n" + p.report());
  return out;
}

}  // namespace ardrone_nav
