#include "ardrone_nav/ros/tracker_ros.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include <opencv2/imgproc.hpp>
#include <sensor_msgs/point_cloud2_iterator.h>

#include "ardrone_nav/ros/estimator_ros.h"
#include "ardrone_nav/ros/parameters.h"

namespace ardrone_nav {

namespace trk = core::tracking;

TrackerParameters readTrackerParameters(const ros::NodeHandle& private_nh) {
  ParameterReader p(private_nh);
  TrackerParameters out;
  trk::TrackerConfig& c = out.core;
  const std::string mode = p.text("init_mode", "explicit", {"explicit", "automatic"});
  c.init_mode = mode == "automatic" ? trk::InitMode::Automatic : trk::InitMode::Explicit;
  c.auto_init_parallax_deg = p.number("auto_init_parallax_deg", c.auto_init_parallax_deg, 0.1, 30.0);
  c.init.min_parallax_deg = p.number("init_min_parallax_deg", c.init.min_parallax_deg, 0.1, 30.0);
  c.init.min_points = p.integer("init_min_points", c.init.min_points, 8, 10000);
  c.init.max_frames = p.integer("init_max_frames", c.init.max_frames, 10, 100000);
  // The AR.Drone 2.0's front camera reads its rows out over ~40 ms (docs/drone-figures.md); 0 for a global shutter.
  c.readout_time = p.number("readout_time", 0.040, 0.0, 0.2);
  c.max_points = p.integer("max_points", c.max_points, 50, 5000);
  c.fine_radius = p.number("fine_radius", c.fine_radius, 1.0, 30.0);
  c.fine_radius_no_coarse = p.number("fine_radius_no_coarse", c.fine_radius_no_coarse, 1.0, 30.0);
  c.good_share = p.number("good_share", c.good_share, 0.01, 1.0);
  c.lost_share = p.number("lost_share", c.lost_share, 0.0, 1.0);
  c.min_inliers = p.integer("min_inliers", c.min_inliers, 6, 1000);
  c.lost_frames = p.integer("lost_frames", c.lost_frames, 1, 1000);
  c.keyframe_min_interval = p.number("keyframe_min_interval", c.keyframe_min_interval, 0.01, 60.0);
  c.keyframe_min_interval_view_change =
      p.number("keyframe_min_interval_view_change", c.keyframe_min_interval_view_change, 0.01, 60.0);
  c.keyframe_distance = p.number("keyframe_distance", c.keyframe_distance, 0.001, 10.0);
  c.keyframe_metric_distance = p.number("keyframe_metric_distance", c.keyframe_metric_distance, 0.01, 100.0);
  c.keyframe_view_change = p.number("keyframe_view_change", c.keyframe_view_change, 0.0, 1.0);
  if (c.lost_share > c.good_share) p.fail("lost_share", "must not be above good_share");

  out.map_frame = p.text("map_frame", out.map_frame);
  out.slam_frame = p.text("slam_frame", out.slam_frame);
  for (const std::string* f : {&out.map_frame, &out.slam_frame}) {
    if (f->empty()) p.fail("map_frame/slam_frame", "a frame name must not be empty");
  }
  out.gravity_window = p.number("gravity_window", out.gravity_window, 0.1, 10.0);
  out.use_prior = p.boolean("use_prior", out.use_prior);
  out.prior_max_ahead = p.number("prior_max_ahead", out.prior_max_ahead, 0.0, 1.0);
  out.map_rate = p.number("map_rate", out.map_rate, 0.01, 30.0);
  // The camera mount, as the estimator reads it (the same parameter names and defaults).
  out.body_from_camera = readCameraMount(p);
  if (!p.ok()) throw std::runtime_error("Tracker: bad parameters:\n" + p.report());
  return out;
}

trk::CameraParameters cameraFromInfo(const sensor_msgs::CameraInfo& info) {
  trk::CameraParameters c;
  c.width = static_cast<int>(info.width);
  c.height = static_cast<int>(info.height);
  c.fx = info.K[0];
  c.fy = info.K[4];
  c.cx = info.K[2];
  c.cy = info.K[5];
  if (c.fx <= 0.0 || c.fy <= 0.0) {
    throw std::invalid_argument("camera_info has no calibration (K is zero): give the driver a ~camera_info_url");
  }
  const bool plumb_bob = info.distortion_model == "plumb_bob" || info.distortion_model == "rational_polynomial";
  if (!info.D.empty() && !plumb_bob) {
    throw std::invalid_argument("camera_info distortion model '" + info.distortion_model +
                                "' is not supported (plumb_bob only)");
  }
  if (info.distortion_model == "rational_polynomial" && info.D.size() > 5 &&
      std::any_of(info.D.begin() + 5, info.D.end(), [](double d) { return d != 0.0; })) {
    throw std::invalid_argument("camera_info has rational_polynomial coefficients k4..k6: plumb_bob only");
  }
  double* d[5] = {&c.k1, &c.k2, &c.p1, &c.p2, &c.k3};
  for (std::size_t i = 0; i < std::min<std::size_t>(5, info.D.size()); ++i) *d[i] = info.D[i];
  const std::string problem = trk::Camera::validate(c);
  if (!problem.empty()) throw std::invalid_argument("camera_info: " + problem);
  return c;
}

TrackerConfig configFromThresholds(const trk::TrackerConfig& c) {
  TrackerConfig r;
  r.max_points = c.max_points;
  r.fine_radius = c.fine_radius;
  r.fine_radius_no_coarse = c.fine_radius_no_coarse;
  r.good_share = c.good_share;
  r.lost_share = c.lost_share;
  r.min_inliers = c.min_inliers;
  r.lost_frames = c.lost_frames;
  r.keyframe_min_interval = c.keyframe_min_interval;
  r.keyframe_min_interval_view_change = c.keyframe_min_interval_view_change;
  r.keyframe_distance = c.keyframe_distance;
  r.keyframe_metric_distance = c.keyframe_metric_distance;
  r.keyframe_view_change = c.keyframe_view_change;
  return r;
}

trk::TrackerConfig applyConfig(const TrackerConfig& r, trk::TrackerConfig c) {
  c.max_points = r.max_points;
  c.fine_radius = r.fine_radius;
  c.fine_radius_no_coarse = r.fine_radius_no_coarse;
  c.good_share = r.good_share;
  c.lost_share = r.lost_share;
  c.min_inliers = r.min_inliers;
  c.lost_frames = r.lost_frames;
  c.keyframe_min_interval = r.keyframe_min_interval;
  c.keyframe_min_interval_view_change = r.keyframe_min_interval_view_change;
  c.keyframe_distance = r.keyframe_distance;
  c.keyframe_metric_distance = r.keyframe_metric_distance;
  c.keyframe_view_change = r.keyframe_view_change;
  return c;
}

geometry_msgs::Pose poseMessage(const Eigen::Isometry3d& T) {
  geometry_msgs::Pose out;
  const Eigen::Quaterniond q(T.linear());
  out.position.x = T.translation().x();
  out.position.y = T.translation().y();
  out.position.z = T.translation().z();
  out.orientation.x = q.x();
  out.orientation.y = q.y();
  out.orientation.z = q.z();
  out.orientation.w = q.w();
  return out;
}

Eigen::Isometry3d isometryOf(const geometry_msgs::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  T.linear() = Eigen::Quaterniond(p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z)
                   .normalized()
                   .toRotationMatrix();
  return T;
}

void toPoseMessage(const trk::TrackResult& r, const ros::Time& stamp, const std::string& slam_frame,
                   geometry_msgs::PoseWithCovarianceStamped& out) {
  out.header.stamp = stamp;
  out.header.frame_id = slam_frame;
  out.pose.pose = poseMessage(r.world_from_camera);
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) out.pose.covariance[6 * i + j] = r.covariance(i, j);
  }
}

