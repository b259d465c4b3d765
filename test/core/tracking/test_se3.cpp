// The tracker's Lie-group helpers: exp/log round trips of SO(3) and SE(3) (near-zero and near-pi rotations
// included), expSE3 against the matrix exponential of the twist and against a composition of small steps, and
// the left-perturbation Jacobian that se3.h documents.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "ardrone_nav/core/tracking/se3.h"

using namespace ardrone_nav::core::tracking;

namespace {

// The matrix exponential of the 4x4 twist matrix [[w]x v; 0 0], by scaling and squaring a Taylor series: an
// independent reference for expSE3's closed form.
Eigen::Matrix4d twistExponential(const Vector6d& xi) {
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  A.topLeftCorner<3, 3>() = skew(xi.tail<3>());
  A.topRightCorner<3, 1>() = xi.head<3>();
  const int squarings = 10;
  const Eigen::Matrix4d B = A / double(1 << squarings);
  Eigen::Matrix4d term = Eigen::Matrix4d::Identity(), sum = Eigen::Matrix4d::Identity();
  for (int k = 1; k < 20; ++k) {
    term = term * B / double(k);
    sum += term;
  }
  for (int k = 0; k < squarings; ++k) sum = sum * sum;
  return sum;
}

// Rotation angles that stress the closed forms: zero, tiny (both sides of the series switch-overs), moderate, and
// up to a hair below pi.
const std::vector<double> kAngles{0.0,  1e-14, 1e-10, 5e-9, 2e-8, 1e-6, 1e-4, 0.01, 0.3,
                                  1.0,  2.0,   3.0,   M_PI - 1e-3, M_PI - 1e-6, M_PI - 1e-9};

Eigen::Vector3d randomAxis(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

double rotationAngle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

}  // namespace

TEST(Se3, SkewIsTheCrossProduct) {
  const Eigen::Vector3d a(0.3, -1.2, 2.5), b(-0.7, 0.4, 1.1);
  EXPECT_LT((skew(a) * b - a.cross(b)).norm(), 1e-15);
  EXPECT_LT((skew(a) + skew(a).transpose()).norm(), 1e-15);
}

TEST(Se3, So3RoundTrips) {
  std::mt19937 rng(11);
  for (double angle : kAngles) {
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::Vector3d w = angle * randomAxis(rng);
      const Eigen::Matrix3d R = expSO3(w);
      EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-14) << angle;
      EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
      // Against Eigen's own axis-angle rotation.
      if (angle > 0.0) {
        EXPECT_LT((R - Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()).norm(), 1e-15 + 1e-15 * angle);
      }
      // log(exp(w)) = w below pi; at pi - 1e-9 the axis is only defined to ~1e-9 / |sin| precision.
      const Eigen::Vector3d back = logSO3(R);
      EXPECT_LT((back - w).norm(), angle < 3.0 ? 1e-12 : 1e-6) << "angle " << angle;
      // exp(log(R)) = R always.
      EXPECT_LT((expSO3(back) - R).norm(), 1e-13) << "angle " << angle;
    }
  }
  // Exactly pi: the rotation vector's sign is arbitrary but exp gives the same rotation.
  const Eigen::Matrix3d half_turn = Eigen::AngleAxisd(M_PI, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d w = logSO3(half_turn);
  EXPECT_NEAR(w.norm(), M_PI, 1e-12);
  EXPECT_LT((expSO3(w) - half_turn).norm(), 1e-12);
}

