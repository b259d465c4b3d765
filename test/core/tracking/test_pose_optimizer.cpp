// The robust pose optimiser on synthetic correspondences: exact recovery without noise, Tukey's rejection of 30 %
// gross outliers, the rolling-shutter projection, the covariance against the scatter of repeated noisy solves,
// and clean failures.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "ardrone_nav/core/tracking/bundle_adjuster.h"
#include "ardrone_nav/core/tracking/camera.h"
#include "ardrone_nav/core/tracking/pose_optimizer.h"
#include "ardrone_nav/core/tracking/se3.h"

using namespace ardrone_nav::core::tracking;

namespace {

constexpr double kFocal = 570.0;
constexpr double kPixel = 1.0 / kFocal;  // one pixel in normalised units

Eigen::Isometry3d truePose() {
  Vector6d xi;
  xi << 0.3, -0.2, 0.5, 0.1, -0.25, 0.05;
  return expSE3(xi);
}

// A known start off the truth by ~7 cm and ~4 degrees.
Eigen::Isometry3d perturbed(const Eigen::Isometry3d& T) {
  Vector6d d;
  d << 0.05, -0.03, 0.04, 0.04, 0.03, -0.05;
  return expSE3(d) * T;
}

// Points seen by the camera T at 2-8 m, spread over the front camera's field of view.
std::vector<Eigen::Vector3d> visiblePoints(const Eigen::Isometry3d& T, int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> x(-0.5, 0.5), y(-0.3, 0.3), depth(2.0, 8.0);
  std::vector<Eigen::Vector3d> points;
  const Eigen::Isometry3d world_from_camera = T.inverse();
  for (int i = 0; i < n; ++i) {
    const double z = depth(rng);
    points.push_back(world_from_camera * Eigen::Vector3d(x(rng) * z, y(rng) * z, z));
  }
  return points;
}

std::vector<PoseObservation> observe(const Eigen::Isometry3d& T, const std::vector<Eigen::Vector3d>& points,
                                     double noise_px, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, noise_px * kPixel);
  std::vector<PoseObservation> obs;
  for (const auto& p : points) {
    PoseObservation o;
    o.point = p;
    const Eigen::Vector3d c = T * p;
    o.measured = c.head<2>() / c.z() + Eigen::Vector2d(noise(rng), noise(rng));
    o.sigma = kPixel;
    obs.push_back(o);
  }
  return obs;
}

double translationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.inverse().translation() - b.inverse().translation()).norm();
}
double rotationError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle();
}

bool allFinite(const PoseResult& r) {
  return r.camera_from_world.matrix().allFinite() && r.covariance.allFinite() &&
         std::all_of(r.weights.begin(), r.weights.end(), [](double w) { return std::isfinite(w); });
}

}  // namespace

TEST(PoseOptimizer, RecoversAKnownPoseFromNoiselessCorrespondences) {
  std::mt19937 rng(31);
  const Eigen::Isometry3d T = truePose();
  const auto obs = observe(T, visiblePoints(T, 100, rng), 0.0, rng);
  const PoseResult r = optimisePose(obs, perturbed(T));
  ASSERT_TRUE(r.ok);
  EXPECT_LT(translationError(r.camera_from_world, T), 1e-6);
  EXPECT_LT(rotationError(r.camera_from_world, T), 1e-6);
  EXPECT_EQ(r.inliers, 100);
  EXPECT_EQ(r.weights.size(), obs.size());
  EXPECT_GT(r.iterations, 1);
  EXPECT_LE(r.iterations, PoseOptimizerConfig{}.iterations);
  // A perfect fit: the robust scale sits at its floor, so nothing is down-weighted.
  EXPECT_DOUBLE_EQ(r.scale, PoseOptimizerConfig{}.min_scale);
  for (double w : r.weights) EXPECT_GT(w, 0.99);
  EXPECT_TRUE(allFinite(r));
}

