/**
 * @file tracker_run.h
 * @brief The visual tracker run over an image sequence with known capture times: what tracker_eval does with a
 * TUM folder and what the tracker's tests and benchmark do with sequences rendered in memory.
 *
 * Frames are taken from a source in order (preloaded or rendered), handed to the Tracker, and every frame's
 * outcome is kept. Without a pose source the tracker runs on its own motion model. The first keyframe's gravity
 * comes from the ground truth's attitude when there is one (standing in for the drone's navdata attitude, which
 * the flight stack averages over a second), else the camera is taken to look horizontally.
 */
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "ardrone_nav/core/evaluation/alignment.h"
#include "ardrone_nav/core/evaluation/tum.h"
#include "ardrone_nav/core/tracking/tracker.h"
#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {
namespace sequences {

using evaluation::EvaluationError;
using evaluation::Trajectory;
using evaluation::AteResult;

struct TrackerRunOptions {
  /// Feed each frame at its timestamp (wall clock), so that the mapper gets only the time it would get in flight;
  /// otherwise flat out.
  bool realtime = false;
  /// Explicit initialisation: startInit() before frame first, finishInit() after frame second (retried on each
  /// later frame while it answers no, each answer recorded). Needs the tracker in InitMode::Explicit.
  std::optional<std::pair<std::size_t, std::size_t>> init_frames;
  bool gravity_from_ground_truth = true;
  /// Once the initialisation has its two keyframes, wait for the mapper to build the map before the next frame, as
  /// PTAM builds it in its tracking thread: flat out, frames would otherwise run on for the ~0.3 s it takes and the
  /// map would arrive already behind the camera.
  bool wait_for_initial_map = false;
  /// s to wait at the end for the mapper to finish what is queued (so that the final map is complete).
  double final_mapping_wait = 10.0;
  /// Called after every frame (progress, live figures).
  std::function<void(std::size_t, const tracking::TrackResult&)> on_frame;
};

/// One frame's outcome.
struct FrameRecord {
  double time = 0.0;
  tracking::TrackResult result;
};

struct TrackerRunResult {
  std::vector<FrameRecord> frames;
  /// The tracked frames' camera poses (SLAM map <- camera optical frame).
  Trajectory trajectory;
  tracking::TrackerCounters counters;
  tracking::MappingStats mapping;
  std::size_t keyframes = 0, map_points = 0;  ///< the map at the end
  std::optional<std::size_t> map_frame;       ///< index of the frame that completed the map
  std::vector<std::string> init_reasons;      ///< explicit mode: finishInit()'s answers until it succeeded
  double wall_seconds = 0.0;
};

/// Gives frame k's grey image (called in order k = 0, 1, ...).
using FrameSource = std::function<Result<bool, EvaluationError>(std::size_t k, cv::Mat& grey)>;

/**
 * @brief Runs @p tracker over @p times.size() frames from @p source.
 * @param ground_truth the camera optical frame in its world (z up) per time, for gravity; may be empty.
 */
Result<TrackerRunResult, EvaluationError> runTracker(tracking::Tracker& tracker, const std::vector<double>& times,
                                                     const FrameSource& source, const Trajectory& ground_truth,
                                                     const TrackerRunOptions& options = {});

/// Sim(3)-aligned ATE of a run's trajectory against the ground truth (nearest timestamps within 5 ms).
Result<AteResult, EvaluationError> runAte(const TrackerRunResult& run, const Trajectory& ground_truth);

/// The q-quantile (0..1) of @p values (nearest rank); 0 for an empty vector.
double quantile(std::vector<double> values, double q);

}  // namespace sequences
}  // namespace core
}  // namespace ardrone_nav
