// The camera renderer: geometry against cv::projectPoints (with and without lens distortion), occlusion, noise
// statistics, determinism, mip-mapping against aliasing, rolling shutter, motion blur (the fast algorithms against
// the reference ones), the camera mounts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "ardrone_nav/core/sim/camera_renderer.h"
#include "ardrone_nav/core/sim/world.h"

using namespace ardrone_nav::core::sim;

namespace {

constexpr double kDeg = M_PI / 180.0;

// Lighting that leaves textures unchanged, so expected grey levels are the texture's.
Lighting flatLight() {
  Lighting l;
  l.ambient = 1.0;
  l.diffuse = 0.0;
  return l;
}

Material flatMaterial(const std::string& name, double grey, double noise = 0.0) {
  Material m;
  m.name = name;
  m.colour = Eigen::Vector3d(grey, grey, grey);
  m.noise = noise;
  m.tile = Eigen::Vector2d(1.0, 1.0);
  return m;
}

// A rectangle facing the camera at the origin of a world whose axes are the camera's optical axes (x right,
// y down, z forward): seen from the origin, u runs right and v up.
Surface facingPlane(const std::string& name, double z, double width, double height, int material) {
  Surface s;
  s.name = name;
  s.corner = Eigen::Vector3d(-width / 2, height / 2, z);
  s.u = Eigen::Vector3d(width, 0, 0);
  s.v = Eigen::Vector3d(0, -height, 0);
  s.material = material;
  s.two_sided = false;
  return s;
}

// A 1024x1024 white texture with 7 x 5 black dots (anti-aliased analytically, radius 12 texels) centred at
// texture coordinates (a, b) = ((i + 1) / 8, (j + 1) / 6); returns the dots' (a, b).
cv::Mat dotTexture(std::vector<Eigen::Vector2d>& dots) {
  constexpr int kSize = 1024;
  constexpr double kRadius = 12.0;
  cv::Mat img(kSize, kSize, CV_8UC3, cv::Scalar::all(255));
  dots.clear();
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i < 7; ++i) {
      const Eigen::Vector2d ab((i + 1) / 8.0, (j + 1) / 6.0);
      dots.push_back(ab);
      // Texel (c, r) covers [c, c + 1) x [r, r + 1) in texture units; v runs up, rows down.
      const double cx = ab.x() * kSize, cy = (1.0 - ab.y()) * kSize;
      for (int r = static_cast<int>(cy - kRadius - 2); r <= static_cast<int>(cy + kRadius + 2); ++r) {
        for (int c = static_cast<int>(cx - kRadius - 2); c <= static_cast<int>(cx + kRadius + 2); ++c) {
          const double d = std::hypot(c + 0.5 - cx, r + 0.5 - cy);
          const double cover = std::clamp(kRadius + 0.5 - d, 0.0, 1.0);
          img.at<cv::Vec3b>(r, c) = cv::Vec3b::all(cv::saturate_cast<uchar>(255.0 * (1.0 - cover)));
        }
      }
    }
  }
  return img;
}

struct DotWorld {
  World world;
  std::vector<Eigen::Vector3d> dots;  // world points of the dot centres
};

DotWorld makeDotWorld() {
  DotWorld dw;
  std::vector<Eigen::Vector2d> ab;
  Material m;
  m.name = "dots";
  m.image = dotTexture(ab);
  m.fit = true;
  const int mat = dw.world.addMaterial(m);
  const Surface s = facingPlane("target", 2.0, 1.6, 1.2, mat);
  dw.world.addPlane(s);
  dw.world.setLighting(flatLight());
  for (const auto& p : ab) dw.dots.push_back(s.corner + p.x() * s.u + p.y() * s.v);
  return dw;
}

CameraRendererConfig noiselessConfig(bool distortion) {
  CameraRendererConfig c = CameraRendererConfig::ardroneFront();
  c.noise_sigma = 0.0;
  if (!distortion) c.intrinsics.k1 = c.intrinsics.k2 = 0.0;
  return c;
}

