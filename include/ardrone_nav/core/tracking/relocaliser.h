/**
 * @file relocaliser.h
 * @brief Recovery after tracking is lost: the frame is recognised among the keyframes by PTAM's small blurry
 * images (zero-mean SSD), then its pose is recovered from ORB matches against the best keyframes' measured points
 * by RANSAC PnP (ViSP's vpPose) and refined by the robust pose optimiser. The tracker then tracks from that pose
 * with a wide search; if that succeeds, tracking resumes on the same map.
 */
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Geometry>

#include "ardrone_nav/core/tracking/camera.h"
#include "ardrone_nav/core/tracking/frame.h"
#include "ardrone_nav/core/tracking/map.h"

namespace ardrone_nav {
namespace core {
namespace tracking {

struct RelocaliserConfig {
  int candidates = 3;             ///< keyframes tried, best small-image matches first
  double max_small_image_ssd = 1.2;  ///< per pixel of the unit-RMS small images; above: not this place
  int min_matches = 15;           ///< ORB matches to try PnP
  int min_inliers = 12;           ///< RANSAC inliers to accept a pose
  double ransac_threshold_px = 3.0;
  int ransac_trials = 300;
  double ratio = 0.8;             ///< Lowe's ratio test on Hamming distances
  int max_hamming = 64;
};

struct RelocalisationResult {
  bool ok = false;
  int keyframe = -1;        ///< id of the keyframe it was recognised against
  double small_image_ssd = 0.0;
  int matches = 0, inliers = 0;
  Eigen::Isometry3d camera_from_world = Eigen::Isometry3d::Identity();
};

class Relocaliser {
 public:
  Relocaliser(const Camera& camera, RelocaliserConfig config = {});
  RelocalisationResult relocalise(const Frame& frame, const MapSnapshot& map) const;

 private:
  Camera camera_;
  RelocaliserConfig config_;
};

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
