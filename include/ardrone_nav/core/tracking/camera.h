/**
 * @file camera.h
 * @brief The tracker's camera model: a pinhole with ROS's plumb_bob distortion (OpenCV's five coefficients k1 k2
 * p1 p2 k3), as a sensor_msgs/CameraInfo describes it.
 *
 * The tracker never undistorts images: it finds features in the distorted image and undistorts their positions.
 * Undistortion is a Newton iteration run to convergence (OpenCV's cv::undistortPoints stops after 5 fixed-point
 * iterations, which leaves ~0.1 px at the corners of the AR.Drone's strongly distorted front camera, k1 = -0.52).
 * Patch warps need the distortion's Jacobian, which distortJacobian() gives.
 *
 * Conventions: pixel (0, 0) has its centre at (0, 0) (OpenCV, ROS); "normalised" coordinates are the undistorted
 * x/z, y/z of the optical frame (z forward, x right, y down).
 */
#pragma once

#include <string>

#include <Eigen/Core>

namespace ardrone_nav {
namespace core {
namespace tracking {

/// Calibration of a plumb_bob camera, as in a ROS camera_calibration YAML file or a CameraInfo.
struct CameraParameters {
  int width = 640;
  int height = 360;
  double fx = 570.0, fy = 570.0, cx = 320.0, cy = 180.0;
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0, k3 = 0.0;

  /// The simulated AR.Drone 2.0 front camera (config/ardrone_front.yaml).
  static CameraParameters ardroneFront();
};

/**
 * @brief A calibrated camera: projection, unprojection and their Jacobians. Cheap to copy; thread-safe (const).
 */
class Camera {
 public:
  Camera() : Camera(CameraParameters{}) {}
  /// Throws std::invalid_argument when validate() finds a problem.
  explicit Camera(const CameraParameters& parameters);

  /// Empty when @p parameters describe a usable camera, else what is wrong (size, focal length, a distortion that
  /// folds over inside the image).
  static std::string validate(const CameraParameters& parameters);

  const CameraParameters& parameters() const { return p_; }
  int width() const { return p_.width; }
  int height() const { return p_.height; }
  double focal() const { return 0.5 * (p_.fx + p_.fy); }
  bool hasDistortion() const { return has_distortion_; }

  /// Normalised undistorted -> normalised distorted coordinates.
  Eigen::Vector2d distort(const Eigen::Vector2d& xn) const;
  /// d distort / d xn (2x2).
  Eigen::Matrix2d distortJacobian(const Eigen::Vector2d& xn) const;
  /// Normalised undistorted coordinates -> pixel.
  Eigen::Vector2d normalisedToPixel(const Eigen::Vector2d& xn) const;
  /// d pixel / d normalised (2x2): the focal lengths times distortJacobian().
  Eigen::Matrix2d pixelJacobian(const Eigen::Vector2d& xn) const;
  /// Pixel -> normalised undistorted coordinates, by Newton iterations to convergence (|step| < 1e-12).
  Eigen::Vector2d pixelToNormalised(const Eigen::Vector2d& pixel) const;
  /// A point of the optical frame (z > 0) -> pixel.
  Eigen::Vector2d project(const Eigen::Vector3d& point_in_camera) const {
    return normalisedToPixel(point_in_camera.head<2>() / point_in_camera.z());
  }
  /// The unit viewing ray of a pixel.
  Eigen::Vector3d ray(const Eigen::Vector2d& pixel) const {
    const Eigen::Vector2d xn = pixelToNormalised(pixel);
    return Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
  }
  /// True when the pixel lies inside the image with @p border pixels to spare.
  bool inImage(const Eigen::Vector2d& pixel, double border = 0.0) const {
    return pixel.x() >= border && pixel.y() >= border && pixel.x() <= p_.width - 1 - border &&
           pixel.y() <= p_.height - 1 - border;
  }
  /// Largest |xn| (radius in normalised coordinates) that the image reaches: projections beyond it are rejected,
  /// since a polynomial distortion folds back outside its calibrated range.
  double maxNormalisedRadius() const { return max_radius_; }

 private:
  CameraParameters p_;
  bool has_distortion_ = false;
  double max_radius_ = 0.0;
};

}  // namespace tracking
}  // namespace core
}  // namespace ardrone_nav
