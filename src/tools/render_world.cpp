// render_world: renders a simulated world from one drone pose to a PNG, to see what the simulated cameras see.
//
//   render_world --world worlds/room.yaml --pose X Y Z YAW_DEG --out frame.png
//                [--roll-pitch ROLL_DEG PITCH_DEG] [--camera front|bottom] [--grey] [--noise SIGMA]
//                [--textures DIR] [--time T]
//
// The pose is the drone body's (map frame, REP 103: x forward, y left, z up; yaw counter-clockwise from x); the
// camera sits where the AR.Drone 2.0's does (front: 0.21 m ahead, looking forward). ${textures} in the world
// file is DIR, else $ARDRONE_NAV_TEXTURES, else $ARDRONE_NAV_WS/textures, else <world dir>/../.ws/textures.
// Exit status: 0 written, 1 the world or the image failed, 2 bad arguments.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>

#include <stdlib.h>  // realpath

#include <opencv2/imgcodecs.hpp>

#include "ardrone_nav/core/sim/camera_renderer.h"
#include "ardrone_nav/core/sim/world.h"

using namespace ardrone_nav::core::sim;

namespace {

void usage() {
  std::cerr << "usage: render_world --world FILE --pose X Y Z YAW_DEG --out FILE.png\n"
               "                    [--roll-pitch ROLL_DEG PITCH_DEG] [--camera front|bottom] [--grey]\n"
               "                    [--noise SIGMA] [--textures DIR] [--time T]\n";
}

bool parseDouble(const char* s, double& out) {
  char* end = nullptr;
  out = std::strtod(s, &end);
  return end != s && *end == '\0' && std::isfinite(out);
}

}  // namespace

int main(int argc, char** argv) {
  std::string world_path, out_path, camera = "front", textures;
  double pose[4] = {0, 0, 1, 0}, roll = 0, pitch = 0, time = 0, noise = -1;
  bool have_pose = false, grey = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto need = [&](int n) {
      if (i + n >= argc) {
        std::cerr << "render_world: " << a << " needs " << n << " value(s)\n";
        usage();
        std::exit(2);
      }
    };
    const auto num = [&](int k, double& v) {
      if (!parseDouble(argv[i + k], v)) {
        std::cerr << "render_world: " << a << ": '" << argv[i + k] << "' is not a number\n";
        std::exit(2);
      }
    };
    if (a == "--world") { need(1); world_path = argv[++i]; }
    else if (a == "--out") { need(1); out_path = argv[++i]; }
    else if (a == "--textures") { need(1); textures = argv[++i]; }
    else if (a == "--camera") { need(1); camera = argv[++i]; }
    else if (a == "--grey") { grey = true; }
    else if (a == "--noise") { need(1); num(1, noise); ++i; }
    else if (a == "--time") { need(1); num(1, time); ++i; }
    else if (a == "--pose") { need(4); for (int k = 0; k < 4; ++k) num(k + 1, pose[k]); i += 4; have_pose = true; }
    else if (a == "--roll-pitch") { need(2); num(1, roll); num(2, pitch); i += 2; }
    else if (a == "--help" || a == "-h") { usage(); return 0; }
    else { std::cerr << "render_world: unknown argument " << a << "\n"; usage(); return 2; }
  }
  if (world_path.empty() || out_path.empty() || !have_pose) {
    std::cerr << "render_world: --world, --pose and --out are required\n";
    usage();
    return 2;
  }
  if (camera != "front" && camera != "bottom") {
    std::cerr << "render_world: --camera must be front or bottom\n";
    return 2;
  }
  WorldLoadOptions options;
  if (textures.empty() && defaultTextureDir().empty()) {
    const auto slash = world_path.find_last_of('/');
    const std::string dir = slash == std::string::npos ? "." : world_path.substr(0, slash);
    char* abs = ::realpath((dir + "/..").c_str(), nullptr);
    textures = std::string(abs != nullptr ? abs : dir + "/..") + "/.ws/textures";
    std::free(abs);
  }
  if (!textures.empty()) options.variables["textures"] = textures;
  auto world = World::load(world_path, options);
  if (!world) {
    std::cerr << "render_world: " << world.error().message << "\n";
    return 1;
  }
  CameraRendererConfig config =
      camera == "front" ? CameraRendererConfig::ardroneFront() : CameraRendererConfig::ardroneBottom();
  if (noise >= 0) config.noise_sigma = noise;
  const double deg = 3.14159265358979323846 / 180.0;
  Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
  body.translation() = Eigen::Vector3d(pose[0], pose[1], pose[2]);
  body.linear() = (Eigen::AngleAxisd(pose[3] * deg, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(pitch * deg, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(roll * deg, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  try {
    CameraRenderer renderer(world.value(), config);
    cv::Mat image;
    const auto start = std::chrono::steady_clock::now();
    if (grey) renderer.renderGrey(renderer.cameraPose(body), time, image);
    else renderer.renderBgr(renderer.cameraPose(body), time, image);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    // Maximum PNG compression: noisy camera images compress poorly, and these files end up in docs.
    if (!cv::imwrite(out_path, image, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
      std::cerr << "render_world: cannot write " << out_path << "\n";
      return 1;
    }
    std::cout << "render_world: " << out_path << " (" << image.cols << "x" << image.rows << ", " << ms
              << " ms, first frame)\n";
  } catch (const std::exception& e) {
    std::cerr << "render_world: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