Eigen::Isometry3d pose(const Eigen::Vector3d& t, double yaw_deg, double pitch_deg, double roll_deg) {
  // Rotations about the optical y (pan), x (tilt) and z (roll) axes.
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = (Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(pitch_deg * kDeg, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(roll_deg * kDeg, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  p.translation() = t;
  return p;
}

// Intensity-weighted centroids of the dark blobs of a grey image on a white (255) background.
std::vector<cv::Point2d> darkCentroids(const cv::Mat& grey) {
  cv::Mat mask = grey < 160, labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids);
  std::vector<cv::Point2d> out;
  for (int k = 1; k < n; ++k) {
    const int x0 = std::max(0, stats.at<int>(k, cv::CC_STAT_LEFT) - 3);
    const int y0 = std::max(0, stats.at<int>(k, cv::CC_STAT_TOP) - 3);
    const int right = stats.at<int>(k, cv::CC_STAT_LEFT) + stats.at<int>(k, cv::CC_STAT_WIDTH);
    const int bottom = stats.at<int>(k, cv::CC_STAT_TOP) + stats.at<int>(k, cv::CC_STAT_HEIGHT);
    const int x1 = std::min(grey.cols - 1, right + 2);
    const int y1 = std::min(grey.rows - 1, bottom + 2);
    if (x0 == 0 || y0 == 0 || x1 == grey.cols - 1 || y1 == grey.rows - 1) continue;  // cut by the image border
    double sw = 0, sx = 0, sy = 0;
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const double w = 255.0 - grey.at<uchar>(y, x);
        sw += w;
        sx += w * x;
        sy += w * y;
      }
    }
    if (sw > 0) out.emplace_back(sx / sw, sy / sw);
  }
  return out;
}

