// The map: adding measurements, removing points and keyframes (new sources for the points of a removed keyframe,
// points left with fewer than two observers removed, the fixed keyframe kept), mean depths, and the read-only
// snapshots the tracker reads.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include <opencv2/core.hpp>

#include "ardrone_nav/core/tracking/map.h"

using namespace ardrone_nav::core::tracking;

namespace {

Measurement measurement(int point, double x, double y, int level) {
  Measurement m;
  m.point = point;
  m.pixel = Eigen::Vector2d(x, y);
  m.normalised = Eigen::Vector2d((x - 320.0) / 570.0, (y - 180.0) / 570.0);
  m.level = level;
  return m;
}

KeyFrame& addKeyFrame(Map& map, bool fixed = false) {
  auto kf = std::make_unique<KeyFrame>();
  kf->id = map.next_keyframe_id++;
  kf->fixed = fixed;
  kf->camera_from_world.translation() = Eigen::Vector3d(-0.2 * kf->id, 0.0, 0.0);
  kf->frame = Frame::create(cv::Mat(48, 64, CV_8UC1, cv::Scalar(kf->id * 10)), 0.5 * kf->id);
  map.keyframes.push_back(std::move(kf));
  return *map.keyframes.back();
}

int addPoint(Map& map, const Eigen::Vector3d& position, int source) {
  MapPoint p;
  p.id = map.next_point_id++;
  p.position = position;
  p.source_keyframe = source;
  map.points.emplace(p.id, p);
  return p.id;
}

// Four keyframes (0 fixed) and five points:
//   A: source 1, seen by 1 (level 1), 2 (level 2), 3 (level 0)    -> new source 3 when 1 goes
//   B: source 1, seen by 1, 2                                       -> removed when 1 goes
//   C: source 0, seen by 0, 1, 2                                    -> stays, source unchanged
//   D: source 2, seen by 2, 3                                       -> untouched
//   E: source 1, seen by 1 (level 0), 2 (level 1), 3 (level 1)     -> new source 2 (the first of the finest)
struct TestMap {
  Map map;
  int a, b, c, d, e;
};

TestMap makeTestMap() {
  TestMap t;
  Map& m = t.map;
  for (int k = 0; k < 4; ++k) addKeyFrame(m, k == 0);
  t.a = addPoint(m, {0.1, 0.0, 2.0}, 1);
  t.b = addPoint(m, {0.2, 0.1, 3.0}, 1);
  t.c = addPoint(m, {-0.3, 0.2, 4.0}, 0);
  t.d = addPoint(m, {0.0, -0.2, 5.0}, 2);
  t.e = addPoint(m, {0.5, 0.5, 6.0}, 1);
  auto kf = [&](int id) -> KeyFrame& { return *m.keyframe(id); };
  m.addMeasurement(kf(1), measurement(t.a, 100.5, 50.25, 1));
  m.addMeasurement(kf(2), measurement(t.a, 110.0, 52.0, 2));
  m.addMeasurement(kf(3), measurement(t.a, 120.75, 54.5, 0));
  m.addMeasurement(kf(1), measurement(t.b, 200.0, 100.0, 0));
  m.addMeasurement(kf(2), measurement(t.b, 210.0, 101.0, 0));
  m.addMeasurement(kf(0), measurement(t.c, 300.0, 150.0, 0));
  m.addMeasurement(kf(1), measurement(t.c, 305.0, 151.0, 0));
  m.addMeasurement(kf(2), measurement(t.c, 310.0, 152.0, 0));
  m.addMeasurement(kf(2), measurement(t.d, 400.0, 200.0, 0));
  m.addMeasurement(kf(3), measurement(t.d, 405.0, 201.0, 1));
  m.addMeasurement(kf(1), measurement(t.e, 500.0, 250.0, 0));
  m.addMeasurement(kf(2), measurement(t.e, 505.0, 251.0, 1));
  m.addMeasurement(kf(3), measurement(t.e, 510.0, 252.0, 1));
  for (auto& [id, p] : m.points) {
    for (const Measurement& me : kf(p.source_keyframe).measurements)
      if (me.point == id) {
        p.source_pixel = me.pixel;
        p.source_level = me.level;
      }
  }
  return t;
}

bool measures(const Map& map, int kf, int point) {
  const KeyFrame* k = map.keyframe(kf);
  return k != nullptr && std::any_of(k->measurements.begin(), k->measurements.end(),
                                     [point](const Measurement& m) { return m.point == point; });
}

// Every measurement's point exists and lists its keyframe; every observer measures the point.
void expectConsistent(const Map& map) {
  for (const auto& kf : map.keyframes) {
    for (const Measurement& m : kf->measurements) {
      const auto it = map.points.find(m.point);
      ASSERT_NE(it, map.points.end()) << "keyframe " << kf->id << " measures the removed point " << m.point;
      EXPECT_EQ(std::count(it->second.observers.begin(), it->second.observers.end(), kf->id), 1);
    }
  }
  for (const auto& [id, p] : map.points) {
    for (int o : p.observers) EXPECT_TRUE(measures(map, o, id)) << "point " << id << " observer " << o;
    EXPECT_NE(map.keyframe(p.source_keyframe), nullptr) << "point " << id;
  }
}

}  // namespace