// 30 % of the measurements replaced by random ones far from their projections: Tukey gives them zero weight and
// the pose is as good as from the inliers alone.
TEST(PoseOptimizer, RejectsThirtyPercentGrossOutliers) {
  std::mt19937 rng(32);
  const Eigen::Isometry3d T = truePose();
  const auto points = visiblePoints(T, 200, rng);
  auto obs = observe(T, points, 0.5, rng);
  std::vector<char> outlier(obs.size(), 0);
  std::uniform_real_distribution<double> offset(20.0, 80.0), sign(-1.0, 1.0);
  for (std::size_t i = 0; i < obs.size(); i += 10) {
    for (std::size_t k : {i, i + 3, i + 7}) {
      outlier[k] = 1;
      const double dx = offset(rng) * (sign(rng) < 0 ? -1 : 1), dy = offset(rng) * (sign(rng) < 0 ? -1 : 1);
      obs[k].measured += Eigen::Vector2d(dx, dy) * kPixel;
    }
  }
  ASSERT_EQ(std::count(outlier.begin(), outlier.end(), 1), 60);
  const PoseResult r = optimisePose(obs, perturbed(T));
  ASSERT_TRUE(r.ok);
  EXPECT_TRUE(allFinite(r));
  double worst_outlier = 0.0;
  int weak_inliers = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (outlier[i]) {
      worst_outlier = std::max(worst_outlier, r.weights[i]);
    } else {
      weak_inliers += r.weights[i] < 0.5;
    }
  }
  EXPECT_LT(worst_outlier, 1e-9);
  EXPECT_LE(weak_inliers, 3);
  EXPECT_GE(r.inliers, 135);
  EXPECT_LE(r.inliers, 140);
  // The inliers alone, for comparison.
  std::vector<PoseObservation> clean;
  for (std::size_t i = 0; i < obs.size(); ++i)
    if (!outlier[i]) clean.push_back(obs[i]);
  const PoseResult reference = optimisePose(clean, T);
  ASSERT_TRUE(reference.ok);
  EXPECT_LT(translationError(r.camera_from_world, reference.camera_from_world), 1e-3);
  EXPECT_LT(translationError(r.camera_from_world, T), 0.01);
  EXPECT_LT(rotationError(r.camera_from_world, T), 0.1 * M_PI / 180.0);
  // The robust scale is the inliers' noise (0.5 px), floored at 1 sigma.
  EXPECT_NEAR(r.scale, 1.0, 0.05);
}

// Noiseless measurements of a camera moving with @p velocity seen through a rolling shutter of 40 ms: each point
// in the row exposed when it was there.
std::vector<PoseObservation> rollingShutterObservations(const Eigen::Isometry3d& T, const Vector6d& velocity,
                                                        std::mt19937& rng) {
  const Camera camera(CameraParameters::ardroneFront());
  const double readout = 0.040;
  std::vector<PoseObservation> obs;
  for (const auto& p : visiblePoints(T, 150, rng)) {
    // The row a point is seen in depends on when that row was exposed: a fixed point of row <-> time.
    double row_time = 0.0;
    Eigen::Vector2d pixel;
    for (int it = 0; it < 20; ++it) {
      pixel = camera.project(poseAt(T, velocity, row_time) * p);
      row_time = rowTime(pixel.y(), camera.height(), readout);
    }
    if (!camera.inImage(pixel)) continue;
    PoseObservation o;
    o.point = p;
    const Eigen::Vector3d c = poseAt(T, velocity, row_time) * p;
    o.measured = c.head<2>() / c.z();
    o.sigma = kPixel;
    o.row_time = row_time;
    obs.push_back(o);
  }
  return obs;
}