// Projects world points seen from a camera pose with OpenCV's model and the renderer's intrinsics.
std::vector<cv::Point2d> projectWithOpenCv(const std::vector<Eigen::Vector3d>& world_points,
                                           const Eigen::Isometry3d& world_from_camera, const CameraIntrinsics& k) {
  std::vector<cv::Point3d> cam;
  for (const auto& p : world_points) {
    const Eigen::Vector3d c = world_from_camera.inverse() * p;
    cam.emplace_back(c.x(), c.y(), c.z());
  }
  const cv::Matx33d K(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const std::vector<double> dist{k.k1, k.k2, k.p1, k.p2, k.k3};
  std::vector<cv::Point2d> px;
  cv::projectPoints(cam, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, px);
  return px;
}

// Renders the dot target at a pose and checks every dot well inside the image against cv::projectPoints.
void checkDotGeometry(bool distortion, const Eigen::Isometry3d& cam_pose, double* max_error_out = nullptr) {
  const DotWorld dw = makeDotWorld();
  const CameraRendererConfig config = noiselessConfig(distortion);
  CameraRenderer renderer(dw.world, config);
  cv::Mat grey;
  renderer.renderGrey(cam_pose, 0.0, grey);
  ASSERT_EQ(grey.type(), CV_8UC1);
  const std::vector<cv::Point2d> expected = projectWithOpenCv(dw.dots, cam_pose, config.intrinsics);
  const std::vector<cv::Point2d> found = darkCentroids(grey);
  int checked = 0;
  double max_err = 0.0;
  for (const auto& e : expected) {
    if (e.x < 15 || e.y < 15 || e.x > grey.cols - 16 || e.y > grey.rows - 16) continue;
    double best = 1e9;
    for (const auto& f : found) best = std::min(best, std::hypot(f.x - e.x, f.y - e.y));
    EXPECT_LT(best, 0.5) << "dot expected at (" << e.x << ", " << e.y << ")";
    max_err = std::max(max_err, best);
    ++checked;
  }
  EXPECT_GE(checked, 12) << "too few dots in view";
  std::cout << "  " << checked << " dots, largest error " << max_err << " px ("
            << (distortion ? "with" : "without") << " distortion)\n";
  if (max_error_out != nullptr) *max_error_out = max_err;
}

TEST(CameraRendererGeometry, FrontalWithoutDistortion) {
  double err = 0;
  checkDotGeometry(false, Eigen::Isometry3d::Identity(), &err);
  EXPECT_LT(err, 0.2);
}

TEST(CameraRendererGeometry, FrontalWithDistortion) {
  double err = 0;
  checkDotGeometry(true, Eigen::Isometry3d::Identity(), &err);
  EXPECT_LT(err, 0.2);
}

TEST(CameraRendererGeometry, ObliqueAndRolledPoses) {
  const Eigen::Isometry3d poses[] = {
      pose(Eigen::Vector3d(0.3, -0.1, 0.4), 15.0, -8.0, 0.0),
      pose(Eigen::Vector3d(-0.9, 0.0, 0.6), 35.0, 0.0, 5.0),   // 35 deg oblique
      pose(Eigen::Vector3d(0.1, 0.2, -0.5), -10.0, 12.0, -20.0),
  };
  for (const bool distortion : {false, true}) {
    for (const auto& p : poses) {
      SCOPED_TRACE(distortion ? "with distortion" : "without distortion");
      checkDotGeometry(distortion, p);
    }
  }
}

TEST(CameraRendererGeometry, BgrMatchesGrey) {
  const DotWorld dw = makeDotWorld();
  CameraRenderer renderer(dw.world, noiselessConfig(true));
  cv::Mat grey, bgr, converted;
  const Eigen::Isometry3d p = pose(Eigen::Vector3d(0.2, 0, 0.3), 10, 5, 0);
  renderer.renderGrey(p, 0.0, grey);
  renderer.renderBgr(p, 0.0, bgr);
  ASSERT_EQ(bgr.type(), CV_8UC3);
  cv::cvtColor(bgr, converted, cv::COLOR_BGR2GRAY);
  cv::Mat diff;
  cv::absdiff(grey, converted, diff);
  EXPECT_LT(cv::mean(diff)[0], 1.0);
}

// A box in front of a wall hides it, wherever the box comes in the surface list.
TEST(CameraRendererOcclusion, BoxInFrontOfWall) {
  for (const bool box_first : {false, true}) {
    World world;
    world.setLighting(flatLight());
    const int white = world.addMaterial(flatMaterial("white", 200));
    const int black = world.addMaterial(flatMaterial("black", 20));
    BoxSpec box;
    box.name = "box";
    box.centre = Eigen::Vector3d(0.0, 0.0, 1.6);
    box.size = Eigen::Vector3d(0.6, 0.4, 0.2);  // front face at z = 1.5
    std::fill(std::begin(box.face_material), std::end(box.face_material), black);
    if (box_first) world.addBox(box);
    world.addPlane(facingPlane("wall", 3.0, 8.0, 6.0, white));
    if (!box_first) world.addBox(box);
    // Box faces are one-sided outwards, and the world's axes are the camera's here, so "front" is +x: the face
    // towards the camera is the box's -z face (its bottom). Colours are the same on all faces anyway.
    CameraRendererConfig config = noiselessConfig(true);
    CameraRenderer renderer(world, config);
    cv::Mat grey;
    renderer.renderGrey(Eigen::Isometry3d::Identity(), 0.0, grey);
    EXPECT_NEAR(grey.at<uchar>(180, 320), 20, 1);   // box centre
    EXPECT_NEAR(grey.at<uchar>(180, 600), 200, 1);  // wall beside it
    EXPECT_NEAR(grey.at<uchar>(20, 320), 200, 1);   // wall above it
    // The box's left edge on the centre row: where the intensity crosses half-way, against the projection.
    const Eigen::Vector2d edge = config.intrinsics.project(Eigen::Vector3d(-0.3, 0.0, 1.5));
    double crossing = -1;
    for (int x = 1; x < 320; ++x) {
      const double a = grey.at<uchar>(180, x - 1), b = grey.at<uchar>(180, x);
      if (a >= 110 && b < 110) crossing = (x - 1) + (a - 110) / (a - b);
    }
    // A pixel of half coverage has its centre on the edge; with 4 samples the crossing is within 1/4 px or so.
    EXPECT_NEAR(crossing, edge.x(), 0.5) << (box_first ? "box first" : "wall first");
  }
}

TEST(CameraRendererNoise, StatisticsMatchSigma) {
  World world;
  world.setLighting(flatLight());
  world.addPlane(facingPlane("grey", 2.0, 20.0, 20.0, world.addMaterial(flatMaterial("grey", 128))));
  CameraRendererConfig config = CameraRendererConfig::ardroneFront();
  config.noise_sigma = 3.0;
  CameraRenderer renderer(world, config);
  cv::Mat grey;
  renderer.renderGrey(Eigen::Isometry3d::Identity(), 0.0, grey);
  cv::Scalar mean, stddev;
  cv::meanStdDev(grey, mean, stddev);
  EXPECT_NEAR(mean[0], 128.0, 0.1);
  // Rounding to integers adds 1/12 to the variance.
  EXPECT_NEAR(stddev[0], std::sqrt(9.0 + 1.0 / 12.0), 0.1);
  // White: neighbouring pixels uncorrelated.
  cv::Mat f;
  grey.convertTo(f, CV_64F, 1.0, -mean[0]);
  const double lag = cv::mean(f(cv::Rect(0, 0, f.cols - 1, f.rows)).mul(f(cv::Rect(1, 0, f.cols - 1, f.rows))))[0];
  EXPECT_LT(std::abs(lag) / (stddev[0] * stddev[0]), 0.03);
  // BGR: the same sigma per channel.
  cv::Mat bgr;
  renderer.renderBgr(Eigen::Isometry3d::Identity(), 0.0, bgr);
  cv::meanStdDev(bgr, mean, stddev);
  for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(stddev[ch], 3.0, 0.12);
}

TEST(CameraRendererNoise, DeterministicForASeed) {
  const DotWorld dw = makeDotWorld();
  CameraRendererConfig config = CameraRendererConfig::ardroneFront();
  config.noise_sigma = 2.0;
  CameraRenderer a(dw.world, config), b(dw.world, config);
  config.seed = 2;
  CameraRenderer c(dw.world, config);
  cv::Mat ia, ib, ia2, ic, later;
  const Eigen::Isometry3d p = pose(Eigen::Vector3d(0.1, 0, 0), 5, 0, 0);
  a.renderGrey(p, 1.5, ia);
  b.renderGrey(p, 1.5, ib);
  a.renderGrey(p, 1.5, ia2);
  c.renderGrey(p, 1.5, ic);
  a.renderGrey(p, 1.6, later);
  EXPECT_EQ(cv::norm(ia, ib, cv::NORM_INF), 0.0);   // same seed, pose, time: identical
  EXPECT_EQ(cv::norm(ia, ia2, cv::NORM_INF), 0.0);  // no hidden state between frames
  EXPECT_GT(cv::norm(ia, ic, cv::NORM_L1), 0.0);    // another seed: other noise
  EXPECT_GT(cv::norm(ia, later, cv::NORM_L1), 0.0); // another time: other noise
}

// A texture far finer than the pixels (1-texel checks) must come out as its mean, not as aliasing patterns,
// and must not shimmer when the camera moves by a fraction of a pixel.
TEST(CameraRendererFiltering, MipMappingPreventsAliasing) {
  cv::Mat checks(1024, 1024, CV_8UC3);
  for (int r = 0; r < 1024; ++r) {
    for (int c = 0; c < 1024; ++c) checks.at<cv::Vec3b>(r, c) = cv::Vec3b::all(((r + c) & 1) ? 255 : 0);
  }
  World world;
  world.setLighting(flatLight());
  Material m;
  m.name = "checks";
  m.image = checks;
  m.tile = Eigen::Vector2d(0.5, 0.5);
  world.addPlane(facingPlane("fine", 4.0, 40.0, 40.0, world.addMaterial(m)));
  // And a floor seen at a grazing angle.
  Surface floor;
  floor.name = "floor";
  floor.corner = Eigen::Vector3d(-20, 1.0, 0.5);
  floor.u = Eigen::Vector3d(40, 0, 0);
  floor.v = Eigen::Vector3d(0, 0, 3.4);
  floor.material = 0;
  world.addPlane(floor);
  CameraRenderer renderer(world, noiselessConfig(true));
  cv::Mat a, b;
  renderer.renderGrey(Eigen::Isometry3d::Identity(), 0.0, a);
  renderer.renderGrey(pose(Eigen::Vector3d(0.0013, 0.0009, 0), 0, 0, 0), 0.0, b);  // ~0.3 px shift
  cv::Scalar mean, stddev;
  cv::meanStdDev(a, mean, stddev);
  EXPECT_NEAR(mean[0], 127.5, 4.0);
  EXPECT_LT(stddev[0], 6.0);
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  EXPECT_LT(cv::mean(diff)[0], 2.0);
}

// A dark and a bright plane meeting in a vertical edge at x = 0, 2 m ahead (a geometric edge: sharp).
World edgeWorld() {
  World world;
  world.setLighting(flatLight());
  const int dark = world.addMaterial(flatMaterial("dark", 25));
  const int bright = world.addMaterial(flatMaterial("bright", 230));
  Surface left = facingPlane("left", 2.0, 8.0, 6.0, dark);
  left.u.x() = 4.0;  // x in [-4, 0]
  Surface right = facingPlane("right", 2.0, 8.0, 6.0, bright);
  right.corner.x() = 0.0;
  right.u.x() = 4.0;  // x in [0, 4]
  world.addPlane(left);
  world.addPlane(right);
  return world;
}

// Sub-pixel column where a row rises through 127.5 (dark left, bright right).
double risingEdge(const cv::Mat& grey, int row) {
  for (int x = 1; x < grey.cols; ++x) {
    const double a = grey.at<uchar>(row, x - 1), b = grey.at<uchar>(row, x);
    if (a < 127.5 && b >= 127.5) return (x - 1) + (127.5 - a) / (b - a);
  }
  return -1;
}

CameraTrajectory sideways(double speed) {
  return [speed](double t) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.translation() = Eigen::Vector3d(speed * t, 0, 0);
    return p;
  };
}

