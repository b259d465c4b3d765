/**
 * @file camera_yaml.h
 * @brief A monocular camera calibration in the YAML format of ROS's camera_calibration and camera_info_manager
 * (config/ardrone_front.yaml is one): image_width, image_height, camera_name, camera_matrix, distortion_model,
 * distortion_coefficients, rectification_matrix, projection_matrix; each matrix as {rows, cols, data}.
 */
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "ardrone_nav/core/evaluation/tum.h"  // EvaluationError
#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {
namespace evaluation {

/// A pinhole camera with its distortion, as a ROS CameraInfo of a monocular camera holds it.
struct CameraCalibration {
  std::string camera_name;
  int width = 0;   ///< px
  int height = 0;  ///< px
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  ///< px, OpenCV convention (pixel centres at integers)
  /// "plumb_bob" (k1 k2 p1 p2 k3), "rational_polynomial" (k1 k2 p1 p2 k3 k4 k5 k6) or "equidistant" (k1..k4).
  std::string distortion_model = "plumb_bob";
  std::vector<double> distortion;  ///< as many coefficients as the model has
};

/**
 * @brief Parses calibration YAML; @p name prefixes errors as "name:line: field: what".
 *
 * Refuses, naming the field, what CameraCalibration cannot represent or what is not a calibration: a missing or
 * unknown field, a matrix whose rows x cols is not its data's size or not the expected shape, a camera matrix
 * with skew or a last row other than 0 0 1, non-positive sizes or focal lengths, a distortion model other than
 * the three above or with the wrong number of coefficients, a rectification matrix other than the identity or a
 * projection matrix with a non-zero last column (those belong to one camera of a stereo pair). The projection
 * matrix's left 3x3 (the rectified image's camera matrix) is not kept.
 */
Result<CameraCalibration, EvaluationError> parseCameraYaml(const std::string& text, const std::string& name);

/// Reads a calibration file (parseCameraYaml on its contents).
Result<CameraCalibration, EvaluationError> readCameraYaml(const std::string& path);

/// The YAML text of @p calibration in the layout of config/ardrone_front.yaml: identity rectification and
/// projection matrix [K | 0]. Numbers are written so that they read back exactly.
std::string formatCameraYaml(const CameraCalibration& calibration);

/// Writes formatCameraYaml() to @p path; an invalid calibration (what parseCameraYaml refuses) or an unwritable
/// file is an error.
std::optional<EvaluationError> writeCameraYaml(const std::string& path, const CameraCalibration& calibration);

/// Empty when @p calibration is one parseCameraYaml() would accept, else what is wrong (naming the field).
std::string validateCalibration(const CameraCalibration& calibration);

}  // namespace evaluation
}  // namespace core
}  // namespace ardrone_nav