void toStateMessage(const trk::TrackResult& r, const trk::TrackerCounters& counters, std::uint32_t frames_dropped,
                    const ros::Time& stamp, double total_ms, TrackerState& out) {
  out.header.stamp = stamp;
  out.state = static_cast<std::uint8_t>(r.state);
  out.inliers = static_cast<std::uint32_t>(std::max(0, r.inliers));
  out.searched = static_cast<std::uint32_t>(std::max(0, r.searched));
  out.keyframes = static_cast<std::uint32_t>(std::max(0, r.keyframes));
  out.map_points = static_cast<std::uint32_t>(std::max(0, r.map_points));
  out.mean_depth = static_cast<float>(r.mean_depth);
  out.init_reason = trk::initReasonName(r.init_reason);
  out.init_message = r.init_message;
  out.frames_dropped = frames_dropped;
  out.relocalisations = static_cast<std::uint32_t>(counters.relocalisations);
  out.init_retries = static_cast<std::uint32_t>(counters.init_retries);
  out.track_ms = static_cast<float>(r.timings.total);
  out.total_ms = static_cast<float>(total_ms);
  out.mapping_queue = static_cast<float>(r.mapping_queue);
}

void toPointCloud(const trk::MapSnapshot& map, const trk::SlamPlacement* placement, const ros::Time& stamp,
                  const std::string& frame, sensor_msgs::PointCloud2& out) {
  out.header.stamp = stamp;
  out.header.frame_id = frame;
  sensor_msgs::PointCloud2Modifier modifier(out);
  modifier.setPointCloud2FieldsByString(1, "xyz");
  modifier.resize(map.points.size());
  sensor_msgs::PointCloud2Iterator<float> x(out, "x"), y(out, "y"), z(out, "z");
  for (const trk::PointView& point : map.points) {
    const Eigen::Vector3d p = placement != nullptr ? placement->toWorld(point.position) : point.position;
    *x = static_cast<float>(p.x());
    *y = static_cast<float>(p.y());
    *z = static_cast<float>(p.z());
    ++x;
    ++y;
    ++z;
  }
}

