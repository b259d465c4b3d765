/**
 * @file map_maker.h
 * @brief The mapping thread (PTAM's MapMaker): it owns the Map, takes keyframes from the tracker through a bounded
 * queue, adds new points by epipolar search and triangulation, runs local bundle adjustment over the new keyframe
 * and its nearest neighbours, and, when idle, global adjustment and refinement (measurements of new points in
 * other keyframes), within a CPU budget. It culls points that keep failing and keeps the number of keyframes
 * bounded. After every change it publishes an immutable MapSnapshot for the tracker.
 *
 * The thread is owned by the MapMaker and joined by its destructor; every request from the tracker is a message
 * on its queue, so the tracker never waits for mapping. A synchronous mode runs the same work in the caller's
 * thread, for tests that need a deterministic map.
 */
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "ardrone_nav/core/tracking/bundle_adjuster.h"
#include "ardrone_nav/core/tracking/camera.h"
#include "ardrone_nav/core/tracking/initializer.h"
#include "ardrone_nav/core/tracking/map.h"

namespace ardrone_nav {
namespace core {
namespace tracking {

struct MapMakerConfig {
  bool synchronous = false;          ///< do the work in the caller's thread (tests); no thread is started
  /// After every adjustment, scale the map about the first keyframe (the origin) so that the points the map was made
  /// with keep their depths in it (the median ratio to their first depths is 1): the unit stays what the
  /// initialisation defined (the first view's median depth), while
  /// the adjustments of a young map, made from 1-3 deg of parallax, would otherwise let it wander by tens of %
  /// as keyframes with a wider baseline arrive (the bundle adjustment fixes the first keyframe's pose, not the
  /// scale).
  bool hold_scale = true;
  int max_queue = 3;                 ///< keyframes waiting; more are refused
  int max_keyframes = 80;            ///< beyond this the most redundant keyframe is removed
  int local_window = 5;              ///< keyframes adjusted by local BA: the new one and its nearest (PTAM: 5)
  int max_new_points = 500;          ///< new points per keyframe
  double min_shi_tomasi = 20.0;      ///< corner score for a new point candidate (level 0; halved per level)
  double epipolar_px = 2.0;          ///< distance to the epipolar line (search level px)
  int max_ssd = 64 * 18 * 18;        ///< zero-mean SSD for a match (8x8 patch, 18 grey levels RMS)
  double min_new_point_parallax_deg = 1.0;
  int cull_min_searched = 20;        ///< a point is judged after this many searches by the tracker...
  double cull_min_found_ratio = 0.25;  ///< ...and removed when found in fewer of them
  /// ORB-SLAM's culling of recent points: a point made with keyframe k and still measured by only its two
  /// keyframes when keyframe k + 2 arrives was found by neither the tracker's keyframes nor the refinement: a
  /// wrong match or a wrong depth, removed before it misleads the tracker.
  bool cull_recent = true;
  double idle_cpu_share = 0.20;      ///< mapping's CPU share (of one core, averaged over 10 s) above which idle
                                     ///< work (global BA, refinement) waits
  int global_ba_iterations = 10;
  int refine_points_per_slice = 40;  ///< points re-searched in other keyframes per idle slice
  BundleAdjusterConfig ba;
};

/// What the tracker hands the mapper with a keyframe.
struct KeyFrameCandidate {
  std::shared_ptr<const Frame> frame;
  Eigen::Isometry3d camera_from_world = Eigen::Isometry3d::Identity();
  Vector6d velocity = Vector6d::Zero();
  std::vector<Measurement> measurements;  ///< the map points found in it
};

/// Per-point outcome of the tracker's searches since the last report.
struct PointStatistic {
  int point = -1;
  int searched = 0;
  int found = 0;
};

/// Timings and counts of the mapper, for reports and benchmarks.
struct MappingStats {
  int keyframes_added = 0;
  int keyframes_refused = 0;          ///< queue full
  int keyframes_removed = 0;
  int points_created = 0;
  int points_culled = 0;
  int local_ba_runs = 0, global_ba_runs = 0, global_ba_aborted = 0;
  std::vector<double> insertion_ms;   ///< per keyframe: adding it and its new points (no BA, no descriptors)
  std::vector<double> descriptor_ms;  ///< per keyframe: the relocaliser's ORB descriptors, after the local BA
  std::vector<double> local_ba_ms;
  std::vector<double> global_ba_ms;
  std::vector<int> local_ba_keyframes;  ///< keyframes in the map at each local BA
  std::vector<int> local_ba_points;     ///< points in the map at each local BA
  double cpu_seconds = 0.0;           ///< mapping thread CPU time since start
};

class MapMaker {
 public:
  MapMaker(const Camera& camera, MapMakerConfig config = {});
  ~MapMaker();
  MapMaker(const MapMaker&) = delete;
  MapMaker& operator=(const MapMaker&) = delete;

