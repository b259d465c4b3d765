// Association by timestamp, Umeyama alignment and the absolute trajectory error on constructed cases: a known
// similarity plus noise is recovered, a pure offset gives zero error, degenerate inputs are errors (never NaN).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ardrone_nav/core/evaluation/alignment.h"

using namespace ardrone_nav::core::evaluation;

namespace {

Eigen::Isometry3d transform(const Eigen::Vector3d& axis, double angle, const Eigen::Vector3d& t) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  p.translation() = t;
  return p;
}

// A 3-D wiggly path: a ground truth with no degenerate direction.
Trajectory groundTruth(int n, double dt = 0.01) {
  Trajectory t;
  for (int i = 0; i < n; ++i) {
    const double s = i * dt;
    t.push_back({100.0 + s, transform(Eigen::Vector3d(0.2, 0.1, 1), 0.3 * s,
                                      Eigen::Vector3d(2 * std::cos(s), 1.5 * std::sin(1.3 * s), 1 + 0.3 * std::sin(2 * s)))});
  }
  return t;
}

// The estimate a monocular tracker would give: est = S^-1 gt, i.e. gt = scale * R est + t, plus position noise.
Trajectory transformed(const Trajectory& gt, const Similarity& s, double noise, unsigned seed, double time_shift = 0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise);
  Trajectory est;
  for (const StampedPose& p : gt) {
    StampedPose e;
    e.time = p.time + time_shift;
    const Eigen::Vector3d x = s.transform.linear().transpose() * (p.pose.translation() - s.transform.translation()) / s.scale;
    e.pose.linear() = s.transform.linear().transpose() * p.pose.linear();
    e.pose.translation() = x + (noise > 0 ? Eigen::Vector3d(n(rng), n(rng), n(rng)) : Eigen::Vector3d::Zero());
    est.push_back(e);
  }
  return est;
}

TEST(Umeyama, RecoversAKnownSimilarityWithoutNoise) {
  Eigen::Matrix3Xd x(3, 10);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int i = 0; i < 10; ++i) x.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  const Eigen::Isometry3d truth = transform(Eigen::Vector3d(1, -2, 0.5), 2.1, Eigen::Vector3d(3, -1, 0.4));
  const double scale = 2.7;
  const Eigen::Matrix3Xd y = (scale * truth.linear() * x).colwise() + truth.translation();
  const auto r = umeyama(x, y, true);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(r.value().scale, scale, 1e-12);
  EXPECT_LT((r.value().transform.linear() - truth.linear()).norm(), 1e-12);
  EXPECT_LT((r.value().transform.translation() - truth.translation()).norm(), 1e-11);
  // Without scale: the rotation is still exact (the centred sets differ by scale only); t fits the centroids.
  const auto se3 = umeyama(x, y, false);
  ASSERT_TRUE(se3.ok());
  EXPECT_DOUBLE_EQ(se3.value().scale, 1.0);
  EXPECT_LT((se3.value().transform.linear() - truth.linear()).norm(), 1e-12);
}

TEST(Umeyama, PlanarPointsAreEnoughAndNoReflectionIsReturned) {
  // Four points in a plane: Sigma_xy has rank 2, the rotation is still unique (the paper's S = diag(1, 1, -1) case).
  Eigen::Matrix3Xd x(3, 4);
  x << 0, 1, 1, 0, 0, 0, 1, 1, 0, 0, 0, 0;
  const Eigen::Isometry3d truth = transform(Eigen::Vector3d(0.3, 1, 0.2), -0.8, Eigen::Vector3d(0.1, 0.2, 0.3));
  const Eigen::Matrix3Xd y = (truth.linear() * x).colwise() + truth.translation();
  const auto r = umeyama(x, y, false);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(r.value().transform.linear().determinant(), 1.0, 1e-12);
  EXPECT_LT((r.value().transform.linear() - truth.linear()).norm(), 1e-12);
}

TEST(Umeyama, DegenerateInputsAreErrors) {
  Eigen::Matrix3Xd two(3, 2);
  two << 0, 1, 0, 0, 0, 0;
  EXPECT_NE(umeyama(two, two, true).error().message.find("at least 3"), std::string::npos);
  Eigen::Matrix3Xd same = Eigen::Matrix3Xd::Ones(3, 5);
  EXPECT_NE(umeyama(same, same, true).error().message.find("coincide"), std::string::npos);
  Eigen::Matrix3Xd line(3, 5);
  for (int i = 0; i < 5; ++i) line.col(i) = Eigen::Vector3d(i, 2.0 * i, -i);
  const auto on_line = umeyama(line, line, false);
  ASSERT_FALSE(on_line.ok());
  EXPECT_NE(on_line.error().message.find("one line"), std::string::npos) << on_line.error().message;
  Eigen::Matrix3Xd spread(3, 4);
  spread << 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1;
  Eigen::Matrix3Xd collapsed = Eigen::Matrix3Xd::Zero(3, 4);
  collapsed.colwise() += Eigen::Vector3d(5, 5, 5);
  EXPECT_NE(umeyama(spread, collapsed, true).error().message.find("target points all coincide"), std::string::npos);
  Eigen::Matrix3Xd bad = spread;
  bad(1, 2) = std::nan("");
  EXPECT_NE(umeyama(bad, spread, true).error().message.find("not finite"), std::string::npos);
  const Eigen::Matrix3Xd three = Eigen::Matrix3Xd::Zero(3, 3);
  EXPECT_FALSE(umeyama(spread, three, true).ok());  // sizes differ
}

