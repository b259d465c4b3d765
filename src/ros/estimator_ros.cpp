#include "ardrone_nav/ros/estimator_ros.h"

#include <cmath>
#include <cstdint>
#include <string>
#include <utility>

#include "ardrone_nav/core/protocol/units.h"
#include "ardrone_nav/ros/parameters.h"

namespace ardrone_nav {

namespace est = core::estimation;

namespace {

constexpr double kDeg = est::kDegToRad;

geometry_msgs::Quaternion quaternionFromRpy(double roll, double pitch, double yaw) {
  const Eigen::Quaterniond q(est::rotationFromRollPitchYaw(roll, pitch, yaw));
  geometry_msgs::Quaternion m;
  m.x = q.x();
  m.y = q.y();
  m.z = q.z();
  m.w = q.w();
  return m;
}

}  // namespace

Eigen::Isometry3d readCameraMount(ParameterReader& p) {
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
  mount.translation() = Eigen::Vector3d(p.number("camera_x", 0.21, -10.0, 10.0), p.number("camera_y", 0.0, -10.0, 10.0),
                                        p.number("camera_z", 0.0, -10.0, 10.0));
  mount.linear() = est::rotationFromRollPitchYaw(p.number("camera_roll", -est::kPiValue / 2, -7.0, 7.0),
                                                 p.number("camera_pitch", 0.0, -7.0, 7.0),
                                                 p.number("camera_yaw", -est::kPiValue / 2, -7.0, 7.0));
  return mount;
}

EstimatorParameters readEstimatorParameters(const ros::NodeHandle& private_nh) {
  ParameterReader p(private_nh);
  EstimatorParameters out;
  est::EstimatorOptions& o = out.core;

  // The model: c4, c6, c8 from the drone's configured limits unless given.
  const double euler_angle_max = p.number("euler_angle_max", 0.2094, 0.0, 0.52);
  // mm/s, as the driver's (and ardrone_autonomy's) parameter of the same name, so one value serves both.
  const double control_vz_max = p.number("control_vz_max", 700.0, 200.0, 2000.0) / 1000.0;
  const double control_yaw = p.number("control_yaw", 1.745, 0.7, 6.11);
  est::ModelConstants m = est::ModelConstants::fromLimits(euler_angle_max, control_vz_max, control_yaw);
  m.c1 = p.number("c1", m.c1, 0.01, 50.0);
  m.c2 = p.number("c2", m.c2, 0.1, 100.0);
  m.c3 = p.number("c3", m.c3, 0.1, 90.0);
  m.c4 = p.number("c4", m.c4, 0.1, 60.0);
  m.c5 = p.number("c5", m.c5, 0.1, 90.0);
  m.c6 = p.number("c6", m.c6, 1.0, 720.0);
  m.c7 = p.number("c7", m.c7, 0.05, 90.0);
  m.c8 = p.number("c8", m.c8, 0.01, 5.0);
  m.tilt_command_clamp = p.number("tilt_command_clamp", m.tilt_command_clamp, 0.05, 1.0);
  m.descent_factor = p.number("descent_factor", m.descent_factor, 0.1, 5.0);
  o.model = m;

  est::NoiseOptions& n = o.noise;
  n.navdata_velocity = p.number("navdata_velocity", n.navdata_velocity, 1e-4, 100.0);
  n.navdata_velocity_vision_factor =
      p.number("navdata_velocity_vision_factor", n.navdata_velocity_vision_factor, 1.0, 1000.0);
  n.navdata_velocity_fallback_factor =
      p.number("navdata_velocity_fallback_factor", n.navdata_velocity_fallback_factor, 1.0, 1000.0);
  n.use_navdata_vz = p.boolean("use_navdata_vz", n.use_navdata_vz);
  n.navdata_vz = p.number("navdata_vz", n.navdata_vz, 1e-4, 100.0);
  n.navdata_attitude = kDeg * p.number("navdata_attitude_deg", n.navdata_attitude / kDeg, 1e-3, 57.0);
  n.navdata_yaw = kDeg * p.number("navdata_yaw_deg", n.navdata_yaw / kDeg, 1e-3, 57.0);
  n.navdata_yaw_vision = kDeg * p.number("navdata_yaw_vision_deg", n.navdata_yaw_vision / kDeg, 1e-3, 57.0);
  n.navdata_height = p.number("navdata_height", n.navdata_height, 1e-4, 10.0);
  n.navdata_height_vision = p.number("navdata_height_vision", n.navdata_height_vision, 1e-4, 10.0);
  n.visual_xy = p.number("visual_xy", n.visual_xy, 1e-4, 10.0);
  n.visual_z = p.number("visual_z", n.visual_z, 1e-4, 10.0);
  n.visual_attitude = kDeg * p.number("visual_attitude_deg", n.visual_attitude / kDeg, 1e-3, 57.0);
  n.visual_yaw = kDeg * p.number("visual_yaw_deg", n.visual_yaw / kDeg, 1e-3, 57.0);
  n.process.acceleration_xy = p.number("process_acceleration_xy", n.process.acceleration_xy, 1e-8, 1e4);
  n.process.acceleration_z = p.number("process_acceleration_z", n.process.acceleration_z, 1e-8, 1e4);
  n.process.attitude_rate = p.number("process_attitude_rate", n.process.attitude_rate, 1e-8, 1e4);
  n.process.yaw_acceleration = p.number("process_yaw_acceleration", n.process.yaw_acceleration, 1e-8, 1e4);

  est::DelayOptions& d = o.delays;
  d.navdata = p.number("navdata_delay", d.navdata, 0.0, 1.0);
  d.video = p.number("video_delay", d.video, 0.0, 1.0);
  d.control = p.number("control_delay", d.control, 0.0, 1.0);
  d.adapt_from_round_trip = p.boolean("adapt_delays", d.adapt_from_round_trip);
  d.round_trip_navdata_share = p.number("round_trip_navdata_share", d.round_trip_navdata_share, 0.0, 1.0);

  est::VisualOptions& v = o.visual;
  v.gate_probability = p.number("gate_probability", v.gate_probability, 0.5, 0.999999);
  v.attitude_consistency = kDeg * p.number("attitude_consistency_deg", v.attitude_consistency / kDeg, 0.1, 180.0);
  v.good_frames_before_fusion = p.integer("good_frames_before_fusion", v.good_frames_before_fusion, 1, 1000);
  v.active_timeout = p.number("vision_active_timeout", v.active_timeout, 0.01, 10.0);
  v.resync_after_rejections = p.integer("resync_after_rejections", v.resync_after_rejections, 1, 100000);
  v.reacquire_gap = p.number("reacquire_gap", v.reacquire_gap, 0.05, 60.0);
  v.initial_scale = p.number("initial_scale", v.initial_scale, 0.0, 1000.0);
  v.anchor_at_map_origin = p.boolean("anchor_at_map_origin", v.anchor_at_map_origin);
  v.anchor_history = p.number("anchor_history", v.anchor_history, 1.0, 3600.0);
  v.climb_scale_min_height = p.number("climb_scale_min_height", v.climb_scale_min_height, 0.0, 100.0);
  v.climb_scale_poses = p.integer("climb_scale_poses", v.climb_scale_poses, 1, 1000);
  v.climb_scale_refine = p.boolean("climb_scale_refine", v.climb_scale_refine);
  v.climb_scale_memory = p.integer("climb_scale_memory", v.climb_scale_memory, 0, 1000000);
  v.climb_scale_sigma = p.number("climb_scale_sigma", v.climb_scale_sigma, 1e-4, 1.0);
  v.pair_scale_bias = p.number("pair_scale_bias", v.pair_scale_bias, 0.0, 1.0);
  v.climb_refine_max_disagreement =
      p.number("climb_refine_max_disagreement", v.climb_refine_max_disagreement, 0.01, 10.0);
  v.initial_scale_relative_sigma = p.number("initial_scale_relative_sigma", v.initial_scale_relative_sigma, 0.0, 10.0);
  v.pair_interval = p.number("scale_pair_interval", v.pair_interval, 0.1, 30.0);
  v.pair_max_interval = p.number("scale_pair_max_interval", v.pair_max_interval, 0.1, 60.0);
  v.pair_navdata_gap = p.number("scale_pair_navdata_gap", v.pair_navdata_gap, 0.001, 10.0);
  v.pair_altitude_jump = p.number("scale_pair_altitude_jump", v.pair_altitude_jump, 0.001, 10.0);
  v.pair_completion_delay = p.number("scale_pair_completion_delay", v.pair_completion_delay, 0.0, 1.0);
  v.scale.sigma_visual = p.number("scale_sigma_visual", v.scale.sigma_visual, 1e-6, 100.0);
  v.scale.sigma_metric = p.number("scale_sigma_metric", v.scale.sigma_metric, 1e-6, 100.0);
  v.scale.weight_xy = p.number("scale_weight_xy", v.scale.weight_xy, 0.0, 100.0);
  v.scale.weight_z = p.number("scale_weight_z", v.scale.weight_z, 0.0, 100.0);
  v.scale.min_pair_norm = p.number("scale_min_pair_norm", v.scale.min_pair_norm, 0.0, 100.0);
  v.scale.median_gate_factor = p.number("scale_median_gate_factor", v.scale.median_gate_factor, 1.01, 1000.0);
  v.scale.median_gate_pairs =
      static_cast<std::size_t>(p.integer("scale_median_gate_pairs", static_cast<int>(v.scale.median_gate_pairs), 1, 100000));

  est::NavdataOptions& nav = o.navdata;
  nav.altitude_jump = p.number("altitude_jump", nav.altitude_jump, 0.001, 10.0);
  nav.altitude_jump_vision = p.number("altitude_jump_vision", nav.altitude_jump_vision, 0.001, 10.0);
  nav.yaw_jump = kDeg * p.number("yaw_jump_deg", nav.yaw_jump / kDeg, 0.1, 180.0);
  nav.altitude_refresh = p.number("altitude_refresh", nav.altitude_refresh, 0.0, 10.0);

  // E_DC: the camera's optical frame in the body frame.
  o.body_from_camera = readCameraMount(p);

  o.buffer_duration = p.number("buffer_duration", o.buffer_duration, 0.05, 10.0);
  o.max_step = p.number("max_step", o.max_step, 1e-4, 0.1);
  o.command_timeout = p.number("command_timeout", o.command_timeout, 0.0, 10.0);
  o.max_prediction = p.number("max_prediction", o.max_prediction, 0.0, 10.0);
  o.max_time_jump = p.number("max_time_jump", o.max_time_jump, 0.1, 3600.0);

  out.map_frame = p.text("map_frame", out.map_frame);
  out.odom_frame = p.text("odom_frame", out.odom_frame);
  out.base_frame = p.text("base_frame", out.base_frame);
  out.camera_frame = p.text("camera_frame", out.camera_frame);
  out.publish_tf = p.boolean("publish_tf", out.publish_tf);
  out.publish_camera_tf = p.boolean("publish_camera_tf", out.publish_camera_tf);
  out.publish_rate = p.number("publish_rate", out.publish_rate, 1.0, 1000.0);
  out.state_rate = p.number("state_rate", out.state_rate, 0.1, 1000.0);
  out.path_rate = p.number("path_rate", out.path_rate, 0.01, 100.0);
  out.path_length = p.integer("path_length", out.path_length, 1, 1000000);
  out.warn_period = p.number("warn_period", out.warn_period, 0.1, 3600.0);
  out.navdata_timeout = p.number("navdata_timeout", out.navdata_timeout, 0.02, 10.0);
  out.delay_compensation = p.boolean("delay_compensation", out.delay_compensation);
  if (!out.delay_compensation) {
    // Nothing is older than its arrival and nothing acts later than now: every delay 0, none adapted.
    d.navdata = d.video = d.control = 0.0;
    d.adapt_from_round_trip = false;
  }
  for (const std::string* f : {&out.map_frame, &out.odom_frame, &out.base_frame, &out.camera_frame}) {
    if (f->empty()) p.fail("frames", "a frame id is empty");
  }

  const std::string problems = o.validate();
  if (!problems.empty()) p.fail("(combination)", problems);
  if (!p.ok()) throw EstimatorParameterError("invalid StateEstimator parameters:\n" + p.report());
  return out;
}

StateEstimatorConfig configFromOptions(const est::EstimatorOptions& o) {
  StateEstimatorConfig c = StateEstimatorConfig::__getDefault__();
  c.c1 = o.model.c1;
  c.c2 = o.model.c2;
  c.c3 = o.model.c3;
  c.c4 = o.model.c4;
  c.c5 = o.model.c5;
  c.c6 = o.model.c6;
  c.c7 = o.model.c7;
  c.c8 = o.model.c8;
  c.tilt_command_clamp = o.model.tilt_command_clamp;
  c.descent_factor = o.model.descent_factor;
  const est::NoiseOptions& n = o.noise;
  c.navdata_velocity = n.navdata_velocity;
  c.navdata_velocity_vision_factor = n.navdata_velocity_vision_factor;
  c.navdata_velocity_fallback_factor = n.navdata_velocity_fallback_factor;
  c.navdata_attitude_deg = n.navdata_attitude / kDeg;
  c.navdata_yaw_deg = n.navdata_yaw / kDeg;
  c.navdata_yaw_vision_deg = n.navdata_yaw_vision / kDeg;
  c.navdata_height = n.navdata_height;
  c.navdata_height_vision = n.navdata_height_vision;
  c.visual_xy = n.visual_xy;
  c.visual_z = n.visual_z;
  c.visual_attitude_deg = n.visual_attitude / kDeg;
  c.visual_yaw_deg = n.visual_yaw / kDeg;
  c.process_acceleration_xy = n.process.acceleration_xy;
  c.process_acceleration_z = n.process.acceleration_z;
  c.process_attitude_rate = n.process.attitude_rate;
  c.process_yaw_acceleration = n.process.yaw_acceleration;
  c.navdata_delay = o.delays.navdata;
  c.video_delay = o.delays.video;
  c.control_delay = o.delays.control;
  c.adapt_delays = o.delays.adapt_from_round_trip;
  c.round_trip_navdata_share = o.delays.round_trip_navdata_share;
  c.gate_probability = o.visual.gate_probability;
  c.attitude_consistency_deg = o.visual.attitude_consistency / kDeg;
  return c;
}

est::EstimatorOptions applyConfig(const StateEstimatorConfig& c, const est::EstimatorOptions& options) {
  est::EstimatorOptions o = options;
  o.model.c1 = c.c1;
  o.model.c2 = c.c2;
  o.model.c3 = c.c3;
  o.model.c4 = c.c4;
  o.model.c5 = c.c5;
  o.model.c6 = c.c6;
  o.model.c7 = c.c7;
  o.model.c8 = c.c8;
  o.model.tilt_command_clamp = c.tilt_command_clamp;
  o.model.descent_factor = c.descent_factor;
  est::NoiseOptions& n = o.noise;
  n.navdata_velocity = c.navdata_velocity;
  n.navdata_velocity_vision_factor = c.navdata_velocity_vision_factor;
  n.navdata_velocity_fallback_factor = c.navdata_velocity_fallback_factor;
  n.navdata_attitude = c.navdata_attitude_deg * kDeg;
  n.navdata_yaw = c.navdata_yaw_deg * kDeg;
  n.navdata_yaw_vision = c.navdata_yaw_vision_deg * kDeg;
  n.navdata_height = c.navdata_height;
  n.navdata_height_vision = c.navdata_height_vision;
  n.visual_xy = c.visual_xy;
  n.visual_z = c.visual_z;
  n.visual_attitude = c.visual_attitude_deg * kDeg;
  n.visual_yaw = c.visual_yaw_deg * kDeg;
  n.process.acceleration_xy = c.process_acceleration_xy;
  n.process.acceleration_z = c.process_acceleration_z;
  n.process.attitude_rate = c.process_attitude_rate;
  n.process.yaw_acceleration = c.process_yaw_acceleration;
  o.delays.navdata = c.navdata_delay;
  o.delays.video = c.video_delay;
  o.delays.control = c.control_delay;
  o.delays.adapt_from_round_trip = c.adapt_delays;
  o.delays.round_trip_navdata_share = c.round_trip_navdata_share;
  o.visual.gate_probability = c.gate_probability;
  o.visual.attitude_consistency = c.attitude_consistency_deg * kDeg;
  return o;
}

est::NavdataMeasurement toMeasurement(const Navdata& n) {
  // ardrone_autonomy's fields are already the ROS body frame (units.h: rotX = phi, rotY = -theta, rotZ = -psi,
  // vy and vz flipped): degrees and mm to SI is all that is left.
  est::NavdataMeasurement m;
  m.stamp = n.header.stamp.toSec();
  m.roll = core::degreesToRadians(n.rotX);
  m.pitch = core::degreesToRadians(n.rotY);
  m.yaw = core::degreesToRadians(n.rotZ);
  m.vx = core::mmPerSecondToMetresPerSecond(n.vx);
  m.vy = core::mmPerSecondToMetresPerSecond(n.vy);
  m.vz = core::mmPerSecondToMetresPerSecond(n.vz);
  m.altitude = core::millimetresToMetres(n.altd);
  // The header's vision_defined says whether vx/vy come from the bottom camera or from the firmware's fallback.
  // A message without decoded options (a bag converted from ardrone_autonomy, whose message has no such flag) is
  // taken as vision: its velocities are fused with the normal sigma.
  m.velocity_from_vision = n.options_present == 0 || n.vision_defined != 0;
  return m;
}

est::CommandSample toCommand(const geometry_msgs::Twist& t, double stamp) {
  est::CommandSample c;
  c.stamp = stamp;
  c.u.linear_x = t.linear.x;
  c.u.linear_y = t.linear.y;
  c.u.linear_z = t.linear.z;
  c.u.angular_z = t.angular.z;
  return c;
}

est::VisualPose toVisualPose(const geometry_msgs::PoseWithCovarianceStamped& m) {
  est::VisualPose p;
  p.stamp = m.header.stamp.toSec();
  const auto& q = m.pose.pose.orientation;
  p.position = Eigen::Vector3d(m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z);
  p.orientation = Eigen::Quaterniond(q.w, q.x, q.y, q.z);  // not normalised here: the core checks and normalises
  return p;
}

est::TrackerStatus toTrackerStatus(std::uint8_t state) {
  switch (state) {
    case TrackerState::INITIALIZING: return est::TrackerStatus::Initializing;
    case TrackerState::GOOD: return est::TrackerStatus::Good;
    case TrackerState::DODGY: return est::TrackerStatus::Dodgy;
    default: return est::TrackerStatus::Lost;
  }
}

void toOdometry(const est::EstimateSnapshot& e, const std::string& map_frame, const std::string& base_frame,
                nav_msgs::Odometry& out) {
  out.header.stamp = ros::Time(std::max(0.0, e.time));
  out.header.frame_id = map_frame;
  out.child_frame_id = base_frame;
  const est::StateVector& x = e.x;
  out.pose.pose.position.x = x[est::kX];
  out.pose.pose.position.y = x[est::kY];
  out.pose.pose.position.z = x[est::kZ];
  out.pose.pose.orientation = quaternionFromRpy(x[est::kRoll], x[est::kPitch], x[est::kYaw]);
  // Pose covariance: (x, y, z, roll, pitch, yaw) of the filter's P. Roll/pitch/yaw are the ZYX Euler angles
  // REP 103 uses for this covariance.
  const int pose_index[6] = {est::kX, est::kY, est::kZ, est::kRoll, est::kPitch, est::kYaw};
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) out.pose.covariance[6 * i + j] = e.P(pose_index[i], pose_index[j]);
  }
  // Twist in the body frame (REP 105): v_body = R^T v_world, its covariance R^T P_vv R; the angular velocity is
  // the yaw rate about the world's z seen in the body; roll and pitch rates are not states (large variance).
  const Eigen::Matrix3d R = est::rotationFromRollPitchYaw(x[est::kRoll], x[est::kPitch], x[est::kYaw]);
  const Eigen::Vector3d v = R.transpose() * x.segment<3>(est::kVx);
  const Eigen::Vector3d w = R.transpose() * Eigen::Vector3d(0.0, 0.0, x[est::kYawRate]);
  out.twist.twist.linear.x = v.x();
  out.twist.twist.linear.y = v.y();
  out.twist.twist.linear.z = v.z();
  out.twist.twist.angular.x = w.x();
  out.twist.twist.angular.y = w.y();
  out.twist.twist.angular.z = w.z();
  const Eigen::Matrix3d Pv = R.transpose() * e.P.block<3, 3>(est::kVx, est::kVx) * R;
  out.twist.covariance.fill(0.0);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.twist.covariance[6 * i + j] = Pv(i, j);
  }
  out.twist.covariance[6 * 3 + 3] = 1e6;
  out.twist.covariance[6 * 4 + 4] = 1e6;
  out.twist.covariance[6 * 5 + 5] = e.P(est::kYawRate, est::kYawRate);
}

