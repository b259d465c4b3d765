#include "ardrone_nav/core/tracking/map_maker.h"

#include <time.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <iterator>
#include <unordered_map>
#include <unordered_set>

#include <opencv2/features2d.hpp>

#include "ardrone_nav/core/tracking/map_io.h"
#include "ardrone_nav/core/tracking/patch.h"
#include "ardrone_nav/core/tracking/pose_optimizer.h"

namespace ardrone_nav {
namespace core {
namespace tracking {

namespace {

double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double wallSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Occupancy of a keyframe's measurements on a coarse grid of level-0 pixels.
class Occupancy {
 public:
  Occupancy(int width, int height, int cell) : cell_(cell), w_((width + cell - 1) / cell), h_((height + cell - 1) / cell),
                                               grid_(static_cast<std::size_t>(w_ * h_), 0) {}
  void mark(const Eigen::Vector2d& p) {
    const int x = static_cast<int>(p.x()) / cell_, y = static_cast<int>(p.y()) / cell_;
    if (x >= 0 && y >= 0 && x < w_ && y < h_) grid_[static_cast<std::size_t>(y * w_ + x)] = 1;
  }
  bool near(const Eigen::Vector2d& p) const {
    const int x = static_cast<int>(p.x()) / cell_, y = static_cast<int>(p.y()) / cell_;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int u = x + dx, v = y + dy;
        if (u >= 0 && v >= 0 && u < w_ && v < h_ && grid_[static_cast<std::size_t>(v * w_ + u)]) return true;
      }
    return false;
  }

 private:
  int cell_, w_, h_;
  std::vector<char> grid_;
};

// Midpoint triangulation of two rays (world frame); false when they are nearly parallel.
bool triangulateRays(const Eigen::Vector3d& ca, const Eigen::Vector3d& ra, const Eigen::Vector3d& cb,
                     const Eigen::Vector3d& rb, Eigen::Vector3d& X) {
  const Eigen::Vector3d w = ca - cb;
  const double a = ra.dot(ra), b = ra.dot(rb), c = rb.dot(rb), d = ra.dot(w), e = rb.dot(w);
  const double den = a * c - b * b;
  if (den < 1e-12) return false;
  const double s = (b * e - c * d) / den, u = (a * e - b * d) / den;
  X = 0.5 * ((ca + s * ra) + (cb + u * rb));
  return s > 0.0 && u > 0.0;
}

}  // namespace

MapMaker::MapMaker(const Camera& camera, MapMakerConfig config)
    : camera_(camera), config_([&] {
        // Synchronous mode promises a result independent of timing: no wall-clock limit on an adjustment.
        if (config.synchronous) config.ba.max_seconds = 1e9;
        return config;
      }()),
      ba_(camera, config_.ba) {
  snapshot_ = MapSnapshot::of(map_, 0);
  if (!config_.synchronous) thread_ = std::thread([this] { run(); });
}

MapMaker::~MapMaker() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
    abort_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void MapMaker::post(Command command, bool is_keyframe) {
  if (config_.synchronous) {
    command();
    // The idle work a thread would do between keyframes, done at once so that results do not depend on timing.
    while (doIdleWork()) {
    }
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.emplace_back(std::move(command), is_keyframe);
    if (is_keyframe) {
      ++queued_keyframes_;
      abort_ = true;  // a keyframe interrupts a running global adjustment
    }
  }
  wake_.notify_all();
}

void MapMaker::run() {
  const double cpu0 = threadCpuSeconds();
  for (;;) {
    std::pair<Command, bool> work;
    bool have = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      if (stop_) return;
      if (!queue_.empty()) {
        work = std::move(queue_.front());
        queue_.pop_front();
        have = true;
        busy_ = true;
        abort_ = queued_keyframes_ > (work.second ? 1 : 0);
      }
    }
    if (have) {
      work.first();
      std::lock_guard<std::mutex> lock(mutex_);
      if (work.second) --queued_keyframes_;
      busy_ = false;
      stats_.cpu_seconds = threadCpuSeconds() - cpu0;
      done_.notify_all();
      continue;
    }
    bool worked = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      busy_ = true;
    }
    worked = idleCpuAvailable() && doIdleWork();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      busy_ = false;
      stats_.cpu_seconds = threadCpuSeconds() - cpu0;
      done_.notify_all();
    }
    if (!worked) {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait_for(lock, std::chrono::milliseconds(50), [this] { return stop_ || !queue_.empty(); });
    }
  }
}

