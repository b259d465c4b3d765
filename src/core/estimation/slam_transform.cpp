#include "ardrone_nav/core/estimation/slam_transform.h"

#include <cmath>

#include "ardrone_nav/core/estimation/filter_model.h"

namespace ardrone_nav {
namespace core {
namespace estimation {

Eigen::Vector3d rollPitchYaw(const Eigen::Matrix3d& R) {
  // ZYX: R(2,0) = -sin(pitch). Clamped so that rounding past +-1 does not give NaN.
  const double sp = std::max(-1.0, std::min(1.0, -R(2, 0)));
  const double pitch = std::asin(sp);
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Eigen::Vector3d(roll, pitch, yaw);
}

Eigen::Matrix3d rotationFromRollPitchYaw(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Matrix3d yawRotation(double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  Eigen::Matrix3d R;
  R << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return R;
}

Eigen::Isometry3d ardroneFrontCameraMount() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R;
  // Columns: the optical x (right = body -y), y (down = body -z), z (forward = body x) in body axes.
  R << 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0;
  T.linear() = R;
  T.translation() = Eigen::Vector3d(0.21, 0.0, 0.0);
  return T;
}

Eigen::Vector3d bodyPositionInSlam(const Eigen::Isometry3d& slam_from_camera, const Eigen::Isometry3d& body_from_camera,
                                   double scale) {
  // Body origin in the camera frame (metric): -R_bc^T t_bc.
  const Eigen::Vector3d body_in_camera = -(body_from_camera.linear().transpose() * body_from_camera.translation());
  return slam_from_camera.translation() + slam_from_camera.linear() * body_in_camera / scale;
}

Eigen::Matrix3d bodyRotationInSlam(const Eigen::Isometry3d& slam_from_camera, const Eigen::Isometry3d& body_from_camera) {
  return slam_from_camera.linear() * body_from_camera.linear().transpose();
}

void SlamToWorld::orient(double world_yaw, double slam_yaw) {
  yaw_offset_ = wrapAngle(world_yaw - slam_yaw);
  oriented_ = true;
}

void SlamToWorld::place(double scale, const Eigen::Vector3d& slam_point, const Eigen::Vector3d& world_point) {
  scale_ = scale;
  translation_ = world_point - scale * (yawRotation(yaw_offset_) * slam_point);
  placed_ = true;
}

void SlamToWorld::placeBody(double scale, const Eigen::Isometry3d& slam_from_camera,
                            const Eigen::Isometry3d& body_from_camera, const Eigen::Vector3d& world_body) {
  // bodyPose() is lambda Rz p_cam + t + Rz R_sc b_c: solve it for t.
  const Eigen::Matrix3d Rz = yawRotation(yaw_offset_);
  const Eigen::Vector3d body_in_camera = -(body_from_camera.linear().transpose() * body_from_camera.translation());
  scale_ = scale;
  translation_ = world_body - scale * (Rz * slam_from_camera.translation()) -
                 Rz * (slam_from_camera.linear() * body_in_camera);
  placed_ = true;
}

void SlamToWorld::rescale(double new_scale, const Eigen::Vector3d& fixpoint) {
  translation_ += (scale_ - new_scale) * (yawRotation(yaw_offset_) * fixpoint);
  scale_ = new_scale;
}

void SlamToWorld::clear() { *this = SlamToWorld{}; }

Eigen::Vector3d SlamToWorld::pointToWorld(const Eigen::Vector3d& p_slam) const {
  return scale_ * (yawRotation(yaw_offset_) * p_slam) + translation_;
}

Eigen::Vector3d SlamToWorld::directionToWorld(const Eigen::Vector3d& d_slam) const {
  return yawRotation(yaw_offset_) * d_slam;
}

BodyPose SlamToWorld::bodyPose(const Eigen::Isometry3d& slam_from_camera,
                               const Eigen::Isometry3d& body_from_camera) const {
  BodyPose pose;
  const Eigen::Matrix3d Rz = yawRotation(yaw_offset_);
  pose.rpy = rollPitchYaw(Rz * bodyRotationInSlam(slam_from_camera, body_from_camera));
  // lambda Rz p_cam + t, plus the metric lever arm rotated into the world.
  const Eigen::Vector3d body_in_camera = -(body_from_camera.linear().transpose() * body_from_camera.translation());
  pose.position = scale_ * (Rz * slam_from_camera.translation()) + translation_ +
                  Rz * (slam_from_camera.linear() * body_in_camera);
  return pose;
}

}  // namespace estimation
}  // namespace core
}  // namespace ardrone_nav
