#include "ardrone_nav/ros/driver_conversions.h"

#include <algorithm>
#include <cmath>

#include "ardrone_nav/core/protocol/units.h"

namespace ardrone_nav {

namespace core_ns = ardrone_nav::core;

ros::Time toRosTime(double seconds) {
  if (!(seconds > 0.0)) return ros::Time(0, 0);
  return ros::Time(seconds);
}

geometry_msgs::Quaternion quaternionFromRollPitchYaw(double roll, double pitch, double yaw) {
  const double cr = std::cos(0.5 * roll), sr = std::sin(0.5 * roll);
  const double cp = std::cos(0.5 * pitch), sp = std::sin(0.5 * pitch);
  const double cy = std::cos(0.5 * yaw), sy = std::sin(0.5 * yaw);
  geometry_msgs::Quaternion q;
  q.w = cr * cp * cy + sr * sp * sy;
  q.x = sr * cp * cy - cr * sp * sy;
  q.y = cr * sp * cy + sr * cp * sy;
  q.z = cr * cp * sy - sr * sp * cy;
  return q;
}

void toNavdataMsg(const core_ns::NavdataSample& sample, const std::string& frame_id, Navdata& m) {
  const core_ns::NavdataPacket& p = *sample.packet;
  m.header.stamp = toRosTime(sample.stamp);
  m.header.frame_id = frame_id;

  // ---- ardrone_autonomy's fields ----
  m.batteryPercent = static_cast<float>(p.demo.vbat_flying_percentage);
  m.state = core_ns::autonomyState(p.demo);
  m.magX = p.magneto.mx;
  m.magY = p.magneto.my;
  m.magZ = p.magneto.mz;
  m.pressure = p.pressure_raw.pression_meas;
  m.temp = p.pressure_raw.temperature_meas;
  m.wind_speed = p.wind_speed.wind_speed;
  m.wind_angle = p.wind_speed.wind_angle;
  m.wind_comp_angle = p.wind_speed.wind_compensation_phi;
  const auto rot = core_ns::autonomyRotationDegrees(p.demo);
  m.rotX = static_cast<float>(rot[0]);
  m.rotY = static_cast<float>(rot[1]);
  m.rotZ = static_cast<float>(rot[2]);
  m.altd = core_ns::autonomyAltitudeMillimetres(p.demo);
  const auto v = core_ns::autonomyVelocityMmPerSecond(p.demo);
  m.vx = static_cast<float>(v[0]);
  m.vy = static_cast<float>(v[1]);
  m.vz = static_cast<float>(v[2]);
  const auto a = core_ns::autonomyAccelerationG(p.phys_measures);
  m.ax = static_cast<float>(a[0]);
  m.ay = static_cast<float>(a[1]);
  m.az = static_cast<float>(a[2]);
  m.motor1 = p.pwm.motor[0];
  m.motor2 = p.pwm.motor[1];
  m.motor3 = p.pwm.motor[2];
  m.motor4 = p.pwm.motor[3];
  const auto& d = p.vision_detect;
  const std::uint32_t tags = std::min<std::uint32_t>(d.nb_detected, core_ns::NavdataVisionDetect::kNumResults);
  m.tags_count = tags;
  m.tags_type.assign(d.type.begin(), d.type.begin() + tags);
  m.tags_xc.assign(d.xc.begin(), d.xc.begin() + tags);
  m.tags_yc.assign(d.yc.begin(), d.yc.begin() + tags);
  m.tags_width.assign(d.width.begin(), d.width.begin() + tags);
  m.tags_height.assign(d.height.begin(), d.height.begin() + tags);
  m.tags_orientation.assign(d.orientation_angle.begin(), d.orientation_angle.begin() + tags);
  m.tags_distance.resize(tags);
  for (std::uint32_t i = 0; i < tags; ++i) m.tags_distance[i] = static_cast<float>(d.dist[i]);
  m.tm = static_cast<float>(core_ns::navdataTimeMicroseconds(p.time.time) +
                            1e6 * core_ns::navdataTimeSeconds(p.time.time));

  // ---- extras ----
  m.sequence = p.sequence;
  m.ardrone_state = p.ardrone_state;
  m.vision_defined = p.vision_defined;
  m.ctrl_state = p.demo.ctrl_state;
  m.minor_state = core_ns::navdataCtrlMinor(p.demo.ctrl_state);
  m.options_present = p.present;
  m.drone_time = sample.drone_time;
  m.arrival = toRosTime(sample.arrival);
  m.stamped_from_drone_clock = sample.stamped_from_drone_clock;

  const auto& r = p.raw_measures;
  std::copy(r.raw_accs.begin(), r.raw_accs.end(), m.raw_accs.begin());
  std::copy(r.raw_gyros.begin(), r.raw_gyros.end(), m.raw_gyros.begin());
  std::copy(r.raw_gyros_110.begin(), r.raw_gyros_110.end(), m.raw_gyros_110.begin());
  m.vbat_raw = r.vbat_raw;
  m.alt_temp_raw = r.alt_temp_raw;

  const auto& ph = p.phys_measures;
  m.accs_temp = ph.accs_temp;
  m.gyro_temp = ph.gyro_temp;
  std::copy(ph.phys_accs.begin(), ph.phys_accs.end(), m.phys_accs.begin());
  std::copy(ph.phys_gyros.begin(), ph.phys_gyros.end(), m.phys_gyros.begin());
  std::copy(p.gyros_offsets.offset_g.begin(), p.gyros_offsets.offset_g.end(), m.gyros_offsets.begin());
  m.theta_a = p.euler_angles.theta_a;
  m.phi_a = p.euler_angles.phi_a;

  const auto& pw = p.pwm;
  std::copy(pw.sat_motor.begin(), pw.sat_motor.end(), m.sat_motor.begin());
  m.gaz_feed_forward = pw.gaz_feed_forward;
  m.gaz_altitude = pw.gaz_altitude;
  m.altitude_integral = pw.altitude_integral;
  m.vz_ref = pw.vz_ref;
  m.u_pitch = pw.u_pitch;
  m.u_roll = pw.u_roll;
  m.u_yaw = pw.u_yaw;
  std::copy(pw.current_motor.begin(), pw.current_motor.end(), m.current_motor.begin());

  const auto& al = p.altitude;
  m.altitude_vision = al.altitude_vision;
  m.altitude_vz = al.altitude_vz;
  m.altitude_ref = al.altitude_ref;
  m.altitude_raw = al.altitude_raw;
  m.obs_acc_z = al.obs_acc_z;
  m.obs_alt = al.obs_alt;
  m.obs_state = al.obs_state;
  m.est_state = al.est_state;

  std::copy(p.vision_of.of_dx.begin(), p.vision_of.of_dx.end(), m.of_dx.begin());
  std::copy(p.vision_of.of_dy.begin(), p.vision_of.of_dy.end(), m.of_dy.begin());

  const auto& vi = p.vision;
  m.vision_state = vi.vision_state;
  m.theta_capture = vi.theta_capture;
  m.phi_capture = vi.phi_capture;
  m.psi_capture = vi.psi_capture;
  m.altitude_capture = vi.altitude_capture;
  m.time_capture = vi.time_capture;
  std::copy(vi.body_v.begin(), vi.body_v.end(), m.body_v.begin());

  const auto& mg = p.magneto;
  std::copy(mg.magneto_raw.begin(), mg.magneto_raw.end(), m.magneto_raw.begin());
  std::copy(mg.magneto_rectified.begin(), mg.magneto_rectified.end(), m.magneto_rectified.begin());
  std::copy(mg.magneto_offset.begin(), mg.magneto_offset.end(), m.magneto_offset.begin());
  m.heading_unwrapped = mg.heading_unwrapped;
  m.heading_gyro_unwrapped = mg.heading_gyro_unwrapped;
  m.heading_fusion_unwrapped = mg.heading_fusion_unwrapped;
  m.magneto_calibration_ok = mg.magneto_calibration_ok;
  m.magneto_state = mg.magneto_state;
  m.magneto_radius = mg.magneto_radius;

  m.pressure_up = p.pressure_raw.up;
  m.pressure_ut = p.pressure_raw.ut;
  m.est_z = p.kalman_pressure.est_z;
  m.est_zdot = p.kalman_pressure.est_zdot;
  m.offset_pressure = p.kalman_pressure.offset_pressure;
  m.wind_compensation_theta = p.wind_speed.wind_compensation_theta;
  m.wind_compensation_phi = p.wind_speed.wind_compensation_phi;

  const auto& vs = p.video_stream;
  m.video_quant = vs.quant;
  m.video_frame_size = vs.frame_size;
  m.video_frame_number = vs.frame_number;
  m.video_out_bitrate = vs.out_bitrate;
  m.video_desired_bitrate = vs.desired_bitrate;
  m.video_tcp_queue_level = vs.tcp_queue_level;
  m.video_fifo_queue_level = vs.fifo_queue_level;

  m.watchdog = p.watchdog.watchdog;
  m.wifi_link_quality = p.wifi.link_quality;
  m.hdvideo_state = p.hdvideo_stream.hdvideo_state;
  m.gps_plugged = p.gps.is_gps_plugged != 0;
  m.gps_satellites = p.gps.nbsat;
  m.gps_latitude = p.gps.latitude;
  m.gps_longitude = p.gps.longitude;
  m.gps_elevation = p.gps.elevation;
}

void toImuMsg(const core_ns::NavdataSample& sample, const std::string& frame_id,
              const std::array<double, 9>& orientation_covariance,
              const std::array<double, 9>& angular_velocity_covariance,
              const std::array<double, 9>& linear_acceleration_covariance, sensor_msgs::Imu& m) {
  const core_ns::NavdataPacket& p = *sample.packet;
  m.header.stamp = toRosTime(sample.stamp);
  m.header.frame_id = frame_id;
  const auto rpy = core_ns::autonomyRotationRadians(p.demo);
  m.orientation = quaternionFromRollPitchYaw(rpy[0], rpy[1], rpy[2]);
  const auto w = core_ns::autonomyAngularVelocityRadiansPerSecond(p.phys_measures);
  m.angular_velocity.x = w[0];
  m.angular_velocity.y = w[1];
  m.angular_velocity.z = w[2];
  const auto acc = core_ns::autonomyAccelerationMetresPerSecondSquared(p.phys_measures);
  m.linear_acceleration.x = acc[0];
  m.linear_acceleration.y = acc[1];
  m.linear_acceleration.z = acc[2];
  std::copy(orientation_covariance.begin(), orientation_covariance.end(), m.orientation_covariance.begin());
  std::copy(angular_velocity_covariance.begin(), angular_velocity_covariance.end(),
            m.angular_velocity_covariance.begin());
  std::copy(linear_acceleration_covariance.begin(), linear_acceleration_covariance.end(),
            m.linear_acceleration_covariance.begin());
}

bool toMagMsg(const core_ns::NavdataSample& sample, const std::string& frame_id, geometry_msgs::Vector3Stamped& m) {
  const auto& mg = sample.packet->magneto;
  const double x = mg.mx, y = mg.my, z = mg.mz;
  const double norm = std::sqrt(x * x + y * y + z * z);
  if (norm < 1e-9) return false;
  m.header.stamp = toRosTime(sample.stamp);
  m.header.frame_id = frame_id;
  m.vector.x = x / norm;
  m.vector.y = y / norm;
  m.vector.z = z / norm;
  return true;
}

void toOdometryMsg(const core_ns::DeadReckoningOutput& dr, const core_ns::NavdataSample& sample,
                   const std::string& odom_frame, const std::string& base_frame, nav_msgs::Odometry& m) {
  m.header.stamp = toRosTime(sample.stamp);
  m.header.frame_id = odom_frame;
  m.child_frame_id = base_frame;
  m.pose.pose.position.x = dr.x;
  m.pose.pose.position.y = dr.y;
  m.pose.pose.position.z = dr.z;
  m.pose.pose.orientation = quaternionFromRollPitchYaw(dr.roll, dr.pitch, dr.yaw);
  m.twist.twist.linear.x = dr.vx;
  m.twist.twist.linear.y = dr.vy;
  m.twist.twist.linear.z = dr.vz;
  const auto w = core_ns::autonomyAngularVelocityRadiansPerSecond(sample.packet->phys_measures);
  m.twist.twist.angular.x = w[0];
  m.twist.twist.angular.y = w[1];
  m.twist.twist.angular.z = w[2];
}

const char* droneStateName(std::uint32_t major) {
  static const char* const kNames[] = {"unknown", "init",       "landed",     "flying",  "hovering",
                                       "test",    "taking_off", "goto_hover", "landing", "looping"};
  return major < sizeof kNames / sizeof kNames[0] ? kNames[major] : "unknown";
}

std::uint64_t droneStateKey(const core_ns::NavdataPacket& p) {
  const std::uint32_t ignored = static_cast<std::uint32_t>(core_ns::NavdataState::CommandAck) |
                                static_cast<std::uint32_t>(core_ns::NavdataState::ComWatchdogProblem);
  return (static_cast<std::uint64_t>(p.ardrone_state & ~ignored) << 32) ^ p.demo.ctrl_state ^
         (static_cast<std::uint64_t>(p.demo.vbat_flying_percentage) << 24);
}

void toDroneStateMsg(const core_ns::NavdataSample& sample, const std::string& frame_id, DroneState& m) {
  using S = core_ns::NavdataState;
  const core_ns::NavdataPacket& p = *sample.packet;
  m.header.stamp = toRosTime(sample.stamp);
  m.header.frame_id = frame_id;
  const std::uint32_t major = core_ns::navdataCtrlMajor(p.demo.ctrl_state);
  m.state = static_cast<std::uint8_t>(std::min<std::uint32_t>(major, 255));
  m.state_name = droneStateName(major);
  m.minor_state = core_ns::navdataCtrlMinor(p.demo.ctrl_state);
  m.ardrone_state = p.ardrone_state;
  m.flying = p.state(S::Flying);
  m.emergency = p.state(S::Emergency);
  m.battery_low = p.state(S::BatteryLow);
  m.communication_lost = p.state(S::CommunicationLost);
  m.communication_watchdog = p.state(S::ComWatchdogProblem);
  m.motor_problem = p.state(S::MotorProblem);
  m.angles_out_of_range = p.state(S::AnglesOutOfRange);
  m.cutout = p.state(S::CutoutDetected);
  m.too_much_wind = p.state(S::TooMuchWind);
  m.ultrasound_deaf = p.state(S::UltrasoundDeaf);
  m.magnetometer_needs_calibration = p.state(S::MagnetoNeedsCalibration);
  m.user_emergency_landing = p.state(S::UserEmergencyLanding);
  m.navdata_demo = p.state(S::NavdataDemo);
  m.navdata_bootstrap = p.state(S::NavdataBootstrap);
  m.battery_percent = static_cast<float>(p.demo.vbat_flying_percentage);
}

void toLinkStatusMsg(const core_ns::DriverStatus& s, const core_ns::DroneEndpoints& drone, const ros::Time& stamp,
                     LinkStatus& m) {
  m.header.stamp = stamp;
  m.state = static_cast<std::uint8_t>(s.link_state);
  m.state_name = core_ns::toString(s.link_state);
  m.configured = s.configured;
  m.configuring = s.configuring;
  m.config.resize(s.config_results.size());
  for (std::size_t i = 0; i < s.config_results.size(); ++i) {
    const auto& r = s.config_results[i];
    ConfigKeyResult& c = m.config[i];
    c.key = r.key;
    c.value = r.value;
    c.outcome = static_cast<std::uint8_t>(r.outcome);
    c.outcome_name = core_ns::toString(r.outcome);
    c.attempts = static_cast<std::uint8_t>(std::clamp(r.attempts, 0, 255));
    c.round_trip = r.round_trip;
  }
  const auto& rt = s.round_trip;
  m.round_trip_valid = rt.valid;
  m.round_trip = rt.median;
  m.round_trip_min = rt.min;
  m.round_trip_max = rt.max;
  m.round_trip_last = rt.last;
  m.round_trip_last_raw = rt.last_raw;
  m.round_trip_stamp = toRosTime(rt.stamp);
  m.round_trip_samples = rt.samples;

  m.navdata_rate = s.navdata_rate;
  m.video_rate = s.video_rate;
  m.navdata_gap = s.navdata_gap;
  m.video_latency = s.video_latency;
  m.clock_offset = s.clock.valid ? s.clock.offset : 0.0;
  m.clock_drift_ppm = s.clock.drift * 1e6;
  m.clock_resets = s.clock_resets;
  m.battery_percent = static_cast<float>(s.battery_percent);

  const auto& n = s.navdata;
  m.navdata_datagrams = n.datagrams;
  m.navdata_accepted = n.accepted;
  m.navdata_spoofed = n.spoofed;
  m.navdata_malformed = n.malformed;
  m.navdata_truncated = n.truncated;
  m.navdata_out_of_order = n.out_of_order;
  m.navdata_lost = n.lost;
  m.navdata_sequence_restarts = n.sequence_restarts;
  m.navdata_without_time = n.without_time;
  m.navdata_last_error = n.last_error;

  const auto& v = s.video;
  m.video_connected = s.video_connected;
  m.video_connections = s.video_connections;
  m.video_connect_failures = s.video_connect_failures;
  m.video_reconnects = s.video_reconnects;
  m.video_bytes = v.bytes;
  m.video_frames = v.frames;
  m.video_decoded = v.decoded;
  m.video_published = v.delivered;
  m.video_waiting_for_idr = v.waiting_for_idr;
  m.video_decode_errors = v.decode_errors + v.conversion_errors;
  m.video_garbage_bytes = v.garbage_bytes;
  m.video_gaps = v.gaps;
  m.video_stamps_drone_clock = v.stamps_drone_clock;
  m.video_stamps_video_clock = v.stamps_video_clock;
  m.video_stamps_arrival = v.stamps_arrival;
  m.camera_channel = static_cast<std::uint8_t>(s.camera_channel);

  m.at_datagrams = s.at_datagrams;
  m.at_send_errors = s.at_send_errors;
  m.sender_overruns = s.sender_overruns;
  m.navdata_triggers = s.triggers;
  m.link_losses = s.link_losses;
  m.reconfigurations = s.reconfigurations;
  m.config_sends = s.config_sends;
  m.round_trip_probes = s.probes;
  m.round_trip_probe_failures = s.probe_failures;
  m.cmd_vel_received = s.commands.velocity_commands + s.commands.rejected_commands;
  m.cmd_vel_rejected = s.commands.rejected_commands;
  m.cmd_vel_stale_ticks = s.commands.stale_ticks;

  m.drone_address = core_ns::ipv4ToString(drone.address);
  m.navdata_local_port = s.navdata_local.port;
  m.video_local_port = s.video_local.port;
  m.replay = s.replay;
  m.replay_finished = s.replay_finished;
}

}  // namespace ardrone_nav