bool MapMaker::idleCpuAvailable() {
  // CPU used by this thread over the last 10 s of wall time, against the idle share.
  const double now = wallSeconds(), cpu = threadCpuSeconds();
  cpu_samples_.emplace_back(now, cpu);
  while (cpu_samples_.size() > 2 && now - cpu_samples_.front().first > 10.0) cpu_samples_.pop_front();
  const double span = now - cpu_samples_.front().first;
  if (span < 1.0) return true;
  return (cpu - cpu_samples_.front().second) / span < config_.idle_cpu_share;
}

void MapMaker::initialise(const InitResult& init) {
  InitResult copy = init;
  post([this, copy] { doInitialise(copy); }, true);
}

bool MapMaker::addKeyFrame(KeyFrameCandidate candidate) {
  if (!config_.synchronous) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (queued_keyframes_ >= config_.max_queue) {
      ++stats_.keyframes_refused;
      return false;
    }
  }
  auto shared = std::make_shared<KeyFrameCandidate>(std::move(candidate));
  post([this, shared] { doAddKeyFrame(*shared); }, true);
  return true;
}

void MapMaker::reportStatistics(std::vector<PointStatistic> statistics) {
  auto shared = std::make_shared<std::vector<PointStatistic>>(std::move(statistics));
  post([this, shared] { doStatistics(*shared); });
}

void MapMaker::reset() {
  post([this] {
    map_.clear();
    refine_queue_.clear();
    global_ba_needed_ = false;
    unit_ = 1.0;
    unit_depths_.clear();
    publish();
  });
}

std::string MapMaker::save(const std::string& path) {
  auto promise = std::make_shared<std::promise<std::string>>();
  auto future = promise->get_future();
  post([this, path, promise] { promise->set_value(saveMap(map_, camera_.parameters(), path)); });
  return future.get();
}

std::string MapMaker::load(const std::string& path) {
  auto promise = std::make_shared<std::promise<std::string>>();
  auto future = promise->get_future();
  post([this, path, promise] {
    Map loaded;
    CameraParameters camera;
    std::string error = loadMap(path, loaded, camera);
    if (error.empty()) {
      const CameraParameters& mine = camera_.parameters();
      // Every parameter: a map made through another principal point or distortion would be searched off by pixels.
      const double a[] = {camera.fx, camera.fy, camera.cx, camera.cy, camera.k1,
                          camera.k2, camera.p1, camera.p2, camera.k3};
      const double b[] = {mine.fx, mine.fy, mine.cx, mine.cy, mine.k1, mine.k2, mine.p1, mine.p2, mine.k3};
      bool same = camera.width == mine.width && camera.height == mine.height;
      for (std::size_t i = 0; i < std::size(a); ++i) same = same && std::abs(a[i] - b[i]) <= 1e-6 * std::max(1.0, std::abs(b[i]));
      if (!same) {
        error = path + ": the map was made with another camera (" + std::to_string(camera.width) + "x" +
                std::to_string(camera.height) + ", fx " + std::to_string(camera.fx) + " fy " +
                std::to_string(camera.fy) + " cx " + std::to_string(camera.cx) + " cy " + std::to_string(camera.cy) +
                ", k1 " + std::to_string(camera.k1) + " k2 " + std::to_string(camera.k2) + ")";
      }
    }
    if (error.empty()) {
      map_ = std::move(loaded);
      unit_ = 1.0;
      unit_depths_.clear();  // a loaded map's unit is left as it is
      for (auto& kf : map_.keyframes) computeDescriptors(*kf);
      refine_queue_.clear();
      global_ba_needed_ = false;
      publish();
    }
    promise->set_value(error);
  });
  return future.get();
}

std::shared_ptr<const MapSnapshot> MapMaker::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return snapshot_;
}

int MapMaker::queueSize() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return queued_keyframes_;
}

bool MapMaker::idle() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return queue_.empty() && !busy_;
}

bool MapMaker::waitIdle(double timeout_seconds) const {
  if (config_.synchronous) return true;
  std::unique_lock<std::mutex> lock(mutex_);
  return done_.wait_for(lock, std::chrono::duration<double>(timeout_seconds),
                        [this] { return queue_.empty() && !busy_; });
}

MappingStats MapMaker::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

