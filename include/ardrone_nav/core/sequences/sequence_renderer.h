/**
 * @file sequence_renderer.h
 * @brief The simulated AR.Drone 2.0 front camera rendered along a body trajectory, frame by frame, with the
 * simulator's image effects (rolling shutter, motion blur, H.264 through the core's encoder and decoder): what
 * render_sequence writes to a folder, and what the tracker's tests and benchmark render in memory.
 *
 * Frames lie at T0 + k / fps; by default T0 is the first multiple of 1 / fps at which the trajectory covers the
 * whole frame (every row's time and the blur's derivative), so that sequences rendered with and without effects
 * share their frame times.
 */
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include "ardrone_nav/core/evaluation/camera_yaml.h"
#include "ardrone_nav/core/evaluation/tum.h"
#include "ardrone_nav/core/sim/world.h"
#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {
namespace sequences {

using evaluation::EvaluationError;
using evaluation::Trajectory;
using evaluation::CameraCalibration;

struct SequenceRenderOptions {
  double fps = 30.0;
  bool rolling_shutter = true;   ///< the front camera's 40 ms readout
  bool motion_blur = true;
  int h264_kbit = 1000;          ///< the drone's stream; 0: no codec
  std::uint64_t seed = 1;        ///< image noise
  double noise = -1.0;           ///< grey levels; negative: the renderer's default (2)
  std::optional<double> start;   ///< first frame time (s)
  std::optional<double> duration;  ///< s
  /// The effects off (no rolling shutter, no blur, no codec): the "clean" variant of a sequence.
  static SequenceRenderOptions clean();
};

class SequenceRenderer {
 public:
  /// Checks the trajectory against the frames the options ask for and prepares the renderer and codec.
  static Result<std::unique_ptr<SequenceRenderer>, EvaluationError> create(const sim::World& world,
                                                                           const Trajectory& body,
                                                                           const SequenceRenderOptions& options);
  ~SequenceRenderer();

  std::size_t frames() const;
  double time(std::size_t k) const;
  /// The camera's optical frame in the map at frame k's time (its middle row).
  Eigen::Isometry3d cameraPose(std::size_t k) const;
  /// The camera's optical frame in the map at any time within the trajectory.
  Eigen::Isometry3d cameraPoseAt(double t) const;
  /// Renders frame @p k (in order: the codec's frames depend on the previous ones) into @p grey (CV_8UC1).
  Result<bool, EvaluationError> render(std::size_t k, cv::Mat& grey);
  /// The front camera's calibration (ROS camera_calibration contents).
  CameraCalibration calibration() const;
  /// s, first to last row; 0 without rolling shutter.
  double readoutTime() const;
  /// Bytes the codec produced so far.
  std::uint64_t encodedBytes() const;
  const SequenceRenderOptions& options() const;

 private:
  struct Impl;
  explicit SequenceRenderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace sequences
}  // namespace core
}  // namespace ardrone_nav
