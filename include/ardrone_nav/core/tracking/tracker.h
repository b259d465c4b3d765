/**
 * @file tracker.h
 * @brief The visual tracker: PTAM-style keyframe SLAM on a monocular camera, ROS-free.
 *
 * Per frame (track()): the pyramid is built once, corners lazily per level (Frame); without a map the Initializer
 * runs; with one, the map's points are projected with the pose prior (the caller's, e.g. the state estimator's
 * prediction at the image's capture time, or a decaying constant-velocity model), searched coarse-to-fine with warped
 * patches (a coarse stage at the two coarsest levels with a wide radius when the motion is large, then a fine stage
 * on up to max_points, 1100), and the pose is found by robust Gauss-Newton with a rolling-shutter projection. The
 * found/searched share gives the state GOOD / DODGY / LOST; a LOST frame is relocalised against the keyframes.
 * Keyframes go to the mapping thread (MapMaker), which the tracker owns; tracking never waits for it.
 *
 * Frames: the SLAM map has its z axis up (gravity from the caller's attitude at the first keyframe), its origin at
 * the first keyframe's camera, and the median depth of the first keyframe's points is 1. Poses are world (SLAM)
 * <- camera optical frame (z forward, x right, y down).
 *
 * Threads: track() runs on the caller's tracking thread; startInit(), finishInit(), reset(), saveMap() and
 * loadMap() may be called from any thread (saveMap and loadMap do not hold the tracker's lock while the mapper
 * works).
 */
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include "ardrone_nav/core/tracking/camera.h"
#include "ardrone_nav/core/tracking/frame.h"
#include "ardrone_nav/core/tracking/initializer.h"
#include "ardrone_nav/core/tracking/map_maker.h"
#include "ardrone_nav/core/tracking/patch.h"
#include "ardrone_nav/core/tracking/pose_optimizer.h"
#include "ardrone_nav/core/tracking/relocaliser.h"

namespace ardrone_nav {
namespace core {
namespace tracking {

/// The tracker's state for a frame (the values of ardrone_nav/TrackerState).
enum class TrackingState : std::uint8_t { Initializing = 0, Good = 1, Dodgy = 2, Lost = 3 };
const char* toString(TrackingState state);

enum class InitMode {
  Automatic,  ///< the second keyframe as soon as the parallax suffices (tracker_eval)
  Explicit,   ///< the map completes only at finishInit() after startInit() (tum_ardrone's autoInit)
};

struct TrackerConfig {
  InitMode init_mode = InitMode::Automatic;
  /// Automatic mode waits for this much parallax (deg), which makes a better first map than the 1 deg an
  /// explicit finishInit accepts; it settles for init.min_parallax_deg once the motion has stalled (the trails
  /// grew by less than 5 % over the last 10 frames). 6 deg made the fast flight's map better (ATE median over 4
  /// renders 110 -> 21 mm) but came too late for flights that start slowly (docs/tracker.md, "Known limits").
  double auto_init_parallax_deg = 2.0;
  FrameConfig frame;
  InitializerConfig init;
  MapMakerConfig mapping;
  RelocaliserConfig relocaliser;
  PoseOptimizerConfig pose;
  /// s, rolling-shutter readout of the camera, first to last row (0: global shutter). The AR.Drone 2.0's front
  /// camera: ~0.040 s.
  double readout_time = 0.0;
  /// rad/s: under a rolling shutter and without a motion model (after a relocalisation or a new map) the frame's
  /// rate of turn is estimated with its pose from the rows' skew, with the last rate as a prior of this sigma.
  double rate_sigma_unknown = 5.0;