void MapMaker::holdScale() {
  if (!config_.hold_scale || map_.keyframes.empty()) return;
  KeyFrame* first = nullptr;
  for (auto& kf : map_.keyframes)
    if (kf->fixed) first = kf.get();
  // The first keyframe sits at the origin: scaling the world about it keeps its pose. The unit is the depths of the
  // points the map was made with, as seen from it: the median ratio of their depths now to their depths then (a
  // fixed set, so that points added to or culled from the first keyframe later do not move the unit).
  if (first == nullptr || first->camera_from_world.translation().norm() > 1e-9) return;
  std::vector<double> ratios;
  ratios.reserve(unit_depths_.size());
  for (const auto& [id, depth] : unit_depths_) {
    auto it = map_.points.find(id);
    if (it == map_.points.end()) continue;
    const double z = (first->camera_from_world * it->second.position).z();
    if (z > 0.0) ratios.push_back(z / depth);
  }
  if (ratios.size() < 20) return;  // too few of them left: the unit is left alone
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  const double s = 1.0 / ratios[ratios.size() / 2];
  if (!std::isfinite(s) || s <= 0.0 || std::abs(s - 1.0) < 1e-4) return;
  for (auto& [id, p] : map_.points) p.position *= s;
  for (auto& kf : map_.keyframes) {
    kf->camera_from_world.translation() *= s;
    kf->velocity.head<3>() *= s;
    kf->mean_depth *= s;
  }
  unit_ *= s;
}

void MapMaker::publish() {
  auto s = MapSnapshot::of(map_, ++version_, unit_);
  std::lock_guard<std::mutex> lock(mutex_);
  snapshot_ = std::move(s);
}

void MapMaker::doInitialise(const InitResult& init) {
  map_.clear();
  unit_ = 1.0;
  refine_queue_.clear();
  auto first = std::make_unique<KeyFrame>();
  first->id = map_.next_keyframe_id++;
  first->frame = init.first;
  first->camera_from_world = init.first_from_world;
  first->fixed = true;
  auto second = std::make_unique<KeyFrame>();
  second->id = map_.next_keyframe_id++;
  second->frame = init.second;
  second->camera_from_world = init.second_from_world;
  KeyFrame& a = *first;
  KeyFrame& b = *second;
  map_.keyframes.push_back(std::move(first));
  map_.keyframes.push_back(std::move(second));
  for (const InitialPoint& ip : init.points) {
    MapPoint p;
    p.id = map_.next_point_id++;
    p.position = ip.position;
    p.normal = (a.centre() - ip.position).normalized();
    p.source_keyframe = a.id;
    p.source_level = 0;
    p.source_pixel = ip.pixel_first;
    map_.points.emplace(p.id, p);
    Measurement ma{p.id, ip.pixel_first, camera_.pixelToNormalised(ip.pixel_first), 0};
    Measurement mb{p.id, ip.pixel_second, camera_.pixelToNormalised(ip.pixel_second), 0};
    map_.addMeasurement(a, ma);
    map_.addMeasurement(b, mb);
  }
  // The second keyframe was taken while moving: its rolling shutter needs its velocity, measured by the
  // initialiser from the frame before it, else the mean over the two keyframes' interval.
  if (config_.ba.readout_time > 0.0) {
    const double dt = b.time() - a.time();
    if (init.has_second_velocity) {
      b.velocity = init.second_velocity;
    } else if (dt > 0.05) {
      b.velocity = logSE3(b.camera_from_world * a.camera_from_world.inverse()) / dt;
    }
  }
  BundleAdjusterConfig ba_config = ba_.config();
  ba_config.max_iterations = 30;
  BundleAdjuster two_view(camera_, ba_config);
  two_view.adjust(map_, {b.id});
  // Back to a median depth of 1 in the first keyframe (it sits at the origin, so scaling keeps it fixed).
  map_.updateMeanDepth(a);
  const double s = 1.0 / a.mean_depth;
  if (std::isfinite(s) && s > 0.0) {
    for (auto& [id, p] : map_.points) p.position *= s;
    b.camera_from_world.translation() *= s;
  }
  b.velocity.head<3>() *= std::isfinite(s) && s > 0.0 ? s : 1.0;
  map_.updateMeanDepth(a);
  map_.updateMeanDepth(b);
  // Points on every level between the two views, both ways.
  addNewPoints(b, a, config_.max_new_points, seedCorners(b));
  addNewPoints(a, b, config_.max_new_points, seedCorners(a));
  ba_.adjust(map_, {b.id});
  // The points the unit is held by (hold_scale), with their depths in the first keyframe now.
  unit_depths_.clear();
  for (const Measurement& m : a.measurements) {
    auto it = map_.points.find(m.point);
    if (it == map_.points.end()) continue;
    const double z = (a.camera_from_world * it->second.position).z();
    if (z > 0.0) unit_depths_.emplace_back(m.point, z);
  }
  computeDescriptors(a);
  computeDescriptors(b);
  global_ba_needed_ = true;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.keyframes_added += 2;
  }
  publish();
}