TEST(CameraRendererMotion, RollingShutterShearsAVerticalEdge) {
  const World world = edgeWorld();
  CameraRendererConfig config = noiselessConfig(false);
  config.rolling_shutter = true;
  config.readout_time = 0.040;
  CameraRenderer rs(world, config);
  cv::Mat img;
  rs.renderGrey(sideways(2.0), 0.0, img);
  // Row r is exposed at (r / 359 - 0.5) * 40 ms; the camera moves right, so the edge moves left down the image.
  const double dt = (340 - 20) / 359.0 * 0.040;
  const double expected = -2.0 * dt / 2.0 * config.intrinsics.fx;
  EXPECT_NEAR(risingEdge(img, 340) - risingEdge(img, 20), expected, 0.5);
  // The middle row is the frame's time: the edge is where a still camera at t = 0 sees it.
  EXPECT_NEAR(risingEdge(img, 180), 320.0, 0.6);
  config.rolling_shutter = false;
  CameraRenderer global(world, config);
  global.renderGrey(sideways(2.0), 0.0, img);
  EXPECT_NEAR(risingEdge(img, 340) - risingEdge(img, 20), 0.0, 0.2);
}

// Width (px) of the 10 %..90 % rise of an edge on a row.
double riseWidth(const cv::Mat& grey, int row) {
  const double lo = 25 + 0.1 * 205, hi = 25 + 0.9 * 205;
  double x_lo = -1, x_hi = -1;
  for (int x = 1; x < grey.cols; ++x) {
    const double a = grey.at<uchar>(row, x - 1), b = grey.at<uchar>(row, x);
    if (x_lo < 0 && a < lo && b >= lo) x_lo = (x - 1) + (lo - a) / (b - a);
    if (x_hi < 0 && a < hi && b >= hi) x_hi = (x - 1) + (hi - a) / (b - a);
  }
  return x_hi - x_lo;
}

