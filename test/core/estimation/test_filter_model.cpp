// The estimator's models: analytic Jacobians against central differences, the discrete step against the model
// equations of method.md §6, the signs of method.md §3, the covariance helpers against their dense forms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>

#include "ardrone_nav/core/estimation/filter_model.h"
#include "ardrone_nav/core/estimation/slam_transform.h"

using namespace ardrone_nav::core::estimation;

namespace {

StateVector randomState(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> pos(-5.0, 5.0), vel(-3.0, 3.0), tilt(-0.4, 0.4), yaw(-3.1, 3.1),
      rate(-2.0, 2.0);
  StateVector x;
  x << pos(rng), pos(rng), pos(rng), vel(rng), vel(rng), vel(rng), tilt(rng), tilt(rng), yaw(rng), rate(rng);
  return x;
}

ControlInput randomInput(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ControlInput c;
  c.linear_x = u(rng);
  c.linear_y = u(rng);
  c.linear_z = u(rng);
  c.angular_z = u(rng);
  return c;
}

// Central differences of f at x, column by column; yaw differences of the outputs are wrapped.
template <int N, typename F>
Eigen::Matrix<double, N, kStateSize> numericJacobian(F f, const StateVector& x, int wrapped_row) {
  Eigen::Matrix<double, N, kStateSize> J;
  const double eps = 1e-6;
  for (int j = 0; j < kStateSize; ++j) {
    StateVector a = x, b = x;
    a[j] += eps;
    b[j] -= eps;
    Eigen::Matrix<double, N, 1> d = f(a) - f(b);
    if (wrapped_row >= 0) d[wrapped_row] = wrapAngle(d[wrapped_row]);
    J.col(j) = d / (2.0 * eps);
  }
  return J;
}

}  // namespace

TEST(FilterModel, PredictJacobianMatchesNumericDifferentiation) {
  std::mt19937_64 rng(7);
  const ModelConstants c = ModelConstants::fromLimits(12.0 * kDegToRad, 0.7, 100.0 * kDegToRad);
  for (int trial = 0; trial < 200; ++trial) {
    const StateVector x = randomState(rng);
    const ControlInput u = randomInput(rng);
    const double h = trial % 2 ? 0.01 : 0.0037;
    const StateMatrix F = predictJacobian(x, u, h, c);
    const auto N = numericJacobian<kStateSize>([&](const StateVector& s) { return predictStep(s, u, h, c); }, x, kYaw);
    EXPECT_LT((F - N).cwiseAbs().maxCoeff(), 1e-7) << "trial " << trial << "\n" << F - N;
  }
}

TEST(FilterModel, NavdataJacobianMatchesNumericDifferentiation) {
  std::mt19937_64 rng(8);
  for (int trial = 0; trial < 200; ++trial) {
    const StateVector x = randomState(rng);
    const NavdataJacobian H = navdataJacobian(x);
    const auto N = numericJacobian<kNavdataObservationSize>(&navdataObservation, x, kObsYaw);
    EXPECT_LT((H - N).cwiseAbs().maxCoeff(), 1e-8) << "trial " << trial;
  }
}

