#include "ardrone_nav/core/evaluation/alignment.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <tuple>

#include <Eigen/SVD>

namespace ardrone_nav {
namespace core {
namespace evaluation {

Result<std::vector<PosePair>, EvaluationError> associate(const Trajectory& estimate, const Trajectory& ground_truth,
                                                         const AssociationOptions& options) {
  if (estimate.empty()) return EvaluationError{"the estimated trajectory is empty"};
  if (ground_truth.empty()) return EvaluationError{"the ground-truth trajectory is empty"};
  if (!(options.max_time_difference >= 0.0)) return EvaluationError{"max_time_difference must be >= 0"};
  std::vector<PosePair> pairs;
  if (options.interpolate_ground_truth) {
    for (const StampedPose& e : estimate) {
      const auto after = std::lower_bound(ground_truth.begin(), ground_truth.end(), e.time,
                                          [](const StampedPose& p, double t) { return p.time < t; });
      if (after == ground_truth.end()) continue;
      PosePair pair{e.time, e.pose, after->pose};
      if (after->time != e.time) {
        if (after == ground_truth.begin()) continue;  // before the ground truth starts
        const StampedPose& a = *(after - 1);
        if (after->time - a.time > options.max_gap + 1e-9) continue;  // a hole in the ground truth
        pair.ground_truth = interpolate(a.pose, after->pose, (e.time - a.time) / (after->time - a.time));
      }
      pairs.push_back(pair);
    }
    return pairs;
  }
  // TUM's associate.py: every candidate pair within the limit, the closest first, each pose used at most once.
  std::vector<std::tuple<double, std::size_t, std::size_t>> candidates;
  std::size_t lo = 0;
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    const double t = estimate[i].time;
    while (lo < ground_truth.size() && ground_truth[lo].time < t - options.max_time_difference) ++lo;
    for (std::size_t j = lo; j < ground_truth.size() && ground_truth[j].time <= t + options.max_time_difference; ++j) {
      candidates.emplace_back(std::abs(ground_truth[j].time - t), i, j);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<int> partner(estimate.size(), -1);
  std::vector<bool> taken(ground_truth.size(), false);
  for (const auto& [dt, i, j] : candidates) {
    if (partner[i] >= 0 || taken[j]) continue;
    partner[i] = static_cast<int>(j);
    taken[j] = true;
  }
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    if (partner[i] >= 0) pairs.push_back({estimate[i].time, estimate[i].pose, ground_truth[partner[i]].pose});
  }
  return pairs;
}

Result<Similarity, EvaluationError> umeyama(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                            bool with_scale) {
  const Eigen::Index n = source.cols();
  if (target.cols() != n) {
    return EvaluationError{"umeyama: " + std::to_string(n) + " source points but " + std::to_string(target.cols()) +
                           " target points"};
  }
  if (n < 3) return EvaluationError{"umeyama: " + std::to_string(n) + " point pairs; at least 3 are needed"};
  if (!source.allFinite() || !target.allFinite()) return EvaluationError{"umeyama: a coordinate is not finite"};
  const Eigen::Vector3d mu_x = source.rowwise().mean(), mu_y = target.rowwise().mean();
  const Eigen::Matrix3Xd x = source.colwise() - mu_x, y = target.colwise() - mu_y;
  const double var_x = x.squaredNorm() / static_cast<double>(n);  // sigma_x^2 of the paper, eq. (36)
  const double var_y = y.squaredNorm() / static_cast<double>(n);
  // Spread relative to the coordinates' magnitude, so that "all at one point" does not depend on units.
  const double size_x = std::max(1.0, mu_x.squaredNorm()), size_y = std::max(1.0, mu_y.squaredNorm());
  if (var_x <= 1e-18 * size_x) return EvaluationError{"umeyama: the source points all coincide"};
  if (var_y <= 1e-18 * size_y) return EvaluationError{"umeyama: the target points all coincide"};
  const Eigen::Matrix3d sigma = y * x.transpose() / static_cast<double>(n);  // Sigma_xy, eq. (38)
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  // rank(Sigma_xy) >= 2 makes R unique (the paper's condition); rank 1 means points on a line (or a
  // correspondence that maps a spread set onto a line), with the rotation about that line free.
  if (d(1) <= 1e-9 * d(0) || d(0) <= 0.0) {
    return EvaluationError{"umeyama: the points lie on one line (or the correspondence is degenerate): "
                           "the rotation is undetermined"};
  }
  Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s(2, 2) = -1.0;  // eq. (43): no reflection
  Similarity out;
  out.transform.linear() = svd.matrixU() * s * svd.matrixV().transpose();  // eq. (40)
  out.scale = with_scale ? (d.asDiagonal() * s).trace() / var_x : 1.0;    // eq. (42)
  if (!(out.scale > 0.0) || !std::isfinite(out.scale)) {
    return EvaluationError{"umeyama: no positive scale fits (the correspondence is degenerate)"};
  }
  out.transform.translation() = mu_y - out.scale * out.transform.linear() * mu_x;  // eq. (41)
  return out;
}

Result<AteResult, EvaluationError> absoluteTrajectoryError(const std::vector<PosePair>& pairs,
                                                           AlignmentKind alignment) {
  if (pairs.empty()) return EvaluationError{"no pose of the estimate has a ground-truth partner"};
  Eigen::Matrix3Xd est(3, pairs.size()), gt(3, pairs.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    est.col(static_cast<Eigen::Index>(i)) = pairs[i].estimate.translation();
    gt.col(static_cast<Eigen::Index>(i)) = pairs[i].ground_truth.translation();
  }
  if (!est.allFinite() || !gt.allFinite()) return EvaluationError{"a position is not finite"};
  Similarity s;
  bool from_orientations = false;
  if (alignment != AlignmentKind::kNone) {
    auto fit = umeyama(est, gt, alignment == AlignmentKind::kSim3);
    if (fit) {
      s = fit.value();
    } else {
      // Positions on a line (Castle-simu's camera moves on one) leave the rotation about the line free: take the
      // rotation from the poses' orientations instead (the chordal mean of R_gt R_est^T), then scale and
      // translation from the positions by least squares.
      Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
      for (const PosePair& p : pairs) M += p.ground_truth.linear() * p.estimate.linear().transpose();
      const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
      if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) D(2, 2) = -1.0;
      const Eigen::Matrix3d R = svd.matrixU() * D * svd.matrixV().transpose();
      const Eigen::Vector3d mu_x = est.rowwise().mean(), mu_y = gt.rowwise().mean();
      const Eigen::Matrix3Xd x = est.colwise() - mu_x, y = gt.colwise() - mu_y;
      const double var_x = x.squaredNorm();
      double scale = 1.0;
      if (alignment == AlignmentKind::kSim3) {
        if (!(var_x > 0.0)) return EvaluationError{"cannot align the trajectories: " + fit.error().message};
        scale = (y.cwiseProduct(R * x)).sum() / var_x;
      }
      if (!(scale > 0.0) || !std::isfinite(scale) || !R.allFinite()) {
        return EvaluationError{"cannot align the trajectories: " + fit.error().message +
                               ", and the orientations give no alignment either"};
      }
      s.scale = scale;
      s.transform.linear() = R;
      s.transform.translation() = mu_y - scale * R * mu_x;
      from_orientations = true;
    }
  }
  std::vector<double> errors(pairs.size());
  double sum = 0.0, sum_sq = 0.0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    const Eigen::Index c = static_cast<Eigen::Index>(i);
    errors[i] = (gt.col(c) - s.apply(est.col(c))).norm();
    sum += errors[i];
    sum_sq += errors[i] * errors[i];
  }
  AteResult r;
  r.rotation_from_orientations = from_orientations;
  r.pairs = pairs.size();
  r.scale = s.scale;
  r.alignment = s.transform;
  r.rmse = std::sqrt(sum_sq / static_cast<double>(errors.size()));
  r.mean = sum / static_cast<double>(errors.size());
  r.max = *std::max_element(errors.begin(), errors.end());
  std::sort(errors.begin(), errors.end());
  const std::size_t m = errors.size() / 2;
  r.median = errors.size() % 2 ? errors[m] : 0.5 * (errors[m - 1] + errors[m]);  // numpy's median
  return r;
}

Result<AteResult, EvaluationError> absoluteTrajectoryError(const Trajectory& estimate, const Trajectory& ground_truth,
                                                           const AteOptions& options) {
  auto pairs = associate(estimate, ground_truth, options.association);
  if (!pairs) return pairs.error();
  if (pairs.value().empty()) {
    std::ostringstream m;
    m << "no pose of the estimate (" << estimate.size() << " poses, " << estimate.front().time << " to "
      << estimate.back().time << " s) has a ground-truth pose within " << options.association.max_time_difference
      << " s (ground truth " << ground_truth.front().time << " to " << ground_truth.back().time << " s)";
    return EvaluationError{m.str()};
  }
  return absoluteTrajectoryError(pairs.value(), options.alignment);
}

}  // namespace evaluation
}  // namespace core
}  // namespace ardrone_nav