std::set<int> MapMaker::localWindow(const KeyFrame& kf) const {
  std::vector<std::pair<double, int>> by_distance;
  const Eigen::Vector3d c = kf.centre();
  for (const auto& other : map_.keyframes)
    if (other->id != kf.id) by_distance.emplace_back((other->centre() - c).norm(), other->id);
  std::sort(by_distance.begin(), by_distance.end());
  std::set<int> window{kf.id};
  for (const auto& [d, id] : by_distance) {
    if (static_cast<int>(window.size()) >= config_.local_window) break;
    window.insert(id);
  }
  return window;
}

void MapMaker::doAddKeyFrame(KeyFrameCandidate& candidate) {
  if (map_.keyframes.empty()) return;  // the map was reset while it waited
  const auto t0 = std::chrono::steady_clock::now();
  auto owned = std::make_unique<KeyFrame>();
  owned->id = map_.next_keyframe_id++;
  owned->frame = candidate.frame;
  owned->camera_from_world = candidate.camera_from_world;
  owned->velocity = candidate.velocity;
  KeyFrame& kf = *owned;
  map_.keyframes.push_back(std::move(owned));
  for (const Measurement& m : candidate.measurements)
    if (map_.point(m.point) != nullptr) map_.addMeasurement(kf, m);
  map_.updateMeanDepth(kf);
  // New points against the keyframes that see most of the same points (ORB-SLAM's covisibility), skipping those
  // too close for parallax; the nearest keyframe when none shares points.
  std::unordered_map<int, int> shared;
  for (const Measurement& m : kf.measurements) {
    const MapPoint* p = map_.point(m.point);
    if (p == nullptr) continue;
    for (int o : p->observers)
      if (o != kf.id) ++shared[o];
  }
  std::vector<std::pair<int, KeyFrame*>> neighbours;
  for (auto& other : map_.keyframes) {
    if (other->id == kf.id) continue;
    const double baseline = (other->centre() - kf.centre()).norm();
    if (baseline < 0.02 * kf.mean_depth) continue;
    auto it = shared.find(other->id);
    neighbours.emplace_back(it == shared.end() ? 0 : it->second, other.get());
  }
  std::sort(neighbours.begin(), neighbours.end(), [&](const auto& x, const auto& y) {
    if (x.first != y.first) return x.first > y.first;
    return (x.second->centre() - kf.centre()).norm() < (y.second->centre() - kf.centre()).norm();
  });
  int budget = config_.max_new_points;
  const SeedCorners seeds = seedCorners(kf);
  for (std::size_t i = 0; i < neighbours.size() && i < 3 && budget > 0; ++i)
    budget -= addNewPoints(kf, *neighbours[i].second, budget, seeds);
  const double insertion = msSince(t0);

  const int kfs = static_cast<int>(map_.keyframes.size()), pts = static_cast<int>(map_.points.size());
  const int kf_id = kf.id;  // the culling may remove the keyframe itself
  const BundleAdjustmentResult local = ba_.adjust(map_, localWindow(kf));
  for (auto& k : map_.keyframes) map_.updateMeanDepth(*k);
  holdScale();
  cullPoints();
  cullKeyFrames();
  // The relocaliser's descriptors last, of the measurements that survived the adjustment and the culling: the
  // local adjustment, which the tracker's next keyframe may be waiting for, does not wait for them.
  const auto t1 = std::chrono::steady_clock::now();
  if (KeyFrame* added = map_.keyframe(kf_id)) computeDescriptors(*added);
  const double descriptors = msSince(t1);
  global_ba_needed_ = true;
  publish();
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.keyframes_added;
  stats_.insertion_ms.push_back(insertion);
  stats_.descriptor_ms.push_back(descriptors);
  if (local.ran) {
    ++stats_.local_ba_runs;
    stats_.local_ba_ms.push_back(local.ms);
    stats_.local_ba_keyframes.push_back(kfs);
    stats_.local_ba_points.push_back(pts);
  }
}

void MapMaker::doStatistics(const std::vector<PointStatistic>& statistics) {
  for (const PointStatistic& s : statistics) {
    MapPoint* p = map_.point(s.point);
    if (p == nullptr) continue;
    p->searched += s.searched;
    p->found += s.found;
  }
}

