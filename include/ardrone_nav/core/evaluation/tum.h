/**
 * @file tum.h
 * @brief Trajectories in the TUM RGB-D benchmark's text format, and poses interpolated between their samples.
 *
 * A TUM trajectory file has one pose per line, `timestamp tx ty tz qx qy qz qw`: seconds, metres, and the unit
 * quaternion of the pose's rotation (Hamilton, x y z w). The pose is parent <- child: for the simulator's ground
 * truth `map <- base_link` (REP 103), for a camera trajectory `world <- camera optical frame`. Lines starting with
 * `#` (after optional whitespace) and empty lines are comments; fields are separated by any whitespace.
 */
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {
namespace evaluation {

/// What went wrong reading, writing or evaluating: a complete message naming the file, line or input at fault.
struct EvaluationError {
  std::string message;
};

/// One pose of a trajectory at a time.
struct StampedPose {
  double time = 0.0;  ///< s
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< parent <- child
};

/// Poses in strictly increasing time.
using Trajectory = std::vector<StampedPose>;

/**
 * @brief Parses TUM trajectory text. @p name (a file name) prefixes every error as "name:line: what".
 *
 * Every pose line must have exactly eight finite numbers; the quaternion must have a norm within 1 % of 1 (it is
 * then normalised: files keep 4 to 9 digits); times must increase strictly. Any byte sequence gives a trajectory
 * or an error, never a crash. An empty trajectory (only comments) is valid here; the users that need poses say so.
 */
Result<Trajectory, EvaluationError> parseTum(const std::string& text, const std::string& name);

/// Reads a TUM trajectory file (parseTum on its contents); an unreadable file is an error naming it.
Result<Trajectory, EvaluationError> readTum(const std::string& path);

/// TUM text of @p trajectory: optional `# ` comment lines (one per line of @p comment), then one line per pose
/// with 9 decimals for the time and the translation and 9 significant digits for the quaternion (qw >= 0).
std::string formatTum(const Trajectory& trajectory, const std::string& comment = "");

/// Writes formatTum() to @p path; an error names the file when it cannot be written.
std::optional<EvaluationError> writeTum(const std::string& path, const Trajectory& trajectory,
                                        const std::string& comment = "");

/**
 * @brief The pose at @p time between the samples around it: the position linearly, the rotation by slerp (the
 * shorter way). A time outside [first, last] is an error, never an extrapolation; so is an empty trajectory.
 */
Result<Eigen::Isometry3d, EvaluationError> interpolatePose(const Trajectory& trajectory, double time);

/// Pose interpolated at @p fraction in [0, 1] from @p a to @p b (position linear, rotation slerp).
Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double fraction);

}  // namespace evaluation
}  // namespace core
}  // namespace ardrone_nav