TEST(Map, AddMeasurementKeepsObserversInStep) {
  TestMap t = makeTestMap();
  expectConsistent(t.map);
  EXPECT_EQ(t.map.points.at(t.a).observers, (std::vector<int>{1, 2, 3}));
  // The same point twice in one keyframe, or an unknown point: ignored.
  KeyFrame& kf1 = *t.map.keyframe(1);
  const std::size_t before = kf1.measurements.size();
  t.map.addMeasurement(kf1, measurement(t.a, 1.0, 1.0, 0));
  t.map.addMeasurement(kf1, measurement(999, 1.0, 1.0, 0));
  EXPECT_EQ(kf1.measurements.size(), before);
  EXPECT_EQ(t.map.points.at(t.a).observers.size(), 3u);
  EXPECT_EQ(t.map.keyframe(7), nullptr);
  EXPECT_EQ(t.map.point(999), nullptr);
  const Map& const_map = t.map;
  EXPECT_EQ(const_map.keyframe(2), t.map.keyframe(2));
}

TEST(Map, RemovePointRemovesItsMeasurements) {
  TestMap t = makeTestMap();
  t.map.removePoint(t.c);
  EXPECT_EQ(t.map.point(t.c), nullptr);
  for (int k : {0, 1, 2}) EXPECT_FALSE(measures(t.map, k, t.c)) << k;
  EXPECT_EQ(t.map.keyframe(0)->measurements.size(), 0u);
  EXPECT_EQ(t.map.keyframe(1)->measurements.size(), 3u);
  EXPECT_EQ(t.map.points.size(), 4u);
  expectConsistent(t.map);
  t.map.removePoint(t.c);  // again, and an unknown id: nothing happens
  t.map.removePoint(12345);
  EXPECT_EQ(t.map.points.size(), 4u);
}

TEST(Map, RemoveKeyFrameReassignsSourcesAndDropsOrphans) {
  TestMap t = makeTestMap();
  Map& m = t.map;
  const Eigen::Vector2d a_in_3 = m.keyframe(3)->measurements.front().pixel;
  m.removeKeyFrame(1);
  ASSERT_EQ(m.keyframes.size(), 3u);
  EXPECT_EQ(m.keyframe(1), nullptr);
  EXPECT_EQ(m.keyframes[0]->id, 0);  // order kept
  EXPECT_EQ(m.keyframes[1]->id, 2);
  EXPECT_EQ(m.keyframes[2]->id, 3);
  // A: its patch now comes from keyframe 3, where it was measured at the finest level.
  const MapPoint* a = m.point(t.a);
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->source_keyframe, 3);
  EXPECT_EQ(a->source_level, 0);
  EXPECT_EQ(a->source_pixel, a_in_3);
  EXPECT_EQ(a->version, 1u);
  EXPECT_EQ(a->observers, (std::vector<int>{2, 3}));
  // B: one observer left, so it goes, with its measurement in keyframe 2.
  EXPECT_EQ(m.point(t.b), nullptr);
  EXPECT_FALSE(measures(m, 2, t.b));
  // C: its source stays; only the observer is gone.
  const MapPoint* c = m.point(t.c);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->source_keyframe, 0);
  EXPECT_EQ(c->version, 0u);
  EXPECT_EQ(c->observers, (std::vector<int>{0, 2}));
  // D: untouched.
  EXPECT_EQ(m.point(t.d)->observers, (std::vector<int>{2, 3}));
  EXPECT_EQ(m.point(t.d)->version, 0u);
  // E: keyframes 2 and 3 both measured it at level 1: the first of them.
  EXPECT_EQ(m.point(t.e)->source_keyframe, 2);
  EXPECT_EQ(m.point(t.e)->source_level, 1);
  expectConsistent(m);

  // The fixed keyframe is never removed; an unknown id changes nothing.
  m.removeKeyFrame(0);
  m.removeKeyFrame(42);
  EXPECT_EQ(m.keyframes.size(), 3u);
  EXPECT_NE(m.keyframe(0), nullptr);
  EXPECT_EQ(m.points.size(), 4u);

  // Removing keyframe 2 leaves every point with one observer: all go, and nothing measures them.
  m.removeKeyFrame(2);
  EXPECT_EQ(m.keyframes.size(), 2u);
  EXPECT_TRUE(m.points.empty());
  for (const auto& kf : m.keyframes) EXPECT_TRUE(kf->measurements.empty()) << kf->id;
}

