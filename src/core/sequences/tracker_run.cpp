#include "ardrone_nav/core/sequences/tracker_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

namespace ardrone_nav {
namespace core {
namespace sequences {

using evaluation::AlignmentKind;
using evaluation::AteOptions;
using evaluation::absoluteTrajectoryError;
using evaluation::interpolatePose;

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double rank = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  return values[static_cast<std::size_t>(std::lround(rank))];
}

Result<TrackerRunResult, EvaluationError> runTracker(tracking::Tracker& tracker, const std::vector<double>& times,
                                                     const FrameSource& source, const Trajectory& ground_truth,
                                                     const TrackerRunOptions& options) {
  using Clock = std::chrono::steady_clock;
  TrackerRunResult run;
  if (options.init_frames) {
    const auto [first, second] = *options.init_frames;
    if (first >= second || second >= times.size()) {
      return EvaluationError{"init frames " + std::to_string(first) + " and " + std::to_string(second) +
                             ": need first < second < " + std::to_string(times.size())};
    }
    if (tracker.config().init_mode != tracking::InitMode::Explicit) {
      return EvaluationError{"init frames need the tracker in explicit initialisation mode"};
    }
  }
  const auto wall0 = Clock::now();
  cv::Mat grey;
  bool map_requested = false;
  for (std::size_t k = 0; k < times.size(); ++k) {
    auto got = source(k, grey);
    if (!got) return got.error();
    if (options.realtime) {
      std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(times[k] - times.front())));
    }
    tracking::TrackInput input;
    if (options.gravity_from_ground_truth && ground_truth.size() >= 2) {
      const double t = std::clamp(times[k], ground_truth.front().time, ground_truth.back().time);
      auto pose = interpolatePose(ground_truth, t);
      if (pose) {
        input.has_gravity = true;
        input.gravity_from_camera = pose.value().linear();
      }
    }
    if (options.init_frames && k == options.init_frames->first) tracker.startInit();
    FrameRecord record;
    record.time = times[k];
    record.result = tracker.track(grey, times[k], input);
    if (record.result.map_created && !run.map_frame) {
      run.map_frame = k;
      if (options.wait_for_initial_map) tracker.waitForMapping(10.0);
    }
    if (options.init_frames && k >= options.init_frames->second && !map_requested) {
      const tracking::InitResult init = tracker.finishInit();
      run.init_reasons.push_back(init.ok ? "ok: " + init.message : init.message);
      if (init.ok) {
        map_requested = true;
        run.map_frame = k;
        if (options.wait_for_initial_map) tracker.waitForMapping(10.0);
      }
    }
    if (record.result.pose_valid) run.trajectory.push_back({times[k], record.result.world_from_camera});
    if (options.on_frame) options.on_frame(k, record.result);
    run.frames.push_back(std::move(record));
  }
  tracker.waitForMapping(options.final_mapping_wait);
  run.wall_seconds = std::chrono::duration<double>(Clock::now() - wall0).count();
  run.counters = tracker.counters();
  run.mapping = tracker.mappingStats();
  const auto map = tracker.map();
  run.keyframes = map->keyframes.size();
  run.map_points = map->points.size();
  return run;
}

Result<AteResult, EvaluationError> runAte(const TrackerRunResult& run, const Trajectory& ground_truth) {
  AteOptions options;
  options.alignment = AlignmentKind::kSim3;
  options.association.max_time_difference = 0.005;
  return absoluteTrajectoryError(run.trajectory, ground_truth, options);
}

}  // namespace sequences
}  // namespace core
}  // namespace ardrone_nav
