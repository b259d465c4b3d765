/**
 * @file initializer.h
 * @brief The map's initialisation from two views, made robust the way ORB-SLAM's initialiser is, where PTAM's
 * produces NaN or hangs on too little parallax.
 *
 * The first keyframe's FAST corners are tracked through the following frames (ViSP's pyramidal KLT,
 * vpKltOpencv). On an attempt, a homography (ViSP's DLT inside a seeded RANSAC) and an essential matrix (OpenCV's
 * five-point RANSAC) are fitted to the same trails and scored by their symmetric transfer errors under a chi-square
 * threshold; the homography is chosen when S_H / (S_H + S_E) > 0.45 (a planar scene or low parallax). The motion
 * of the chosen model is accepted only when one of its decompositions is clearly better than the others and enough
 * points triangulate with enough parallax; otherwise the attempt answers a named reason and the map waits for
 * more motion (or, for some reasons, starts over from a new first keyframe).
 *
 * The accepted map is gravity-aligned (the caller gives the first keyframe's attitude) and scaled so that the
 * median depth of the first keyframe's points is 1. Bundle adjustment of the two views is the caller's job.
 */
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ardrone_nav/core/tracking/camera.h"
#include "ardrone_nav/core/tracking/frame.h"
#include "ardrone_nav/core/tracking/se3.h"

class vpKltOpencv;

namespace ardrone_nav {
namespace core {
namespace tracking {

/// Why an initialisation attempt gave no map.
enum class InitReason {
  None = 0,            ///< no failure (a map was made, or nothing was tried yet)
  BlankView,           ///< too few corners for a first keyframe (a textureless view)
  TrailsLost,          ///< too many feature trails were lost since the first keyframe
  TooLittleMotion,     ///< the trails have barely moved
  PureRotation,        ///< the camera rotated without translating: nothing can be triangulated
  NoModel,             ///< neither a homography nor an essential matrix has a consensus
  TooLittleParallax,   ///< too few points triangulate with enough parallax
  Ambiguous,           ///< two decompositions of the motion fit about equally well
  TimedOut,            ///< too long since the first keyframe without a map
  NotStarted,          ///< explicit mode: finishInit() without startInit()
};

/// A short machine-friendly name of a reason ("too_little_parallax").
const char* initReasonName(InitReason reason);

struct InitializerConfig {
  int min_corners = 100;          ///< level-0 corners needed for a first keyframe
  int max_trails = 1000;          ///< corners tracked from the first keyframe
  int min_trails = 80;            ///< fewer alive trails: start over
  double min_disparity_px = 6.0;  ///< median trail length before an attempt is worth making
  double ransac_threshold_px = 1.5;
  int ransac_iterations = 300;    ///< homography RANSAC iterations
  double homography_ratio = 0.45; ///< S_H / (S_H + S_E) above which the homography is chosen
  double min_parallax_deg = 1.0;  ///< parallax of the min_points-th best triangulated point
  int min_points = 50;            ///< points that must triangulate (with the parallax above)
  double median_parallax_share = 0.75;  ///< the median point's parallax must reach this share of it
  double ambiguity_ratio = 0.75;  ///< the second-best decomposition must keep fewer than this share of the best's
  int max_frames = 300;           ///< frames after the first keyframe before starting over
  /// Pure rotation: the trails are explained by a rotation alone to within this (px, median)...
  double rotation_only_residual_px = 1.0;
  /// ...while they moved at least this much (px, median).
  double rotation_min_disparity_px = 8.0;
  /// deg: with the camera's attitude from the gyros at both frames, trails that a rotation explains are still
  /// taken as translation when that rotation is this far from the measured one (a climb in front of a flat wall
  /// moves the image as a pitch would; the gyros tell them apart). The navdata attitude is good to ~0.1 deg.
  double rotation_prior_tolerance_deg = 0.5;
  std::uint64_t seed = 1;
};

/// One point of an initial map.
struct InitialPoint {
  Eigen::Vector3d position;       ///< world (SLAM) frame
  Eigen::Vector2d pixel_first;    ///< level-0 pixel in the first keyframe (the corner)
  Eigen::Vector2d pixel_second;   ///< level-0 pixel in the second keyframe (the trail's end)
  double parallax_deg = 0.0;
};

/// The outcome of an attempt.
struct InitResult {
  bool ok = false;
  InitReason reason = InitReason::None;
  std::string message;            ///< the reason with its figures, for logs and services
  bool homography_chosen = false; ///< which model made the map
  double score_ratio = 0.0;       ///< S_H / (S_H + S_E)
  std::shared_ptr<const Frame> first, second;
  Eigen::Isometry3d first_from_world = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d second_from_world = Eigen::Isometry3d::Identity();
  /// The camera's motion at the second keyframe (left twist of second_from_world per second), from the frame
  /// before it, when it could be measured.
  bool has_second_velocity = false;
  Vector6d second_velocity = Vector6d::Zero();
  std::vector<InitialPoint> points;
};

class Initializer {
 public:
  Initializer(const Camera& camera, InitializerConfig config = {});
  ~Initializer();
  Initializer(const Initializer&) = delete;
  Initializer& operator=(const Initializer&) = delete;

  /**
   * @brief Takes @p frame as the first keyframe. @p gravity_from_camera is the camera's orientation in any
   * frame whose z axis points up (its yaw does not matter).
   * @return false with InitReason::BlankView in @p why when the frame has too few corners.
   */
  bool start(const std::shared_ptr<const Frame>& frame, const Eigen::Matrix3d& gravity_from_camera,
             InitResult* why = nullptr);
  /// The camera's attitude (world <- camera, any fixed world frame, e.g. the estimator's) at the frame last given
  /// to start() or track(), from the gyros: the relative rotation it implies tells a translation from a rotation
  /// that moves the image alike. Call after start() / track(); a frame without one clears it.
  void setAttitude(const Eigen::Matrix3d* world_from_camera);
  bool started() const { return first_ != nullptr; }
  void reset();
  /// Tracks the trails into @p frame; returns the number still alive.
  int track(const std::shared_ptr<const Frame>& frame);
  /// Frames tracked since start().
  int framesSinceStart() const { return frames_; }
  /// Median trail length (px) at the last track().
  double medianDisparity() const { return median_disparity_; }
  /// Tries to make a map from the first keyframe and the last tracked frame. @p min_parallax_deg (when > 0)
  /// replaces the configured parallax the map needs.
  InitResult attempt(double min_parallax_deg = 0.0);
  const std::shared_ptr<const Frame>& first() const { return first_; }

 private:
  Camera camera_;
  InitializerConfig config_;
  std::unique_ptr<vpKltOpencv> klt_;
  std::shared_ptr<const Frame> first_, last_;
  Eigen::Matrix3d gravity_from_camera_ = Eigen::Matrix3d::Identity();
  bool first_attitude_valid_ = false, last_attitude_valid_ = false;
  Eigen::Matrix3d first_attitude_ = Eigen::Matrix3d::Identity(), last_attitude_ = Eigen::Matrix3d::Identity();
  std::vector<Eigen::Vector2d> start_pixels_;  ///< by trail id
  std::vector<Eigen::Vector2d> previous_pixels_;  ///< by trail id, in the frame before the last (x < 0: none)
  double previous_time_ = 0.0;
  std::vector<int> alive_ids_;
  std::vector<Eigen::Vector2d> alive_pixels_;
  int frames_ = 0;
  double median_disparity_ = 0.0;
  std::uint64_t attempts_ = 0;
};

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