TEST(Se3, Se3RoundTrips) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> t(-3.0, 3.0);
  for (double angle : kAngles) {
    for (int trial = 0; trial < 20; ++trial) {
      Vector6d xi;
      xi.head<3>() = Eigen::Vector3d(t(rng), t(rng), t(rng));
      xi.tail<3>() = angle * randomAxis(rng);
      const Eigen::Isometry3d T = expSE3(xi);
      const Vector6d back = logSE3(T);
      // Near pi the translation part of the log is ill-conditioned like the axis is (V^-1 has a 1/(1 - cos) term).
      const double tol = angle < 3.0 ? 1e-11 : 1e-5;
      EXPECT_LT((back - xi).norm(), tol * (1.0 + xi.norm())) << "angle " << angle << ": " << (back - xi).transpose();
      const Eigen::Isometry3d again = expSE3(back);
      EXPECT_LT((again.matrix() - T.matrix()).norm(), 1e-11) << "angle " << angle;
    }
  }
  // A pure translation.
  Vector6d xi = Vector6d::Zero();
  xi.head<3>() = Eigen::Vector3d(1.0, -2.0, 0.5);
  EXPECT_LT((expSE3(xi).translation() - xi.head<3>()).norm(), 1e-15);
  EXPECT_LT((expSE3(xi).linear() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_LT((logSE3(expSE3(xi)) - xi).norm(), 1e-15);
}

// expSE3 is the exponential of the twist matrix: the closed form against a Taylor series with scaling and
// squaring, for small and large twists.
TEST(Se3, ExpMatchesTheMatrixExponential) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> t(-2.0, 2.0);
  for (double angle : kAngles) {
    if (angle > 3.0) continue;  // the reference loses digits when squaring near pi
    for (int trial = 0; trial < 10; ++trial) {
      Vector6d xi;
      xi.head<3>() = Eigen::Vector3d(t(rng), t(rng), t(rng));
      xi.tail<3>() = angle * randomAxis(rng);
      const Eigen::Matrix4d expected = twistExponential(xi);
      EXPECT_LT((expSE3(xi).matrix() - expected).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + xi.norm()))
          << "angle " << angle << "\n" << expSE3(xi).matrix() << "\n" << expected;
    }
  }
}

// For a small step, exp(xi) p is p + v + w x p to first order (the left-perturbation Jacobian [I | -[p]x] of
// se3.h), the error shrinking with the square of the step; and n equal small steps compose to exp(n xi).
TEST(Se3, SmallStepsAgreeWithDirectComposition) {
  const Eigen::Vector3d p(0.7, -0.4, 2.3);
  Vector6d direction;
  direction << 0.3, -0.2, 0.5, 0.4, -0.7, 0.2;
  double previous = 0.0;
  for (double step : {1e-2, 1e-3, 1e-4}) {
    const Vector6d xi = step * direction;
    const Eigen::Vector3d first_order = p + xi.head<3>() + xi.tail<3>().cross(p);
    const double error = (expSE3(xi) * p - first_order).norm();
    EXPECT_LT(error, 2.0 * step * step * direction.squaredNorm() * (1.0 + p.norm()));
    // Quadratic: a 10x smaller step gives a 100x smaller error.
    if (previous > 0.0) {
      EXPECT_NEAR(previous / error, 100.0, 10.0);
    }
    previous = error;
  }
  // The Jacobian of exp(xi) T p at xi = 0 by central differences is [I | -[T p]x].
  Eigen::Isometry3d T = expSE3((Vector6d() << 0.5, 1.0, -0.3, 0.2, 0.1, -0.4).finished());
  const Eigen::Vector3d q = T * p;
  Eigen::Matrix<double, 3, 6> numeric;
  for (int k = 0; k < 6; ++k) {
    Vector6d d = Vector6d::Zero();
    d[k] = 1e-6;
    numeric.col(k) = ((expSE3(d) * T) * p - (expSE3(-d) * T) * p) / 2e-6;
  }
  Eigen::Matrix<double, 3, 6> analytic;
  analytic.leftCols<3>().setIdentity();
  analytic.rightCols<3>() = -skew(q);
  EXPECT_LT((numeric - analytic).cwiseAbs().maxCoeff(), 1e-8);
  // 1000 steps of xi / 1000 compose to exp(xi), and the composition stays a rotation after normalise().
  const Vector6d xi = (Vector6d() << 0.8, -0.5, 1.2, 0.9, 0.3, -1.1).finished();
  Eigen::Isometry3d composed = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 1000; ++i) composed = expSE3(xi / 1000.0) * composed;
  normalise(composed);
  EXPECT_LT((composed.matrix() - expSE3(xi).matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((composed.linear().transpose() * composed.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  EXPECT_NEAR(rotationAngle(composed.linear()), xi.tail<3>().norm(), 1e-12);
}
