#include "ardrone_nav/core/tracking/bundle_adjuster.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <memory>
#include <unordered_map>
#include <vector>

#include <ceres/ceres.h>

#include "ardrone_nav/core/tracking/pose_optimizer.h"

namespace ardrone_nav {
namespace core {
namespace tracking {

namespace {

// Ambient layout of a pose block: translation (3), then the quaternion x, y, z, w (4), of camera_from_world.
void toParameters(const Eigen::Isometry3d& T, double* x) {
  const Eigen::Quaterniond q(T.linear());
  x[0] = T.translation().x();
  x[1] = T.translation().y();
  x[2] = T.translation().z();
  x[3] = q.x();
  x[4] = q.y();
  x[5] = q.z();
  x[6] = q.w();
}

Eigen::Isometry3d fromParameters(const double* x) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(x[6], x[3], x[4], x[5]).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(x[0], x[1], x[2]);
  return T;
}

// T <- exp(delta) T. The cost functions give their Jacobians directly in the tangent space (in the first six
// ambient columns, zero in the seventh), so the Plus Jacobian is the identity padded with a zero row: the
// product Ceres forms is then exactly the tangent Jacobian.
class LeftSe3Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const Vector6d d = Eigen::Map<const Vector6d>(delta);
    toParameters(expSE3(d) * fromParameters(x), x_plus_delta);
    return true;
  }
  bool PlusJacobian(const double*, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
    J.setZero();
    J.topRows<6>().setIdentity();
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    Eigen::Map<Vector6d> out(y_minus_x);
    out = logSE3(fromParameters(y) * fromParameters(x).inverse());
    return true;
  }
  bool MinusJacobian(const double*, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
    J.setZero();
    J.leftCols<6>().setIdentity();
    return true;
  }
};

class ReprojectionCost final : public ceres::SizedCostFunction<2, 7, 3> {
 public:
  ReprojectionCost(const Eigen::Vector2d& measured, double inv_sigma, const Eigen::Isometry3d& row_motion)
      : measured_(measured), inv_sigma_(inv_sigma), row_motion_(row_motion) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Isometry3d T = fromParameters(parameters[0]);
    const Eigen::Map<const Eigen::Vector3d> X(parameters[1]);
    const Eigen::Vector3d Y = T * X;
    const Eigen::Vector3d Xc = row_motion_ * Y;
    if (Xc.z() <= 1e-9) return false;
    const double iz = 1.0 / Xc.z();
    residuals[0] = (Xc.x() * iz - measured_.x()) * inv_sigma_;
    residuals[1] = (Xc.y() * iz - measured_.y()) * inv_sigma_;
    if (jacobians == nullptr) return true;
    Eigen::Matrix<double, 2, 3> Jp;
    Jp << iz, 0.0, -Xc.x() * iz * iz, 0.0, iz, -Xc.y() * iz * iz;
    Jp = (Jp * inv_sigma_) * row_motion_.linear();
    if (jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(jacobians[0]);
      J.leftCols<3>() = Jp;
      J.block<2, 3>(0, 3) = -Jp * skew(Y);
      J.col(6).setZero();
    }
    if (jacobians[1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[1]);
      J = Jp * T.linear();
    }
    return true;
  }

 private:
  Eigen::Vector2d measured_;
  double inv_sigma_;
  Eigen::Isometry3d row_motion_;
};

