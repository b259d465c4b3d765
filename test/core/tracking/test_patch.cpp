// Patch search: the affine warp against a numeric one (a neighbourhood projected through the point's plane, lens
// distortion included), the search level, the zero-mean SSD of an unwarped patch at its own corner, the corner
// search, and sub-pixel refinement of a known sub-pixel shift with and without a brightness offset, which must not
// wander off on an image with nothing to lock on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "ardrone_nav/core/tracking/camera.h"
#include "ardrone_nav/core/tracking/frame.h"
#include "ardrone_nav/core/tracking/patch.h"
#include "ardrone_nav/core/tracking/se3.h"

using namespace ardrone_nav::core::tracking;

namespace {

// A smooth random texture defined everywhere (five plane waves of 12-20 px wavelength, softly limited to 28..228
// so that nothing saturates), so that an image shifted by a fraction of a pixel is known exactly.
class SmoothTexture {
 public:
  explicit SmoothTexture(std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), wavelength(12.0, 20.0), amplitude(20.0, 24.0);
    for (int k = 0; k < 5; ++k) {
      const double a = angle(rng), l = wavelength(rng);
      waves_.push_back({std::cos(a) * 2.0 * M_PI / l, std::sin(a) * 2.0 * M_PI / l, angle(rng), amplitude(rng)});
    }
  }
  double operator()(double x, double y) const {
    double v = 0.0;
    for (const Wave& w : waves_) v += w.amplitude * std::sin(w.kx * x + w.ky * y + w.phase);
    return 128.0 + 100.0 * std::tanh(v / 100.0);
  }
  /// The texture seen shifted by (dx, dy) (a feature at p appears at p + d), plus a brightness offset.
  cv::Mat render(int width, int height, double dx = 0.0, double dy = 0.0, double offset = 0.0) const {
    cv::Mat out(height, width, CV_8UC1);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        out.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>((*this)(x - dx, y - dy) + offset);
    return out;
  }

 private:
  struct Wave {
    double kx, ky, phase, amplitude;
  };
  std::vector<Wave> waves_;
};

Eigen::Isometry3d pose(const Eigen::Vector3d& rotation_vector, const Eigen::Vector3d& translation) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = expSO3(rotation_vector);
  T.translation() = translation;
  return T;
}

// Where the source pixel @p source_pixel, seen on the plane through @p point with normal @p normal, appears in the
// current camera: the ray through the pixel intersected with the plane, then projected.
Eigen::Vector2d transfer(const Camera& camera, const Eigen::Isometry3d& source_from_world,
                         const Eigen::Isometry3d& current_from_world, const Eigen::Vector3d& point,
                         const Eigen::Vector3d& normal, const Eigen::Vector2d& source_pixel) {
  const Eigen::Isometry3d world_from_source = source_from_world.inverse();
  const Eigen::Vector2d xn = camera.pixelToNormalised(source_pixel);
  const Eigen::Vector3d origin = world_from_source.translation();
  const Eigen::Vector3d direction = world_from_source.linear() * Eigen::Vector3d(xn.x(), xn.y(), 1.0);
  const double s = normal.dot(point - origin) / normal.dot(direction);
  return camera.project(current_from_world * (origin + s * direction));
}

// Up to @p count level-l corners spread over a frame (every k-th in row order), whose unwarped template is valid.
std::vector<Corner> usableCorners(const Frame& frame, int level, std::size_t count) {
  std::vector<Corner> out;
  const PyramidLevel& l = frame.level(level);
  const std::size_t stride = std::max<std::size_t>(1, l.corners.size() / (2 * count));
  for (std::size_t i = 0; i < l.corners.size() && out.size() < count; i += stride) {
    const Corner& c = l.corners[i];
    if (c.x < 12 || c.y < 12 || c.x >= l.image.cols - 12 || c.y >= l.image.rows - 12) continue;
    WarpedPatch patch;
    makeWarpedPatch(frame, level, {levelToZero(c.x, level), levelToZero(c.y, level)}, Eigen::Matrix2d::Identity(),
                    level, patch);
    if (patch.valid) out.push_back(c);
  }
  return out;
}