bool MapMaker::doIdleWork() {
  if (map_.keyframes.size() < 2) return false;
  if (!refine_queue_.empty()) {
    if (refinePoints(config_.refine_points_per_slice) > 0) publish();
    return true;
  }
  if (global_ba_needed_) {
    global_ba_needed_ = false;
    std::set<int> all;
    for (const auto& kf : map_.keyframes) all.insert(kf->id);
    BundleAdjusterConfig c = ba_.config();
    c.max_iterations = config_.global_ba_iterations;
    BundleAdjuster global(camera_, c);
    const BundleAdjustmentResult r = global.adjust(map_, all, config_.synchronous ? nullptr : &abort_);
    if (r.aborted) global_ba_needed_ = true;
    for (auto& k : map_.keyframes) map_.updateMeanDepth(*k);
    holdScale();
    publish();
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.global_ba_runs;
    if (r.aborted) ++stats_.global_ba_aborted;
    stats_.global_ba_ms.push_back(r.ms);
    return true;
  }
  return false;
}

MapMaker::SeedCorners MapMaker::seedCorners(const KeyFrame& kf) const {
  SeedCorners seeds(kPyramidLevels);
  if (!kf.frame) return seeds;
  // A corner next to one of the keyframe's measurements can never seed a point (addNewPoints skips it): it is
  // left out before its score is computed, which is most of this function's time.
  Occupancy occupied(kf.frame->width(), kf.frame->height(), 4);
  for (const Measurement& m : kf.measurements) occupied.mark(m.pixel);
  for (int level = 0; level < kPyramidLevels; ++level) {
    const PyramidLevel& l = kf.frame->level(level);
    const double min_score = config_.min_shi_tomasi / double(1 << level);
    for (std::size_t i = 0; i < l.corners.size(); ++i) {
      if (occupied.near(Eigen::Vector2d(levelToZero(l.corners[i].x, level), levelToZero(l.corners[i].y, level))))
        continue;
      const double score = shiTomasiScore(l.image, l.corners[i].x, l.corners[i].y);
      if (score >= min_score) seeds[level].emplace_back(score, static_cast<int>(i));
    }
    std::sort(seeds[level].begin(), seeds[level].end(), std::greater<>());
  }
  return seeds;
}

