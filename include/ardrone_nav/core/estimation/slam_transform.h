/**
 * @file slam_transform.h
 * @brief The visual pose observation's geometry (docs/method.md §4): the SLAM map frame to the world
 * frame `map` (scale, yaw offset, translation), the camera-to-body transform E_DC, and Euler angles.
 *
 * The tracker's map has its z axis along gravity (method.md §2), so SLAM and world differ by a yaw rotation, a
 * translation and the metric scale lambda: p_world = lambda Rz(yaw_offset) p_slam + translation. The camera pose
 * E_C (SLAM <- camera optical frame) becomes the body pose world <- body = T(E_C) E_DC^-1, where E_DC (body <-
 * camera) is metric: the lever arm between camera and body is NOT scaled by lambda.
 */
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace ardrone_nav {
namespace core {
namespace estimation {

/// Roll, pitch, yaw (rad, REP 103 ZYX: R = Rz(yaw) Ry(pitch) Rx(roll)) of a rotation matrix.
Eigen::Vector3d rollPitchYaw(const Eigen::Matrix3d& R);
/// The rotation Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Matrix3d rotationFromRollPitchYaw(double roll, double pitch, double yaw);
/// The rotation about z by `yaw`.
Eigen::Matrix3d yawRotation(double yaw);

/// The AR.Drone 2.0 front camera in the body frame: 0.21 m ahead of the body origin, optical frame (z forward
/// along body x, x right, y down), as the simulator mounts it (CameraRendererConfig::ardroneFront).
Eigen::Isometry3d ardroneFrontCameraMount();

/// The body pose a visual pose implies, in the world frame.
struct BodyPose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< m, world
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();       ///< rad
};

/// The body origin in the SLAM frame (SLAM units) for a camera pose, the metric lever arm divided by `scale`.
Eigen::Vector3d bodyPositionInSlam(const Eigen::Isometry3d& slam_from_camera, const Eigen::Isometry3d& body_from_camera,
                                   double scale);
/// The body orientation in the SLAM frame (SLAM <- body).
Eigen::Matrix3d bodyRotationInSlam(const Eigen::Isometry3d& slam_from_camera, const Eigen::Isometry3d& body_from_camera);

/**
 * @brief SLAM frame -> world frame: scale, yaw offset, translation, each known or not yet.
 *
 * The yaw offset is known once a first visual pose was related to the filter's yaw (oriented()); the scale and
 * translation once a scale was estimated and a pose related to the filter's position (placed()).
 */
class SlamToWorld {
 public:
  bool oriented() const { return oriented_; }
  bool placed() const { return placed_; }
  double scale() const { return scale_; }
  double yawOffset() const { return yaw_offset_; }
  const Eigen::Vector3d& translation() const { return translation_; }

  /// Sets the yaw offset so that a body yaw `slam_yaw` in the SLAM frame is `world_yaw` in the world.
  void orient(double world_yaw, double slam_yaw);
  /// Sets scale and translation so that the SLAM point `slam_point` maps to `world_point`.
  void place(double scale, const Eigen::Vector3d& slam_point, const Eigen::Vector3d& world_point);
  /// Sets scale and translation so that the body of the camera pose `slam_from_camera` is at `world_body` (the
  /// metric lever arm of `body_from_camera` included, unscaled).
  void placeBody(double scale, const Eigen::Isometry3d& slam_from_camera, const Eigen::Isometry3d& body_from_camera,
                 const Eigen::Vector3d& world_body);
  /**
   * @brief Changes the scale keeping the SLAM point `fixpoint` where it is in the world (tum's lockScaleFP):
   * translation += (old - new) Rz(yaw_offset) fixpoint.
   */
  void rescale(double new_scale, const Eigen::Vector3d& fixpoint);
  void clear();

  /// A SLAM point in the world (placed() required).
  Eigen::Vector3d pointToWorld(const Eigen::Vector3d& p_slam) const;
  /// A SLAM displacement in world axes, still in SLAM units (oriented() required): what scale pairs use.
  Eigen::Vector3d directionToWorld(const Eigen::Vector3d& d_slam) const;
  /**
   * @brief The body pose in the world for a camera pose in the SLAM frame: the position needs placed(), the
   * yaw oriented(); roll and pitch need neither (the SLAM frame's z is vertical).
   */
  BodyPose bodyPose(const Eigen::Isometry3d& slam_from_camera, const Eigen::Isometry3d& body_from_camera) const;

 private:
  bool oriented_ = false, placed_ = false;
  double scale_ = 1.0;
  double yaw_offset_ = 0.0;
  Eigen::Vector3d translation_ = Eigen::Vector3d::Zero();
};

}  // namespace estimation
}  // namespace core
}  // namespace ardrone_nav