TEST(FilterModel, VisualJacobianMatchesNumericDifferentiation) {
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 50; ++trial) {
    const StateVector x = randomState(rng);
    const VisualJacobian H = visualJacobian(x);
    const auto N =
        numericJacobian<kVisualObservationSize>(&visualObservation, x, 5);
    EXPECT_LT((H - N).cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(FilterModel, ThrustDirectionIsTheThirdColumnOfTheRotation) {
  std::mt19937_64 rng(10);
  for (int trial = 0; trial < 50; ++trial) {
    const StateVector x = randomState(rng);
    const Eigen::Matrix3d R = rotationFromRollPitchYaw(x[kRoll], x[kPitch], x[kYaw]);
    const ThrustDirection d = thrustDirection(x[kRoll], x[kPitch], x[kYaw]);
    EXPECT_NEAR(d.r13, R(0, 2), 1e-12);
    EXPECT_NEAR(d.r23, R(1, 2), 1e-12);
  }
}

// One step against the equations written out independently (method.md §6, tum's predictInternal in REP 103).
TEST(FilterModel, StepMatchesTheModelEquations) {
  std::mt19937_64 rng(11);
  const ModelConstants c = ModelConstants::tumFitted();  // clamp 0.5 and the doubled descent exercised too
  for (int trial = 0; trial < 100; ++trial) {
    const StateVector x = randomState(rng);
    const ControlInput u = randomInput(rng);
    const double h = 0.01;
    const StateVector n = predictStep(x, u, h, c);
    const double roll_t = -c.c4 * kDegToRad * std::clamp(u.linear_y, -0.5, 0.5);
    const double pitch_t = c.c4 * kDegToRad * std::clamp(u.linear_x, -0.5, 0.5);
    const double yaw_rate_t = c.c6 * kDegToRad * u.angular_z;
    const double vz_t = c.c8 * u.linear_z * (u.linear_z < 0 ? 2.0 : 1.0);
    const double cr = std::cos(x[kRoll]), sr = std::sin(x[kRoll]),
                 sp = std::sin(x[kPitch]), cy = std::cos(x[kYaw]), sy = std::sin(x[kYaw]);
    const double ax = c.c1 * (c.c2 * (cy * sp * cr + sy * sr) - x[kVx]);
    const double ay = c.c1 * (c.c2 * (sy * sp * cr - cy * sr) - x[kVy]);
    const double az = c.c7 * (vz_t - x[kVz]);
    const double ar = c.c5 * (yaw_rate_t - x[kYawRate]);
    EXPECT_NEAR(n[kVx], x[kVx] + h * ax, 1e-12);
    EXPECT_NEAR(n[kVy], x[kVy] + h * ay, 1e-12);
    EXPECT_NEAR(n[kVz], x[kVz] + h * az, 1e-12);
    EXPECT_NEAR(n[kX], x[kX] + h * x[kVx] + 0.5 * h * h * ax, 1e-12);
    EXPECT_NEAR(n[kY], x[kY] + h * x[kVy] + 0.5 * h * h * ay, 1e-12);
    EXPECT_NEAR(n[kZ], x[kZ] + h * x[kVz] + 0.5 * h * h * az, 1e-12);
    EXPECT_NEAR(n[kRoll], x[kRoll] + h * c.c3 * (roll_t - x[kRoll]), 1e-12);
    EXPECT_NEAR(n[kPitch], x[kPitch] + h * c.c3 * (pitch_t - x[kPitch]), 1e-12);
    EXPECT_NEAR(n[kYawRate], x[kYawRate] + h * ar, 1e-12);
    EXPECT_NEAR(wrapAngle(n[kYaw] - (x[kYaw] + h * x[kYawRate] + 0.5 * h * h * ar)), 0.0, 1e-12);
  }
}

// Holding a command, the first-order states settle on the steady-state gains, which by default are the drone's
// configured limits; the signs are method.md §3's table.
TEST(FilterModel, SteadyStatesAreTheConfiguredLimitsWithRep103Signs) {
  const ModelConstants c = ModelConstants::fromLimits(12.0 * kDegToRad, 0.7, 100.0 * kDegToRad);
  EXPECT_NEAR(c.c4, 12.0, 1e-3);
  EXPECT_NEAR(c.c6, 100.0, 1e-3);
  EXPECT_NEAR(c.c8, 0.7, 1e-12);
  EXPECT_STREQ(c.invalidReason(), "");
  ControlInput u;
  u.linear_x = 1.0;   // forward
  u.linear_y = 0.5;   // left
  u.linear_z = -1.0;  // descend
  u.angular_z = 1.0;  // counter-clockwise
  StateVector x = StateVector::Zero();
  for (int i = 0; i < 4000; ++i) x = predictStep(x, u, 0.005, c);  // 20 s
  EXPECT_NEAR(x[kPitch], 12.0 * kDegToRad, 1e-9);   // nose down
  EXPECT_NEAR(x[kRoll], -6.0 * kDegToRad, 1e-9);    // left side down
  EXPECT_NEAR(x[kVz], -0.7, 1e-6);
  EXPECT_NEAR(x[kYawRate], 100.0 * kDegToRad, 1e-9);
  // Without yaw: the speed settles at c2 times the thrust direction's horizontal part, forward and left.
  u.angular_z = 0.0;
  x.setZero();
  for (int i = 0; i < 8000; ++i) x = predictStep(x, u, 0.005, c);  // 40 s, >> 1/c1
  const ThrustDirection d = thrustDirection(x[kRoll], x[kPitch], 0.0);
  EXPECT_NEAR(x[kVx], c.c2 * d.r13, 1e-3);
  EXPECT_NEAR(x[kVy], c.c2 * d.r23, 1e-3);
  EXPECT_GT(x[kVx], 0.0);
  EXPECT_GT(x[kVy], 0.0);
  EXPECT_GT(x[kX], 0.0);
  EXPECT_GT(x[kY], 0.0);
}

TEST(FilterModel, TumConstantsAreDocumentedBesideTheDefaults) {
  const ModelConstants t = ModelConstants::tumFitted();
  EXPECT_DOUBLE_EQ(t.c1, 0.58);
  EXPECT_DOUBLE_EQ(t.c2, 17.5);
  EXPECT_DOUBLE_EQ(t.c3, 7.0);
  EXPECT_DOUBLE_EQ(t.c4, 24.0);
  EXPECT_DOUBLE_EQ(t.c5, 25.0);
  EXPECT_DOUBLE_EQ(t.c6, 90.0);
  EXPECT_DOUBLE_EQ(t.c7, 0.8);
  EXPECT_DOUBLE_EQ(t.c8, 0.6);
  // tum's clamp makes its maximum tilt c4 * 0.5 = 12 deg, the configured limit.
  EXPECT_DOUBLE_EQ(t.c4 * t.tilt_command_clamp, 12.0);
  ModelConstants bad;
  bad.c3 = std::nan("");
  EXPECT_STRNE(bad.invalidReason(), "");
}

TEST(FilterModel, SparseCovariancePropagationEqualsTheDenseProduct) {
  std::mt19937_64 rng(12);
  const ModelConstants c;
  for (int trial = 0; trial < 50; ++trial) {
    const StateVector x = randomState(rng);
    const StateMatrix A = StateMatrix::Random();
    StateMatrix P = A * A.transpose() + StateMatrix::Identity();
    const StateMatrix F = predictJacobian(x, randomInput(rng), 0.01, c);
    const StateMatrix dense = F * P * F.transpose();
    propagateCovariance(P, F);
    EXPECT_LT((P - dense).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(P, P.transpose());
  }
}

TEST(FilterModel, ProcessNoiseIsTheIntegratedWhiteNoise) {
  ProcessNoise q;
  // Two half steps of a double integrator propagated exactly give the same covariance as one full step.
  StateMatrix F = StateMatrix::Identity();
  const double h = 0.01;
  F(kX, kVx) = h / 2;
  F(kY, kVy) = h / 2;
  F(kZ, kVz) = h / 2;
  F(kYaw, kYawRate) = h / 2;
  StateMatrix P = processNoiseCovariance(h / 2, q);
  P = F * P * F.transpose() + processNoiseCovariance(h / 2, q);
  const StateMatrix full = processNoiseCovariance(h, q);
  EXPECT_LT((P - full).cwiseAbs().maxCoeff(), 1e-15);
  StateMatrix Q = StateMatrix::Zero();
  addProcessNoise(Q, h, q);
  EXPECT_EQ(Q, full);
  Eigen::SelfAdjointEigenSolver<StateMatrix> eig(full);
  EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-18);
}

TEST(FilterModel, AnglesWrapIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrapAngle(0.5), 0.5);
  EXPECT_NEAR(wrapAngle(3 * kPiValue), kPiValue, 1e-12);
  EXPECT_NEAR(wrapAngle(-kPiValue), kPiValue, 1e-12);
  EXPECT_NEAR(wrapAngle(2 * kPiValue + 0.1), 0.1, 1e-12);
  EXPECT_NEAR(wrapAngle(-7.0), -7.0 + 2 * kPiValue, 1e-12);
  EXPECT_TRUE(std::isnan(wrapAngle(std::nan(""))));
  for (double a = -20.0; a < 20.0; a += 0.37) {
    const double w = wrapAngle(a);
    EXPECT_GT(w, -kPiValue);
    EXPECT_LE(w, kPiValue);
    EXPECT_NEAR(std::remainder(w - a, 2 * kPiValue), 0.0, 1e-12);
  }
}

TEST(FilterModel, ChiSquareQuantiles) {
  EXPECT_NEAR(chiSquareQuantile(0.95, 1), 3.841459, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(0.999, 3), 16.266236, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(0.999, 6), 22.457744, 1e-5);
  EXPECT_NEAR(chiSquareQuantile(0.5, 2), 1.386294, 1e-5);
  EXPECT_TRUE(std::isnan(chiSquareQuantile(1.0, 3)));
}

TEST(SlamTransform, EulerRoundTripAndCameraMount) {
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 50; ++trial) {
    const StateVector x = randomState(rng);
    const Eigen::Vector3d rpy = rollPitchYaw(rotationFromRollPitchYaw(x[kRoll], x[kPitch], x[kYaw]));
    EXPECT_NEAR(rpy[0], x[kRoll], 1e-12);
    EXPECT_NEAR(rpy[1], x[kPitch], 1e-12);
    EXPECT_NEAR(rpy[2], x[kYaw], 1e-12);
  }
  const Eigen::Isometry3d mount = ardroneFrontCameraMount();
  // The optical axis (camera z) looks along body x; image right (camera x) is body -y; image down is body -z.
  EXPECT_TRUE(mount.linear().col(2).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE(mount.linear().col(0).isApprox(-Eigen::Vector3d::UnitY()));
  EXPECT_TRUE(mount.linear().col(1).isApprox(-Eigen::Vector3d::UnitZ()));
  // The ROS optical-frame convention: rpy (-pi/2, 0, -pi/2).
  EXPECT_TRUE(mount.linear().isApprox(rotationFromRollPitchYaw(-kPiValue / 2, 0.0, -kPiValue / 2)));
}

// A body pose rendered into a scaled, rotated, shifted SLAM frame comes back through SlamToWorld; rescaling
// about a fixpoint keeps that point where it was.
TEST(SlamTransform, BodyPoseRoundTripAndFixpoint) {
  std::mt19937_64 rng(14);
  const Eigen::Isometry3d mount = ardroneFrontCameraMount();
  const double lambda = 2.7, psi = 0.8;
  const Eigen::Vector3d shift(1.0, -2.0, 0.5);
  SlamToWorld T;
  T.orient(psi, 0.0);
  T.place(lambda, Eigen::Vector3d::Zero(), shift);
  for (int trial = 0; trial < 30; ++trial) {
    const StateVector x = randomState(rng);
    Eigen::Isometry3d world_body = Eigen::Isometry3d::Identity();
    world_body.linear() = rotationFromRollPitchYaw(x[kRoll], x[kPitch], x[kYaw]);
    world_body.translation() = x.head<3>();
    const Eigen::Isometry3d world_camera = world_body * mount;
    // SLAM <- camera: p_slam = Rz(-psi) (p_world - shift) / lambda.
    Eigen::Isometry3d slam_camera = Eigen::Isometry3d::Identity();
    slam_camera.linear() = yawRotation(-psi) * world_camera.linear();
    slam_camera.translation() = yawRotation(-psi) * (world_camera.translation() - shift) / lambda;
    const BodyPose b = T.bodyPose(slam_camera, mount);
    EXPECT_LT((b.position - x.head<3>()).norm(), 1e-12);
    EXPECT_NEAR(b.rpy[0], x[kRoll], 1e-12);
    EXPECT_NEAR(b.rpy[1], x[kPitch], 1e-12);
    EXPECT_NEAR(wrapAngle(b.rpy[2] - x[kYaw]), 0.0, 1e-12);
    const Eigen::Vector3d slam_body = bodyPositionInSlam(slam_camera, mount, lambda);
    EXPECT_LT((T.pointToWorld(slam_body) - x.head<3>()).norm(), 1e-12);
  }
  const Eigen::Vector3d fixpoint(0.3, 0.4, -0.2);
  const Eigen::Vector3d before = T.pointToWorld(fixpoint);
  T.rescale(3.5, fixpoint);
  EXPECT_LT((T.pointToWorld(fixpoint) - before).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(T.scale(), 3.5);
}
