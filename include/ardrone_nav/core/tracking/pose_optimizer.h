/**
 * @file pose_optimizer.h
 * @brief The camera pose from 2-D/3-D correspondences: iteratively reweighted Gauss-Newton on the reprojection
 * error with Tukey biweights (ViSP's vpRobust, scale from the median absolute deviation), a rolling-shutter
 * projection, and the 6x6 covariance at the end.
 *
 * ViSP's vpPose::poseVirtualVSrobust would do the same job but builds a dense 2N x 2N weight matrix (67 ms for
 * 150 points, 12 s for 1000 measured here); this solver accumulates the 6x6 normal equations directly.
 *
 * Rolling shutter: a feature found in row v was exposed at the frame's time plus `row_time` (the caller computes
 * it from the row and the readout time); the camera pose at that moment is exp(row_time * velocity) T, with T the
 * pose at the frame's time (the one optimised) and `velocity` the camera's left twist per second from the motion
 * prior. Its translation part is held; its rotation part is held too, or estimated with the pose (the skew of a
 * rolling shutter makes the rate observable within one frame), with the prior's rate as a weak prior.
 */
#pragma once

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ardrone_nav/core/tracking/se3.h"

namespace ardrone_nav {
namespace core {
namespace tracking {

struct PoseObservation {
  Eigen::Vector3d point;     ///< world (SLAM) coordinates
  Eigen::Vector2d measured;  ///< undistorted normalised coordinates
  double sigma = 1e-3;       ///< measurement noise, normalised units (2^level px / focal)
  double row_time = 0.0;     ///< s, exposure time of its row relative to the frame's time
};

struct PoseOptimizerConfig {
  int iterations = 10;
  /// Tukey's constant is 4.6851 times the robust scale; the scale (in units of each observation's sigma) never
  /// drops below this, so that a near-perfect fit does not reject its own good points.
  double min_scale = 1.0;
  /// rad/s: > 0 estimates the camera's angular velocity with the pose, from the rolling shutter's skew, with
  /// the given velocity's rate as a prior of this sigma (a global shutter makes it unobservable: leave it 0).
  double angular_velocity_sigma = 0.0;
  double convergence = 1e-6;  ///< stop when the update's norm (m, rad) falls below this
};

struct PoseResult {
  bool ok = false;
  Eigen::Isometry3d camera_from_world = Eigen::Isometry3d::Identity();
  /// Covariance of a left perturbation of camera_from_world (translation, rotation), including the residuals'
  /// robust scale.
  Matrix6d covariance = Matrix6d::Identity();
  /// The velocity used: the given one, its rotational part estimated when angular_velocity_sigma > 0.
  Vector6d velocity = Vector6d::Zero();
  std::vector<double> weights;  ///< final Tukey weight per observation (0 = outlier)
  int inliers = 0;              ///< observations with weight > 0.1
  double scale = 1.0;           ///< robust residual scale in units of sigma
  int iterations = 0;
};

/**
 * @brief Optimises the pose from @p initial. Needs at least 4 observations in front of the camera; fails
 * (ok = false) when the normal equations are singular or the result is not finite.
 */
PoseResult optimisePose(const std::vector<PoseObservation>& observations, const Eigen::Isometry3d& initial,
                        const Vector6d& velocity = Vector6d::Zero(), const PoseOptimizerConfig& config = {});

/// The camera pose at time offset @p dt from the pose @p T moving with left twist @p velocity.
inline Eigen::Isometry3d poseAt(const Eigen::Isometry3d& T, const Vector6d& velocity, double dt) {
  if (dt == 0.0 || velocity.isZero()) return T;
  return expSE3(velocity * dt) * T;
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
