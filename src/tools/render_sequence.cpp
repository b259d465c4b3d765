// render_sequence: renders the simulated AR.Drone 2.0's front camera along a trajectory into a TUM RGB-D-style
// folder, the input of the visual tracker's offline tests and benchmarks (docs/evaluation.md).
//
//   render_sequence --world W --trajectory T.tum --out DIR [--fps 30] [--seed S] [--rolling-shutter on|off]
//                   [--motion-blur on|off] [--h264 KBIT] [--start T0] [--duration D] [--textures DIR]
//                   [--noise SIGMA]
//
// Frames are at T0 + k / fps; by default T0 is the first multiple of 1 / fps at which the trajectory covers the
// whole frame (every row's time, and the blur's derivative), and they run to the last frame it covers.
// The trajectory is of the drone's body (TUM format, map <- body, REP 103, as the simulator writes its ground
// truth), interpolated between its samples (position linear, rotation slerp). The camera is the simulator's front
// camera (CameraRendererConfig::ardroneFront(): mount, intrinsics, distortion, noise) with the simulator's image
// effects; by default as the real drone delivers it: rolling shutter (40 ms readout), motion blur, H.264 at
// 1000 kbit/s with the simulator's encoder settings, decoded by the core's decoder. --h264 0: no codec.
//
// DIR (created; it must be empty or new) gets rgb/<timestamp>.png (8-bit grey), rgb.txt (`timestamp filename`,
// the frame's time is its middle row's), groundtruth.txt (the camera optical frame in the map at each frame's
// time, TUM format), camera.yaml (the front camera's calibration, ROS camera_calibration format).
// ${textures} in the world file is DIR, else $ARDRONE_NAV_TEXTURES, else $ARDRONE_NAV_WS/textures, else
// <world dir>/../.ws/textures (as render_world).
// Exit status: 0 written, 1 failed (world, trajectory, codec, output), 2 bad arguments.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <stdlib.h>  // realpath

#include <opencv2/imgcodecs.hpp>

#include "ardrone_nav/core/evaluation/camera_yaml.h"
#include "ardrone_nav/core/evaluation/tum.h"
#include "ardrone_nav/core/sequences/sequence_renderer.h"
#include "ardrone_nav/core/sim/world.h"
#include "cli_args.h"

namespace core = ardrone_nav::core;
namespace evaluation = ardrone_nav::core::evaluation;
namespace sequences = ardrone_nav::core::sequences;
namespace sim = ardrone_nav::core::sim;
namespace fs = std::filesystem;