struct ErrorStats {
  std::vector<Eigen::Vector2d> errors;
  void add(const Eigen::Vector2d& e) { errors.push_back(e); }
  double rms() const {
    double s = 0.0;
    for (const auto& e : errors) s += e.squaredNorm();
    return errors.empty() ? 0.0 : std::sqrt(s / errors.size());
  }
  double worst() const {
    double w = 0.0;
    for (const auto& e : errors) w = std::max(w, e.norm());
    return w;
  }
  Eigen::Vector2d mean() const {
    Eigen::Vector2d m = Eigen::Vector2d::Zero();
    for (const auto& e : errors) m += e;
    return errors.empty() ? m : Eigen::Vector2d(m / errors.size());
  }
};

}  // namespace

// patchWarp is the Jacobian of the source-to-current pixel transfer through the point's plane: central
// differences of transfer() at random points, poses and normals, out to the distorted image corners.
TEST(Patch, WarpMatchesNumericTransfer) {
  const Camera camera(CameraParameters::ardroneFront());
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 200 && checked < 60; ++trial) {
    const Eigen::Isometry3d source = pose({0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)}, {0.2 * u(rng), 0.2 * u(rng), 0});
    const Eigen::Isometry3d current =
        pose({0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng)}, {0.5 * u(rng), 0.3 * u(rng), 0.3 * u(rng)}) * source;
    // A point anywhere in the source image (corners included) at 1-6 m.
    const Eigen::Vector2d source_pixel((u(rng) * 0.5 + 0.5) * 639.0, (u(rng) * 0.5 + 0.5) * 359.0);
    const double depth = 3.5 + 2.5 * u(rng);
    const Eigen::Vector2d xn = camera.pixelToNormalised(source_pixel);
    const Eigen::Vector3d point = source.inverse() * (depth * Eigen::Vector3d(xn.x(), xn.y(), 1.0));
    // A normal within ~60 degrees of facing the source camera.
    const Eigen::Vector3d towards_camera = (source.inverse().translation() - point).normalized();
    const Eigen::Vector3d normal = (towards_camera + 0.6 * Eigen::Vector3d(u(rng), u(rng), u(rng))).normalized();
    const Eigen::Vector2d current_pixel = camera.project(current * point);
    if ((current * point).z() < 0.5 || !camera.inImage(current_pixel)) continue;
    Eigen::Matrix2d warp;
    ASSERT_TRUE(patchWarp(camera, source, current, point, normal, warp));
    Eigen::Matrix2d numeric;
    const double h = 1e-3;
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d d = Eigen::Vector2d::Zero();
      d[k] = h;
      numeric.col(k) = (transfer(camera, source, current, point, normal, source_pixel + d) -
                        transfer(camera, source, current, point, normal, source_pixel - d)) / (2.0 * h);
    }
    EXPECT_LT((warp - numeric).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + numeric.norm()))
        << "trial " << trial << "\nwarp\n" << warp << "\nnumeric\n" << numeric;
    ++checked;
  }
  EXPECT_GE(checked, 40);
}

TEST(Patch, WarpRefusesPointsBehindACameraAndEdgeOnPlanes) {
  const Camera camera(CameraParameters::ardroneFront());
  const Eigen::Isometry3d source = Eigen::Isometry3d::Identity();
  const Eigen::Isometry3d current = pose({0, 0.1, 0}, {0.2, 0, 0});
  Eigen::Matrix2d warp;
  // The unmoved camera and a fronto-parallel plane: the identity.
  ASSERT_TRUE(patchWarp(camera, source, source, {0, 0, 2}, {0, 0, -1}, warp));
  EXPECT_LT((warp - Eigen::Matrix2d::Identity()).norm(), 1e-12);
  EXPECT_FALSE(patchWarp(camera, source, current, {0, 0, -2}, {0, 0, 1}, warp));  // behind the source
  const Eigen::Isometry3d turned_away = pose({0, M_PI, 0}, {0, 0, 0});
  EXPECT_FALSE(patchWarp(camera, source, turned_away, {0, 0, 2}, {0, 0, -1}, warp));  // behind the current camera
  EXPECT_FALSE(patchWarp(camera, source, current, {0, 0, 2}, {1, 0, 0}, warp));       // a plane seen edge-on
}