// The scale gauge: the distance from the fixed first keyframe's centre to a second keyframe's stays what it was
// when the adjustment started. The first keyframe holds position and orientation; without this the scale is a
// free direction that any slightly inconsistent term (a rolling-shutter velocity, a bad measurement) can drag.
class BaselineCost final : public ceres::SizedCostFunction<1, 7> {
 public:
  BaselineCost(const Eigen::Vector3d& fixed_centre, double baseline, double weight)
      : fixed_centre_(fixed_centre), baseline_(baseline), weight_(weight) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Isometry3d world_from_camera = fromParameters(parameters[0]).inverse();
    const Eigen::Vector3d d = world_from_camera.translation() - fixed_centre_;
    const double n = d.norm();
    if (n < 1e-12) return false;
    residuals[0] = weight_ * (n - baseline_);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      // A left perturbation eps of camera_from_world moves the centre by -R_wc eps_v.
      Eigen::Map<Eigen::Matrix<double, 1, 7, Eigen::RowMajor>> J(jacobians[0]);
      J.setZero();
      J.leftCols<3>() = -weight_ * (d / n).transpose() * world_from_camera.linear();
    }
    return true;
  }

 private:
  Eigen::Vector3d fixed_centre_;
  double baseline_;
  double weight_;
};

class AbortCallback final : public ceres::IterationCallback {
 public:
  explicit AbortCallback(const std::atomic<bool>* abort) : abort_(abort) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return abort_ != nullptr && abort_->load(std::memory_order_relaxed) ? ceres::SOLVER_ABORT
                                                                          : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::atomic<bool>* abort_;
};

}  // namespace

BundleAdjuster::BundleAdjuster(const Camera& camera, BundleAdjusterConfig config)
    : camera_(camera), config_(config) {}

