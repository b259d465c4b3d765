#include "ardrone_nav/core/tracking/tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace ardrone_nav {
namespace core {
namespace tracking {

namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// A camera looking along the world's x axis with level image rows: the attitude assumed without one.
Eigen::Matrix3d levelCamera() {
  Eigen::Matrix3d R;
  // Columns: the camera's x (right), y (down), z (forward) in a z-up world.
  R.col(0) = Eigen::Vector3d(0, -1, 0);
  R.col(1) = Eigen::Vector3d(0, 0, -1);
  R.col(2) = Eigen::Vector3d(1, 0, 0);
  return R;
}

// A deterministic spread of points over frames: the order in which candidates are kept when there are too many.
inline std::uint32_t mix(std::uint32_t id, std::uint64_t frame) {
  std::uint64_t x = (std::uint64_t(id) << 32) ^ (frame * 0x9E3779B97F4A7C15ULL);
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  return static_cast<std::uint32_t>(x);
}

}  // namespace

const char* toString(TrackingState state) {
  switch (state) {
    case TrackingState::Initializing: return "initializing";
    case TrackingState::Good: return "good";
    case TrackingState::Dodgy: return "dodgy";
    case TrackingState::Lost: return "lost";
  }
  return "unknown";
}

Tracker::Tracker(const Camera& camera, TrackerConfig config)
    : camera_(camera),
      config_([&] {
        config.mapping.ba.readout_time = config.readout_time;
        return config;
      }()),
      mapper_(camera, config_.mapping),
      initializer_(camera, config_.init),
      relocaliser_(camera, config_.relocaliser) {}

Tracker::~Tracker() = default;

TrackerCounters Tracker::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counters_;
}

void Tracker::clearTracking() {
  have_pose_ = false;
  velocity_.setZero();
  have_prior_ = false;
  lost_streak_ = 0;
  just_relocalised_ = false;
  last_keyframe_time_ = -1e9;
  last_keyframe_inliers_ = 0;
  patches_.clear();
  statistics_.clear();
  frames_since_statistics_ = 0;
}

void Tracker::reset() {
  std::lock_guard<std::mutex> lock(mutex_);
  mapper_.reset();
  initializer_.reset();
  clearTracking();
  state_ = TrackingState::Initializing;
  map_pending_ = false;
  start_requested_ = false;
  last_init_reason_ = InitReason::None;
  last_init_message_.clear();
}

void Tracker::startInit() {
  std::lock_guard<std::mutex> lock(mutex_);
  mapper_.reset();
  initializer_.reset();
  clearTracking();
  state_ = TrackingState::Initializing;
  map_pending_ = false;
  start_requested_ = true;
}

InitResult Tracker::finishInit() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!initializer_.started()) {
    InitResult r;
    r.reason = InitReason::NotStarted;
    r.message = start_requested_ ? "the first keyframe is not taken yet (no frame since startInit, or a blank view)"
                                 : "finishInit without startInit";
    return r;
  }
  InitResult r = initializer_.attempt();
  if (r.ok) {
    mapper_.initialise(r);
    map_pending_ = true;
    initializer_.reset();
  } else {
    last_init_reason_ = r.reason;
    last_init_message_ = r.message;
  }
  return r;
}

