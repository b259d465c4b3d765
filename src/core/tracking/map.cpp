#include "ardrone_nav/core/tracking/map.h"

#include <algorithm>

namespace ardrone_nav {
namespace core {
namespace tracking {

KeyFrame* Map::keyframe(int id) {
  for (auto& kf : keyframes)
    if (kf->id == id) return kf.get();
  return nullptr;
}

const KeyFrame* Map::keyframe(int id) const {
  for (const auto& kf : keyframes)
    if (kf->id == id) return kf.get();
  return nullptr;
}

MapPoint* Map::point(int id) {
  auto it = points.find(id);
  return it == points.end() ? nullptr : &it->second;
}

void Map::addMeasurement(KeyFrame& kf, const Measurement& m) {
  MapPoint* p = point(m.point);
  if (p == nullptr) return;
  if (std::find(p->observers.begin(), p->observers.end(), kf.id) != p->observers.end()) return;
  kf.measurements.push_back(m);
  p->observers.push_back(kf.id);
}

void Map::removePoint(int id) {
  auto it = points.find(id);
  if (it == points.end()) return;
  for (int kf_id : it->second.observers) {
    KeyFrame* kf = keyframe(kf_id);
    if (kf == nullptr) continue;
    auto& ms = kf->measurements;
    ms.erase(std::remove_if(ms.begin(), ms.end(), [id](const Measurement& m) { return m.point == id; }), ms.end());
  }
  points.erase(it);
}

void Map::removeKeyFrame(int id) {
  auto it = std::find_if(keyframes.begin(), keyframes.end(), [id](const auto& k) { return k->id == id; });
  if (it == keyframes.end() || (*it)->fixed) return;
  std::unique_ptr<KeyFrame> kf = std::move(*it);
  keyframes.erase(it);
  std::vector<int> orphans;
  for (const Measurement& m : kf->measurements) {
    MapPoint* p = point(m.point);
    if (p == nullptr) continue;
    p->observers.erase(std::remove(p->observers.begin(), p->observers.end(), id), p->observers.end());
    if (p->observers.size() < 2) {
      orphans.push_back(p->id);
      continue;
    }
    if (p->source_keyframe != id) continue;
    // A new source: the observer that measured it at the finest level.
    const Measurement* best = nullptr;
    int best_kf = -1;
    for (int o : p->observers) {
      const KeyFrame* other = keyframe(o);
      if (other == nullptr) continue;
      for (const Measurement& om : other->measurements) {
        if (om.point == p->id && (best == nullptr || om.level < best->level)) {
          best = &om;
          best_kf = o;
        }
      }
    }
    if (best == nullptr) {
      orphans.push_back(p->id);
      continue;
    }
    p->source_keyframe = best_kf;
    p->source_level = best->level;
    p->source_pixel = best->pixel;
    ++p->version;
  }
  for (int o : orphans) removePoint(o);
}

void Map::updateMeanDepth(KeyFrame& kf) const {
  std::vector<double> depths;
  depths.reserve(kf.measurements.size());
  for (const Measurement& m : kf.measurements) {
    auto it = points.find(m.point);
    if (it == points.end()) continue;
    const double z = (kf.camera_from_world * it->second.position).z();
    if (z > 0) depths.push_back(z);
  }
  if (depths.empty()) return;
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  kf.mean_depth = depths[depths.size() / 2];
}

void Map::clear() {
  keyframes.clear();
  points.clear();
}

std::shared_ptr<const MapSnapshot> MapSnapshot::of(const Map& map, std::uint64_t version, double unit) {
  auto s = std::make_shared<MapSnapshot>();
  s->version = version;
  s->unit = unit;
  s->keyframes.reserve(map.keyframes.size());
  for (const auto& kf : map.keyframes) {
    KeyFrameView v;
    v.id = kf->id;
    v.frame = kf->frame;
    v.camera_from_world = kf->camera_from_world;
    v.descriptors = kf->descriptors;
    v.mean_depth = kf->mean_depth;
    v.velocity = kf->velocity;
    s->keyframe_index[kf->id] = static_cast<int>(s->keyframes.size());
    s->keyframes.push_back(std::move(v));
  }
  s->points.reserve(map.points.size());
  for (const auto& [id, p] : map.points) {
    auto it = s->keyframe_index.find(p.source_keyframe);
    if (it == s->keyframe_index.end()) continue;
    PointView v;
    v.id = id;
    v.position = p.position;
    v.normal = p.normal;
    v.source_index = it->second;
    v.source_level = p.source_level;
    v.source_pixel = p.source_pixel;
    v.version = p.version;
    s->points.push_back(v);
  }
  // A deterministic order (unordered_map's is not): by id.
  std::sort(s->points.begin(), s->points.end(), [](const PointView& a, const PointView& b) { return a.id < b.id; });
  return s;
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