TEST(Ate, ATrajectoryOnALineIsAlignedByItsOrientations) {
  // Castle-simu's case: positions on a line, orientations turning. Umeyama alone cannot fix the rotation about the
  // line; the orientations can, and the known similarity comes back.
  Trajectory gt;
  for (int i = 0; i < 40; ++i) {
    StampedPose p;
    p.time = i / 30.0;
    p.pose = transform(Eigen::Vector3d(0.3, -0.2, 0.9), 0.02 * i, Eigen::Vector3d(0.01 * i, 0.02 * i, -0.005 * i));
    gt.push_back(p);
  }
  Similarity s;
  s.scale = 2.5;
  s.transform = transform(Eigen::Vector3d(1, 2, 3), 0.7, Eigen::Vector3d(0.3, -1.0, 0.2));
  const Trajectory est = transformed(gt, s, 0.0, 5);
  const auto r = absoluteTrajectoryError(est, gt);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r.value().rotation_from_orientations);
  EXPECT_LT(r.value().rmse, 1e-9);
  EXPECT_NEAR(r.value().scale, s.scale, 1e-9);
  // A trajectory that is not a line keeps Umeyama's rotation.
  const auto spread = absoluteTrajectoryError(transformed(groundTruth(100), s, 0.0, 5), groundTruth(100));
  ASSERT_TRUE(spread.ok());
  EXPECT_FALSE(spread.value().rotation_from_orientations);
}

TEST(Ate, RecoversASimilarityFromANoisyMonocularEstimate) {
  const Trajectory gt = groundTruth(600);
  Similarity s;
  s.scale = 0.37;  // a monocular map's arbitrary scale
  s.transform = transform(Eigen::Vector3d(0.5, 0.2, -1), 1.2, Eigen::Vector3d(-0.4, 2.0, 0.3));
  const double sigma = 0.01;  // m, in ground-truth units: the estimate's noise is sigma / scale
  const Trajectory est = transformed(gt, s, sigma / s.scale, 11);
  const auto r = absoluteTrajectoryError(est, gt);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r.value().pairs, gt.size());
  EXPECT_NEAR(r.value().scale, s.scale, 0.002);
  EXPECT_LT(Eigen::AngleAxisd(r.value().alignment.linear().transpose() * s.transform.linear()).angle(), 0.003);
  EXPECT_LT((r.value().alignment.translation() - s.transform.translation()).norm(), 0.01);
  // Residuals of 3-D Gaussian noise: RMSE sqrt(3) sigma, mean about 1.6 sigma, median 1.54 sigma.
  EXPECT_NEAR(r.value().rmse, std::sqrt(3.0) * sigma, 0.15 * sigma);
  EXPECT_LT(r.value().median, r.value().mean * 1.05);
  EXPECT_LE(r.value().mean, r.value().rmse);
  EXPECT_LE(r.value().rmse, r.value().max);
  // SE(3) alignment cannot absorb the scale: a much larger error.
  AteOptions se3;
  se3.alignment = AlignmentKind::kSE3;
  EXPECT_GT(absoluteTrajectoryError(est, gt, se3).value().rmse, 0.3);
}

TEST(Ate, APureOffsetIsZeroAfterAlignmentAndItsLengthWithout) {
  const Trajectory gt = groundTruth(300);
  Similarity offset;
  offset.transform.translation() = Eigen::Vector3d(0.3, -0.4, 0.0);  // 0.5 m
  const Trajectory est = transformed(gt, offset, 0.0, 1);
  for (AlignmentKind kind : {AlignmentKind::kSE3, AlignmentKind::kSim3}) {
    AteOptions o;
    o.alignment = kind;
    const auto r = absoluteTrajectoryError(est, gt, o);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_LT(r.value().rmse, 1e-9);
    EXPECT_NEAR(r.value().scale, 1.0, 1e-9);
    EXPECT_LT((r.value().alignment.translation() - offset.transform.translation()).norm(), 1e-9);
  }
  AteOptions none;
  none.alignment = AlignmentKind::kNone;
  const auto r = absoluteTrajectoryError(est, gt, none);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.value().rmse, 0.5, 1e-9);
  EXPECT_NEAR(r.value().median, 0.5, 1e-9);
  EXPECT_NEAR(r.value().max, 0.5, 1e-9);
}