geometry_msgs::PoseStamped toPose(const est::EstimateSnapshot& e, const std::string& map_frame) {
  geometry_msgs::PoseStamped p;
  p.header.stamp = ros::Time(std::max(0.0, e.time));
  p.header.frame_id = map_frame;
  p.pose.position.x = e.x[est::kX];
  p.pose.position.y = e.x[est::kY];
  p.pose.position.z = e.x[est::kZ];
  p.pose.orientation = quaternionFromRpy(e.x[est::kRoll], e.x[est::kPitch], e.x[est::kYaw]);
  return p;
}

void toFilterState(const est::StateEstimator& estimator, const std::string& map_frame, FilterState& out) {
  const est::EstimateSnapshot e = estimator.estimate();
  out.header.stamp = ros::Time(std::max(0.0, e.time));
  out.header.frame_id = map_frame;
  out.x = e.x[est::kX];
  out.y = e.x[est::kY];
  out.z = e.x[est::kZ];
  out.vx = e.x[est::kVx];
  out.vy = e.x[est::kVy];
  out.vz = e.x[est::kVz];
  out.roll = e.x[est::kRoll];
  out.pitch = e.x[est::kPitch];
  out.yaw = e.x[est::kYaw];
  out.yaw_rate = e.x[est::kYawRate];
  for (int i = 0; i < est::kStateSize; ++i) {
    for (int j = 0; j < est::kStateSize; ++j) out.covariance[est::kStateSize * i + j] = e.P(i, j);
  }
  const est::ScaleEstimate& s = estimator.scale();
  out.scale_valid = s.valid;
  out.scale = s.scale;
  out.scale_sigma = s.sigma;
  out.scale_pairs = static_cast<std::uint32_t>(s.pairs_used);
  out.scale_pairs_gated = static_cast<std::uint32_t>(s.pairs_gated);
  out.scale_fixpoint_locked = estimator.scaleFixpointLocked();
  const est::SlamToWorld& T = estimator.slamToWorld();
  out.slam_oriented = T.oriented();
  out.slam_placed = T.placed();
  out.slam_scale = T.placed() ? T.scale() : 0.0;
  out.slam_yaw = T.yawOffset();
  out.slam_translation.x = T.translation().x();
  out.slam_translation.y = T.translation().y();
  out.slam_translation.z = T.translation().z();
  out.slam_anchored = estimator.anchoredAtMapOrigin();
  out.map_origin_position.x = estimator.mapOriginInWorld().x();
  out.map_origin_position.y = estimator.mapOriginInWorld().y();
  out.map_origin_position.z = estimator.mapOriginInWorld().z();
  out.tracker_state = static_cast<std::uint8_t>(estimator.trackerStatus());
  out.vision_active = e.vision_active;
  const est::DelaysInUse d = estimator.delays();
  out.navdata_delay = d.navdata;
  out.video_delay = d.video;
  out.control_delay = d.control;
  out.round_trip = d.round_trip;
  out.buffered_events = static_cast<std::uint32_t>(estimator.bufferedEvents());
  out.buffered_commands = static_cast<std::uint32_t>(estimator.bufferedCommands());
  const est::EstimatorCounters& c = estimator.counters();
  out.navdata_received = c.navdata_received;
  out.navdata_fused = c.navdata_fused;
  out.navdata_invalid = c.navdata_invalid;
  out.navdata_too_old = c.navdata_too_old;
  out.time_jumps = c.time_jumps;
  out.clock_resets = c.clock_resets;
  out.commands_received = c.commands_received;
  out.commands_invalid = c.commands_invalid;
  out.commands_too_old = c.commands_too_old;
  out.visual_received = c.visual_received;
  out.visual_fused = c.visual_fused;
  out.visual_reacquisitions = c.visual_reacquisitions;
  out.visual_invalid = c.visual_invalid;
  out.visual_too_old = c.visual_too_old;
  out.visual_not_tracking = c.visual_not_tracking;
  out.visual_not_initialized = c.visual_not_initialized;
  out.visual_gated = c.visual_gated;
  out.visual_attitude_rejected = c.visual_attitude_rejected;
  out.visual_warming_up = c.visual_warming_up;
  out.visual_resyncs = c.visual_resyncs;
  out.map_resets = c.map_resets;
  out.altitude_jumps = c.altitude_jumps;
  out.yaw_jumps = c.yaw_jumps;
  out.replays = c.replays;
  out.replayed_events = c.replayed_events;
  out.scale_pairs_added = c.scale_pairs_added;
  out.scale_pairs_rejected = c.scale_pairs_rejected;
  out.scale_rejected = c.scale_rejected;
  out.numerical_recoveries = c.numerical_recoveries;
  out.predictions_clamped = c.predictions_clamped;
}

