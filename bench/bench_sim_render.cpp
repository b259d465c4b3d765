// Simulated camera figures: render of the default world (grey and BGR) at a few poses, and render + H.264 encode
// of one 640x360 frame. Budgets: render + encode of one 640x360 frame, median <= 8 ms on one core (issue 3); the
// same with rolling shutter and motion blur on, <= 12 ms (issue 11).
// Run: bench_sim_render --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
// Needs the default world's textures: $ARDRONE_NAV_TEXTURES, $ARDRONE_NAV_WS/textures or <repo>/.ws/textures
// (scripts/extract_textures.py fills them).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "ardrone_nav/core/sim/camera_renderer.h"
#include "ardrone_nav/core/sim/world.h"
#include "ardrone_nav/core/video/h264_encoder.h"

using namespace ardrone_nav::core;
using namespace ardrone_nav::core::sim;

namespace {

// The repository this file is in (CMake compiles it by its absolute path), so the benchmark finds the world
// wherever it is run from.
std::string sourceDir() {
  const std::string file = __FILE__;
  const auto bench = file.rfind("/bench/");
  return bench == std::string::npos ? std::string(".") : file.substr(0, bench);
}

const World& defaultWorld() {
  static const World world = [] {
    WorldLoadOptions options;
    if (defaultTextureDir().empty()) options.variables["textures"] = sourceDir() + "/.ws/textures";
    const std::string path = sourceDir() + "/worlds/room.yaml";
    auto w = World::load(path, options);
    if (!w) {
      std::cerr << "bench_sim_render: " << w.error().message << "\n";
      std::exit(1);
    }
    return std::move(w.value());
  }();
  return world;
}

// Body poses of a drone flying in the room: x, y, z, yaw (deg), pitch (deg).
struct BodyPose {
  double x, y, z, yaw, pitch;
};
const BodyPose kPoses[] = {
    {0.0, 0.0, 1.2, 0.0, 0.0},     // towards the bookcase and posters
    {0.5, -0.5, 1.0, 90.0, 5.0},   // the couch and brick wall, nose down
    {1.0, 0.5, 1.5, -120.0, 0.0},  // the window, table and white wall (poor texture)
    {2.0, 1.0, 0.8, 180.0, -3.0},  // the back wall and door, floor at grazing angle
};

Eigen::Isometry3d cameraPose(const CameraRenderer& r, const BodyPose& p) {
  const double deg = M_PI / 180.0;
  Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
  body.translation() = Eigen::Vector3d(p.x, p.y, p.z);
  body.linear() = (Eigen::AngleAxisd(p.yaw * deg, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(p.pitch * deg, Eigen::Vector3d::UnitY()))
                      .toRotationMatrix();
  return r.cameraPose(body);
}

void BM_SimRenderGrey(benchmark::State& state) {
  CameraRenderer renderer(defaultWorld());
  const Eigen::Isometry3d pose = cameraPose(renderer, kPoses[state.range(0)]);
  cv::Mat image;
  double t = 0.0;
  for (auto _ : state) {
    renderer.renderGrey(pose, t, image);
    benchmark::DoNotOptimize(image.data);
    t += 1.0 / 30.0;
  }
}
BENCHMARK(BM_SimRenderGrey)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

void BM_SimRenderBgr(benchmark::State& state) {
  CameraRenderer renderer(defaultWorld());
  const Eigen::Isometry3d pose = cameraPose(renderer, kPoses[state.range(0)]);
  cv::Mat image;
  double t = 0.0;
  for (auto _ : state) {
    renderer.renderBgr(pose, t, image);
    benchmark::DoNotOptimize(image.data);
    t += 1.0 / 30.0;
  }
}
BENCHMARK(BM_SimRenderBgr)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

// A moving camera (1 m/s forward, 60 deg/s yaw) with rolling shutter and/or motion blur on.
void renderMoving(benchmark::State& state, bool rolling_shutter, bool motion_blur) {
  CameraRendererConfig config = CameraRendererConfig::ardroneFront();
  config.rolling_shutter = rolling_shutter;
  config.motion_blur = motion_blur;
  CameraRenderer renderer(defaultWorld(), config);
  DroneTruth truth;
  truth.position = Eigen::Vector3d(0, 0, 1.2);
  truth.velocity = Eigen::Vector3d(1.0, 0, 0);
  truth.angular_velocity = Eigen::Vector3d(0, 0, 60.0 * M_PI / 180.0);
  const CameraTrajectory traj = CameraRenderer::trajectoryFromTruth(truth, renderer.bodyFromCamera());
  cv::Mat image;
  for (auto _ : state) {
    renderer.renderGrey(traj, 0.0, image);
    benchmark::DoNotOptimize(image.data);
  }
}

void BM_SimRenderGreyRollingShutterBlur(benchmark::State& state) { renderMoving(state, true, true); }
BENCHMARK(BM_SimRenderGreyRollingShutterBlur)->Unit(benchmark::kMillisecond);

void BM_SimRenderGreyRollingShutter(benchmark::State& state) { renderMoving(state, true, false); }
BENCHMARK(BM_SimRenderGreyRollingShutter)->Unit(benchmark::kMillisecond);

void BM_SimRenderGreyMotionBlur(benchmark::State& state) { renderMoving(state, false, true); }
BENCHMARK(BM_SimRenderGreyMotionBlur)->Unit(benchmark::kMillisecond);

// The bottom camera: 320x180 rendered, streamed as 640x360.
void BM_SimRenderBottomGrey(benchmark::State& state) {
  CameraRenderer renderer(defaultWorld(), CameraRendererConfig::ardroneBottom());
  Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
  body.translation() = Eigen::Vector3d(1.0, 0.3, 1.0);
  const Eigen::Isometry3d pose = renderer.cameraPose(body);
  cv::Mat image;
  for (auto _ : state) {
    renderer.renderGrey(pose, 0.0, image);
    benchmark::DoNotOptimize(image.data);
  }
}
BENCHMARK(BM_SimRenderBottomGrey)->Unit(benchmark::kMillisecond);

// What the simulator does per video frame: render the front camera and encode it like the drone (the camera
// moves a little each frame, so the encoder codes real motion, not a still). Effects: rolling shutter and motion
// blur on, the camera flying 1 m/s forward and turning 60 deg/s at each frame's pose (as
// BM_SimRenderGreyRollingShutterBlur).
template <bool Bgr, bool Effects = false>
void renderEncode(benchmark::State& state) {
  CameraRendererConfig config = CameraRendererConfig::ardroneFront();
  config.rolling_shutter = Effects;
  config.motion_blur = Effects;
  CameraRenderer renderer(defaultWorld(), config);
  H264Encoder encoder;
  if (!encoder.ok()) {
    state.SkipWithError(encoder.initError().message.c_str());
    return;
  }
  cv::Mat image;
  int frame = 0;
  for (auto _ : state) {
    BodyPose p = kPoses[0];
    p.yaw = 10.0 * std::sin(frame * 0.05);
    p.x = 0.3 * std::sin(frame * 0.03);
    const Eigen::Isometry3d pose = cameraPose(renderer, p);
    if (Effects) {
      const double deg = M_PI / 180.0;
      DroneTruth truth;
      truth.time = frame / 30.0;
      truth.position = Eigen::Vector3d(p.x, p.y, p.z);
      truth.orientation = Eigen::AngleAxisd(p.yaw * deg, Eigen::Vector3d::UnitZ()) *
                          Eigen::AngleAxisd(p.pitch * deg, Eigen::Vector3d::UnitY());
      truth.velocity = truth.orientation * Eigen::Vector3d(1.0, 0, 0);
      truth.angular_velocity = Eigen::Vector3d(0, 0, 60.0 * deg);
      const CameraTrajectory traj = CameraRenderer::trajectoryFromTruth(truth, renderer.bodyFromCamera());
      if (Bgr) renderer.renderBgr(traj, truth.time, image);
      else renderer.renderGrey(traj, truth.time, image);
    } else if (Bgr) {
      renderer.renderBgr(pose, frame / 30.0, image);
    } else {
      renderer.renderGrey(pose, frame / 30.0, image);
    }
    auto encoded = encoder.encode(image);
    if (!encoded) {
      state.SkipWithError(encoded.error().message.c_str());
      return;
    }
    benchmark::DoNotOptimize(encoded.value().data.data());
    ++frame;
  }
}

void BM_SimRenderEncodeFrame(benchmark::State& state) { renderEncode<false>(state); }
BENCHMARK(BM_SimRenderEncodeFrame)->Unit(benchmark::kMillisecond);

void BM_SimRenderEncodeFrameBgr(benchmark::State& state) { renderEncode<true>(state); }
BENCHMARK(BM_SimRenderEncodeFrameBgr)->Unit(benchmark::kMillisecond);

// Budget (issue 11): render + encode with rolling shutter and motion blur, median <= 12 ms on one core.
void BM_SimRenderEncodeRollingShutterBlur(benchmark::State& state) { renderEncode<false, true>(state); }
BENCHMARK(BM_SimRenderEncodeRollingShutterBlur)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