namespace {

void usage() {
  std::cerr << "usage: render_sequence --world FILE --trajectory BODY.tum --out DIR [--fps 30] [--seed S]\n"
               "                       [--rolling-shutter on|off] [--motion-blur on|off] [--h264 KBIT]\n"
               "                       [--start T0] [--duration D] [--textures DIR] [--noise SIGMA]\n"
               "  defaults: 30 fps, seed 1, rolling shutter on, motion blur on, --h264 1000 (0: no codec), noise 2\n"
               "  grey levels; frames at multiples of 1/fps, from the first to the last the trajectory covers whole\n";
}

[[noreturn]] void badArgument(const std::string& what) {
  std::cerr << "render_sequence: " << what << "\n";
  usage();
  std::exit(2);
}

bool parseDouble(const char* s, double& out) {
  char* end = nullptr;
  out = std::strtod(s, &end);
  return end != s && *end == '\0' && std::isfinite(out);
}

struct Options {
  std::string world, trajectory, out, textures;
  double fps = 30.0;
  std::uint64_t seed = 1;
  bool rolling_shutter = true;
  bool motion_blur = true;
  std::uint64_t h264_kbit = 1000;
  std::optional<double> start, duration;
  double noise = -1.0;  // < 0: the renderer's default
};

Options parseArguments(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      usage();
      std::exit(0);
    }
    static const char* const kFlags[] = {"--world",       "--trajectory", "--out",    "--textures",
                                         "--fps",         "--seed",       "--h264",   "--rolling-shutter",
                                         "--motion-blur", "--start",      "--duration", "--noise"};
    if (std::none_of(std::begin(kFlags), std::end(kFlags), [&](const char* f) { return a == f; })) {
      badArgument("unknown argument " + a);
    }
    if (i + 1 >= argc) badArgument(a + " needs a value");
    const char* v = argv[++i];
    const auto number = [&](double& out) {
      if (!parseDouble(v, out)) badArgument(a + ": '" + v + "' is not a number");
    };
    const auto onOff = [&]() {
      if (std::string(v) == "on") return true;
      if (std::string(v) == "off") return false;
      badArgument(a + " must be on or off, got '" + v + "'");
    };
    if (a == "--world") {
      o.world = v;
    } else if (a == "--trajectory") {
      o.trajectory = v;
    } else if (a == "--out") {
      o.out = v;
    } else if (a == "--textures") {
      o.textures = v;
    } else if (a == "--fps") {
      number(o.fps);
      if (!(o.fps > 0.0 && o.fps <= 1000.0)) badArgument("--fps must be in (0, 1000], got " + std::string(v));
    } else if (a == "--seed") {
      if (!ardrone_nav::tools::parseUnsigned(v, UINT64_MAX, o.seed)) {
        badArgument("--seed must be an unsigned integer, got '" + std::string(v) + "'");
      }
    } else if (a == "--rolling-shutter") {
      o.rolling_shutter = onOff();
    } else if (a == "--motion-blur") {
      o.motion_blur = onOff();
    } else if (a == "--h264") {
      if (!ardrone_nav::tools::parseUnsigned(v, 100000, o.h264_kbit)) {
        badArgument("--h264 must be a bit rate in kbit/s from 0 (no codec) to 100000, got '" + std::string(v) + "'");
      }
    } else if (a == "--start") {
      double t = 0.0;
      number(t);
      o.start = t;
    } else if (a == "--duration") {
      double d = 0.0;
      number(d);
      if (!(d > 0.0)) badArgument("--duration must be positive, got " + std::string(v));
      o.duration = d;
    } else if (a == "--noise") {
      number(o.noise);
      if (!(o.noise >= 0.0 && o.noise <= 50.0)) badArgument("--noise must be in [0, 50] grey levels, got " + std::string(v));
    } else {
      badArgument("unknown argument " + a);
    }
  }
  if (o.world.empty() || o.trajectory.empty() || o.out.empty()) {
    badArgument("--world, --trajectory and --out are required");
  }
  return o;
}

std::string textureDirFor(const Options& o) {
  if (!o.textures.empty() || !sim::defaultTextureDir().empty()) return o.textures;
  const auto slash = o.world.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : o.world.substr(0, slash);
  char* abs = ::realpath((dir + "/..").c_str(), nullptr);
  const std::string textures = std::string(abs != nullptr ? abs : dir + "/..") + "/.ws/textures";
  std::free(abs);
  return textures;
}

int fail(const std::string& what) {
  std::cerr << "render_sequence: " << what << "\n";
  return 1;
}

