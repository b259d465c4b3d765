/**
 * @file frame.h
 * @brief One camera image as the tracker uses it: a 4-level image pyramid built once, FAST corners on every level
 * (non-maximum suppressed, capped per grid cell so that they spread over the image), a row index of the corners
 * for searches in a window, and PTAM's small blurry image for relocalisation.
 *
 * A Frame is immutable once made and shared (std::shared_ptr<const Frame>) between the tracker, the keyframe that
 * keeps it and the mapping thread, so a pyramid is built exactly once per image. Corners are detected per level
 * on first use (thread-safe): a tracked frame that never becomes a keyframe needs no level-0 corners, which are
 * half of a frame's cost.
 */
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <atomic>
#include <mutex>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace ardrone_nav {
namespace core {
namespace tracking {

constexpr int kPyramidLevels = 4;

/// Settings of the pyramid and its corners.
struct FrameConfig {
  /// FAST-9 thresholds per level (grey levels). PTAM uses 10, 15, 15, 10 with FAST-10.
  std::array<int, kPyramidLevels> fast_threshold{{10, 12, 12, 10}};
  /// Grid cell size at level 0 (px, halved per level down to 8) and the most corners kept per cell.
  int grid_cell = 24;
  int max_corners_per_cell = 10;
  /// Size of the small blurry image's long side (px) and its blur (px at that size).
  int small_image_width = 40;
  double small_image_blur = 0.75;
};

/// A FAST corner in one pyramid level (that level's integer pixel coordinates).
struct Corner {
  std::int16_t x = 0;
  std::int16_t y = 0;
  float score = 0.0f;
};

/// One level of the pyramid: the image and its corners, sorted by row then column.
struct PyramidLevel {
  cv::Mat image;                 ///< CV_8UC1, continuous
  std::vector<Corner> corners;   ///< sorted by (y, x)
  std::vector<int> row_start;    ///< corners of row r are [row_start[r], row_start[r + 1]); size rows + 1

  /// Index range of the corners whose row lies in [y0, y1] (clamped to the image).
  void rowsRange(int y0, int y1, int& begin, int& end) const;
};

/// Where a pixel of level L lies at level 0 and back: level L pixel p is level-0 pixel (p + 0.5) * 2^L - 0.5.
inline double levelToZero(double v, int level) { return (v + 0.5) * double(1 << level) - 0.5; }
inline double zeroToLevel(double v, int level) { return (v + 0.5) / double(1 << level) - 0.5; }

class Frame {
 public:
  /**
   * @brief Builds the pyramid, the corners and the small blurry image of a grey image (CV_8UC1; any step). The
   * image is copied into level 0, so the caller's buffer may be reused at once.
   */
  static std::shared_ptr<const Frame> create(const cv::Mat& grey, double time, const FrameConfig& config = {});

  double time() const { return time_; }
  /// Level @p l with its corners (detected now if this is their first use).
  const PyramidLevel& level(int l) const;
  /// Level @p l's image only (no corner detection).
  const cv::Mat& image(int l) const { return levels_[static_cast<std::size_t>(l)].image; }
  /// Whether level @p l's corners were already detected.
  bool hasCorners(int l) const;
  int width() const { return levels_[0].image.cols; }
  int height() const { return levels_[0].image.rows; }
  /// Zero-mean, blurred, CV_32F; its values' RMS normalised to 1 (0 for a uniform image).
  const cv::Mat& smallImage() const { return small_; }
  /// Corners on every level (detecting what is not yet).
  std::size_t cornerCount() const;

 private:
  Frame() = default;
  double time_ = 0.0;
  FrameConfig config_;
  mutable std::array<PyramidLevel, kPyramidLevels> levels_;
  mutable std::array<std::once_flag, kPyramidLevels> detected_;
  mutable std::array<std::atomic<bool>, kPyramidLevels> has_corners_{};
  cv::Mat small_;
};

/// Shi-Tomasi score (the smaller eigenvalue of the structure tensor, per pixel) of a window of half-size
/// @p half around (x, y); 0 near the border.
double shiTomasiScore(const cv::Mat& image, int x, int y, int half = 3);

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