TEST(CameraRendererMotion, MotionBlurSmearsAlongTheMotion) {
  const World world = edgeWorld();
  CameraRendererConfig config = noiselessConfig(false);
  config.motion_blur = true;
  config.exposure_time = 0.010;
  CameraRenderer renderer(world, config);
  cv::Mat still, moving;
  renderer.renderGrey(Eigen::Isometry3d::Identity(), 0.0, still);  // a still camera: no blur
  renderer.renderGrey(sideways(2.0), 0.0, moving);
  const double smear = 2.0 * config.exposure_time / 2.0 * config.intrinsics.fx;  // 5.7 px
  EXPECT_LT(riseWidth(still, 180), 2.2);  // a sharp, antialiased edge: one intermediate pixel
  EXPECT_NEAR(riseWidth(moving, 180), 0.8 * smear, 1.0);  // a box blur's 10-90 % width is 0.8 of its length
  EXPECT_NEAR(risingEdge(moving, 180), risingEdge(still, 180), 0.5);  // centred on the frame's time
  // Blur off: the moving camera renders sharp.
  config.motion_blur = false;
  CameraRenderer sharp(world, config);
  sharp.renderGrey(sideways(2.0), 0.0, moving);
  EXPECT_LT(riseWidth(moving, 180), 2.2);
}