// The level whose warp is nearest to unit scale: each level divides the determinant by 4.
TEST(Patch, SearchLevel) {
  EXPECT_EQ(searchLevel(1.0, 0), 0);
  EXPECT_EQ(searchLevel(1.0, 2), 2);
  EXPECT_EQ(searchLevel(4.0, 0), 1);    // seen twice as large: one level coarser
  EXPECT_EQ(searchLevel(16.0, 1), 3);
  EXPECT_EQ(searchLevel(1.9, 0), 0);    // log4(1.9) = 0.46: still nearer level 0
  EXPECT_EQ(searchLevel(2.1, 0), 1);
  EXPECT_EQ(searchLevel(0.25, 2), 1);   // seen half as large: one level finer
  EXPECT_EQ(searchLevel(0.0625, 3), 1);
  EXPECT_EQ(searchLevel(1000.0, 1), kPyramidLevels - 1);  // clamped to the pyramid
  EXPECT_EQ(searchLevel(1e-6, 2), 0);
  EXPECT_EQ(searchLevel(0.0, 2), 2);    // degenerate warps stay at the source level
  EXPECT_EQ(searchLevel(-3.0, 1), 1);
  EXPECT_EQ(searchLevel(std::nan(""), 1), 1);
}

// An unwarped patch matches itself: zero-mean SSD ~0 (only the template's rounding to integers) at its own corner,
// much more at the other corners, and the corner search finds it from a nearby prediction.
TEST(Patch, IdentityWarpFindsItsOwnCorner) {
  const SmoothTexture texture(22);
  cv::Mat grey = texture.render(640, 360);
  const auto frame = Frame::create(grey, 0.0);
  for (int level = 0; level < 2; ++level) {
    const std::vector<Corner> corners = usableCorners(*frame, level, 40);
    ASSERT_GE(corners.size(), 20u) << "level " << level;
    const PyramidLevel& l = frame->level(level);
    for (const Corner& c : corners) {
      WarpedPatch patch;
      makeWarpedPatch(*frame, level, {levelToZero(c.x, level), levelToZero(c.y, level)}, Eigen::Matrix2d::Identity(),
                      level, patch);
      ASSERT_TRUE(patch.valid);
      EXPECT_EQ(patch.level, level);
      // Each template value is rounded by at most 0.5: at most 64 * 0.25.
      const int own = zeroMeanSsd(patch, l.image, c.x, c.y);
      EXPECT_LE(own, 16) << "level " << level << " corner " << c.x << "," << c.y;
      EXPECT_GE(own, 0);
      // The same brightness pattern plus a constant is the same zero-mean patch.
      cv::Mat brighter = l.image + 30;
      EXPECT_LE(zeroMeanSsd(patch, brighter, c.x, c.y), 16 + 64);
      // The search finds the corner from a prediction 3 px away.
      Eigen::Vector2d found;
      int ssd = -1;
      ASSERT_TRUE(searchCorners(patch, l, Eigen::Vector2d(c.x + 2.4, c.y - 1.8), 4.0, 64 * 20 * 20, found, ssd));
      EXPECT_EQ(found, Eigen::Vector2d(c.x, c.y));
      EXPECT_EQ(ssd, own);
      // Out of the radius it is not found; with a threshold below its SSD, nothing is.
      Eigen::Vector2d elsewhere;
      if (searchCorners(patch, l, Eigen::Vector2d(c.x + 9.0, c.y), 4.0, 64 * 20 * 20, elsewhere, ssd)) {
        EXPECT_NE(elsewhere, Eigen::Vector2d(c.x, c.y));
      }
      if (own > 0) {
        EXPECT_FALSE(searchCorners(patch, l, Eigen::Vector2d(c.x, c.y), 0.5, own, found, ssd));
      }
    }
    // Other corners of the image are much worse matches than a patch's own.
    WarpedPatch patch;
    const Corner& c0 = corners.front();
    makeWarpedPatch(*frame, level, {levelToZero(c0.x, level), levelToZero(c0.y, level)}, Eigen::Matrix2d::Identity(),
                    level, patch);
    int better = 0;
    for (const Corner& c : corners) {
      if (c.x == c0.x && c.y == c0.y) continue;
      better += zeroMeanSsd(patch, l.image, c.x, c.y) < 64 * 5 * 5;
    }
    // (The texture is only five waves, so a few places of the image do look alike.)
    EXPECT_LE(better, static_cast<int>(corners.size()) / 10) << "level " << level;
  }
}

