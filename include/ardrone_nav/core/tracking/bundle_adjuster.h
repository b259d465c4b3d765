/**
 * @file bundle_adjuster.h
 * @brief Bundle adjustment of keyframe poses and map points with Ceres: the reprojection error of every
 * measurement (in units of its level's noise, rolling shutter included), a Huber loss, the Schur complement on the
 * cameras, and an abort flag checked after every iteration so that a waiting keyframe interrupts a long
 * adjustment.
 *
 * Poses are parametrised by a left perturbation on SE(3) (a Ceres Manifold of ambient size 7: translation and
 * quaternion), points by their three coordinates. The first keyframe is always fixed and the distance from it to
 * the oldest other keyframe is held: together they hold the gauge (position, orientation and scale). Under a
 * rolling shutter every measurement is projected at its row's time with its keyframe's velocity.
 */
#pragma once

#include <atomic>
#include <set>

#include "ardrone_nav/core/tracking/camera.h"
#include "ardrone_nav/core/tracking/map.h"

namespace ardrone_nav {
namespace core {
namespace tracking {

struct BundleAdjusterConfig {
  int max_iterations = 12;
  double huber = 2.45;            ///< Huber threshold in units of the measurement noise (sqrt of chi2 2-dof 95 %)
  double outlier_chi2 = 16.0;     ///< after the adjustment, measurements above this squared error are removed
  double readout_time = 0.0;      ///< s, rolling-shutter readout of the camera (0: global shutter)
  double max_seconds = 1.0;       ///< wall-time limit of one adjustment
};

struct BundleAdjustmentResult {
  bool ran = false;
  bool aborted = false;
  bool converged = false;
  int iterations = 0;
  int keyframes_adjusted = 0;
  int keyframes_fixed = 0;
  int points_adjusted = 0;
  int measurements = 0;
  int outliers_removed = 0;
  double initial_cost = 0.0, final_cost = 0.0;
  double ms = 0.0;
};

/// The row-time of a level-0 pixel row for a camera whose rows are read out over @p readout_time, relative to the
/// middle row (the frame's time).
inline double rowTime(double row, int height, double readout_time) {
  return readout_time == 0.0 ? 0.0 : (row / double(height - 1) - 0.5) * readout_time;
}

class BundleAdjuster {
 public:
  BundleAdjuster(const Camera& camera, BundleAdjusterConfig config = {});

  /**
   * @brief Adjusts the keyframes @p adjustable (ids) and every point they measure; other keyframes that measure
   * those points hold them as fixed constraints. The fixed first keyframe is never adjusted. Measurements that end
   * as outliers are removed from the map (and points left with fewer than two measurements).
   * @param abort when set during the adjustment, it stops after the current iteration (the map then holds the
   * best state reached).
   */
  BundleAdjustmentResult adjust(Map& map, const std::set<int>& adjustable, const std::atomic<bool>* abort = nullptr);

  const BundleAdjusterConfig& config() const { return config_; }
  void setConfig(const BundleAdjusterConfig& config) { config_ = config; }

 private:
  Camera camera_;
  BundleAdjusterConfig config_;
};

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
