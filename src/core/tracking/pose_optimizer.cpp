#include "ardrone_nav/core/tracking/pose_optimizer.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <visp3/core/vpColVector.h>
#include <visp3/core/vpRobust.h>

namespace ardrone_nav {
namespace core {
namespace tracking {

PoseResult optimisePose(const std::vector<PoseObservation>& observations, const Eigen::Isometry3d& initial,
                        const Vector6d& velocity, const PoseOptimizerConfig& config) {
  using Matrix9d = Eigen::Matrix<double, 9, 9>;
  using Vector9d = Eigen::Matrix<double, 9, 1>;
  PoseResult result;
  result.camera_from_world = initial;
  result.velocity = velocity;
  const std::size_t n = observations.size();
  result.weights.assign(n, 0.0);
  if (n < 4) return result;

  // The row's motion, to second order in its rotation: the offsets are below 20 ms and the rates below a few rad/s,
  // so the third-order term stays under a hundredth of a pixel, and exp() per point and iteration is not needed.
  const bool estimate_w = config.angular_velocity_sigma > 0.0;
  const int dim = estimate_w ? 9 : 6;
  const Eigen::Vector3d v = velocity.head<3>(), w_prior = velocity.tail<3>();
  Eigen::Vector3d w = w_prior;
  const bool rolling = estimate_w || !velocity.isZero();

  std::vector<Eigen::Matrix<double, 2, 9>> jacobians(n);
  std::vector<Eigen::Vector2d> residuals(n);
  std::vector<char> valid(n, 0);
  vpColVector components(static_cast<unsigned int>(2 * n)), robust_weights(static_cast<unsigned int>(2 * n));
  vpRobust robust;
  robust.setMinMedianAbsoluteDeviation(config.min_scale);

  Eigen::Isometry3d T = initial;
  Matrix9d H = Matrix9d::Zero();
  const double prior_weight = estimate_w ? 1.0 / (config.angular_velocity_sigma * config.angular_velocity_sigma) : 0.0;
  for (int it = 0; it < std::max(1, config.iterations); ++it) {
    int in_front = 0;
    const Eigen::Matrix3d R = T.linear();
    const Eigen::Vector3d t = T.translation();
    for (std::size_t i = 0; i < n; ++i) {
      const PoseObservation& o = observations[i];
      const Eigen::Vector3d X = R * o.point + t;
      Eigen::Vector3d Xc = X;
      Eigen::Vector3d theta = Eigen::Vector3d::Zero();
      if (rolling && o.row_time != 0.0) {
        theta = o.row_time * w;
        const Eigen::Vector3d tx = theta.cross(X);
        Xc = X + o.row_time * v + tx + 0.5 * theta.cross(tx);
      }
      const unsigned int k = static_cast<unsigned int>(2 * i);
      if (Xc.z() <= 1e-6) {
        valid[i] = 0;
        components[k] = 0.0;
        components[k + 1] = 0.0;
        continue;
      }
      valid[i] = 1;
      ++in_front;
      const double iz = 1.0 / Xc.z();
      const double u = Xc.x() * iz, vv = Xc.y() * iz;
      const double s = 1.0 / o.sigma;
      residuals[i] = Eigen::Vector2d((u - o.measured.x()) * s, (vv - o.measured.y()) * s);
      // d(u, v) / dXc; through the row's rotation (first order) for the pose; the rotational part of a left
      // perturbation is then X x g, and the angular velocity's is row_time times the same of the unrotated g.
      const Eigen::Vector3d gu(iz * s, 0.0, -u * iz * s), gv(0.0, iz * s, -vv * iz * s);
      const Eigen::Vector3d gu_r = gu - theta.cross(gu), gv_r = gv - theta.cross(gv);
      auto& J = jacobians[i];
      J.row(0).head<3>() = gu_r.transpose();
      J.row(0).segment<3>(3) = X.cross(gu_r).transpose();
      J.row(1).head<3>() = gv_r.transpose();
      J.row(1).segment<3>(3) = X.cross(gv_r).transpose();
      if (estimate_w) {
        J.row(0).tail<3>() = o.row_time * X.cross(gu).transpose();
        J.row(1).tail<3>() = o.row_time * X.cross(gv).transpose();
      }
      components[k] = residuals[i].x();
      components[k + 1] = residuals[i].y();
    }
    if (in_front < 4) return result;
    robust.MEstimator(vpRobust::TUKEY, components, robust_weights);
    result.scale = robust.getMedianAbsoluteDeviation();

    H.setZero();
    Vector9d b = Vector9d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      if (!valid[i]) {
        result.weights[i] = 0.0;
        continue;
      }
      const unsigned int k = static_cast<unsigned int>(2 * i);
      const double wt = std::min(robust_weights[k], robust_weights[k + 1]);
      result.weights[i] = wt;
      if (wt <= 0.0) continue;
      const auto& J = jacobians[i];
      const Vector9d j0 = J.row(0).transpose(), j1 = J.row(1).transpose();
      for (int c = 0; c < dim; ++c) {
        const double a0 = wt * j0[c], a1 = wt * j1[c];
        for (int r = 0; r <= c; ++r) H(r, c) += a0 * j0[r] + a1 * j1[r];
      }
      b.head(dim).noalias() += (wt * residuals[i].x()) * j0.head(dim) + (wt * residuals[i].y()) * j1.head(dim);
    }
    if (estimate_w) {
      // The motion prior's rate, weakly: a frame whose rows say little keeps it.
      for (int c = 6; c < 9; ++c) H(c, c) += prior_weight;
      b.tail<3>() += prior_weight * (w - w_prior);
    }
    for (int c = 0; c < dim; ++c)
      for (int r = c + 1; r < dim; ++r) H(r, c) = H(c, r);
    Vector9d delta = Vector9d::Zero();
    if (estimate_w) {
      const Eigen::LDLT<Matrix9d> ldlt(H);
      if (ldlt.info() != Eigen::Success) return result;
      delta = -ldlt.solve(b);
    } else {
      const Matrix6d H6 = H.topLeftCorner<6, 6>();
      const Eigen::LDLT<Matrix6d> ldlt(H6);
      if (ldlt.info() != Eigen::Success) return result;
      delta.head<6>() = -ldlt.solve(b.head<6>());
    }
    if (!delta.allFinite()) return result;
    T = expSE3(delta.head<6>()) * T;
    w += delta.tail<3>();
    result.iterations = it + 1;
    if (delta.squaredNorm() < config.convergence * config.convergence) break;
  }
  normalise(T);
  Matrix6d cov;
  if (estimate_w) {
    // The pose's covariance with the rate marginalised out.
    const Matrix9d full = H.inverse();
    cov = full.topLeftCorner<6, 6>();
  } else {
    cov = Matrix6d(H.topLeftCorner<6, 6>()).inverse();
  }
  cov *= std::max(1.0, result.scale * result.scale);
  if (!cov.allFinite()) return result;
  result.covariance = cov;
  result.camera_from_world = T;
  result.velocity.tail<3>() = w;
  result.inliers = static_cast<int>(std::count_if(result.weights.begin(), result.weights.end(),
                                                   [](double wt) { return wt > 0.1; }));
  result.ok = true;
  return result;
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