// A template from one image refined in the same texture shifted by a fraction of a pixel (and brightened): the
// refined positions are the shifted ones to 0.05 px RMS, without a bias, at level 0 and level 1. Single corners
// can be off by more: bilinear interpolation and 8-bit rounding move the SSD's minimum itself (its value there is
// below the one at the true shift), by up to ~0.1 px at FAST corners of a smooth texture.
TEST(Patch, RefineSubPixelRecoversAKnownShift) {
  const SmoothTexture texture(23);
  const auto source = Frame::create(texture.render(640, 360), 0.0);
  struct Case {
    double dx, dy, offset;
  };
  for (const Case k : {Case{0.37, -0.21, 0.0}, Case{0.37, -0.21, 25.0}, Case{-0.62, 0.48, -18.0},
                       Case{1.3, -0.9, 10.0}, Case{0.0, 0.0, 12.0}}) {
    const auto shifted = Frame::create(texture.render(640, 360, k.dx, k.dy, k.offset), 0.0);
    for (int level = 0; level < 2; ++level) {
      // A level-0 shift d is d / 2^level in level coordinates (level pixel p is level-0 (p + 0.5) 2^l - 0.5).
      const Eigen::Vector2d d = Eigen::Vector2d(k.dx, k.dy) / double(1 << level);
      const std::vector<Corner> corners = usableCorners(*source, level, 80);
      ASSERT_GE(corners.size(), 60u);
      ErrorStats stats;
      double mse_sum = 0.0;
      for (const Corner& c : corners) {
        WarpedPatch patch;
        makeWarpedPatch(*source, level, {levelToZero(c.x, level), levelToZero(c.y, level)},
                        Eigen::Matrix2d::Identity(), level, patch);
        Eigen::Vector2d p(c.x, c.y);
        double mse = -1.0;
        if (!refineSubPixel(patch, shifted->image(level), p, 10, mse)) continue;
        stats.add(p - (Eigen::Vector2d(c.x, c.y) + d));
        mse_sum += mse;
      }
      const std::string what = "shift " + std::to_string(k.dx) + "," + std::to_string(k.dy) + " offset " +
                               std::to_string(k.offset) + " level " + std::to_string(level);
      EXPECT_GE(stats.errors.size(), 0.95 * corners.size()) << what;
      EXPECT_LT(stats.rms(), 0.05) << what;
      EXPECT_LT(stats.mean().norm(), 0.02) << what;
      EXPECT_LT(stats.worst(), 0.15) << what;
      // The brightness offset is absorbed: what is left is rounding, interpolation and, at level 1, that the 2x2
      // average of a shifted image is not exactly the shifted 2x2 average.
      EXPECT_LT(mse_sum / std::max<std::size_t>(1, stats.errors.size()), level == 0 ? 2.0 : 8.0) << what;
      std::printf("[figures] %s: %zu of %zu refined, error RMS %.4f px, largest %.4f px\n", what.c_str(),
                  stats.errors.size(), corners.size(), stats.rms(), stats.worst());
    }
  }
}

// A patch already at its place in a brighter image converges at once; the error it reports is the one left after
// the brightness offset, not the brightness difference itself (which the tracker's 14-grey-level bound on the
// refined error would take for a bad match).
TEST(Patch, RefineSubPixelReportsTheErrorAfterTheBrightnessOffset) {
  const SmoothTexture texture(26);
  const auto source = Frame::create(texture.render(640, 360), 0.0);
  for (const double offset : {30.0, -25.0, 8.0}) {
    const auto brighter = Frame::create(texture.render(640, 360, 0.0, 0.0, offset), 0.0);
    const std::vector<Corner> corners = usableCorners(*source, 0, 40);
    ASSERT_GE(corners.size(), 30u);
    for (const Corner& c : corners) {
      WarpedPatch patch;
      makeWarpedPatch(*source, 0, {double(c.x), double(c.y)}, Eigen::Matrix2d::Identity(), 0, patch);
      Eigen::Vector2d p(c.x, c.y);
      double mse = -1.0;
      ASSERT_TRUE(refineSubPixel(patch, brighter->image(0), p, 10, mse)) << "offset " << offset;
      EXPECT_LT((p - Eigen::Vector2d(c.x, c.y)).norm(), 0.01) << "offset " << offset;
      // Both images are rounded to integers: ~1/6 grey level squared is left.
      EXPECT_LT(mse, 1.0) << "offset " << offset << " corner " << c.x << "," << c.y;
      EXPECT_GE(mse, 0.0);
    }
  }
}

