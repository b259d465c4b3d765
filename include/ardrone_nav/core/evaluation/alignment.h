/**
 * @file alignment.h
 * @brief Comparing an estimated trajectory with ground truth: association by timestamp, Umeyama's closed-form
 * alignment (rotation, translation and optionally scale), and the absolute trajectory error (ATE).
 *
 * The ATE is the usual one (Sturm et al., IROS 2012, and evo's `evo_ape ... -a` / `-as`): associate the poses of
 * the two trajectories by time, find the transform S (SE(3), or Sim(3) for a monocular estimate whose scale is
 * arbitrary) that minimises sum |p_gt,i - S p_est,i|^2 over the positions, and report statistics of the residual
 * translations |p_gt,i - S p_est,i| in metres. docs/evaluation.md has the definition and the cross-check against evo.
 */
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ardrone_nav/core/evaluation/tum.h"
#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {
namespace evaluation {

/// How estimate poses find their ground-truth partners.
struct AssociationOptions {
  /// Nearest mode: the ground-truth pose nearest in time is accepted within this many seconds (the 0.02 s of
  /// TUM's associate.py; evo's --t_max_diff defaults to 0.01 s).
  double max_time_difference = 0.02;
  /// Interpolate the ground truth at each estimate's time (within its span) instead of taking the nearest sample.
  bool interpolate_ground_truth = false;
  /// Interpolation only: the two ground-truth samples around the time may be at most this far apart (s), so that
  /// a gap in the ground truth is not bridged by a straight line.
  double max_gap = 0.1;
};

/// One associated pair.
struct PosePair {
  double time = 0.0;  ///< the estimate's time
  Eigen::Isometry3d estimate = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d ground_truth = Eigen::Isometry3d::Identity();
};

/**
 * @brief Pairs every estimate pose with a ground-truth pose (nearest within max_time_difference, each ground-truth
 * sample used at most once as in TUM's associate.py, or interpolated). Estimate poses without a partner are left
 * out. Both trajectories must be in increasing time. Errors: an empty input.
 */
Result<std::vector<PosePair>, EvaluationError> associate(const Trajectory& estimate, const Trajectory& ground_truth,
                                                         const AssociationOptions& options = {});

/// A similarity transform y = scale * R x + t.
struct Similarity {
  double scale = 1.0;
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();  ///< R and t

  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return scale * (transform.linear() * x) + transform.translation(); }
};

/**
 * @brief Umeyama (IEEE PAMI 13(4), 1991): the R, t (and, with @p with_scale, c) minimising
 * sum |target_i - (c R source_i + t)|^2, in closed form from the SVD of the cross-covariance.
 *
 * Errors instead of a meaningless answer: fewer than 3 points, sizes that differ, non-finite coordinates,
 * source or target points that all coincide, or points on one line (the rotation about it is undetermined).
 */
Result<Similarity, EvaluationError> umeyama(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                                            bool with_scale);

/// Which transform the ATE aligns with.
enum class AlignmentKind {
  kNone,  ///< none: the estimate is already in the ground truth's frame
  kSE3,   ///< rotation and translation (evo -a)
  kSim3,  ///< rotation, translation and scale (evo -as): a monocular estimate
};

/// The absolute trajectory error.
struct AteResult {
  std::size_t pairs = 0;  ///< associated poses used
  double scale = 1.0;     ///< the alignment's scale (1 unless Sim(3))
  double rmse = 0.0, mean = 0.0, median = 0.0, max = 0.0;  ///< m, translations after alignment
  Eigen::Isometry3d alignment = Eigen::Isometry3d::Identity();  ///< R, t of ground truth <- estimate
  /// The positions lie on a line, which leaves Umeyama's rotation free: the rotation came from the poses'
  /// orientations (scale and translation still from the positions).
  bool rotation_from_orientations = false;
};

/// Options of absoluteTrajectoryError().
struct AteOptions {
  AlignmentKind alignment = AlignmentKind::kSim3;
  AssociationOptions association;
};

/// ATE of @p estimate against @p ground_truth, over the associated pairs; errors from associate(), no pair, or
/// umeyama().
Result<AteResult, EvaluationError> absoluteTrajectoryError(const Trajectory& estimate, const Trajectory& ground_truth,
                                                           const AteOptions& options = {});

/// ATE over already associated pairs.
Result<AteResult, EvaluationError> absoluteTrajectoryError(const std::vector<PosePair>& pairs,
                                                           AlignmentKind alignment);

}  // namespace evaluation
}  // namespace core
}  // namespace ardrone_nav