std::string stamp(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parseArguments(argc, argv);

  auto body_trajectory = evaluation::readTum(o.trajectory);
  if (!body_trajectory) return fail(body_trajectory.error().message);
  const evaluation::Trajectory& body = body_trajectory.value();
  if (body.size() < 2) return fail(o.trajectory + ": needs at least 2 poses, has " + std::to_string(body.size()));

  sim::WorldLoadOptions world_options;
  const std::string textures = textureDirFor(o);
  if (!textures.empty()) world_options.variables["textures"] = textures;
  auto world = sim::World::load(o.world, world_options);
  if (!world) return fail(world.error().message);

  sequences::SequenceRenderOptions options;
  options.fps = o.fps;
  options.rolling_shutter = o.rolling_shutter;
  options.motion_blur = o.motion_blur;
  options.h264_kbit = o.h264_kbit;
  options.seed = o.seed;
  options.noise = o.noise;
  options.start = o.start;
  options.duration = o.duration;
  auto created = sequences::SequenceRenderer::create(world.value(), body, options);
  if (!created) return fail(o.trajectory + ": " + created.error().message);
  sequences::SequenceRenderer& renderer = *created.value();
  const std::size_t frames = renderer.frames();

  std::error_code ec;
  if (fs::exists(o.out, ec) && !(fs::is_directory(o.out, ec) && fs::is_empty(o.out, ec))) {
    return fail(o.out + " exists and is not an empty directory (remove it or choose another)");
  }
  fs::create_directories(fs::path(o.out) / "rgb", ec);
  if (ec) return fail("cannot create " + o.out + "/rgb: " + ec.message());
  if (auto e = evaluation::writeCameraYaml((fs::path(o.out) / "camera.yaml").string(), renderer.calibration())) {
    return fail(e->message);
  }

  std::cout << "render_sequence: " << frames << " frames at " << o.fps << " fps from " << stamp(renderer.time(0))
            << " s, rolling shutter " << (o.rolling_shutter ? "on" : "off") << ", motion blur "
            << (o.motion_blur ? "on" : "off") << ", "
            << (o.h264_kbit > 0 ? "H.264 " + std::to_string(o.h264_kbit) + " kbit/s" : std::string("no codec"))
            << " -> " << o.out << std::endl;

  std::string list = "# rendered by render_sequence from " + o.trajectory + " in " + o.world +
                     "\n# timestamp filename\n";
  evaluation::Trajectory truth;
  cv::Mat image;
  double render_s = 0.0, write_s = 0.0;
  const std::size_t report_every = std::max<std::size_t>(1, (frames + 9) / 10);
  using Clock = std::chrono::steady_clock;
  const auto seconds = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };
  for (std::size_t k = 0; k < frames; ++k) {
    const double t = renderer.time(k);
    const auto a = Clock::now();
    auto rendered = renderer.render(k, image);
    if (!rendered) return fail(rendered.error().message);
    const auto b = Clock::now();
    const std::string name = "rgb/" + stamp(t) + ".png";
    if (!cv::imwrite((fs::path(o.out) / name).string(), image)) return fail("cannot write " + o.out + "/" + name);
    const auto c = Clock::now();
    render_s += seconds(a, b);
    write_s += seconds(b, c);
    list += stamp(t) + " " + name + "\n";
    truth.push_back({t, renderer.cameraPose(k)});
    if ((k + 1) % report_every == 0 || k + 1 == frames) {
      std::cout << "render_sequence: " << k + 1 << "/" << frames << " frames (" << (100 * (k + 1)) / frames << " %)"
                << std::endl;
    }
  }
  std::ofstream rgb_txt(fs::path(o.out) / "rgb.txt");
  rgb_txt << list;
  rgb_txt.close();
  if (!rgb_txt) return fail("cannot write " + o.out + "/rgb.txt");
  if (auto e = evaluation::writeTum((fs::path(o.out) / "groundtruth.txt").string(), truth,
                                    "camera optical frame (z forward, x right, y down) in map, render_sequence\n"
                                    "timestamp tx ty tz qx qy qz qw")) {
    return fail(e->message);
  }
  const double n = static_cast<double>(frames);
  char summary[512];
  std::snprintf(summary, sizeof summary, "render_sequence: %zu frames in %s, %.1f ms per frame (render and codec %.1f, PNG %.1f)",
                frames, o.out.c_str(), 1e3 * (render_s + write_s) / n, 1e3 * render_s / n, 1e3 * write_s / n);
  std::cout << summary;
  if (o.h264_kbit > 0) {
    std::cout << ", stream " << std::lround(static_cast<double>(renderer.encodedBytes()) * 8.0 * o.fps / n / 1000.0)
              << " kbit/s";
  }
  std::cout << std::endl;
  return 0;
}
