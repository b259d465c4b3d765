/**
 * @file patch.h
 * @brief PTAM's patch search: a map point's 8x8 patch from its source keyframe, warped by the affine warp that
 * the relative pose and the point's surface normal give (distortion included), searched at the pyramid level
 * whose warp is nearest to a unit determinant, by zero-mean SSD at the FAST corners within a radius, then refined
 * to sub-pixel precision by inverse-compositional alignment (position and brightness offset).
 */
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ardrone_nav/core/tracking/camera.h"
#include "ardrone_nav/core/tracking/frame.h"

namespace ardrone_nav {
namespace core {
namespace tracking {

constexpr int kPatchSize = 8;
constexpr int kPatchPixels = kPatchSize * kPatchSize;

/**
 * @brief d(current level-0 pixel) / d(source level-0 pixel) at a point on its local plane.
 * @return false when the point is behind either camera or the plane is seen edge-on.
 */
bool patchWarp(const Camera& camera, const Eigen::Isometry3d& source_from_world,
               const Eigen::Isometry3d& current_from_world, const Eigen::Vector3d& point,
               const Eigen::Vector3d& normal, Eigen::Matrix2d& warp);

/// The pyramid level at which a warp of determinant @p det (source level @p source_level) is nearest to unit
/// scale, clamped to the pyramid.
int searchLevel(double det, int source_level);

/// A patch warped into a search level, ready for searching and sub-pixel refinement.
struct WarpedPatch {
  int level = 0;                        ///< search level of the current frame
  Eigen::Matrix2d warp = Eigen::Matrix2d::Identity();  ///< level-0 warp it was made for
  std::array<std::int16_t, kPatchPixels> zero_mean{};  ///< template minus its mean, rounded
  std::int32_t zero_mean_sum = 0;       ///< sum of zero_mean (not exactly 0 after rounding)
  std::int32_t zero_mean_sq = 0;        ///< sum of zero_mean^2
  std::array<float, kPatchPixels> value{};  ///< template (grey levels)
  std::array<float, kPatchPixels> gx{}, gy{};  ///< its gradients
  Eigen::Matrix3d hessian_inverse = Eigen::Matrix3d::Identity();  ///< inverse-compositional (x, y, offset)
  bool valid = false;                   ///< false when the source patch leaves its image or has no texture
};

/**
 * @brief Makes the warped template of a patch centred at @p source_pixel (level-0 pixel) at @p source_level of
 * @p source, for a level-0 warp @p warp and search level @p level.
 */
void makeWarpedPatch(const Frame& source, int source_level, const Eigen::Vector2d& source_pixel,
                     const Eigen::Matrix2d& warp, int level, WarpedPatch& patch);

/// Zero-mean SSD of the template against the image patch centred at integer pixel (x, y) of @p image.
int zeroMeanSsd(const WarpedPatch& patch, const cv::Mat& image, int x, int y);

/**
 * @brief Searches the FAST corners of @p level within @p radius (that level's pixels) of @p predicted (that
 * level's pixel coordinates) for the best zero-mean SSD below @p max_ssd.
 * @return true with @p found (that level's integer pixel) and @p ssd of the best corner.
 */
bool searchCorners(const WarpedPatch& patch, const PyramidLevel& level, const Eigen::Vector2d& predicted,
                   double radius, int max_ssd, Eigen::Vector2d& found, int& ssd);

/**
 * @brief Inverse-compositional refinement of the patch's position in @p image (that level's pixel
 * coordinates), starting at @p position, with a brightness offset.
 * @return true when it converged (step below 0.03 px within @p iterations) inside the image, with the final mean
 * squared error per pixel in @p mse.
 */
bool refineSubPixel(const WarpedPatch& patch, const cv::Mat& image, Eigen::Vector2d& position, int iterations,
                    double& mse);

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