  int max_points = 1100;          ///< points searched in the fine stage
  int coarse_points = 60;         ///< points searched in the coarse stage
  int coarse_min_level = 2;       ///< the coarse stage uses points found at this level or coarser
  double coarse_radius = 8.0;     ///< px at the search level
  double coarse_motion_px = 10.0; ///< predicted image motion above which the coarse stage runs
  double fine_radius = 5.0;       ///< px at the search level, after the coarse stage...
  double fine_radius_no_coarse = 6.0;  ///< ...or without it
  int fine_first_pass = 150;      ///< points of the fine stage's first pass (one level up), which corrects the prior
  int max_ssd = 64 * 20 * 20;     ///< zero-mean SSD to accept a corner (8x8 patch, 20 grey levels RMS)
  double max_refined_mse = 14.0 * 14.0;  ///< after sub-pixel refinement, per pixel...
  double max_relative_mse = 0.3;  ///< ...or this share of the template's variance, if larger
  double velocity_decay = 0.9;    ///< constant-velocity prior decay per frame (PTAM)

  double good_share = 0.30;       ///< inliers / searched for GOOD (PTAM: 0.3)
  double lost_share = 0.13;       ///< below: a lost frame (PTAM: 0.13 of the coarse stage)
  int min_inliers = 20;           ///< fewer inliers: a lost frame
  int lost_frames = 3;            ///< consecutive lost frames before the state is LOST

  double keyframe_min_interval = 0.25;  ///< s (tum_ardrone: 0.5 s; shorter is measurably better here)
  /// s: the shorter interval allowed when the view changes fast (a turn), where waiting would run out of map
  double keyframe_min_interval_view_change = 0.15;
  double keyframe_distance = 0.05;   ///< x the median scene depth (tum_ardrone: 0.075)
  double keyframe_metric_distance = 0.4;  ///< m, once the metric scale is known (tum_ardrone)
  double keyframe_view_change = 0.6;    ///< a keyframe when inliers fall below this share of the last keyframe's
  int statistics_every = 15;            ///< frames between point statistics sent to the mapper
};

/// What the caller knows at a frame.
struct TrackInput {
  /// A pose prior in the SLAM frame (world <- camera) at the image's capture time; else constant velocity.
  bool has_prior = false;
  Eigen::Isometry3d world_from_camera_prior = Eigen::Isometry3d::Identity();
  /// Without a full prior: the camera's orientation in the SLAM frame (world <- camera) from the caller's attitude
  /// (gyros) while the map's scale and place are unknown; the position then moves with the constant-velocity model.
  bool has_rotation_prior = false;
  Eigen::Matrix3d world_from_camera_rotation = Eigen::Matrix3d::Identity();
  /// The camera's attitude in a gravity-aligned frame (any yaw), averaged over >= 1 s; needed for the first
  /// keyframe (without it the camera is taken to look horizontally with image rows level).
  bool has_gravity = false;
  Eigen::Matrix3d gravity_from_camera = Eigen::Matrix3d::Identity();
  /// The camera's attitude at this frame (world <- camera, in any fixed world frame, e.g. the estimator's), from
  /// the gyros: while initialising, the relative rotation between the two keyframes tells a climb in front of a
  /// flat wall from a pitch (InitializerConfig::rotation_prior_tolerance_deg).
  bool has_attitude = false;
  Eigen::Matrix3d attitude_from_camera = Eigen::Matrix3d::Identity();
  /// Metres per SLAM unit once the estimator knows the scale (0: unknown): the metric keyframe distance.
  double metric_scale = 0.0;
  /// Fill TrackResult::features (the debug image): only when someone looks.
  bool collect_features = false;
};

/// A map point measured in a frame (the debug image).
struct TrackedFeature {
  Eigen::Vector2f pixel = Eigen::Vector2f::Zero();  ///< level-0 pixel (distorted image)
  int level = 0;                                    ///< pyramid level it was found at
  bool inlier = false;                              ///< kept by the robust pose
};

/// Wall-time of each stage of one frame (ms).
struct FrameTimings {
  double frame = 0.0;     ///< pyramid and corners
  double init = 0.0;      ///< trails and attempts while initialising
  double relocalise = 0.0;
  double project = 0.0;   ///< visibility and warps
  double coarse = 0.0;    ///< coarse stage (search and pose)
  double search = 0.0;    ///< fine stage: the first pass and the patch search
  double pose = 0.0;      ///< fine stage: the pose (with the rolling-shutter pass)
  double total = 0.0;
};

struct TrackResult {
  TrackingState state = TrackingState::Initializing;
  double time = 0.0;
  bool pose_valid = false;   ///< the pose below is the frame's: always when GOOD; DODGY may also mean untracked
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  /// Covariance of the camera's position (m^2 in SLAM units, world axes) and orientation (rad^2, rotations about the
  /// world axes): the order of geometry_msgs/PoseWithCovariance.
  Matrix6d covariance = Matrix6d::Identity();
  int searched = 0, found = 0, inliers = 0;
  int coarse_searched = 0, coarse_found = 0;
  bool coarse_stage = false;
  int keyframes = 0, map_points = 0;
  double mean_depth = 0.0;   ///< median depth of the inliers (SLAM units)
  bool keyframe_added = false;
  bool relocalised = false;  ///< this frame recovered from LOST
  bool map_created = false;  ///< this frame completed the initialisation...
  double map_first_time = 0.0, map_second_time = 0.0;  ///< ...from the frames of these times
  InitReason init_reason = InitReason::None;  ///< while initialising: why there is no map yet
  std::string init_message;
  int mapping_queue = 0;
  FrameTimings timings;
  std::vector<TrackedFeature> features;  ///< with TrackInput::collect_features: the points measured (fine stage)
};

/// Counters since construction or reset().
struct TrackerCounters {
  int frames = 0;
  int good = 0, dodgy = 0, lost = 0, initializing = 0;
  int relocalisations = 0;
  int keyframes_sent = 0;
  int init_retries = 0;                 ///< first keyframes taken again
  std::vector<std::string> init_retry_reasons;  ///< the reason of each retry
};

class Tracker {
 public:
  Tracker(const Camera& camera, TrackerConfig config = {});
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  /// Tracks one grey image (CV_8UC1) taken at @p time (s; the middle row's time for a rolling shutter).
  TrackResult track(const cv::Mat& grey, double time, const TrackInput& input = {});