std::string Tracker::setThresholds(const TrackerConfig& c) {
  const auto check = [](const char* name, double v, double lo, double hi) -> std::string {
    if (std::isfinite(v) && v >= lo && v <= hi) return "";
    return std::string(name) + " = " + std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
           std::to_string(hi) + "]";
  };
  for (const std::string& e :
       {check("max_points", c.max_points, 50, 5000), check("fine_radius", c.fine_radius, 1, 30),
        check("fine_radius_no_coarse", c.fine_radius_no_coarse, 1, 30), check("good_share", c.good_share, 0.01, 1),
        check("lost_share", c.lost_share, 0, 1), check("min_inliers", c.min_inliers, 6, 1000),
        check("lost_frames", c.lost_frames, 1, 1000),
        check("keyframe_min_interval", c.keyframe_min_interval, 0.01, 60),
        check("keyframe_min_interval_view_change", c.keyframe_min_interval_view_change, 0.01, 60),
        check("keyframe_distance", c.keyframe_distance, 0.001, 10),
        check("keyframe_metric_distance", c.keyframe_metric_distance, 0.01, 100),
        check("keyframe_view_change", c.keyframe_view_change, 0, 1)}) {
    if (!e.empty()) return e;
  }
  if (c.lost_share > c.good_share) {
    return "lost_share " + std::to_string(c.lost_share) + " is above good_share " + std::to_string(c.good_share);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  config_.max_points = c.max_points;
  config_.fine_radius = c.fine_radius;
  config_.fine_radius_no_coarse = c.fine_radius_no_coarse;
  config_.good_share = c.good_share;
  config_.lost_share = c.lost_share;
  config_.min_inliers = c.min_inliers;
  config_.lost_frames = c.lost_frames;
  config_.keyframe_min_interval = c.keyframe_min_interval;
  config_.keyframe_min_interval_view_change = c.keyframe_min_interval_view_change;
  config_.keyframe_distance = c.keyframe_distance;
  config_.keyframe_metric_distance = c.keyframe_metric_distance;
  config_.keyframe_view_change = c.keyframe_view_change;
  return "";
}

std::string Tracker::saveMap(const std::string& path) {
  // The mapper alone (thread-safe): tracking goes on while the mapper finishes what it is doing and writes.
  if (mapper_.snapshot()->keyframes.empty()) return "no map to save";
  return mapper_.save(path);
}

std::string Tracker::loadMap(const std::string& path) {
  // The mapper replaces its map (tracking goes on meanwhile, on the old one), then the tracking state goes.
  const std::string error = mapper_.load(path);
  if (!error.empty()) return error;
  std::lock_guard<std::mutex> lock(mutex_);
  initializer_.reset();
  clearTracking();
  map_pending_ = false;
  start_requested_ = false;
  state_ = TrackingState::Lost;
  return "";
}

TrackResult Tracker::track(const cv::Mat& grey, double time, const TrackInput& input) {
  const auto t0 = Clock::now();
  const std::shared_ptr<const Frame> frame = Frame::create(grey, time, config_.frame);
  const double frame_ms = msSince(t0);
  std::lock_guard<std::mutex> lock(mutex_);
  collect_features_ = input.collect_features;
  TrackResult r = trackFrame(frame, input);
  r.timings.frame = frame_ms;
  r.timings.total = msSince(t0);
  r.mapping_queue = mapper_.queueSize();
  ++counters_.frames;
  switch (r.state) {
    case TrackingState::Initializing: ++counters_.initializing; break;
    case TrackingState::Good: ++counters_.good; break;
    case TrackingState::Dodgy: ++counters_.dodgy; break;
    case TrackingState::Lost: ++counters_.lost; break;
  }
  if (r.relocalised) ++counters_.relocalisations;
  if (r.keyframe_added) ++counters_.keyframes_sent;
  return r;
}

TrackResult Tracker::trackFrame(const std::shared_ptr<const Frame>& frame, const TrackInput& input) {
  TrackResult result;
  result.time = frame->time();
  ++frame_counter_;
  if (frame_counter_ % 256 == 0) {
    // Templates of points that left the view (or the map) go.
    for (auto it = patches_.begin(); it != patches_.end();) {
      it = it->second.last_used + 256 < frame_counter_ ? patches_.erase(it) : std::next(it);
    }
  }
  const std::shared_ptr<const MapSnapshot> map = mapper_.snapshot();
  const bool has_map = map->keyframes.size() >= 2;
  result.keyframes = static_cast<int>(map->keyframes.size());
  result.map_points = static_cast<int>(map->points.size());

  if (map_pending_) {
    if (!has_map) {
      result.state = TrackingState::Initializing;
      result.init_message = "building the map";
      return result;
    }
    // The map is there: start from its second keyframe, moving as the camera moved between the two.
    map_pending_ = false;
    const KeyFrameView& a = map->keyframes[0];
    const KeyFrameView& b = map->keyframes[1];
    last_pose_ = b.camera_from_world;
    last_time_ = b.frame->time();
    // The second keyframe's own velocity when the initialiser measured it (a flight that starts from a hover is
    // still accelerating there: the mean over the two keyframes was measured a third of it), else that mean.
    const double dt = b.frame->time() - a.frame->time();
    if (!b.velocity.isZero()) {
      velocity_ = b.velocity;
    } else {
      velocity_ = dt > 1e-3 ? Vector6d(logSE3(b.camera_from_world * a.camera_from_world.inverse()) / dt)
                            : Vector6d(Vector6d::Zero());
    }
    have_pose_ = true;
    just_relocalised_ = true;  // the first frame on a new map takes the coarse stage
    state_ = TrackingState::Good;
    last_unit_ = map->unit;
  }
  if (has_map && map->unit != last_unit_) {
    // The mapper rescaled the map (MapMakerConfig::hold_scale): the pose and motion held from before follow.
    const double r = map->unit / last_unit_;
    last_pose_.translation() *= r;
    velocity_.head<3>() *= r;
    last_prior_.translation() *= r;
    last_unit_ = map->unit;
  }
  if (!has_map) {
    if (state_ != TrackingState::Initializing) {
      // The map went away (reset while tracking).
      clearTracking();
      state_ = TrackingState::Initializing;
    }
    const auto t0 = Clock::now();
    initialiseStep(frame, input, result);
    result.timings.init = msSince(t0);
    return result;
  }

  // The pose prior.
  Eigen::Isometry3d prior = last_pose_;
  if (input.has_prior) {
    prior = input.world_from_camera_prior.inverse();
    if (have_prior_ && frame->time() - last_prior_time_ > 1e-3 && frame->time() - last_prior_time_ < 0.5) {
      velocity_ = logSE3(prior * last_prior_.inverse()) / (frame->time() - last_prior_time_);
    }
    have_prior_ = true;
    last_prior_ = prior;
    last_prior_time_ = frame->time();
  } else if (have_pose_) {
    const double dt = frame->time() - last_time_;
    if (dt > 0.0 && dt < 1.0) {
      velocity_ *= config_.velocity_decay;
      prior = expSE3(velocity_ * dt) * last_pose_;
    }
    if (input.has_rotation_prior) {
      // The caller's orientation (gyros), the camera centre where the motion model puts it.
      const Eigen::Vector3d centre = -(prior.linear().transpose() * prior.translation());
      prior.linear() = input.world_from_camera_rotation.transpose();
      prior.translation() = -(prior.linear() * centre);
    }
  }

  bool force_coarse = just_relocalised_ || state_ == TrackingState::Dodgy;
  const bool was_lost = state_ == TrackingState::Lost;
  bool ok = false;
  if (was_lost) {
    // The caller's pose first (in flight the filter's, which flew on navdata while the view was lost): the drone
    // may have moved away from every keyframe meanwhile, where the relocaliser (which takes a keyframe's position)
    // cannot find it, while the prior is off by the navdata drift alone, within the coarse stage's reach.
    if (input.has_prior) ok = trackMap(*frame, *map, prior, true, result);
    if (!ok) {
      const auto t0 = Clock::now();
      const RelocalisationResult reloc = relocaliser_.relocalise(*frame, *map);
      result.timings.relocalise = msSince(t0);
      if (!reloc.ok) {
        result.state = TrackingState::Lost;
        return result;
      }
      prior = reloc.camera_from_world;
      velocity_.setZero();
      force_coarse = true;
    }
  }
  if (!ok) ok = trackMap(*frame, *map, prior, force_coarse, result);
  just_relocalised_ = false;
  if (!ok) {
    ++lost_streak_;
    result.pose_valid = false;
    state_ = was_lost || lost_streak_ >= config_.lost_frames ? TrackingState::Lost : TrackingState::Dodgy;
    if (state_ == TrackingState::Lost) have_pose_ = false;
    result.state = state_;
    sendStatistics(false);
    return result;
  }
  lost_streak_ = 0;
  if (was_lost) {
    result.relocalised = true;
    just_relocalised_ = true;
  }
  state_ = result.state;
  maybeAddKeyFrame(frame, *map, input, result);
  sendStatistics(false);
  return result;
}

void Tracker::initialiseStep(const std::shared_ptr<const Frame>& frame, const TrackInput& input, TrackResult& result) {
  result.state = TrackingState::Initializing;
  const Eigen::Matrix3d gravity = input.has_gravity ? input.gravity_from_camera : levelCamera();
  const Eigen::Matrix3d* attitude = input.has_attitude ? &input.attitude_from_camera : nullptr;
  const auto note = [&](InitReason reason, const std::string& message) {
    last_init_reason_ = reason;
    last_init_message_ = message;
  };
  const auto retry = [&](const InitResult& why) {
    ++counters_.init_retries;
    counters_.init_retry_reasons.push_back(why.message);
    note(why.reason, why.message);
    InitResult blank;
    if (!initializer_.start(frame, gravity, &blank)) note(blank.reason, blank.message);
    initializer_.setAttitude(attitude);
  };

  if (config_.init_mode == InitMode::Explicit) {
    if (start_requested_) {
      InitResult why;
      if (initializer_.start(frame, gravity, &why)) {
        initializer_.setAttitude(attitude);
        start_requested_ = false;
        note(InitReason::TooLittleMotion, "first keyframe taken; waiting for finishInit");
      } else {
        note(why.reason, why.message);
      }
    } else if (initializer_.started()) {
      const int alive = initializer_.track(frame);
      initializer_.setAttitude(attitude);
      if (alive < config_.init.min_trails) {
        note(InitReason::TrailsLost, "trails lost: " + std::to_string(alive) + " left");
      }
    } else if (last_init_reason_ == InitReason::None) {
      note(InitReason::NotStarted, "waiting for startInit");
    }
    result.init_reason = last_init_reason_;
    result.init_message = last_init_message_;
    return;
  }

  // Automatic: the first keyframe as soon as the view has corners, the second as soon as the parallax suffices.
  if (!initializer_.started()) {
    InitResult why;
    if (!initializer_.start(frame, gravity, &why)) note(why.reason, why.message);
    else note(InitReason::TooLittleMotion, "first keyframe taken");
    initializer_.setAttitude(attitude);
    result.init_reason = last_init_reason_;
    result.init_message = last_init_message_;
    return;
  }
  const int alive = initializer_.track(frame);
  initializer_.setAttitude(attitude);
  if (initializer_.framesSinceStart() <= 1) init_disparity_.clear();
  init_disparity_.push_back(initializer_.medianDisparity());
  if (alive < config_.init.min_trails) {
    InitResult why;
    why.reason = InitReason::TrailsLost;
    why.message = "trails lost: " + std::to_string(alive) + " left (need " + std::to_string(config_.init.min_trails) + ")";
    retry(why);
  } else if (initializer_.framesSinceStart() > config_.init.max_frames) {
    InitResult why;
    why.reason = InitReason::TimedOut;
    why.message = "timed out: no map " + std::to_string(initializer_.framesSinceStart()) +
                  " frames after the first keyframe (last: " + last_init_message_ + ")";
    retry(why);
  } else if (initializer_.medianDisparity() >= config_.init.min_disparity_px) {
    const std::size_t n = init_disparity_.size();
    const bool stalled = n > 10 && init_disparity_[n - 1] < 1.05 * init_disparity_[n - 11];
    const InitResult a = initializer_.attempt(stalled ? config_.init.min_parallax_deg : config_.auto_init_parallax_deg);
    if (a.ok) {
      mapper_.initialise(a);
      map_pending_ = true;
      initializer_.reset();
      result.map_created = true;
      result.map_first_time = a.first->time();
      result.map_second_time = a.second->time();
      note(InitReason::None, a.message);
    } else {
      note(a.reason, a.message);
    }
  } else {
    note(InitReason::TooLittleMotion, "too little motion: the trails moved " +
                                          std::to_string(initializer_.medianDisparity()) + " px (median)");
  }
  result.init_reason = last_init_reason_;
  result.init_message = last_init_message_;
}

void Tracker::project(const Frame& frame, const MapSnapshot& map, const Eigen::Isometry3d& T, const Vector6d& velocity,
                      std::vector<Candidate>& out) {
  out.clear();
  const double max_radius = camera_.maxNormalisedRadius();
  const Eigen::Vector3d centre = T.inverse().translation();
  const bool rolling = config_.readout_time > 0.0 && !velocity.isZero();
  const Eigen::Vector3d v = velocity.head<3>(), w = velocity.tail<3>();
  const int height = frame.height();
  for (const PointView& p : map.points) {
    Eigen::Vector3d Xc = T * p.position;
    if (Xc.z() < 1e-3) continue;
    Eigen::Vector2d xn = Xc.head<2>() / Xc.z();
    if (xn.norm() > max_radius) continue;
    Eigen::Vector2d px = camera_.normalisedToPixel(xn);
    if (rolling) {
      // The row is exposed at its own time: move the point by the camera's motion over that offset.
      const double dt = rowTime(px.y(), height, config_.readout_time);
      Xc += dt * (v + w.cross(Xc));
      if (Xc.z() < 1e-3) continue;
      xn = Xc.head<2>() / Xc.z();
      if (xn.norm() > max_radius) continue;
      px = camera_.normalisedToPixel(xn);
    }
    if (!camera_.inImage(px, 6.0)) continue;
    if ((centre - p.position).dot(p.normal) <= 0.0) continue;  // seen from behind its surface
    const KeyFrameView& source = map.keyframes[static_cast<std::size_t>(p.source_index)];
    Candidate c;
    if (!patchWarp(camera_, source.camera_from_world, T, p.position, p.normal, c.warp)) continue;
    const double det = c.warp.determinant();
    c.level = searchLevel(det, p.source_level);
    // The scale at the chosen level must stay within a factor of two of the source's.
    const double level_det = det * std::pow(4.0, p.source_level - c.level);
    if (level_det < 0.25 || level_det > 4.0) continue;
    c.point = &p;
    c.predicted = px;
    c.source_level = p.source_level;
    out.push_back(c);
  }
}

void Tracker::reproject(const Eigen::Isometry3d& T, const Vector6d& velocity, int height,
                        std::vector<Candidate>& candidates) const {
  // New predictions with a better pose; the warps and levels stay (they barely change with a small correction).
  const bool rolling = config_.readout_time > 0.0 && !velocity.isZero();
  const Eigen::Vector3d v = velocity.head<3>(), w = velocity.tail<3>();
  for (Candidate& c : candidates) {
    Eigen::Vector3d Xc = T * c.point->position;
    if (Xc.z() < 1e-3) continue;
    Eigen::Vector2d px = camera_.project(Xc);
    if (rolling) {
      Xc += rowTime(px.y(), height, config_.readout_time) * (v + w.cross(Xc));
      if (Xc.z() < 1e-3) continue;
      px = camera_.project(Xc);
    }
    c.predicted = px;
  }
}

const WarpedPatch* Tracker::patchFor(const MapSnapshot& map, const Candidate& c) {
  // A warped template stays good while the point's source is the same and the warp has barely changed (the
  // pose changes little between frames): warping 8x8 bilinear samples per point per frame is the cost saved.
  // Keyed by point and search level: the coarse stage's template of a point lives beside its fine one.
  CachedPatch& cached = patches_[(static_cast<std::int64_t>(c.point->id) << 2) | c.level];
  const double scale = std::ldexp(1.0, c.source_level - c.level);
  const bool reusable = cached.last_used != 0 && cached.patch.level == c.level &&
                        cached.version == c.point->version &&
                        (c.warp - cached.patch.warp).cwiseAbs().maxCoeff() * scale < 0.04;
  if (!reusable) {
    const KeyFrameView& source = map.keyframes[static_cast<std::size_t>(c.point->source_index)];
    makeWarpedPatch(*source.frame, c.source_level, c.point->source_pixel, c.warp, c.level, cached.patch);
    cached.version = c.point->version;
  }
  cached.last_used = frame_counter_;
  return &cached.patch;
}

int Tracker::search(const Frame& frame, const MapSnapshot& map, std::vector<Candidate>& candidates, double radius,
                    std::vector<Found>& found, bool fallback_refine, bool record) {
  found.clear();
  int searched = 0;
  for (const Candidate& c : candidates) {
    const WarpedPatch* patch = patchFor(map, c);
    if (!patch->valid) continue;
    ++searched;
    if (record) {
      PointStatistic& stat = statistics_[c.point->id];
      stat.point = c.point->id;
      ++stat.searched;
    }
    const Eigen::Vector2d predicted(zeroToLevel(c.predicted.x(), c.level), zeroToLevel(c.predicted.y(), c.level));
    const cv::Mat& image = frame.image(c.level);
    Eigen::Vector2d at;
    int ssd = 0;
    double mse = 0.0;
    bool ok = false;
    // Corners are searched on the coarser levels (and always in the coarse stage). At level 0 the fine stage
    // aligns the patch directly from the prediction, which the coarse stage or a smooth motion makes good to a
    // pixel or two: level-0 corners would cost half a frame and FAST does not fire on every point every frame.
    // Acceptance scales with the template's contrast: a strongly textured patch under motion blur or H.264 keeps
    // a large residual at the right place (the robust pose rejects what is still wrong).
    const double variance = double(patch->zero_mean_sq) / kPatchPixels;
    const double mse_limit = std::max(config_.max_refined_mse, config_.max_relative_mse * variance);
    const int ssd_limit = std::max(config_.max_ssd, static_cast<int>(2.0 * config_.max_relative_mse * variance * kPatchPixels));
    if (c.level > 0 || !fallback_refine) {
      if (searchCorners(*patch, frame.level(c.level), predicted, radius, ssd_limit, at, ssd)) {
        ok = refineSubPixel(*patch, image, at, 10, mse) && mse < mse_limit;
      }
    }
    if (!ok && fallback_refine) {
      at = predicted;
      ok = refineSubPixel(*patch, image, at, 12, mse) && mse < mse_limit &&
           (at - predicted).squaredNorm() < radius * radius;
    }
    if (!ok) continue;
    Found f;
    f.point = c.point;
    f.pixel = Eigen::Vector2d(levelToZero(at.x(), c.level), levelToZero(at.y(), c.level));
    f.level = c.level;
    found.push_back(f);
  }
  return searched;
}

PoseResult Tracker::solvePose(const std::vector<Found>& found, const Eigen::Isometry3d& T,
                              const Vector6d& velocity, int iterations, double rate_sigma) const {
  std::vector<PoseObservation> obs(found.size());
  const double focal = camera_.focal();
  const int height = camera_.height();
  for (std::size_t i = 0; i < found.size(); ++i) {
    obs[i].point = found[i].point->position;
    obs[i].measured = camera_.pixelToNormalised(found[i].pixel);
    obs[i].sigma = double(1 << found[i].level) / focal;
    obs[i].row_time = rowTime(found[i].pixel.y(), height, config_.readout_time);
  }
  PoseOptimizerConfig c = config_.pose;
  if (iterations > 0) c.iterations = iterations;
  if (config_.readout_time > 0.0) c.angular_velocity_sigma = rate_sigma;
  return optimisePose(obs, T, config_.readout_time > 0.0 ? velocity : Vector6d(Vector6d::Zero()), c);
}

Tracker::FineResult Tracker::fineStage(const Frame& frame, const MapSnapshot& map, Eigen::Isometry3d T,
                                       std::vector<Candidate> candidates, double radius, bool record) {
  const auto t0 = Clock::now();
  FineResult out;
  // A first pass corrects the prior for the rest: a share of the points, searched one level up (corners within a
  // radius twice as wide in level-0 pixels, templates from one level up in their keyframes), then a quick pose.
  // The fine pass then starts within a fraction of a pixel: direct alignment at level 0 needs that (its basin is
  // a few pixels), and it converges in fewer iterations.
  if (config_.fine_first_pass > 0 && !candidates.empty()) {
    std::vector<Candidate> first;
    for (std::size_t i = 0; i < candidates.size() && static_cast<int>(first.size()) < config_.fine_first_pass; ++i) {
      Candidate c = candidates[i];
      const int up = std::max(0, 1 - c.level);
      if (c.source_level + up >= kPyramidLevels) continue;
      c.level += up;
      c.source_level += up;
      first.push_back(c);
    }
    search(frame, map, first, config_.fine_radius_no_coarse, out.found, true, false);
    if (out.found.size() >= 20) {
      const PoseResult early = solvePose(out.found, T, velocity_, 4);
      if (early.ok && early.inliers >= 15) {
        T = early.camera_from_world;
        reproject(T, velocity_, frame.height(), candidates);
      }
    }
  }
  out.searched = search(frame, map, candidates, radius, out.found, true, record);
  out.search_ms = msSince(t0);
  if (static_cast<int>(out.found.size()) < config_.min_inliers) return out;
  struct PoseTimer {
    FineResult& out;
    Clock::time_point start = Clock::now();
    ~PoseTimer() { out.pose_ms = msSince(start); }
  } pose_timer{out};
  if (config_.readout_time <= 0.0) {
    out.pose = solvePose(out.found, T, velocity_);
    return out;
  }
  // Under a rolling shutter the model needs the camera's motion at this frame. With a motion model it is the
  // motion since the last frame, measured once the pose is known, then the pose solved again with it (estimating
  // the rate of turn from the frame's own skew instead was measured worse: 2-3x the ATE on the rendered flights).
  // Without one (right after a relocalisation or a new map) the skew is all there is: the rate of turn is
  // estimated with the pose, loosely held to the prior's.
  const double dt = frame.time() - last_time_;
  const bool known = have_pose_ && dt > 1e-3 && dt < 0.5;
  if (!known) {
    Vector6d v = velocity_;
    v.head<3>().setZero();
    out.pose = solvePose(out.found, T, v, 0, config_.rate_sigma_unknown);
    if (out.pose.ok) {
      out.velocity = out.pose.velocity;
      out.has_velocity = true;
    }
    return out;
  }
  out.pose = solvePose(out.found, T, velocity_);
  if (!out.pose.ok) return out;
  const Vector6d v = logSE3(out.pose.camera_from_world * last_pose_.inverse()) / dt;
  const PoseResult again = solvePose(out.found, out.pose.camera_from_world, v, 4);
  if (again.ok) {
    out.pose = again;
    out.velocity = v;
    out.has_velocity = true;
  }
  return out;
}

bool Tracker::trackMap(const Frame& frame, const MapSnapshot& map, Eigen::Isometry3d T, bool force_coarse,
                       TrackResult& result) {
  const double focal = camera_.focal();
  std::vector<Candidate> candidates;
  auto t0 = Clock::now();
  project(frame, map, T, velocity_, candidates);
  result.timings.project = msSince(t0);
  if (candidates.size() < static_cast<std::size_t>(config_.min_inliers)) return false;
  // The fine stage's points: up to max_points, spread over the map deterministically.
  const auto spread = [&](const Candidate& a, const Candidate& b) {
    return mix(static_cast<std::uint32_t>(a.point->id), frame_counter_) <
           mix(static_cast<std::uint32_t>(b.point->id), frame_counter_);
  };
  if (static_cast<int>(candidates.size()) > config_.max_points) {
    std::nth_element(candidates.begin(), candidates.begin() + config_.max_points, candidates.end(), spread);
    candidates.resize(static_cast<std::size_t>(config_.max_points));
  }

  // The coarse stage when the motion since the last frame is large (or tracking is shaky): few points at the
  // coarse levels with a wide radius.
  const Eigen::Isometry3d prior = T;
  double motion_px = 0.0;
  if (have_pose_) {
    const Eigen::Isometry3d delta = T * last_pose_.inverse();
    motion_px = (logSO3(delta.linear()).norm() + delta.translation().norm() / std::max(0.1, last_mean_depth_)) * focal;
  }
  std::vector<Candidate> fine = candidates;
  if (force_coarse || !have_pose_ || motion_px > config_.coarse_motion_px) {
    t0 = Clock::now();
    // Any point can be searched coarsely: its template is taken from as many levels up in its source keyframe
    // as the search goes up in the frame (a larger, blurrier patch at the same scale).
    std::vector<Candidate> coarse;
    for (Candidate c : candidates) {
      const int up = std::max(0, config_.coarse_min_level - c.level);
      if (c.source_level + up >= kPyramidLevels) continue;
      c.level += up;
      c.source_level += up;
      coarse.push_back(c);
    }
    std::sort(coarse.begin(), coarse.end(), spread);
    if (static_cast<int>(coarse.size()) > config_.coarse_points) coarse.resize(static_cast<std::size_t>(config_.coarse_points));
    if (coarse.size() >= 10) {
      std::vector<Found> found;
      result.coarse_stage = true;
      result.coarse_searched = search(frame, map, coarse, config_.coarse_radius, found, true, false);
      result.coarse_found = static_cast<int>(found.size());
      if (found.size() >= 10) {
        const PoseResult coarse_pose = solvePose(found, T, velocity_);
        if (coarse_pose.ok && coarse_pose.inliers >= 8) {
          T = coarse_pose.camera_from_world;
          reproject(T, velocity_, frame.height(), fine);
        }
      }
    }
    result.timings.coarse = msSince(t0);
  }

  t0 = Clock::now();
  const double radius = result.coarse_stage ? config_.fine_radius : config_.fine_radius_no_coarse;
  FineResult best = fineStage(frame, map, T, fine, radius, true);
  // A coarse stage that found few points can also mislead: when the fine stage then does badly, it tries again
  // from the prior itself and keeps the better outcome.
  const auto inlierShare = [](const FineResult& f) {
    return f.searched > 0 && f.pose.ok ? double(f.pose.inliers) / double(f.searched) : 0.0;
  };
  if (result.coarse_stage && inlierShare(best) < config_.good_share) {
    FineResult again = fineStage(frame, map, prior, candidates, config_.fine_radius_no_coarse, false);
    if (inlierShare(again) > inlierShare(best)) best = std::move(again);
  }
  result.searched = best.searched;
  result.found = static_cast<int>(best.found.size());
  result.timings.search = best.search_ms;
  result.timings.pose = best.pose_ms;
  if (!best.pose.ok || result.found < config_.min_inliers) return false;
  PoseResult& pose = best.pose;
  if (best.has_velocity) velocity_ = best.velocity;
  const std::vector<Found>& found = best.found;
  result.inliers = pose.inliers;
  for (std::size_t i = 0; i < found.size(); ++i)
    if (pose.weights[i] > 0.1) ++statistics_[found[i].point->id].found;
  last_found_ = found;
  last_weights_ = pose.weights;
  if (collect_features_) {
    result.features.reserve(found.size());
    for (std::size_t i = 0; i < found.size(); ++i) {
      result.features.push_back({found[i].pixel.cast<float>(), found[i].level, pose.weights[i] > 0.1});
    }
  }

  const double share = result.searched > 0 ? double(result.inliers) / double(result.searched) : 0.0;
  if (share < config_.lost_share || result.inliers < config_.min_inliers) return false;
  result.state = share >= config_.good_share ? TrackingState::Good : TrackingState::Dodgy;
  result.pose_valid = true;
  result.world_from_camera = pose.camera_from_world.inverse();
  result.covariance = worldCovariance(pose.camera_from_world, pose.covariance);
  std::vector<double> depths;
  for (std::size_t i = 0; i < found.size(); ++i) {
    if (pose.weights[i] <= 0.1) continue;
    const double z = (pose.camera_from_world * found[i].point->position).z();
    if (z > 0.0) depths.push_back(z);
  }
  if (!depths.empty()) {
    std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
    result.mean_depth = depths[depths.size() / 2];
    last_mean_depth_ = result.mean_depth;
  }
  // The motion model.
  if (have_pose_ && config_.readout_time == 0.0) {
    const double dt = frame.time() - last_time_;
    if (dt > 1e-3 && dt < 0.5) velocity_ = logSE3(pose.camera_from_world * last_pose_.inverse()) / dt;
  }
  last_pose_ = pose.camera_from_world;
  last_time_ = frame.time();
  have_pose_ = true;
  return true;
}

void Tracker::maybeAddKeyFrame(const std::shared_ptr<const Frame>& frame, const MapSnapshot& map,
                               const TrackInput& input, TrackResult& result) {
  if (result.state != TrackingState::Good) return;
  if (last_keyframe_inliers_ == 0) last_keyframe_inliers_ = result.inliers;  // the first frame on a new map
  const double since = frame->time() - last_keyframe_time_;
  if (since < std::min(config_.keyframe_min_interval, config_.keyframe_min_interval_view_change)) return;
  if (mapper_.queueSize() > 0) return;
  const Eigen::Vector3d centre = last_pose_.inverse().translation();
  double nearest = 1e18;
  for (const KeyFrameView& kf : map.keyframes)
    nearest = std::min(nearest, (kf.camera_from_world.inverse().translation() - centre).norm());
  // tum_ardrone's rule (far enough from every keyframe relative to the scene depth, or metrically once the scale
  // is known), plus ORB-SLAM's: the view has changed so much that the map's points are running out.
  const bool far = nearest > config_.keyframe_distance * std::max(1e-3, result.mean_depth) ||
                   (input.metric_scale > 0.0 && nearest * input.metric_scale > config_.keyframe_metric_distance);
  const bool view_changed = result.inliers < config_.keyframe_view_change * last_keyframe_inliers_;
  if (!(far && since >= config_.keyframe_min_interval) && !view_changed) return;
  KeyFrameCandidate candidate;
  candidate.frame = frame;
  candidate.camera_from_world = last_pose_;
  candidate.velocity = velocity_;
  for (std::size_t i = 0; i < last_found_.size(); ++i) {
    if (last_weights_[i] < 0.5) continue;
    const Found& f = last_found_[i];
    candidate.measurements.push_back(Measurement{f.point->id, f.pixel, camera_.pixelToNormalised(f.pixel), f.level});
  }
  if (!mapper_.addKeyFrame(std::move(candidate))) return;
  last_keyframe_time_ = frame->time();
  last_keyframe_inliers_ = result.inliers;
  result.keyframe_added = true;
}

void Tracker::sendStatistics(bool force) {
  if (!force && ++frames_since_statistics_ < config_.statistics_every) return;
  frames_since_statistics_ = 0;
  if (statistics_.empty()) return;
  std::vector<PointStatistic> s;
  s.reserve(statistics_.size());
  for (const auto& [id, stat] : statistics_) s.push_back(stat);
  statistics_.clear();
  mapper_.reportStatistics(std::move(s));
}

Matrix6d Tracker::worldCovariance(const Eigen::Isometry3d& camera_from_world, const Matrix6d& covariance) const {
  // The optimiser's covariance is of a left perturbation eps of camera_from_world. world_from_camera then moves by
  // the left world-frame twist -Ad(world_from_camera) eps, whose effect on the position is v + w x t.
  const Eigen::Isometry3d Twc = camera_from_world.inverse();
  const Eigen::Matrix3d R = Twc.linear();
  const Eigen::Vector3d t = Twc.translation();
  Matrix6d Ad = Matrix6d::Zero();
  Ad.topLeftCorner<3, 3>() = R;
  Ad.topRightCorner<3, 3>() = skew(t) * R;
  Ad.bottomRightCorner<3, 3>() = R;
  Matrix6d P = Matrix6d::Identity();
  P.topRightCorner<3, 3>() = -skew(t);
  const Matrix6d J = -P * Ad;
  return J * covariance * J.transpose();
}

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