TEST(Ate, MedianAndMeanOfKnownErrors) {
  // Errors 1, 2, 3, 10 m along x with no alignment: mean 4, median 2.5, max 10, RMSE sqrt(114 / 4).
  std::vector<PosePair> pairs(4);
  const double e[4] = {1, 2, 3, 10};
  for (int i = 0; i < 4; ++i) {
    pairs[i].time = i;
    pairs[i].estimate.translation() = Eigen::Vector3d(e[i], 0, 0);
  }
  const auto r = absoluteTrajectoryError(pairs, AlignmentKind::kNone);
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r.value().mean, 4.0);
  EXPECT_DOUBLE_EQ(r.value().median, 2.5);
  EXPECT_DOUBLE_EQ(r.value().max, 10.0);
  EXPECT_DOUBLE_EQ(r.value().rmse, std::sqrt(114.0 / 4.0));
  pairs.pop_back();
  EXPECT_DOUBLE_EQ(absoluteTrajectoryError(pairs, AlignmentKind::kNone).value().median, 2.0);
}

TEST(Ate, DegenerateTrajectoriesAreErrorsNotNan) {
  // A tracker that reports the same position all the time (static, or pure rotation): no alignment exists.
  Trajectory gt = groundTruth(100), est = gt;
  for (StampedPose& p : est) p.pose.translation() = Eigen::Vector3d(1, 2, 3);
  const auto r = absoluteTrajectoryError(est, gt);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("cannot align"), std::string::npos) << r.error().message;
  EXPECT_FALSE(absoluteTrajectoryError(Trajectory{}, gt).ok());
  EXPECT_FALSE(absoluteTrajectoryError(gt, Trajectory{}).ok());
  // No overlap in time.
  const Trajectory later = transformed(gt, Similarity{}, 0.0, 1, 50.0);
  const auto apart = absoluteTrajectoryError(later, gt);
  ASSERT_FALSE(apart.ok());
  EXPECT_NE(apart.error().message.find("within 0.02 s"), std::string::npos) << apart.error().message;
  // A straight line: the positions leave the rotation about it free, and the orientations fix it instead.
  Trajectory line;
  for (int i = 0; i < 20; ++i) line.push_back({i * 0.1, transform(Eigen::Vector3d::UnitZ(), 0, Eigen::Vector3d(i, 0, 0))});
  const auto on_line = absoluteTrajectoryError(line, line);
  ASSERT_TRUE(on_line.ok()) << on_line.error().message;
  EXPECT_TRUE(on_line.value().rotation_from_orientations);
  EXPECT_LT(on_line.value().rmse, 1e-9);
}

TEST(Associate, NearestWithinTheLimitEachGroundTruthPoseOnce) {
  Trajectory gt, est;
  for (int i = 0; i < 10; ++i) gt.push_back({i * 0.1, Eigen::Isometry3d::Identity()});
  // 0.005 off: matched; 0.03 off: not; two estimates near one ground-truth pose: only the closer one.
  est = {{0.105, Eigen::Isometry3d::Identity()}, {0.33, Eigen::Isometry3d::Identity()},
         {0.498, Eigen::Isometry3d::Identity()}, {0.51, Eigen::Isometry3d::Identity()}};
  const auto r = associate(est, gt);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r.value().size(), 2u);
  EXPECT_DOUBLE_EQ(r.value()[0].time, 0.105);
  EXPECT_DOUBLE_EQ(r.value()[1].time, 0.498);
  AssociationOptions wide;
  wide.max_time_difference = 0.04;
  // 0.33 now finds 0.3; 0.51 still loses 0.5 to the closer 0.498 and has no other partner within 0.04 s.
  EXPECT_EQ(associate(est, gt, wide).value().size(), 3u);
}

TEST(Associate, InterpolatesTheGroundTruth) {
  Trajectory gt;
  for (int i = 0; i <= 10; ++i) gt.push_back({i * 0.1, transform(Eigen::Vector3d::UnitZ(), 0.1 * i, Eigen::Vector3d(i, 0, 0))});
  gt.push_back({5.0, transform(Eigen::Vector3d::UnitZ(), 0, Eigen::Vector3d(0, 0, 0))});  // after a 4 s gap
  AssociationOptions o;
  o.interpolate_ground_truth = true;
  const Trajectory est = {{-0.1, Eigen::Isometry3d::Identity()}, {0.25, Eigen::Isometry3d::Identity()},
                          {1.0, Eigen::Isometry3d::Identity()}, {3.0, Eigen::Isometry3d::Identity()}};
  const auto r = associate(est, gt, o);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r.value().size(), 2u);  // -0.1 before, 3.0 inside the gap
  EXPECT_NEAR(r.value()[0].ground_truth.translation().x(), 2.5, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(r.value()[0].ground_truth.linear()).angle(), 0.25, 1e-12);
  EXPECT_NEAR(r.value()[1].ground_truth.translation().x(), 10.0, 1e-12);
}

}  // namespace
