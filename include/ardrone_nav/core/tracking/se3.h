/**
 * @file se3.h
 * @brief The few Lie-group operations the tracker needs, on Eigen types: the exponential and logarithm of SO(3)
 * and SE(3), and the skew matrix. Twists are (v, w): translation part first, rotation part second.
 *
 * Pose updates are applied on the left (T <- exp(xi) T), so a pose Jacobian of a point p' = T p is
 * d p' / d xi = [ I | -[p']x ].
 */
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace ardrone_nav {
namespace core {
namespace tracking {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// exp of so(3): the rotation by |w| about w.
inline Eigen::Matrix3d expSO3(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  if (theta < 1e-12) return Eigen::Matrix3d::Identity() + skew(w);
  return Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
}

/// log of SO(3): the rotation vector.
inline Eigen::Vector3d logSO3(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

/// exp of se(3) for the twist (v, w).
inline Eigen::Isometry3d expSE3(const Vector6d& xi) {
  const Eigen::Vector3d v = xi.head<3>(), w = xi.tail<3>();
  const double theta = w.norm();
  const Eigen::Matrix3d W = skew(w);
  Eigen::Matrix3d V;
  if (theta < 1e-8) {
    V = Eigen::Matrix3d::Identity() + 0.5 * W;
  } else {
    const double s = std::sin(0.5 * theta);
    const double a = 2.0 * s * s / (theta * theta);  // (1 - cos) / theta^2 without the cancellation of 1 - cos
    const double b = (theta - std::sin(theta)) / (theta * theta * theta);
    V = Eigen::Matrix3d::Identity() + a * W + b * W * W;
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = expSO3(w);
  T.translation() = V * v;
  return T;
}

/// log of SE(3): the twist (v, w) with expSE3(logSE3(T)) = T.
inline Vector6d logSE3(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d w = logSO3(T.linear());
  const double theta = w.norm();
  const Eigen::Matrix3d W = skew(w);
  Eigen::Matrix3d V_inv;
  if (theta < 1e-8) {
    V_inv = Eigen::Matrix3d::Identity() - 0.5 * W;
  } else {
    const double half = 0.5 * theta;
    const double c = (1.0 - half * std::cos(half) / std::sin(half)) / (theta * theta);
    V_inv = Eigen::Matrix3d::Identity() - 0.5 * W + c * W * W;
  }
  Vector6d xi;
  xi.head<3>() = V_inv * T.translation();
  xi.tail<3>() = w;
  return xi;
}

/// Orthonormalises the rotation part (after many compositions).
inline void normalise(Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  T.linear() = q.normalized().toRotationMatrix();
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