  /// Drops the map and starts over (INITIALIZING).
  void reset();
  /// Explicit mode: the next frame becomes the first keyframe (a map in place is dropped).
  void startInit();
  /// Explicit mode: completes the map with the last tracked frame, or answers why not (the state stays
  /// INITIALIZING and the first keyframe is kept, so that a later call may succeed).
  InitResult finishInit();

  std::string saveMap(const std::string& path);
  /// Replaces the map; the tracker is then LOST until it relocalises on the loaded map.
  std::string loadMap(const std::string& path);

  /// Live tuning: takes from @p config the values read per frame (max_points, the search radii, good_share,
  /// lost_share, min_inliers, lost_frames and the keyframe_* rules; the rest is fixed at construction). Returns
  /// an error naming the first bad value and changes nothing, or "" when applied.
  std::string setThresholds(const TrackerConfig& config);

  std::shared_ptr<const MapSnapshot> map() const { return mapper_.snapshot(); }
  MappingStats mappingStats() const { return mapper_.stats(); }
  TrackerCounters counters() const;
  /// Waits until the mapper has processed everything queued (tools and tests).
  bool waitForMapping(double timeout_seconds) { return mapper_.waitIdle(timeout_seconds); }
  const Camera& camera() const { return camera_; }
  const TrackerConfig& config() const { return config_; }

 private:
  struct CachedPatch {
    std::uint32_t version = 0;
    std::uint64_t last_used = 0;
    WarpedPatch patch;
  };
  struct Candidate {
    const PointView* point = nullptr;
    Eigen::Vector2d predicted;  ///< level-0 pixel
    Eigen::Matrix2d warp;
    int level = 0;              ///< search level in the frame
    int source_level = 0;       ///< level of the source keyframe the template is taken from
  };
  struct Found {
    const PointView* point = nullptr;
    Eigen::Vector2d pixel;      ///< level-0
    int level = 0;
  };