void toKeyframeMarkers(const trk::MapSnapshot& map, const trk::SlamPlacement& placement, const ros::Time& stamp,
                       const std::string& frame, visualization_msgs::MarkerArray& out) {
  visualization_msgs::Marker arrows;
  arrows.header.stamp = stamp;
  arrows.header.frame_id = frame;
  arrows.ns = "keyframes";
  arrows.id = 0;
  arrows.type = visualization_msgs::Marker::LINE_LIST;
  arrows.action = visualization_msgs::Marker::ADD;
  arrows.pose.orientation.w = 1.0;
  arrows.scale.x = 0.01;
  arrows.color.r = 1.0f;
  arrows.color.g = 0.6f;
  arrows.color.a = 1.0f;
  visualization_msgs::Marker centres = arrows;
  centres.id = 1;
  centres.type = visualization_msgs::Marker::SPHERE_LIST;
  centres.scale.x = centres.scale.y = centres.scale.z = 0.04;
  const auto point = [](const Eigen::Vector3d& v) {
    geometry_msgs::Point p;
    p.x = v.x();
    p.y = v.y();
    p.z = v.z();
    return p;
  };
  for (const trk::KeyFrameView& kf : map.keyframes) {
    const Eigen::Isometry3d world_from_camera = kf.camera_from_world.inverse();
    const Eigen::Vector3d c = placement.toWorld(world_from_camera.translation());
    // The optical axis, 0.2 m long in the world whatever the scale.
    const Eigen::Vector3d axis = Eigen::AngleAxisd(placement.yaw, Eigen::Vector3d::UnitZ()) *
                                 world_from_camera.linear().col(2);
    centres.points.push_back(point(c));
    arrows.points.push_back(point(c));
    arrows.points.push_back(point(c + 0.2 * axis));
  }
  out.markers.push_back(arrows);
  out.markers.push_back(centres);
}

cv::Mat drawDebugImage(const cv::Mat& grey, const trk::TrackResult& r) {
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  for (const trk::TrackedFeature& f : r.features) {
    const cv::Point centre(static_cast<int>(std::lround(f.pixel.x())), static_cast<int>(std::lround(f.pixel.y())));
    const int radius = 2 << std::min(f.level, 3);
    cv::circle(bgr, centre, radius, f.inlier ? cv::Scalar(0, 220, 0) : cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
  }
  char text[160];
  std::snprintf(text, sizeof text, "%s  %d/%d inliers  %d KF  %d pts  %.1f ms", trk::toString(r.state), r.inliers,
                r.searched, r.keyframes, r.map_points, r.timings.total);
  cv::putText(bgr, text, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(bgr, text, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  if (r.state == trk::TrackingState::Initializing && !r.init_message.empty()) {
    cv::putText(bgr, r.init_message, cv::Point(8, 38), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 200, 255), 1,
                cv::LINE_AA);
  }
  return bgr;
}

}  // namespace ardrone_nav