  /// Builds a new map from an accepted initialisation (replacing any map): the two keyframes, their points,
  /// a bundle adjustment, points on every level by epipolar search. Asynchronous (see snapshot()).
  void initialise(const InitResult& init);
  /// Queues a keyframe; false (and counted) when the queue is full.
  bool addKeyFrame(KeyFrameCandidate candidate);
  void reportStatistics(std::vector<PointStatistic> statistics);
  /// Clears the map (asynchronous; the next snapshot is empty).
  void reset();
  /// Writes the map to @p path (waits for the mapper to finish what it is doing). Empty on success, else why.
  std::string save(const std::string& path);
  /// Replaces the map by the one in @p path. Empty on success, else why (the map is then unchanged).
  std::string load(const std::string& path);

  /// The latest published map (never null; empty before a map exists).
  std::shared_ptr<const MapSnapshot> snapshot() const;
  int queueSize() const;
  /// True while no keyframe waits and the last one is processed.
  bool idle() const;
  /// Waits until the queue is empty and nothing is being processed (tests, tools); false on timeout.
  bool waitIdle(double timeout_seconds) const;
  MappingStats stats() const;
  const Camera& camera() const { return camera_; }

 private:
  using Command = std::function<void()>;
  void post(Command command, bool is_keyframe = false);
  void run();
  void doInitialise(const InitResult& init);
  void doAddKeyFrame(KeyFrameCandidate& candidate);
  void doStatistics(const std::vector<PointStatistic>& statistics);
  bool doIdleWork();
  void publish();
  /// hold_scale: the map scaled about the origin so that the initial points keep their depths in the first keyframe.
  void holdScale();
  /// Per level, the keyframe's corners good enough to seed points (Shi-Tomasi score, index), best first.
  using SeedCorners = std::vector<std::vector<std::pair<double, int>>>;
  SeedCorners seedCorners(const KeyFrame& kf) const;
  /// New points of @p kf against @p other; @p seeds from seedCorners(kf), computed once for all the neighbours.
  int addNewPoints(KeyFrame& kf, const KeyFrame& other, int budget, const SeedCorners& seeds);
  int refinePoints(int budget);
  void computeDescriptors(KeyFrame& kf) const;
  void cullPoints();
  void cullKeyFrames();
  std::set<int> localWindow(const KeyFrame& kf) const;
  bool idleCpuAvailable();

  Camera camera_;
  MapMakerConfig config_;
  BundleAdjuster ba_;

  // Owned by the mapping thread (or the caller in synchronous mode).
  Map map_;
  std::uint64_t version_ = 0;
  double unit_ = 1.0;  ///< MapSnapshot::unit (mapping thread)
  std::vector<std::pair<int, double>> unit_depths_;  ///< hold_scale: the first map's points, their first depths
  bool global_ba_needed_ = false;
  std::deque<int> refine_queue_;  ///< new points to look for in other keyframes
  std::deque<std::pair<double, double>> cpu_samples_;  ///< (wall s, thread cpu s)

  mutable std::mutex mutex_;  ///< guards queue_, snapshot_, stats_, busy_
  mutable std::condition_variable wake_, done_;
  std::deque<std::pair<Command, bool>> queue_;  ///< (work, is a keyframe)
  int queued_keyframes_ = 0;
  bool busy_ = false;
  bool stop_ = false;
  std::atomic<bool> abort_{false};  ///< set when a keyframe arrives: interrupts global adjustment
  std::shared_ptr<const MapSnapshot> snapshot_;
  MappingStats stats_;
  std::thread thread_;
};

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
