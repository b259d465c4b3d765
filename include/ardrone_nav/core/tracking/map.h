/**
 * @file map.h
 * @brief The SLAM map: keyframes (a shared Frame, a pose, the measurements of map points in it) and map points
 * (a position, a surface normal, the keyframe and pyramid level their patch comes from).
 *
 * Ownership and threads: the mapping thread (MapMaker) owns the one mutable Map and is the only code that changes
 * it. The tracking thread reads immutable MapSnapshots that the mapper publishes after every change, so tracking
 * never takes a lock that mapping holds for longer than a pointer swap.
 *
 * Frames: poses are `camera_from_world` (world = the SLAM map frame, z up, units of the map's scale: the mean
 * depth of the first keyframe's points is 1); the camera frame is the optical one (z forward, x right, y down).
 */
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include "ardrone_nav/core/tracking/frame.h"
#include "ardrone_nav/core/tracking/se3.h"

namespace ardrone_nav {
namespace core {
namespace tracking {

/// A map point seen in a keyframe.
struct Measurement {
  int point = -1;             ///< MapPoint id
  Eigen::Vector2d pixel;      ///< level-0 pixel (distorted image), sub-pixel
  Eigen::Vector2d normalised; ///< the same, undistorted normalised coordinates
  int level = 0;              ///< pyramid level it was found at (its noise is 2^level px)
};

/// What relocalisation needs of a keyframe: binary descriptors of its measurements.
struct KeyFrameDescriptors {
  cv::Mat descriptors;                     ///< one row per measurement that has a descriptor (CV_8U, ORB)
  std::vector<int> points;                 ///< the map point of each row
};

struct KeyFrame {
  int id = -1;
  std::shared_ptr<const Frame> frame;
  Eigen::Isometry3d camera_from_world = Eigen::Isometry3d::Identity();
  /// The camera's motion at the keyframe's time (left twist of camera_from_world per second), for rolling shutter.
  Vector6d velocity = Vector6d::Zero();
  bool fixed = false;  ///< the first keyframe: never moved by an adjustment (it holds the gauge)
  std::vector<Measurement> measurements;
  std::shared_ptr<const KeyFrameDescriptors> descriptors;
  double mean_depth = 1.0;  ///< median depth of its measured points (SLAM units)
  double time() const { return frame ? frame->time() : 0.0; }
  Eigen::Vector3d centre() const { return camera_from_world.inverse().translation(); }
};

struct MapPoint {
  int id = -1;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit, towards the source camera when created
  int source_keyframe = -1;                           ///< KeyFrame id its patch is taken from
  int created_with = -1;          ///< id of the newest keyframe when the point was made (-1: loaded or initial)
  int source_level = 0;
  Eigen::Vector2d source_pixel = Eigen::Vector2d::Zero();  ///< patch centre, level-0 pixel of the source keyframe
  std::uint32_t version = 0;     ///< bumped when the source (patch) changes
  int searched = 0, found = 0;   ///< tracker statistics (frames it was searched in / found in)
  int outlier_count = 0;         ///< times bundle adjustment found it an outlier
  std::vector<int> observers;    ///< KeyFrame ids that measure it
};

/// The mapping thread's map. Not thread-safe: one owner.
class Map {
 public:
  std::vector<std::unique_ptr<KeyFrame>> keyframes;  ///< in insertion order
  std::unordered_map<int, MapPoint> points;
  int next_keyframe_id = 0;
  int next_point_id = 0;

  KeyFrame* keyframe(int id);
  const KeyFrame* keyframe(int id) const;
  MapPoint* point(int id);
  /// Adds a measurement of point @p m.point to keyframe @p kf (and the keyframe to the point's observers).
  void addMeasurement(KeyFrame& kf, const Measurement& m);
  /// Removes the point and every measurement of it.
  void removePoint(int id);
  /// Removes a keyframe and its measurements; points it was the source of get a new source among their other
  /// observers, points left with fewer than two observers are removed. Never removes the fixed keyframe.
  void removeKeyFrame(int id);
  /// Recomputes kf.mean_depth from its measurements.
  void updateMeanDepth(KeyFrame& kf) const;
  void clear();
};

/// A read-only copy of what the tracker needs of a point.
struct PointView {
  int id = -1;
  Eigen::Vector3d position;
  Eigen::Vector3d normal;
  int source_index = -1;  ///< index of the source keyframe in MapSnapshot::keyframes
  int source_level = 0;
  Eigen::Vector2d source_pixel;
  std::uint32_t version = 0;
};

/// A read-only copy of what the tracker needs of a keyframe.
struct KeyFrameView {
  int id = -1;
  std::shared_ptr<const Frame> frame;
  Eigen::Isometry3d camera_from_world = Eigen::Isometry3d::Identity();
  std::shared_ptr<const KeyFrameDescriptors> descriptors;
  double mean_depth = 1.0;
  Vector6d velocity = Vector6d::Zero();  ///< the camera's motion when it was taken (as KeyFrame::velocity)
};

/// An immutable state of the map, published by the mapper.
struct MapSnapshot {
  std::uint64_t version = 0;
  /// The product of the scale changes MapMakerConfig::hold_scale made since the map was made: a pose the tracker
  /// holds from an older snapshot is brought to this one's unit by the ratio of the two.
  double unit = 1.0;
  std::vector<KeyFrameView> keyframes;
  std::vector<PointView> points;
  /// Index in keyframes of every keyframe id.
  std::unordered_map<int, int> keyframe_index;

  static std::shared_ptr<const MapSnapshot> of(const Map& map, std::uint64_t version, double unit = 1.0);
};

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
