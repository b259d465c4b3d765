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
  PoseResult result;
  result.camera_from_world = initial;
  const std::size_t n = observations.size();
  result.weights.assign(n, 0.0);
  if (n < 4) return result;

  // The rolling-shutter offset of each observation's row, fixed during the solve.
  const bool rolling = !velocity.isZero();
  std::vector<Eigen::Isometry3d> row_motion;
  if (rolling) {
    row_motion.resize(n);
    for (std::size_t i = 0; i < n; ++i) row_motion[i] = expSE3(velocity * observations[i].row_time);
  }

  std::vector<Eigen::Matrix<double, 2, 6>> jacobians(n);
  std::vector<Eigen::Vector2d> residuals(n);
  std::vector<char> valid(n, 0);
  vpColVector components(static_cast<unsigned int>(2 * n)), robust_weights(static_cast<unsigned int>(2 * n));
  vpRobust robust;
  robust.setMinMedianAbsoluteDeviation(config.min_scale);

  Eigen::Isometry3d T = initial;
  Matrix6d H = Matrix6d::Zero();
  for (int it = 0; it < std::max(1, config.iterations); ++it) {
    int in_front = 0;
    const Eigen::Matrix3d R = T.linear();
    const Eigen::Vector3d t = T.translation();
    for (std::size_t i = 0; i < n; ++i) {
      const PoseObservation& o = observations[i];
      const Eigen::Vector3d X = R * o.point + t;
      const Eigen::Vector3d Xc = rolling ? Eigen::Vector3d(row_motion[i] * X) : X;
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
      const double u = Xc.x() * iz, v = Xc.y() * iz;
      const double s = 1.0 / o.sigma;
      residuals[i] = Eigen::Vector2d((u - o.measured.x()) * s, (v - o.measured.y()) * s);
      // d(u, v) / dXc, through the row's motion; the rotational part of a left perturbation is then X x g.
      Eigen::Vector3d gu(iz * s, 0.0, -u * iz * s), gv(0.0, iz * s, -v * iz * s);
      if (rolling) {
        const Eigen::Matrix3d& Rr = row_motion[i].linear();
        gu = Rr.transpose() * gu;
        gv = Rr.transpose() * gv;
      }
      auto& J = jacobians[i];
      J.row(0).head<3>() = gu.transpose();
      J.row(0).tail<3>() = X.cross(gu).transpose();
      J.row(1).head<3>() = gv.transpose();
      J.row(1).tail<3>() = X.cross(gv).transpose();
      components[k] = residuals[i].x();
      components[k + 1] = residuals[i].y();
    }
    if (in_front < 4) return result;
    robust.MEstimator(vpRobust::TUKEY, components, robust_weights);
    result.scale = robust.getMedianAbsoluteDeviation();

    H.setZero();
    Vector6d b = Vector6d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      if (!valid[i]) {
        result.weights[i] = 0.0;
        continue;
      }
      const unsigned int k = static_cast<unsigned int>(2 * i);
      const double w = std::min(robust_weights[k], robust_weights[k + 1]);
      result.weights[i] = w;
      if (w <= 0.0) continue;
      const auto& J = jacobians[i];
      const Eigen::Matrix<double, 6, 1> j0 = J.row(0).transpose(), j1 = J.row(1).transpose();
      for (int c = 0; c < 6; ++c) {
        const double a0 = w * j0[c], a1 = w * j1[c];
        for (int r = 0; r <= c; ++r) H(r, c) += a0 * j0[r] + a1 * j1[r];
      }
      b.noalias() += (w * residuals[i].x()) * j0 + (w * residuals[i].y()) * j1;
    }
    H.triangularView<Eigen::StrictlyLower>() = H.transpose();
    const Eigen::LDLT<Matrix6d> ldlt(H);
    if (ldlt.info() != Eigen::Success) return result;
    const Vector6d delta = -ldlt.solve(b);
    if (!delta.allFinite()) return result;
    T = expSE3(delta) * T;
    result.iterations = it + 1;
    if (delta.squaredNorm() < config.convergence * config.convergence) break;
  }
  normalise(T);
  const Matrix6d cov = H.inverse() * std::max(1.0, result.scale * result.scale);
  if (!cov.allFinite()) return result;
  result.covariance = cov;
  result.camera_from_world = T;
  result.inliers = static_cast<int>(std::count_if(result.weights.begin(), result.weights.end(),
                                                   [](double w) { return w > 0.1; }));
  result.ok = true;
  return result;
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