  struct FineResult {
    std::vector<Found> found;
    int searched = 0;
    PoseResult pose;
    bool has_velocity = false;
    Vector6d velocity = Vector6d::Zero();  ///< the motion the rolling-shutter pass measured
    double search_ms = 0.0, pose_ms = 0.0;  ///< the first pass and the search; the final pose
  };

  TrackResult trackFrame(const std::shared_ptr<const Frame>& frame, const TrackInput& input);
  void initialiseStep(const std::shared_ptr<const Frame>& frame, const TrackInput& input, TrackResult& result);
  bool trackMap(const Frame& frame, const MapSnapshot& map, Eigen::Isometry3d prior, bool force_coarse,
                TrackResult& result);
  void project(const Frame& frame, const MapSnapshot& map, const Eigen::Isometry3d& T, const Vector6d& velocity,
               std::vector<Candidate>& out);
  void reproject(const Eigen::Isometry3d& T, const Vector6d& velocity, int height,
                 std::vector<Candidate>& candidates) const;
  /// Searches the candidates' patches; @p record counts them in the point statistics sent to the mapper.
  int search(const Frame& frame, const MapSnapshot& map, std::vector<Candidate>& candidates, double radius,
             std::vector<Found>& found, bool fallback_refine, bool record);
  /// The fine stage from pose @p T: a first pass one level up, then every candidate, then the pose.
  FineResult fineStage(const Frame& frame, const MapSnapshot& map, Eigen::Isometry3d T,
                       std::vector<Candidate> candidates, double radius, bool record);
  PoseResult solvePose(const std::vector<Found>& found, const Eigen::Isometry3d& T, const Vector6d& velocity,
                       int iterations = 0, double rate_sigma = 0.0) const;
  const WarpedPatch* patchFor(const MapSnapshot& map, const Candidate& c);
  void maybeAddKeyFrame(const std::shared_ptr<const Frame>& frame, const MapSnapshot& map, const TrackInput& input,
                        TrackResult& result);
  void sendStatistics(bool force);
  void clearTracking();
  Matrix6d worldCovariance(const Eigen::Isometry3d& camera_from_world, const Matrix6d& covariance) const;

  Camera camera_;
  TrackerConfig config_;
  MapMaker mapper_;
  Initializer initializer_;
  Relocaliser relocaliser_;

  mutable std::mutex mutex_;  ///< one frame or one API call at a time
  // Tracking state (under mutex_).
  TrackingState state_ = TrackingState::Initializing;
  bool map_pending_ = false;       ///< an initialisation was handed to the mapper, its map not published yet
  bool start_requested_ = false;   ///< explicit mode: take the next frame as the first keyframe
  bool have_pose_ = false;
  Eigen::Isometry3d last_pose_ = Eigen::Isometry3d::Identity();  ///< camera_from_world of the last tracked frame
  double last_time_ = 0.0;
  double last_mean_depth_ = 1.0;
  Vector6d velocity_ = Vector6d::Zero();  ///< left twist of camera_from_world per second
  bool have_prior_ = false;
  Eigen::Isometry3d last_prior_ = Eigen::Isometry3d::Identity();
  double last_prior_time_ = 0.0;
  int lost_streak_ = 0;
  bool just_relocalised_ = false;
  double last_keyframe_time_ = -1e9;
  int last_keyframe_inliers_ = 0;
  std::uint64_t frame_counter_ = 0;
  std::uint64_t last_snapshot_version_ = 0;
  double last_unit_ = 1.0;  ///< MapSnapshot::unit of the map the pose above is in
  std::unordered_map<std::int64_t, CachedPatch> patches_;
  std::vector<Found> last_found_;       ///< the last tracked frame's measurements (for its keyframe)
  std::vector<double> last_weights_;
  bool collect_features_ = false;       ///< this frame's TrackInput::collect_features
  std::unordered_map<int, PointStatistic> statistics_;
  int frames_since_statistics_ = 0;
  std::vector<double> init_disparity_;  ///< automatic mode: median trail length per frame since the first keyframe
  InitReason last_init_reason_ = InitReason::None;
  std::string last_init_message_;
  TrackerCounters counters_;
};

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