void diagnoseEstimator(const FilterState* state, diagnostic_updater::DiagnosticStatusWrapper& stat) {
  using diagnostic_msgs::DiagnosticStatus;
  if (!state) {
    stat.summary(DiagnosticStatus::WARN, "no estimate yet: waiting for navdata (ardrone/navdata)");
    return;
  }
  const FilterState& s = *state;
  if (s.navdata_stale) {
    stat.summary(DiagnosticStatus::WARN, "navdata stale: estimator/predicted stopped, the autopilot hovers");
  } else if (s.vision_active) {
    stat.summary(DiagnosticStatus::OK, "fusing navdata and visual poses");
  } else {
    stat.summary(DiagnosticStatus::OK, "navdata only: the horizontal position drifts with the bottom camera");
  }
  stat.add("position (m)", std::to_string(s.x) + " " + std::to_string(s.y) + " " + std::to_string(s.z));
  stat.add("tracker state", static_cast<int>(s.tracker_state));
  stat.add("vision active", s.vision_active);
  stat.add("scale valid", s.scale_valid);
  if (s.scale_valid) {
    stat.add("scale (m per SLAM unit)", s.scale);
    stat.add("scale sigma", s.scale_sigma);
  }
  stat.add("navdata delay (ms)", 1e3 * s.navdata_delay);
  stat.add("video delay (ms)", 1e3 * s.video_delay);
  stat.add("control delay (ms)", 1e3 * s.control_delay);
  stat.add("round trip (ms)", s.round_trip >= 0.0 ? 1e3 * s.round_trip : -1.0);
  stat.add("navdata fused", s.navdata_fused);
  stat.add("visual poses fused", s.visual_fused);
  stat.add("buffered events", s.buffered_events);
  // The rejection counters, by the FilterState field names (docs/estimator.md explains each).
  const std::pair<const char*, std::uint64_t> rejected[] = {
      {"navdata_invalid", s.navdata_invalid},   {"navdata_too_old", s.navdata_too_old},
      {"time_jumps", s.time_jumps},             {"clock_resets", s.clock_resets},
      {"commands_invalid", s.commands_invalid}, {"commands_too_old", s.commands_too_old},
      {"visual_invalid", s.visual_invalid},     {"visual_too_old", s.visual_too_old},
      {"visual_gated", s.visual_gated},         {"visual_attitude_rejected", s.visual_attitude_rejected},
      {"scale_rejected", s.scale_rejected},     {"numerical_recoveries", s.numerical_recoveries}};
  for (const auto& r : rejected) stat.add(r.first, r.second);
}

}  // namespace ardrone_nav
