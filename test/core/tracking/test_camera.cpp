// The tracker's camera model: projection against OpenCV's, undistortion to convergence over the whole image of the
// AR.Drone's strongly distorted front camera (where cv::undistortPoints' five iterations are not enough), the
// distortion's Jacobians against central differences, what validate() refuses, and the largest usable radius.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>

#include "ardrone_nav/core/tracking/camera.h"

using namespace ardrone_nav::core::tracking;

namespace {

// A camera with all five plumb_bob coefficients, so that the tangential terms are exercised too.
CameraParameters fullDistortion() {
  CameraParameters p = CameraParameters::ardroneFront();
  p.fx = 565.0;
  p.fy = 575.0;
  p.cx = 318.5;
  p.cy = 182.25;
  p.p1 = 1.5e-3;
  p.p2 = -8e-4;
  p.k3 = -0.04;
  return p;
}

cv::Matx33d cameraMatrix(const CameraParameters& p) { return {p.fx, 0.0, p.cx, 0.0, p.fy, p.cy, 0.0, 0.0, 1.0}; }
std::vector<double> distortion(const CameraParameters& p) { return {p.k1, p.k2, p.p1, p.p2, p.k3}; }

// Every 4th pixel of the image plus its whole border, so that the four corners (the largest radius) are in.
std::vector<Eigen::Vector2d> imagePixels(const CameraParameters& p) {
  std::vector<Eigen::Vector2d> out;
  for (int v = 0; v < p.height; ++v) {
    for (int u = 0; u < p.width; ++u) {
      const bool border = u == 0 || v == 0 || u == p.width - 1 || v == p.height - 1;
      if (border || (u % 4 == 0 && v % 4 == 0)) out.emplace_back(u, v);
    }
  }
  return out;
}

void expectRefused(CameraParameters p, const std::string& what) {
  const std::string why = Camera::validate(p);
  EXPECT_NE(why.find(what), std::string::npos) << "validate() said \"" << why << "\", expected \"" << what << "\"";
  EXPECT_THROW(Camera{p}, std::invalid_argument);
}

}  // namespace

// Points anywhere the image sees (out to the corners) project to the same pixel as cv::projectPoints with the
// same camera matrix and distortion coefficients.
TEST(Camera, ProjectionMatchesOpenCv) {
  for (const CameraParameters& p : {CameraParameters::ardroneFront(), fullDistortion()}) {
    const Camera camera(p);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> x(-0.75, 0.75), y(-0.45, 0.45), depth(0.3, 20.0);
    std::vector<cv::Point3d> points;
    for (int i = 0; i < 2000; ++i) {
      const double z = depth(rng);
      points.emplace_back(x(rng) * z, y(rng) * z, z);
    }
    std::vector<cv::Point2d> expected;
    cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cameraMatrix(p), distortion(p), expected);
    double worst = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector2d px = camera.project({points[i].x, points[i].y, points[i].z});
      worst = std::max(worst, (px - Eigen::Vector2d(expected[i].x, expected[i].y)).norm());
    }
    EXPECT_LT(worst, 1e-9) << "k1 " << p.k1 << " p1 " << p.p1;
  }
}

// pixelToNormalised inverts normalisedToPixel to 1e-9 px over the whole front-camera image, corners included;
// cv::undistortPoints (five fixed-point iterations by default) is measurably worse there. Both errors are recorded.
TEST(Camera, UndistortionConvergesOverTheWholeImage) {
  const CameraParameters p = CameraParameters::ardroneFront();
  const Camera camera(p);
  const std::vector<Eigen::Vector2d> pixels = imagePixels(p);
  std::vector<cv::Point2d> cv_in;
  for (const auto& px : pixels) cv_in.emplace_back(px.x(), px.y());
  std::vector<cv::Point2d> cv_out;
  cv::undistortPoints(cv_in, cv_out, cameraMatrix(p), distortion(p));

  double ours = 0.0, opencv = 0.0, opencv_corner = 0.0;
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector2d xn = camera.pixelToNormalised(pixels[i]);
    ASSERT_TRUE(xn.allFinite()) << pixels[i].transpose();
    ours = std::max(ours, (camera.normalisedToPixel(xn) - pixels[i]).norm());
    const double e = (camera.normalisedToPixel({cv_out[i].x, cv_out[i].y}) - pixels[i]).norm();
    opencv = std::max(opencv, e);
    if ((pixels[i].x() == 0 || pixels[i].x() == p.width - 1) && (pixels[i].y() == 0 || pixels[i].y() == p.height - 1))
      opencv_corner = std::max(opencv_corner, e);
  }
  std::printf("[figures] undistortion round trip over %zu pixels: Camera %.3g px, cv::undistortPoints %.3g px "
              "(corners %.3g px)\n", pixels.size(), ours, opencv, opencv_corner);
  ::testing::Test::RecordProperty("camera_roundtrip_px", std::to_string(ours));
  ::testing::Test::RecordProperty("opencv_roundtrip_px", std::to_string(opencv));
  EXPECT_LT(ours, 1e-9);
  // OpenCV's error is largest at the corners and orders of magnitude above ours.
  EXPECT_GT(opencv_corner, 1e-3);
  EXPECT_GT(opencv, 1e4 * std::max(ours, 1e-12));
}