// On an image with nothing to lock on (uniform, or a level different from the template's texture), the refinement
// does not report a position.
TEST(Patch, RefineSubPixelDoesNotWanderOnAFlatImage) {
  const SmoothTexture texture(24);
  const auto source = Frame::create(texture.render(640, 360), 0.0);
  const cv::Mat flat(360, 640, CV_8UC1, cv::Scalar(140));
  const std::vector<Corner> corners = usableCorners(*source, 0, 60);
  ASSERT_GE(corners.size(), 30u);
  for (const Corner& c : corners) {
    WarpedPatch patch;
    makeWarpedPatch(*source, 0, {double(c.x), double(c.y)}, Eigen::Matrix2d::Identity(), 0, patch);
    Eigen::Vector2d p(c.x, c.y);
    double mse = 0.0;
    EXPECT_FALSE(refineSubPixel(patch, flat, p, 10, mse)) << "corner " << c.x << "," << c.y << " -> " << p.transpose();
  }
  // A template of a flat image is refused: nothing could be refined against it.
  const auto blank = Frame::create(flat, 0.0);
  WarpedPatch patch;
  makeWarpedPatch(*blank, 0, {320.0, 180.0}, Eigen::Matrix2d::Identity(), 0, patch);
  EXPECT_FALSE(patch.valid);
  // So is a patch whose samples would leave the source image.
  makeWarpedPatch(*source, 0, {2.0, 180.0}, Eigen::Matrix2d::Identity(), 0, patch);
  EXPECT_FALSE(patch.valid);
  // Near the border of the searched image the refinement stops instead of reading outside it.
  makeWarpedPatch(*source, 0, {320.0, 180.0}, Eigen::Matrix2d::Identity(), 0, patch);
  ASSERT_TRUE(patch.valid);
  Eigen::Vector2d p(2.0, 180.0);
  double mse = 0.0;
  EXPECT_FALSE(refineSubPixel(patch, source->image(0), p, 10, mse));
}

// A patch warped by a known affine map (a zoom and a rotation of the texture) is found and refined where the
// warp puts it, at the level searchLevel() picks.
TEST(Patch, WarpedTemplateMatchesAWarpedImage) {
  const SmoothTexture texture(25);
  const auto source = Frame::create(texture.render(640, 360), 0.0);
  // Current image: the source texture scaled by 1.15 and rotated by 8 degrees about (320, 180).
  const double angle = 8.0 * M_PI / 180.0, zoom = 1.15;
  Eigen::Matrix2d A;
  A << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  A *= zoom;
  const Eigen::Vector2d centre(320.0, 180.0);
  const Eigen::Matrix2d A_inv = A.inverse();
  cv::Mat current(360, 640, CV_8UC1);
  for (int y = 0; y < 360; ++y) {
    for (int x = 0; x < 640; ++x) {
      const Eigen::Vector2d s = centre + A_inv * (Eigen::Vector2d(x, y) - centre);
      current.at<std::uint8_t>(y, x) = cv::saturate_cast<std::uint8_t>(texture(s.x(), s.y()));
    }
  }
  const auto frame = Frame::create(current, 0.0);
  EXPECT_EQ(searchLevel(A.determinant(), 0), 0);
  const std::vector<Corner> corners = usableCorners(*source, 0, 80);
  ErrorStats stats;
  for (const Corner& c : corners) {
    const Eigen::Vector2d expected = centre + A * (Eigen::Vector2d(c.x, c.y) - centre);
    if (expected.x() < 12 || expected.y() < 12 || expected.x() > 627 || expected.y() > 347) continue;
    WarpedPatch patch;
    makeWarpedPatch(*source, 0, {double(c.x), double(c.y)}, A, 0, patch);
    if (!patch.valid) continue;
    Eigen::Vector2d p = expected.array().round().matrix();
    double mse = 0.0;
    if (!refineSubPixel(patch, frame->image(0), p, 10, mse)) continue;
    stats.add(p - expected);
  }
  EXPECT_GE(stats.errors.size(), 40u);
  EXPECT_LT(stats.rms(), 0.05);
  EXPECT_LT(stats.worst(), 0.15);
  std::printf("[figures] warped template: %zu refined, error RMS %.4f px, largest %.4f px\n", stats.errors.size(),
              stats.rms(), stats.worst());
}
