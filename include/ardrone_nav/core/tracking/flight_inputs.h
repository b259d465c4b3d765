/**
 * @file flight_inputs.h
 * @brief What the tracker takes from the rest of the stack in flight, ROS-free: the gravity direction (the navdata
 * attitude averaged over a window), the pose prior (the estimator's body poses, buffered and interpolated at an
 * image's capture time) and the SLAM frame's placement in the metric world (scale, yaw offset, translation).
 *
 * Frames: world is the estimator's `map` (REP 103, z up, metres); SLAM is the tracker's map (z up, its own unit);
 * p_world = scale Rz(yaw) p_slam + translation (FilterState's scale, slam_yaw, slam_translation). The camera mount
 * body <- camera optical frame is metric.
 */
#pragma once

#include <deque>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace ardrone_nav {
namespace core {
namespace tracking {

/// Roll and pitch (rad, REP 103) samples; their mean over a window before a time.
class AttitudeAverager {
 public:
  /// Samples older than @p keep seconds behind the newest are dropped.
  explicit AttitudeAverager(double keep = 5.0) : keep_(keep) {}
  /// A sample at @p time (s); a time before the newest (a clock reset) starts over.
  void add(double time, double roll, double pitch);
  /**
   * @brief The mean roll and pitch of the samples in [until - window, until]; false unless they span at least
   * 90 % of the window (the average is over >= window, not over a few packets).
   */
  bool mean(double until, double window, double& roll, double& pitch) const;
  void clear() { samples_.clear(); }

 private:
  struct Sample {
    double time, roll, pitch;
  };
  double keep_;
  std::deque<Sample> samples_;
};

/// The camera's attitude in a gravity-aligned frame with yaw 0 (the tracker's TrackInput::gravity_from_camera).
Eigen::Matrix3d gravityFromCamera(double roll, double pitch, const Eigen::Isometry3d& body_from_camera);

/// Stamped poses (world <- body), interpolated at a time.
class PoseBuffer {
 public:
  explicit PoseBuffer(double keep = 3.0) : keep_(keep) {}
  /// A pose at @p time; a time before the newest (a clock reset) starts over.
  void add(double time, const Eigen::Isometry3d& world_from_body);
  /**
   * @brief The pose at @p time: interpolated between the two around it (position linearly, orientation by
   * slerp), or the newest held when @p time is at most @p max_ahead after it. False before the oldest, beyond
   * max_ahead, or across a gap longer than @p max_gap.
   */
  bool at(double time, Eigen::Isometry3d& out, double max_ahead = 0.05, double max_gap = 0.25) const;
  bool empty() const { return poses_.empty(); }
  double newest() const { return poses_.empty() ? 0.0 : poses_.back().time; }
  void clear() { poses_.clear(); }

 private:
  struct Stamped {
    double time;
    Eigen::Vector3d position;
    Eigen::Quaterniond orientation;
  };
  double keep_;
  std::deque<Stamped> poses_;
};

/// Where the SLAM frame sits in the world, as the estimator knows it.
struct SlamPlacement {
  bool oriented = false;  ///< yaw known
  bool placed = false;    ///< scale and translation known
  double scale = 0.0;     ///< world units (m) per SLAM unit
  double yaw = 0.0;       ///< rad
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  /// A SLAM point in the world (placed only).
  Eigen::Vector3d toWorld(const Eigen::Vector3d& p_slam) const;
  /// The camera pose in the SLAM frame (SLAM <- camera) for a body pose in the world (placed only).
  Eigen::Isometry3d cameraInSlam(const Eigen::Isometry3d& world_from_body, const Eigen::Isometry3d& body_from_camera) const;
  /// The camera's orientation in the SLAM frame (SLAM <- camera) for a body pose in the world (oriented only).
  Eigen::Matrix3d cameraRotationInSlam(const Eigen::Isometry3d& world_from_body,
                                       const Eigen::Isometry3d& body_from_camera) const;
};

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