int MapMaker::addNewPoints(KeyFrame& kf, const KeyFrame& other, int budget, const SeedCorners& seeds) {
  if (budget <= 0 || !kf.frame || !other.frame) return 0;
  const Frame& fa = *kf.frame;
  const Frame& fb = *other.frame;
  const double focal = camera_.focal();
  const double readout = config_.ba.readout_time;
  const int height = camera_.height();

  // Depth range of the new keyframe's scene.
  std::vector<double> depths;
  for (const Measurement& m : kf.measurements) {
    const MapPoint* p = map_.point(m.point);
    if (p == nullptr) continue;
    const double z = (kf.camera_from_world * p->position).z();
    if (z > 0) depths.push_back(z);
  }
  if (depths.size() < 10) return 0;
  std::sort(depths.begin(), depths.end());
  const double d_median = depths[depths.size() / 2];
  const double d_near = std::max(0.05 * d_median, 0.5 * depths[depths.size() / 10]);
  const double d_far = 2.0 * depths[depths.size() * 9 / 10];

  Occupancy occupied_a(fa.width(), fa.height(), 4), occupied_b(fb.width(), fb.height(), 4);
  for (const Measurement& m : kf.measurements) occupied_a.mark(m.pixel);
  for (const Measurement& m : other.measurements) occupied_b.mark(m.pixel);
  // The other keyframe's corners in normalised coordinates, each undistorted once, when the epipolar search
  // first looks at it: undistortion iterates to convergence, and every candidate's search band overlaps the
  // last one's (NaN: not yet computed).
  std::array<std::vector<Eigen::Vector2d>, kPyramidLevels> normalised_b;
  for (int level = 0; level < kPyramidLevels; ++level)
    normalised_b[static_cast<std::size_t>(level)].assign(fb.level(level).corners.size(),
                                                         Eigen::Vector2d::Constant(std::nan("")));
  auto normalisedCorner = [&](int level_b, int i) -> const Eigen::Vector2d& {
    Eigen::Vector2d& y = normalised_b[static_cast<std::size_t>(level_b)][static_cast<std::size_t>(i)];
    if (std::isnan(y.x())) {
      const Corner& cb = fb.level(level_b).corners[static_cast<std::size_t>(i)];
      y = camera_.pixelToNormalised(Eigen::Vector2d(levelToZero(cb.x, level_b), levelToZero(cb.y, level_b)));
    }
    return y;
  };

  int created = 0;
  for (int level = 0; level < kPyramidLevels && created < budget; ++level) {
    const PyramidLevel& la = fa.level(level);
    // Candidates: corners with a good Shi-Tomasi score (seeds), away from existing measurements (below).
    const std::vector<std::pair<double, int>>& candidates = seeds[static_cast<std::size_t>(level)];
    const int level_budget = std::max(1, (budget - created) / (kPyramidLevels - level));
    int level_created = 0;
    for (const auto& [score, index] : candidates) {
      if (level_created >= level_budget || created >= budget) break;
      const Corner& c = la.corners[static_cast<std::size_t>(index)];
      const Eigen::Vector2d p0(levelToZero(c.x, level), levelToZero(c.y, level));
      if (occupied_a.near(p0)) continue;
      // Both cameras at the rows' exposure times.
      const Eigen::Isometry3d Ta = poseAt(kf.camera_from_world, kf.velocity, rowTime(p0.y(), height, readout));
      const Eigen::Vector2d xa = camera_.pixelToNormalised(p0);
      const Eigen::Vector3d ra(xa.x(), xa.y(), 1.0);
      const Eigen::Isometry3d Tb_guess = other.camera_from_world;
      const Eigen::Isometry3d Tba = Tb_guess * Ta.inverse();
      const Eigen::Vector3d Rr = Tba.linear() * ra;
      const Eigen::Vector3d& t = Tba.translation();
      double near_d = d_near;
      // Keep the near end in front of the other camera.
      if (Rr.z() * near_d + t.z() < 0.02) {
        if (Rr.z() <= 0.0) continue;
        near_d = (0.02 - t.z()) / Rr.z();
        if (near_d >= d_far) continue;
      }
      if (Rr.z() * d_far + t.z() < 0.02) continue;
      const Eigen::Vector3d Xn = Rr * near_d + t, Xf = Rr * d_far + t;
      const Eigen::Vector2d yn = Xn.head<2>() / Xn.z(), yf = Xf.head<2>() / Xf.z();
      const Eigen::Vector2d seg = yf - yn;
      const double seg_len = seg.norm();
      // The search level in the other keyframe, from the warp at the median depth.
      const Eigen::Vector3d Xw = Ta.inverse() * (ra * std::clamp(d_median, near_d, d_far));
      Eigen::Matrix2d warp;
      const Eigen::Vector3d normal = (kf.centre() - Xw).normalized();
      if (!patchWarp(camera_, Ta, other.camera_from_world, Xw, normal, warp)) continue;
      const int level_b = searchLevel(warp.determinant(), level);
      WarpedPatch patch;
      makeWarpedPatch(fa, level, p0, warp, level_b, patch);
      if (!patch.valid) continue;
      const PyramidLevel& lb = fb.level(level_b);
      // The segment's extent in the other image (distorted: sampled along inverse depth).
      double min_x = 1e9, max_x = -1e9, min_y = 1e9, max_y = -1e9;
      bool any = false;
      for (int k = 0; k <= 8; ++k) {
        const double inv = 1.0 / near_d + (1.0 / d_far - 1.0 / near_d) * k / 8.0;
        const Eigen::Vector3d X = Rr / inv + t;
        if (X.z() <= 0.02) continue;
        const Eigen::Vector2d xn = X.head<2>() / X.z();
        if (xn.norm() > camera_.maxNormalisedRadius()) continue;
        const Eigen::Vector2d px = camera_.normalisedToPixel(xn);
        const double lx = zeroToLevel(px.x(), level_b), ly = zeroToLevel(px.y(), level_b);
        min_x = std::min(min_x, lx);
        max_x = std::max(max_x, lx);
        min_y = std::min(min_y, ly);
        max_y = std::max(max_y, ly);
        any = true;
      }
      if (!any) continue;
      const double margin = config_.epipolar_px + 1.0;
      int begin, end;
      lb.rowsRange(static_cast<int>(std::floor(min_y - margin)), static_cast<int>(std::ceil(max_y + margin)), begin, end);
      const double line_tol = config_.epipolar_px * double(1 << level_b) / focal;
      int best_ssd = config_.max_ssd;
      Eigen::Vector2d best(0, 0);
      bool found = false;
      for (int i = begin; i < end; ++i) {
        const Corner& cb = lb.corners[static_cast<std::size_t>(i)];
        if (cb.x < min_x - margin || cb.x > max_x + margin) continue;
        const Eigen::Vector2d pb0(levelToZero(cb.x, level_b), levelToZero(cb.y, level_b));
        if (occupied_b.near(pb0)) continue;
        const Eigen::Vector2d& yb = normalisedCorner(level_b, i);
        const Eigen::Vector2d rel = yb - yn;
        double along = seg_len > 1e-12 ? rel.dot(seg) / (seg_len * seg_len) : 0.0;
        if (along < -0.05 || along > 1.05) continue;
        const double dist = seg_len > 1e-12 ? std::abs(rel.x() * seg.y() - rel.y() * seg.x()) / seg_len : rel.norm();
        if (dist > line_tol) continue;
        const int ssd = zeroMeanSsd(patch, lb.image, cb.x, cb.y);
        if (ssd < best_ssd) {
          best_ssd = ssd;
          best = Eigen::Vector2d(cb.x, cb.y);
          found = true;
        }
      }
      if (!found) continue;
      double mse;
      Eigen::Vector2d refined = best;
      if (!refineSubPixel(patch, lb.image, refined, 10, mse)) continue;
      const Eigen::Vector2d pb(levelToZero(refined.x(), level_b), levelToZero(refined.y(), level_b));
      const Eigen::Isometry3d Tb = poseAt(other.camera_from_world, other.velocity, rowTime(pb.y(), height, readout));
      const Eigen::Vector2d xb = camera_.pixelToNormalised(pb);
      const Eigen::Isometry3d Ta_inv = Ta.inverse(), Tb_inv = Tb.inverse();
      const Eigen::Vector3d ca = Ta_inv.translation(), cb_ = Tb_inv.translation();
      const Eigen::Vector3d rwa = Ta_inv.linear() * ra;
      const Eigen::Vector3d rwb = Tb_inv.linear() * Eigen::Vector3d(xb.x(), xb.y(), 1.0);
      Eigen::Vector3d X;
      if (!triangulateRays(ca, rwa, cb_, rwb, X)) continue;
      const double parallax = std::acos(std::clamp(rwa.normalized().dot(rwb.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
      if (parallax < config_.min_new_point_parallax_deg) continue;
      const Eigen::Vector3d Xa = Ta * X, Xb = Tb * X;
      if (Xa.z() <= 0.0 || Xb.z() <= 0.0) continue;
      if (Xa.z() < 0.5 * d_near || Xa.z() > 2.0 * d_far) continue;
      const double ea = (Xa.head<2>() / Xa.z() - xa).norm() * focal / double(1 << level);
      const double eb = (Xb.head<2>() / Xb.z() - xb).norm() * focal / double(1 << level_b);
      if (ea > 2.0 || eb > 2.0) continue;
      MapPoint p;
      p.id = map_.next_point_id++;
      p.position = X;
      p.normal = (ca - X).normalized();
      p.source_keyframe = kf.id;
      p.source_level = level;
      p.source_pixel = p0;
      p.created_with = map_.next_keyframe_id - 1;
      map_.points.emplace(p.id, p);
      map_.addMeasurement(kf, Measurement{p.id, p0, xa, level});
      map_.addMeasurement(*map_.keyframe(other.id), Measurement{p.id, pb, xb, level_b});
      occupied_a.mark(p0);
      occupied_b.mark(pb);
      refine_queue_.push_back(p.id);
      ++created;
      ++level_created;
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.points_created += created;
  return created;
}

int MapMaker::refinePoints(int budget) {
  // New points searched for in the keyframes that do not measure them yet (PTAM's ReFind): more measurements
  // make their positions and the keyframes' poses better constrained.
  int added = 0;
  const int height = camera_.height();
  const double readout = config_.ba.readout_time;
  while (budget-- > 0 && !refine_queue_.empty()) {
    const int id = refine_queue_.front();
    refine_queue_.pop_front();
    MapPoint* p = map_.point(id);
    if (p == nullptr) continue;
    const KeyFrame* source = map_.keyframe(p->source_keyframe);
    if (source == nullptr) continue;
    for (auto& kf : map_.keyframes) {
      if (std::find(p->observers.begin(), p->observers.end(), kf->id) != p->observers.end()) continue;
      const Eigen::Vector3d Xc = kf->camera_from_world * p->position;
      if (Xc.z() <= 0.0) continue;
      const Eigen::Vector2d xn = Xc.head<2>() / Xc.z();
      if (xn.norm() > camera_.maxNormalisedRadius()) continue;
      Eigen::Vector2d px = camera_.normalisedToPixel(xn);
      if (!camera_.inImage(px, 8.0)) continue;
      const Eigen::Isometry3d Tk = poseAt(kf->camera_from_world, kf->velocity, rowTime(px.y(), height, readout));
      const Eigen::Vector3d Xr = Tk * p->position;
      if (Xr.z() <= 0.0) continue;
      px = camera_.project(Xr);
      if (!camera_.inImage(px, 8.0)) continue;
      if ((Tk.inverse().translation() - p->position).normalized().dot(p->normal) < 0.3) continue;
      Eigen::Matrix2d warp;
      if (!patchWarp(camera_, source->camera_from_world, Tk, p->position, p->normal, warp)) continue;
      const int level = searchLevel(warp.determinant(), p->source_level);
      WarpedPatch patch;
      makeWarpedPatch(*source->frame, p->source_level, p->source_pixel, warp, level, patch);
      if (!patch.valid) continue;
      const PyramidLevel& l = kf->frame->level(level);
      const Eigen::Vector2d predicted(zeroToLevel(px.x(), level), zeroToLevel(px.y(), level));
      Eigen::Vector2d found;
      int ssd;
      if (!searchCorners(patch, l, predicted, 3.0, config_.max_ssd, found, ssd)) continue;
      double mse;
      if (!refineSubPixel(patch, l.image, found, 10, mse)) continue;
      if ((found - predicted).norm() > 3.0) continue;
      const Eigen::Vector2d p0(levelToZero(found.x(), level), levelToZero(found.y(), level));
      map_.addMeasurement(*kf, Measurement{id, p0, camera_.pixelToNormalised(p0), level});
      ++added;
    }
  }
  if (added > 0) global_ba_needed_ = true;
  return added;
}

void MapMaker::computeDescriptors(KeyFrame& kf) const {
  // ORB descriptors of the keyframe's measurements at level 0, for relocalisation by PnP. The keypoints keep
  // angle 0 (no rotation invariance): the drone does not roll, and unrotated descriptors discriminate better.
  if (!kf.frame) return;
  std::vector<cv::KeyPoint> keypoints;
  for (const Measurement& m : kf.measurements) {
    cv::KeyPoint k(cv::Point2f(static_cast<float>(m.pixel.x()), static_cast<float>(m.pixel.y())), 31.0f, 0.0f);
    k.class_id = m.point;
    keypoints.push_back(k);
  }
  auto d = std::make_shared<KeyFrameDescriptors>();
  if (!keypoints.empty()) {
    cv::Ptr<cv::ORB> orb = cv::ORB::create(static_cast<int>(keypoints.size()), 1.2f, 1, 31, 0, 2,
                                           cv::ORB::HARRIS_SCORE, 31);
    orb->compute(kf.frame->level(0).image, keypoints, d->descriptors);
    for (const cv::KeyPoint& k : keypoints) d->points.push_back(k.class_id);
  }
  kf.descriptors = d;
}

void MapMaker::cullPoints() {
  std::vector<int> bad;
  for (const auto& [id, p] : map_.points) {
    if (p.searched >= config_.cull_min_searched &&
        double(p.found) < config_.cull_min_found_ratio * double(p.searched)) {
      bad.push_back(id);
    } else if (p.outlier_count >= 3 && p.observers.size() <= 2) {
      bad.push_back(id);
    } else if (config_.cull_recent && p.created_with >= 0 && p.observers.size() <= 2 &&
               map_.next_keyframe_id - 1 >= p.created_with + 2) {
      bad.push_back(id);
    }
  }
  for (int id : bad) map_.removePoint(id);
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.points_culled += static_cast<int>(bad.size());
}

void MapMaker::cullKeyFrames() {
  while (static_cast<int>(map_.keyframes.size()) > config_.max_keyframes) {
    // The most redundant keyframe: the largest share of its points measured by at least three others.
    int worst = -1;
    double worst_share = -1.0;
    const std::size_t n = map_.keyframes.size();
    for (std::size_t i = 0; i + 2 < n; ++i) {  // never the two newest
      const KeyFrame& kf = *map_.keyframes[i];
      if (kf.fixed || kf.measurements.empty()) continue;
      int redundant = 0;
      for (const Measurement& m : kf.measurements) {
        const MapPoint* p = map_.point(m.point);
        if (p != nullptr && p->observers.size() >= 4) ++redundant;
      }
      const double share = double(redundant) / double(kf.measurements.size());
      if (share > worst_share) {
        worst_share = share;
        worst = kf.id;
      }
    }
    if (worst < 0) break;
    map_.removeKeyFrame(worst);
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.keyframes_removed;
  }
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
