/**
 * @file camera_renderer.h
 * @brief Renders the simulated AR.Drone 2.0's cameras (front 640x360, bottom) from a World: exact perspective
 * texture mapping with exact visibility, trilinear mip-mapping, plumb_bob lens distortion, image noise, and
 * optional motion blur and rolling shutter.
 *
 * Frames: the camera pose is world <- camera *optical* frame (z forward, x right, y down, REP 103 optical
 * convention). Pixel coordinates follow OpenCV: pixel (0, 0) has its centre at (0, 0), so a rendered point
 * appears where cv::projectPoints() puts it with the same camera matrix and distortion coefficients.
 *
 * How (see docs/simulator-world.md): for every output pixel the undistorted viewing ray is computed once (a map);
 * per frame every surface gets a 3x3 matrix from viewing rays to its (a, b, 1/depth) and one to texture
 * coordinates, and its projected polygon. The image is split into 16x16 tiles; each tile gets the surfaces that
 * can be seen in it (occluded ones are dropped by an exact inverse-depth bound). A tile fully covered by one
 * visible surface is shaded without visibility tests; the others test each candidate per pixel (nearest wins)
 * and supersample the pixels on an edge between surfaces.
 */
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include "ardrone_nav/core/sim/sim_types.h"
#include "ardrone_nav/core/sim/world.h"

namespace ardrone_nav {
namespace core {
namespace sim {

/// A pinhole camera with plumb_bob (OpenCV 5-coefficient) distortion, as in a ROS CameraInfo.
struct CameraIntrinsics {
  int width = 640;   ///< px
  int height = 360;  ///< px
  double fx = 570.0, fy = 570.0;  ///< px
  double cx = 320.0, cy = 180.0;  ///< px, OpenCV convention (pixel centres at integers)
  double k1 = -0.52, k2 = 0.27, p1 = 0.0, p2 = 0.0, k3 = 0.0;  ///< plumb_bob: radial k1 k2 k3, tangential p1 p2

  /// Pixel of a point given in the optical frame (z > 0), through the distortion model; what cv::projectPoints does.
  Eigen::Vector2d project(const Eigen::Vector3d& point_in_camera) const;
  /// The distortion model on a normalised undistorted point (x/z, y/z) -> normalised distorted point.
  Eigen::Vector2d distort(const Eigen::Vector2d& normalised) const;
};

/// Everything a CameraRenderer needs besides the world.
struct CameraRendererConfig {
  CameraIntrinsics intrinsics;
  /// body <- camera optical frame. Front camera: 0.21 m ahead of the body origin looking along body +x.
  Eigen::Isometry3d body_from_camera = Eigen::Isometry3d::Identity();
  /// Size of the delivered image when it differs from the rendered one (the bottom camera renders its sensor's
  /// resolution and the drone streams it upscaled to 640x360); 0 x 0: deliver the rendered image as is.
  int stream_width = 0;
  int stream_height = 0;
  double noise_sigma = 2.0;  ///< grey levels, Gaussian, white, added per pixel (and per channel) before rounding
  std::uint64_t seed = 1;    ///< noise seed: the same seed, pose and time give the same image
  bool rolling_shutter = false;
  /// s, first to last row (~40 ms on the drone, drone-figures.md §3.1). Row r is exposed at
  /// time + (r / (height - 1) - 0.5) * readout_time: the frame's time is the middle row's.
  double readout_time = 0.040;
  bool motion_blur = false;
  double exposure_time = 0.008;  ///< s, motion-blur exposure (centred on each row's time)
  /// Renders rolling shutter and motion blur with the straightforward reference algorithms instead of the fast
  /// ones (each row's matrices from its own pose; the blur one pixel and one float bilinear sample at a time).
  /// The same physical model, several times slower: for the tests that bound the fast path's difference.
  bool reference_effects = false;
  bool antialias_edges = true;   ///< 4 samples per pixel on the edges between surfaces
  double near_clip = 0.02;       ///< m: nothing nearer than this to the camera is drawn
  unsigned char background = 0;  ///< grey level where no surface is seen

  /// The front camera as drone-figures.md §3.2 recommends: 640x360, fx = fy = 570, cx 320, cy 180,
  /// k1 -0.52, k2 0.27, mounted 0.21 m ahead of the body origin looking along body +x.
  static CameraRendererConfig ardroneFront();
  /// The bottom camera (§3.3): the part of its 320x240 sensor image that the drone streams (320x180 at
  /// fx = fy = 350, HFOV 49 deg), upscaled to 640x360; looks down (body -z), image top towards body +x.
  static CameraRendererConfig ardroneBottom();
};

/// Camera pose (world <- optical frame) as a function of time, for rolling shutter and motion blur.
using CameraTrajectory = std::function<Eigen::Isometry3d(double time)>;

/**
 * @brief Renders one camera of a world. Construction prepares the textures (mip pyramids) and the ray map;
 * rendering allocates nothing after the first frame of a kind.
 *
 * Not thread-safe (it keeps scratch buffers): one renderer per thread. The world may be destroyed after
 * construction. Throws std::invalid_argument from the constructor when the configuration is invalid (see
 * validate()).
 */
class CameraRenderer {
 public:
  explicit CameraRenderer(const World& world, CameraRendererConfig config = CameraRendererConfig::ardroneFront());
  ~CameraRenderer();
  CameraRenderer(CameraRenderer&&) noexcept;
  CameraRenderer& operator=(CameraRenderer&&) noexcept;
  CameraRenderer(const CameraRenderer&) = delete;
  CameraRenderer& operator=(const CameraRenderer&) = delete;

  /// Empty when @p config can be rendered, else what is wrong (size, focal length, a distortion that folds).
  static std::string validate(const CameraRendererConfig& config);

  /// Renders a grey image (CV_8UC1) of a camera that does not move (rolling shutter and blur then do nothing).
  void renderGrey(const Eigen::Isometry3d& world_from_camera, double time, cv::Mat& out);
  /// Renders a BGR image (CV_8UC3) of a camera that does not move.
  void renderBgr(const Eigen::Isometry3d& world_from_camera, double time, cv::Mat& out);
  /// Renders a grey image of a moving camera: each row at its own time (rolling shutter), blurred over the
  /// exposure (motion blur), as the configuration asks. @p time is the frame's (middle row's) time.
  void renderGrey(const CameraTrajectory& trajectory, double time, cv::Mat& out);
  /// Renders a BGR image of a moving camera.
  void renderBgr(const CameraTrajectory& trajectory, double time, cv::Mat& out);

  /// Camera pose (world <- optical) of a body pose (world <- body).
  Eigen::Isometry3d cameraPose(const Eigen::Isometry3d& world_from_body) const;
  /// body <- camera optical frame: what the estimator needs to relate camera and body.
  const Eigen::Isometry3d& bodyFromCamera() const;
  const CameraRendererConfig& config() const;

  /**
   * @brief The camera trajectory of a body moving with constant velocity and angular velocity from @p truth
   * (its position, orientation, world-frame velocity and body-frame angular velocity at truth.time).
   */
  static CameraTrajectory trajectoryFromTruth(const DroneTruth& truth, const Eigen::Isometry3d& body_from_camera);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