TEST(Map, UpdateMeanDepthIsTheMedianDepthInFront) {
  TestMap t = makeTestMap();
  KeyFrame& kf2 = *t.map.keyframe(2);  // sees A, B, C, D, E at depths 2, 3, 4, 5, 6 (it is translated in x only)
  t.map.updateMeanDepth(kf2);
  EXPECT_DOUBLE_EQ(kf2.mean_depth, 4.0);
  // Points behind the camera do not count.
  t.map.point(t.e)->position.z() = -6.0;
  t.map.point(t.d)->position.z() = -5.0;
  t.map.updateMeanDepth(kf2);
  EXPECT_DOUBLE_EQ(kf2.mean_depth, 3.0);
  // No point in front: unchanged.
  KeyFrame& kf0 = *t.map.keyframe(0);
  kf0.mean_depth = 7.0;
  t.map.point(t.c)->position.z() = -1.0;
  t.map.updateMeanDepth(kf0);
  EXPECT_DOUBLE_EQ(kf0.mean_depth, 7.0);
}

TEST(Map, SnapshotIsAnIndexedCopy) {
  TestMap t = makeTestMap();
  Map& m = t.map;
  m.point(t.b)->source_keyframe = 77;  // a source that is not in the map: the tracker could not use the point
  m.keyframe(2)->mean_depth = 3.5;
  const auto s = MapSnapshot::of(m, 9);
  EXPECT_EQ(s->version, 9u);
  ASSERT_EQ(s->keyframes.size(), 4u);
  for (std::size_t i = 0; i < s->keyframes.size(); ++i) {
    const KeyFrameView& v = s->keyframes[i];
    EXPECT_EQ(v.id, m.keyframes[i]->id);
    EXPECT_EQ(v.frame, m.keyframes[i]->frame);  // shared, not copied
    EXPECT_EQ(v.camera_from_world.matrix(), m.keyframes[i]->camera_from_world.matrix());
    EXPECT_EQ(s->keyframe_index.at(v.id), static_cast<int>(i));
  }
  EXPECT_EQ(s->keyframes[2].mean_depth, 3.5);
  ASSERT_EQ(s->points.size(), 4u);  // B is left out
  for (std::size_t i = 1; i < s->points.size(); ++i) EXPECT_LT(s->points[i - 1].id, s->points[i].id);
  for (const PointView& v : s->points) {
    EXPECT_NE(v.id, t.b);
    const MapPoint& p = m.points.at(v.id);
    EXPECT_EQ(v.position, p.position);
    EXPECT_EQ(v.normal, p.normal);
    EXPECT_EQ(s->keyframes[static_cast<std::size_t>(v.source_index)].id, p.source_keyframe);
    EXPECT_EQ(v.source_level, p.source_level);
    EXPECT_EQ(v.source_pixel, p.source_pixel);
    EXPECT_EQ(v.version, p.version);
  }
  // A copy: later changes to the map do not show.
  const Eigen::Vector3d a = s->points[0].position;
  m.point(s->points[0].id)->position.x() += 1.0;
  m.removeKeyFrame(3);
  EXPECT_EQ(s->points[0].position, a);
  EXPECT_EQ(s->keyframes.size(), 4u);
  // An empty map gives an empty snapshot.
  const auto empty = MapSnapshot::of(Map{}, 0);
  EXPECT_TRUE(empty->keyframes.empty());
  EXPECT_TRUE(empty->points.empty());
}

TEST(Map, ClearEmptiesIt) {
  TestMap t = makeTestMap();
  t.map.clear();
  EXPECT_TRUE(t.map.keyframes.empty());
  EXPECT_TRUE(t.map.points.empty());
}