// A textured room (floor, ceiling, four walls, two boxes) for comparing renders: blotchy texture at two scales
// with hard-edged patches, so both smooth gradients and sharp steps are blurred.
cv::Mat blotchTexture(std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat fine(256, 256, CV_8UC3), coarse(32, 32, CV_8UC3);
  rng.fill(fine, cv::RNG::UNIFORM, 0, 256);
  rng.fill(coarse, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(fine, fine, cv::Size(0, 0), 1.5);
  cv::resize(coarse, coarse, fine.size(), 0, 0, cv::INTER_CUBIC);
  cv::Mat tex;
  cv::addWeighted(fine, 1.5, coarse, 0.6, -0.55 * 128, tex);
  for (int k = 0; k < 12; ++k) {
    const cv::Point a(rng.uniform(0, 256), rng.uniform(0, 256));
    const cv::Point b = a + cv::Point(rng.uniform(10, 60), rng.uniform(10, 60));
    cv::rectangle(tex, a, b, cv::Scalar::all(rng.uniform(0, 2) * 220 + 20), cv::FILLED);
  }
  return tex;
}

World texturedRoom() {
  World world;
  int mat[4];
  for (int k = 0; k < 4; ++k) {
    Material m;
    m.name = "blotch" + std::to_string(k);
    m.image = blotchTexture(100 + k);
    m.tile = Eigen::Vector2d(1.0 + 0.3 * k, 1.0 + 0.3 * k);
    mat[k] = world.addMaterial(m);
  }
  const auto plane = [&](const std::string& name, const Eigen::Vector3d& corner, const Eigen::Vector3d& u,
                         const Eigen::Vector3d& v, int material) {
    Surface s;
    s.name = name;
    s.corner = corner;
    s.u = u;
    s.v = v;
    s.material = material;
    world.addPlane(s);
  };
  plane("floor", {-4, -3, 0}, {8, 0, 0}, {0, 6, 0}, mat[0]);
  plane("ceiling", {-4, -3, 2.8}, {8, 0, 0}, {0, 6, 0}, mat[1]);
  plane("front", {4, -3, 0}, {0, 6, 0}, {0, 0, 2.8}, mat[2]);
  plane("back", {-4, -3, 0}, {0, 6, 0}, {0, 0, 2.8}, mat[2]);
  plane("left", {-4, 3, 0}, {8, 0, 0}, {0, 0, 2.8}, mat[3]);
  plane("right", {-4, -3, 0}, {8, 0, 0}, {0, 0, 2.8}, mat[3]);
  BoxSpec box;
  box.name = "crate";
  box.centre = Eigen::Vector3d(1.8, 0.4, 0.6);
  box.size = Eigen::Vector3d(0.6, 0.6, 0.6);
  box.yaw = 0.4;
  std::fill(std::begin(box.face_material), std::end(box.face_material), mat[1]);
  world.addBox(box);
  box.name = "pillar";
  box.centre = Eigen::Vector3d(2.6, -0.9, 1.0);
  box.size = Eigen::Vector3d(0.3, 0.4, 2.0);
  box.yaw = -0.2;
  std::fill(std::begin(box.face_material), std::end(box.face_material), mat[0]);
  world.addBox(box);
  return world;
}

struct ImageDifference {
  double mean = 0.0;  // grey levels, mean absolute difference over all pixels (and channels)
  int p99 = 0;        // 99th percentile of the absolute difference
  int max = 0;
};

ImageDifference difference(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat d;
  cv::absdiff(a, b, d);
  d = d.reshape(1);
  long histogram[256] = {};
  double sum = 0.0;
  for (int r = 0; r < d.rows; ++r) {
    for (int c = 0; c < d.cols; ++c) {
      const int v = d.at<uchar>(r, c);
      ++histogram[v];
      sum += v;
    }
  }
  ImageDifference out;
  const long n = static_cast<long>(d.total());
  out.mean = sum / static_cast<double>(n);
  long below = 0;
  bool found = false;
  for (int v = 0; v < 256; ++v) {
    below += histogram[v];
    if (!found && below >= (99 * n + 99) / 100) {
      out.p99 = v;
      found = true;
    }
    if (histogram[v] > 0) out.max = v;
  }
  return out;
}

// The fast rolling shutter (band set-ups shared, rows interpolated) and motion blur (paths four or eight pixels
// at a time, fixed-point bilinear samples) against the reference algorithms (every row's own pose; one pixel
// and one float sample at a time), with both effects on: the benchmark's motion and a faster, rotating one, in
// grey and BGR, at 640 px and at an odd width (637: the AVX2, SSE2 and scalar parts of a row all run).
TEST(CameraRendererMotion, FastEffectsMatchTheReference) {
  const World world = texturedRoom();
  struct Motion {
    const char* name;
    Eigen::Vector3d velocity, angular_velocity;
  };
  const Motion motions[] = {
      {"1 m/s forward, 60 deg/s yaw", {1.0, 0.0, 0.0}, {0.0, 0.0, 60.0 * kDeg}},
      {"1.5 m/s sideways and up, 90 deg/s yaw, roll and pitch", {0.3, 1.5, 0.4}, {0.6, -0.5, 90.0 * kDeg}},
  };
  for (const int width : {640, 637}) {
    CameraRendererConfig config = CameraRendererConfig::ardroneFront();
    config.intrinsics.width = width;
    config.intrinsics.cx = (width - 1) / 2.0;
    config.noise_sigma = 0.0;  // the same noise would be added to both; without it the difference is the algorithms'
    config.rolling_shutter = true;
    config.motion_blur = true;
    CameraRenderer fast(world, config);
    CameraRendererConfig ref_config = config;
    ref_config.reference_effects = true;
    CameraRenderer reference(world, ref_config);
    CameraRendererConfig still_config = config;
    still_config.rolling_shutter = still_config.motion_blur = false;
    CameraRenderer still(world, still_config);
    for (const Motion& m : motions) {
      DroneTruth truth;
      truth.position = Eigen::Vector3d(0.0, 0.0, 1.2);
      truth.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.15, Eigen::Vector3d::UnitZ()));
      truth.velocity = m.velocity;
      truth.angular_velocity = m.angular_velocity;
      const CameraTrajectory traj = CameraRenderer::trajectoryFromTruth(truth, fast.bodyFromCamera());
      for (const bool bgr : {false, true}) {
        cv::Mat a, b, c;
        if (bgr) {
          fast.renderBgr(traj, 0.0, a);
          reference.renderBgr(traj, 0.0, b);
          still.renderBgr(traj, 0.0, c);
        } else {
          fast.renderGrey(traj, 0.0, a);
          reference.renderGrey(traj, 0.0, b);
          still.renderGrey(traj, 0.0, c);
        }
        const ImageDifference d = difference(a, b);
        const ImageDifference effects = difference(b, c);
        std::printf("[ info     ] %d px, %s, %s: fast vs reference mean %.3f, p99 %d, max %d grey levels "
                    "(the effects themselves: mean %.2f, p99 %d)\n",
                    width, m.name, bgr ? "BGR" : "grey", d.mean, d.p99, d.max, effects.mean, effects.p99);
        // Measured: mean <= 0.007, p99 0, max 3. (Rolling shutter alone, interpolated rows against each row's
        // own set-up: mean <= 0.002, max 1, except a handful of pixels at 637 px, up to 12.)
        EXPECT_LT(d.mean, 0.25) << width << " px, " << m.name << (bgr ? ", BGR" : ", grey");
        EXPECT_LE(d.p99, 1) << width << " px, " << m.name << (bgr ? ", BGR" : ", grey");
        EXPECT_LE(d.max, 8) << width << " px, " << m.name << (bgr ? ", BGR" : ", grey");
        // The comparison means something: the effects change the image far more than the fast path does.
        EXPECT_GT(effects.mean, 3.0) << width << " px, " << m.name;
      }
    }
  }
}