// Measurements of a moving camera with a rolling shutter (each row at its own time): the rolling model with the
// right velocity recovers the pose; the global-shutter model is off by centimetres.
TEST(PoseOptimizer, RollingShutterModelRecoversThePose) {
  std::mt19937 rng(33);
  const Eigen::Isometry3d T = truePose();
  Vector6d velocity;
  velocity << 0.8, -0.2, 0.3, 0.1, 0.6, -0.1;  // m/s and rad/s: a drone moving sideways and turning
  const std::vector<PoseObservation> obs = rollingShutterObservations(T, velocity, rng);
  ASSERT_GT(obs.size(), 100u);
  const PoseResult rolling = optimisePose(obs, perturbed(T), velocity);
  const PoseResult global = optimisePose(obs, perturbed(T));
  ASSERT_TRUE(rolling.ok);
  ASSERT_TRUE(global.ok);
  const double rolling_t = translationError(rolling.camera_from_world, T);
  const double global_t = translationError(global.camera_from_world, T);
  const double global_r = rotationError(global.camera_from_world, T);
  const double rolling_r = rotationError(rolling.camera_from_world, T);
  std::printf("[figures] rolling shutter (40 ms readout): rolling model %.2g m, %.2g deg; global-shutter model "
              "%.4f m, %.3f deg\n", rolling_t, rolling_r * 180.0 / M_PI, global_t, global_r * 180.0 / M_PI);
  // The row's motion is projected to second order (pose_optimizer.cpp), which leaves ~0.01 px at the first and
  // last rows: tens of micrometres here, where the global-shutter model is off by a centimetre.
  EXPECT_LT(rolling_t, 1e-4);
  EXPECT_LT(rolling_r, 1e-5);
  EXPECT_GT(global_t, 100.0 * rolling_t);
  EXPECT_GT(global_t + global_r * 5.0, 5e-3);  // at least ~5 mm (or 0.06 deg at 5 m) off
  EXPECT_GT(global.scale, rolling.scale);    // and the residuals show it
}

// With angular_velocity_sigma > 0 the rate of turn is estimated from the rolling shutter's skew: from a prior of
// no rotation, the true rate is found and the pose with it; the velocity used is returned.
TEST(PoseOptimizer, EstimatesTheRateOfTurnFromTheRollingShutter) {
  std::mt19937 rng(36);
  const Eigen::Isometry3d T = truePose();
  Vector6d velocity;
  velocity << 0.4, 0.0, 0.1, 0.2, 1.2, -0.3;
  std::vector<PoseObservation> obs = rollingShutterObservations(T, velocity, rng);
  ASSERT_GT(obs.size(), 100u);
  std::normal_distribution<double> noise(0.0, 0.3 * kPixel);
  for (auto& o : obs) o.measured += Eigen::Vector2d(noise(rng), noise(rng));
  Vector6d prior = velocity;
  prior.tail<3>().setZero();
  PoseOptimizerConfig config;
  config.angular_velocity_sigma = 2.0;
  const PoseResult estimated = optimisePose(obs, perturbed(T), prior, config);
  const PoseResult held = optimisePose(obs, perturbed(T), prior);
  ASSERT_TRUE(estimated.ok);
  ASSERT_TRUE(held.ok);
  const double rate_error = (estimated.velocity.tail<3>() - velocity.tail<3>()).norm();
  std::printf("[figures] rate of turn from the skew: %.3f rad/s off (true %.2f); pose %.4f m with it, %.4f m with "
              "the rate held at 0\n", rate_error, velocity.tail<3>().norm(),
              translationError(estimated.camera_from_world, T), translationError(held.camera_from_world, T));
  EXPECT_LT(rate_error, 0.05);
  EXPECT_EQ(estimated.velocity.head<3>(), prior.head<3>());  // the translation part is held
  EXPECT_EQ(held.velocity, prior);
  EXPECT_LT(translationError(estimated.camera_from_world, T), 0.5 * translationError(held.camera_from_world, T));
  EXPECT_TRUE(allFinite(estimated));
  // Without a rolling shutter the rate is not observable: it stays at the prior.
  std::vector<PoseObservation> global = observe(T, visiblePoints(T, 100, rng), 0.3, rng);
  const PoseResult unobservable = optimisePose(global, perturbed(T), prior, config);
  ASSERT_TRUE(unobservable.ok);
  EXPECT_LT(unobservable.velocity.tail<3>().norm(), 1e-9);
}