BundleAdjustmentResult BundleAdjuster::adjust(Map& map, const std::set<int>& adjustable,
                                              const std::atomic<bool>* abort) {
  const auto t0 = std::chrono::steady_clock::now();
  BundleAdjustmentResult result;

  // Points measured by an adjustable keyframe; every keyframe measuring one of them takes part.
  std::unordered_map<int, Eigen::Vector3d> point_params;
  for (const auto& kf : map.keyframes) {
    if (!adjustable.count(kf->id)) continue;
    for (const Measurement& m : kf->measurements) {
      const MapPoint* p = map.point(m.point);
      if (p != nullptr && p->observers.size() >= 2) point_params.emplace(m.point, p->position);
    }
  }
  if (point_params.empty()) return result;

  std::unordered_map<int, std::array<double, 7>> pose_params;

  LeftSe3Manifold manifold;
  ceres::HuberLoss loss(config_.huber);
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);

  const int height = camera_.height();
  const double focal = camera_.focal();
  for (const auto& kf : map.keyframes) {
    bool used = false;
    for (const Measurement& m : kf->measurements) {
      auto pit = point_params.find(m.point);
      if (pit == point_params.end()) continue;
      auto [it, inserted] = pose_params.try_emplace(kf->id);
      if (inserted) toParameters(kf->camera_from_world, it->second.data());
      // The keyframe's rolling shutter: each row at its own time, with the velocity the tracker measured (held
      // fixed: estimating it too lets it absorb structure, measured here as a 2-4x larger ATE).
      const double row_time = rowTime(m.pixel.y(), height, config_.readout_time);
      const Eigen::Isometry3d row_motion =
          row_time == 0.0 || kf->velocity.isZero() ? Eigen::Isometry3d::Identity() : expSE3(kf->velocity * row_time);
      const double inv_sigma = focal / double(1 << m.level);
      problem.AddResidualBlock(new ReprojectionCost(m.normalised, inv_sigma, row_motion), &loss, it->second.data(),
                               pit->second.data());
      ++result.measurements;
      used = true;
    }
    if (!used) continue;
    double* pose = pose_params[kf->id].data();
    problem.SetManifold(pose, &manifold);
    if (kf->fixed || !adjustable.count(kf->id)) {
      problem.SetParameterBlockConstant(pose);
      ++result.keyframes_fixed;
    } else {
      ++result.keyframes_adjusted;
    }

  }
  // The scale gauge, when the fixed keyframe and the oldest other one both take part and the latter may move.
  {
    const KeyFrame* fixed = nullptr;
    const KeyFrame* second = nullptr;
    for (const auto& kf : map.keyframes) {
      if (kf->fixed) fixed = kf.get();
      else if (second == nullptr) second = kf.get();
    }
    if (fixed != nullptr && second != nullptr && adjustable.count(second->id) && pose_params.count(fixed->id) &&
        pose_params.count(second->id)) {
      const double baseline = (second->centre() - fixed->centre()).norm();
      if (baseline > 1e-9) {
        problem.AddResidualBlock(new BaselineCost(fixed->centre(), baseline, 1e3 / baseline), nullptr,
                                 pose_params[second->id].data());
      }
    }
  }
  result.points_adjusted = static_cast<int>(point_params.size());
  if (result.keyframes_adjusted == 0 && result.points_adjusted == 0) return result;

  ceres::Solver::Options options;
  options.linear_solver_type = result.keyframes_adjusted + result.keyframes_fixed <= 40 ? ceres::DENSE_SCHUR
                                                                                       : ceres::SPARSE_SCHUR;
  if (options.linear_solver_type == ceres::SPARSE_SCHUR &&
      !ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) &&
      !ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    options.linear_solver_type = ceres::ITERATIVE_SCHUR;
  }
  options.max_num_iterations = config_.max_iterations;
  // A relative decrease of the cost below 1e-5 moves the points by far less than their noise (Ceres stops at
  // 1e-6 by default): the last iterations of a local adjustment bought nothing measurable.
  options.function_tolerance = 1e-5;
  options.max_solver_time_in_seconds = config_.max_seconds;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  options.update_state_every_iteration = true;
  AbortCallback callback(abort);
  options.callbacks.push_back(&callback);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  result.ran = true;
  result.aborted = summary.termination_type == ceres::USER_FAILURE;
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  result.iterations = static_cast<int>(summary.iterations.size());
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;

  // Write back (the state is the best reached even when aborted: update_state_every_iteration).
  for (auto& kf : map.keyframes) {
    if (kf->fixed || !adjustable.count(kf->id)) continue;
    auto it = pose_params.find(kf->id);
    if (it != pose_params.end()) kf->camera_from_world = fromParameters(it->second.data());
  }
  for (const auto& [id, X] : point_params) {
    MapPoint* p = map.point(id);
    if (p != nullptr && X.allFinite()) p->position = X;
  }

  // Outliers: measurements (of the adjusted points) whose error stayed large.
  std::vector<std::pair<int, int>> outliers;  // (keyframe id, point id)
  for (const auto& kf : map.keyframes) {
    for (const Measurement& m : kf->measurements) {
      auto pit = point_params.find(m.point);
      if (pit == point_params.end()) continue;
      const double row_time = rowTime(m.pixel.y(), height, config_.readout_time);
      const Eigen::Vector3d Xc = poseAt(kf->camera_from_world, kf->velocity, row_time) * pit->second;
      double e2 = 1e12;
      if (Xc.z() > 1e-9) {
        const double inv_sigma = focal / double(1 << m.level);
        e2 = ((Xc.head<2>() / Xc.z() - m.normalised) * inv_sigma).squaredNorm();
      }
      // Not after an abort: that adjustment has not ended (aborted before its first step, the errors are the
      // unadjusted ones), so its errors do not yet tell outliers.
      if (!result.aborted && e2 > config_.outlier_chi2) outliers.emplace_back(kf->id, m.point);
    }
  }
  for (const auto& [kf_id, point_id] : outliers) {
    KeyFrame* kf = map.keyframe(kf_id);
    MapPoint* p = map.point(point_id);
    if (kf == nullptr || p == nullptr) continue;
    auto& ms = kf->measurements;
    ms.erase(std::remove_if(ms.begin(), ms.end(), [id = point_id](const Measurement& m) { return m.point == id; }),
             ms.end());
    p->observers.erase(std::remove(p->observers.begin(), p->observers.end(), kf_id), p->observers.end());
    ++p->outlier_count;
    ++result.outliers_removed;
    if (p->observers.size() < 2 || p->source_keyframe == kf_id) map.removePoint(point_id);
  }
  result.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