// The Jacobians against central differences, at points spread over the image (distorted and undistorted).
TEST(Camera, JacobiansMatchCentralDifferences) {
  for (const CameraParameters& p : {CameraParameters::ardroneFront(), fullDistortion(), CameraParameters{}}) {
    const Camera camera(p);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> x(-0.7, 0.7), y(-0.4, 0.4);
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector2d xn(x(rng), y(rng));
      const double h = 1e-6;
      Eigen::Matrix2d numeric_distort, numeric_pixel;
      for (int k = 0; k < 2; ++k) {
        Eigen::Vector2d d = Eigen::Vector2d::Zero();
        d[k] = h;
        numeric_distort.col(k) = (camera.distort(xn + d) - camera.distort(xn - d)) / (2 * h);
        numeric_pixel.col(k) = (camera.normalisedToPixel(xn + d) - camera.normalisedToPixel(xn - d)) / (2 * h);
      }
      EXPECT_LT((camera.distortJacobian(xn) - numeric_distort).cwiseAbs().maxCoeff(), 1e-8) << xn.transpose();
      // Pixel Jacobian entries are ~570 px per unit: the same relative precision.
      EXPECT_LT((camera.pixelJacobian(xn) - numeric_pixel).cwiseAbs().maxCoeff(), 1e-5) << xn.transpose();
    }
  }
}

TEST(Camera, ValidateAcceptsTheFrontCamera) {
  EXPECT_EQ(Camera::validate(CameraParameters::ardroneFront()), "");
  EXPECT_EQ(Camera::validate(fullDistortion()), "");
  EXPECT_EQ(Camera::validate(CameraParameters{}), "");
  EXPECT_NO_THROW(Camera{CameraParameters::ardroneFront()});
}

TEST(Camera, ValidateRefusesBadCameras) {
  const CameraParameters good = CameraParameters::ardroneFront();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  CameraParameters p = good;
  p.width = 8;
  expectRefused(p, "image size 8x360");
  p = good;
  p.height = 0;
  expectRefused(p, "image size");
  p = good;
  p.width = 100000;
  expectRefused(p, "image size");
  p = good;
  p.fx = 0.0;
  expectRefused(p, "focal lengths");
  p = good;
  p.fy = -570.0;
  expectRefused(p, "focal lengths");
  p = good;
  p.fx = nan;
  expectRefused(p, "focal lengths");
  p = good;
  p.fy = inf;
  expectRefused(p, "focal lengths");
  p = good;
  p.cx = nan;
  expectRefused(p, "principal point");
  p = good;
  p.cy = 1e6;
  expectRefused(p, "principal point");
  for (double CameraParameters::*k : {&CameraParameters::k1, &CameraParameters::k2, &CameraParameters::p1,
                                      &CameraParameters::p2, &CameraParameters::k3}) {
    p = good;
    p.*k = nan;
    expectRefused(p, "distortion coefficients must be finite");
    p = good;
    p.*k = -inf;
    expectRefused(p, "distortion coefficients must be finite");
  }
  // k1 alone at -0.52: r (1 - 0.52 r^2) peaks at r = 0.80, a distorted radius of 0.53, short of the corners' 0.64.
  p = good;
  p.k2 = 0.0;
  expectRefused(p, "folds over");
  p = good;
  p.k1 = -2.0;
  p.k2 = 0.0;
  expectRefused(p, "before reaching the image corners");
}

// The largest accepted undistorted radius: 1.25 times the corners' when the distortion is monotonic well beyond
// them, and just short of the fold (where the radial slope falls to 0.05) when that comes first.
TEST(Camera, MaxNormalisedRadius) {
  for (const CameraParameters& p : {CameraParameters::ardroneFront(), CameraParameters{}}) {
    const Camera camera(p);
    double corner = 0.0;
    for (double u : {0.0, p.width - 1.0})
      for (double v : {0.0, p.height - 1.0}) corner = std::max(corner, camera.pixelToNormalised({u, v}).norm());
    EXPECT_NEAR(camera.maxNormalisedRadius(), 1.25 * corner, 1e-12);
    // The front camera's corners are 0.84 in undistorted normalised radius (0.64 distorted).
    if (p.k1 != 0.0) {
      EXPECT_NEAR(corner, 0.839, 0.001);
    }
  }
  // k1 = -0.33 alone: d(r (1 + k1 r^2))/dr = 1 + 3 k1 r^2 reaches 0.05 at r = sqrt(0.95 / 0.99) = 0.980, before
  // 1.25 times the corners' radius (1.05): the limit is 0.98 of that.
  CameraParameters p = CameraParameters::ardroneFront();
  p.k1 = -0.33;
  p.k2 = 0.0;
  ASSERT_EQ(Camera::validate(p), "");
  const Camera camera(p);
  EXPECT_NEAR(camera.maxNormalisedRadius(), 0.98 * std::sqrt(0.95 / 0.99), 2e-3);
  // Inside the limit the projection is still one-to-one: the slope is positive all the way.
  const double r = camera.maxNormalisedRadius();
  EXPECT_GT(camera.distortJacobian({r, 0.0})(0, 0), 0.0);
}