// The covariance (of a left perturbation) against the scatter of the estimates over repeated noisy solves: the
// diagonal within a factor 1.5 and the Mahalanobis distances averaging ~6 (a chi-square of 6 dof).
TEST(PoseOptimizer, CovarianceMatchesTheEmpiricalScatter) {
  std::mt19937 rng(34);
  const Eigen::Isometry3d T = truePose();
  const auto points = visiblePoints(T, 80, rng);
  const int trials = 400;
  Matrix6d scatter = Matrix6d::Zero(), predicted = Matrix6d::Zero();
  double mahalanobis = 0.0;
  for (int k = 0; k < trials; ++k) {
    const auto obs = observe(T, points, 1.0, rng);
    const PoseResult r = optimisePose(obs, perturbed(T));
    ASSERT_TRUE(r.ok);
    // camera_from_world = exp(e) T: the error in the covariance's own convention.
    const Vector6d e = logSE3(r.camera_from_world * T.inverse());
    scatter += e * e.transpose();
    predicted += r.covariance;
    mahalanobis += e.dot(r.covariance.ldlt().solve(e));
  }
  scatter /= trials;
  predicted /= trials;
  mahalanobis /= trials;
  for (int i = 0; i < 6; ++i) {
    const double ratio = predicted(i, i) / scatter(i, i);
    EXPECT_GT(ratio, 1.0 / 1.5) << "component " << i;
    EXPECT_LT(ratio, 1.5) << "component " << i;
  }
  std::printf("[figures] pose covariance: predicted/empirical variance %.2f %.2f %.2f (t) %.2f %.2f %.2f (r), "
              "mean Mahalanobis %.2f (6 expected)\n", predicted(0, 0) / scatter(0, 0), predicted(1, 1) / scatter(1, 1),
              predicted(2, 2) / scatter(2, 2), predicted(3, 3) / scatter(3, 3), predicted(4, 4) / scatter(4, 4),
              predicted(5, 5) / scatter(5, 5), mahalanobis);
  EXPECT_GT(mahalanobis, 6.0 / 1.5);
  EXPECT_LT(mahalanobis, 6.0 * 1.5);
  // The correlations too: the whitened scatter is near the identity.
  const Eigen::LLT<Matrix6d> llt(predicted);
  const Matrix6d L_inv = llt.matrixL().solve(Matrix6d::Identity());
  const Matrix6d whitened = L_inv * scatter * L_inv.transpose();
  EXPECT_LT((whitened - Matrix6d::Identity()).cwiseAbs().maxCoeff(), 0.5) << whitened;
}

TEST(PoseOptimizer, FailsCleanly) {
  std::mt19937 rng(35);
  const Eigen::Isometry3d T = truePose();
  const Eigen::Isometry3d start = perturbed(T);
  const auto obs = observe(T, visiblePoints(T, 20, rng), 0.5, rng);
  // Fewer than four observations.
  for (std::size_t n : {0u, 1u, 3u}) {
    const std::vector<PoseObservation> few(obs.begin(), obs.begin() + static_cast<std::ptrdiff_t>(n));
    const PoseResult r = optimisePose(few, start);
    EXPECT_FALSE(r.ok) << n;
    EXPECT_TRUE(allFinite(r)) << n;
    EXPECT_EQ(r.weights.size(), n);
    EXPECT_TRUE(r.camera_from_world.isApprox(start)) << n;
  }
  // Every point behind the camera.
  std::vector<PoseObservation> behind = obs;
  for (auto& o : behind) o.point = T.inverse() * (-(T * o.point));
  const PoseResult r = optimisePose(behind, start);
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(allFinite(r));
  EXPECT_EQ(r.inliers, 0);
  // Only three in front.
  std::vector<PoseObservation> three_in_front = behind;
  for (int i = 0; i < 3; ++i) three_in_front[static_cast<std::size_t>(i)] = obs[static_cast<std::size_t>(i)];
  EXPECT_FALSE(optimisePose(three_in_front, T).ok);
  // All points at one place: the normal equations are singular.
  std::vector<PoseObservation> one_place = obs;
  for (auto& o : one_place) {
    o.point = obs[0].point;
    o.measured = obs[0].measured;
  }
  const PoseResult singular = optimisePose(one_place, start);
  EXPECT_FALSE(singular.ok);
  EXPECT_TRUE(allFinite(singular));
  // A non-finite measurement never makes a non-finite pose (today it fails the solve).
  std::vector<PoseObservation> nan_input = obs;
  nan_input[4].measured.x() = std::numeric_limits<double>::quiet_NaN();
  const PoseResult with_nan = optimisePose(nan_input, start);
  EXPECT_TRUE(with_nan.camera_from_world.matrix().allFinite());
  if (with_nan.ok) {
    EXPECT_TRUE(with_nan.covariance.allFinite());
  }
}