TEST(CameraRendererMounts, FrontAndBottomCameras) {
  const CameraRendererConfig front = CameraRendererConfig::ardroneFront();
  EXPECT_EQ(front.intrinsics.width, 640);
  EXPECT_EQ(front.intrinsics.height, 360);
  EXPECT_DOUBLE_EQ(front.intrinsics.fx, 570.0);
  EXPECT_DOUBLE_EQ(front.intrinsics.k1, -0.52);
  EXPECT_TRUE(front.body_from_camera.translation().isApprox(Eigen::Vector3d(0.21, 0, 0)));
  // Optical z (forward) is body x, optical x (right) is body -y, optical y (down) is body -z.
  EXPECT_TRUE((front.body_from_camera.linear() * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE((front.body_from_camera.linear() * Eigen::Vector3d::UnitX()).isApprox(-Eigen::Vector3d::UnitY()));
  EXPECT_TRUE((front.body_from_camera.linear() * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitZ()));

  const DotWorld dw = makeDotWorld();
  CameraRenderer renderer(dw.world, front);
  EXPECT_TRUE(renderer.bodyFromCamera().isApprox(front.body_from_camera));
  Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
  body.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  body.translation() = Eigen::Vector3d(1, 2, 3);
  EXPECT_TRUE(renderer.cameraPose(body).isApprox(body * front.body_from_camera));
  EXPECT_TRUE(renderer.cameraPose(body).translation().isApprox(
      Eigen::Vector3d(1 + 0.21 * std::cos(0.5), 2 + 0.21 * std::sin(0.5), 3)));

  // The bottom camera looks down and is streamed at 640x360.
  const CameraRendererConfig bottom = CameraRendererConfig::ardroneBottom();
  EXPECT_TRUE((bottom.body_from_camera.linear() * Eigen::Vector3d::UnitZ()).isApprox(-Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE((bottom.body_from_camera.linear() * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitX()));
  World floor_world;
  floor_world.setLighting(flatLight());
  std::vector<Eigen::Vector2d> ab;
  Material m;
  m.name = "dots";
  m.image = dotTexture(ab);
  m.fit = true;
  Surface floor;
  floor.name = "floor";
  floor.corner = Eigen::Vector3d(-0.8, -0.6, 0);
  floor.u = Eigen::Vector3d(1.6, 0, 0);
  floor.v = Eigen::Vector3d(0, 1.2, 0);
  floor.material = floor_world.addMaterial(m);
  floor_world.addPlane(floor);
  CameraRenderer down(floor_world, bottom);
  Eigen::Isometry3d above = Eigen::Isometry3d::Identity();
  above.translation() = Eigen::Vector3d(0, 0, 1.0);
  cv::Mat img;
  down.renderGrey(down.cameraPose(above), 0.0, img);
  EXPECT_EQ(img.cols, 640);
  EXPECT_EQ(img.rows, 360);
  cv::Scalar mean, stddev;
  cv::meanStdDev(img, mean, stddev);
  EXPECT_GT(stddev[0], 20.0);  // the dots are seen
  // The dot at (a, b) = (0.5, 0.5) lies under the camera (0.02 m to the side): the stream's centre.
  const std::vector<cv::Point2d> found = darkCentroids(img);
  double best = 1e9;
  // The camera is 2 cm to the drone's right, so the point below the body origin is 7 native px left of the
  // principal point (160, 90); the 2x upscale maps native x to 2x + 0.5.
  const double expected_x = 2.0 * (160.0 - 0.02 * 350.0) + 0.5, expected_y = 2.0 * 90.0 + 0.5;
  for (const auto& f : found) best = std::min(best, std::hypot(f.x - expected_x, f.y - expected_y));
  EXPECT_LT(best, 1.0);
}

TEST(CameraRendererMounts, TrajectoryFromTruth) {
  DroneTruth truth;
  truth.time = 10.0;
  truth.position = Eigen::Vector3d(1, 0, 1);
  truth.velocity = Eigen::Vector3d(0.5, 0, 0);
  truth.angular_velocity = Eigen::Vector3d(0, 0, 0.2);
  const Eigen::Isometry3d mount = CameraRendererConfig::ardroneFront().body_from_camera;
  const CameraTrajectory traj = CameraRenderer::trajectoryFromTruth(truth, mount);
  Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
  body.translation() = truth.position;
  EXPECT_TRUE(traj(10.0).isApprox(body * mount));
  const Eigen::Isometry3d later = traj(11.0) * mount.inverse();
  EXPECT_TRUE(later.translation().isApprox(Eigen::Vector3d(1.5, 0, 1)));
  EXPECT_NEAR(Eigen::AngleAxisd(later.linear()).angle(), 0.2, 1e-9);
}

TEST(CameraRendererConfig, InvalidConfigurationsAreRefused) {
  CameraRendererConfig c = CameraRendererConfig::ardroneFront();
  EXPECT_EQ(CameraRenderer::validate(c), "");
  EXPECT_EQ(CameraRenderer::validate(CameraRendererConfig::ardroneBottom()), "");
  c.intrinsics.fx = 0;
  EXPECT_NE(CameraRenderer::validate(c).find("focal"), std::string::npos);
  c = CameraRendererConfig::ardroneFront();
  c.intrinsics.k1 = -2.0;  // folds the image: two world directions in one pixel
  EXPECT_NE(CameraRenderer::validate(c).find("fold"), std::string::npos);
  const World world = edgeWorld();
  EXPECT_THROW(CameraRenderer(world, c), std::invalid_argument);
  c = CameraRendererConfig::ardroneFront();
  c.stream_width = 640;
  EXPECT_NE(CameraRenderer::validate(c).find("stream size"), std::string::npos);
  c = CameraRendererConfig::ardroneFront();
  c.near_clip = 0;
  EXPECT_NE(CameraRenderer::validate(c), "");
}

// Nothing nearer than the near plane is drawn, and a surface crossing it is clipped, not wrapped around.
TEST(CameraRendererGeometry, NearClipAndBehindTheCamera) {
  World world;
  world.setLighting(flatLight());
  const int white = world.addMaterial(flatMaterial("white", 200));
  const int black = world.addMaterial(flatMaterial("black", 20));
  world.addPlane(facingPlane("far", 3.0, 20.0, 20.0, white));
  world.addPlane(facingPlane("behind", -1.0, 20.0, 20.0, black));
  // A floor under the camera, from behind it to far ahead: its far part is seen in the lower half only.
  Surface floor;
  floor.name = "floor";
  floor.corner = Eigen::Vector3d(-10, 0.5, -5);
  floor.u = Eigen::Vector3d(20, 0, 0);
  floor.v = Eigen::Vector3d(0, 0, 7.9);
  floor.material = black;
  world.addPlane(floor);
  CameraRenderer renderer(world, noiselessConfig(true));
  cv::Mat img;
  renderer.renderGrey(Eigen::Isometry3d::Identity(), 0.0, img);
  EXPECT_NEAR(img.at<uchar>(60, 320), 200, 1);   // upper half: the far wall
  EXPECT_NEAR(img.at<uchar>(350, 320), 20, 1);   // bottom: the floor
  // The floor meets the wall at z = 2.9, y = 0.5: row cy + fy * 0.5 / 2.9 (near the centre, little distortion).
  const double row = renderer.config().intrinsics.project(Eigen::Vector3d(0, 0.5, 2.9)).y();
  EXPECT_NEAR(img.at<uchar>(static_cast<int>(row) - 3, 320), 200, 1);
  EXPECT_NEAR(img.at<uchar>(static_cast<int>(row) + 4, 320), 20, 1);
}

}  // namespace
