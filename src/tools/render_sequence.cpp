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
#include "ardrone_nav/core/sim/camera_renderer.h"
#include "ardrone_nav/core/sim/world.h"
#include "ardrone_nav/core/video/h264_decoder.h"
#include "ardrone_nav/core/video/h264_encoder.h"
#include "cli_args.h"

namespace core = ardrone_nav::core;
namespace evaluation = ardrone_nav::core::evaluation;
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

  sim::CameraRendererConfig config = sim::CameraRendererConfig::ardroneFront();
  config.rolling_shutter = o.rolling_shutter;
  config.motion_blur = o.motion_blur;
  config.seed = o.seed;
  if (o.noise >= 0.0) config.noise_sigma = o.noise;

  // Every row of a frame is rendered at its own time, and motion blur differentiates the trajectory 1 ms either
  // side of a row's time: a frame needs the trajectory over [t - margin, t + margin].
  const double margin = (o.rolling_shutter ? 0.5 * config.readout_time : 0.0) + (o.motion_blur ? 0.0011 : 0.0);
  const double first_possible = body.front().time + margin, last_possible = body.back().time - margin;
  const double period = 1.0 / o.fps;
  // By default the frames lie on the grid k / fps, so that sequences rendered with and without the effects (whose
  // margins differ) share their frame times.
  const double t0 = o.start.value_or(std::ceil(first_possible * o.fps - 1e-9) * period);
  if (t0 < first_possible - 1e-9) {
    return fail("--start " + stamp(t0) + ": the first frame's rows need the trajectory from " + stamp(t0 - margin) +
                " s, but it starts at " + stamp(body.front().time) + " s (earliest start " + stamp(first_possible) +
                ")");
  }
  std::size_t frames = 0;
  if (o.duration) {
    frames = static_cast<std::size_t>(std::ceil(*o.duration * o.fps - 1e-9));
    const double last = t0 + static_cast<double>(frames - 1) * period;
    if (last > last_possible + 1e-9) {
      return fail("--duration " + stamp(*o.duration) + ": the last frame at " + stamp(last) +
                  " s needs the trajectory up to " + stamp(last + margin) + " s, but it ends at " +
                  stamp(body.back().time) + " s");
    }
  } else if (t0 <= last_possible + 1e-9) {
    frames = static_cast<std::size_t>(std::floor((last_possible - t0) / period + 1e-9)) + 1;
  }
  if (frames == 0) {
    return fail(o.trajectory + ": from " + stamp(t0) + " s to its end at " + stamp(body.back().time) +
                " s there is no room for one frame (" + stamp(2 * margin) + " s with these effects)");
  }

  std::error_code ec;
  if (fs::exists(o.out, ec) && !(fs::is_directory(o.out, ec) && fs::is_empty(o.out, ec))) {
    return fail(o.out + " exists and is not an empty directory (remove it or choose another)");
  }
  fs::create_directories(fs::path(o.out) / "rgb", ec);
  if (ec) return fail("cannot create " + o.out + "/rgb: " + ec.message());

  try {
    sim::CameraRenderer renderer(world.value(), config);
    const Eigen::Isometry3d body_from_camera = renderer.bodyFromCamera();
    // The camera at any time the renderer asks for; clamped to the trajectory's span, which only the blur's
    // 1 ms derivative step at the very ends can leave.
    const sim::CameraTrajectory camera = [&](double t) {
      const double clamped = std::min(std::max(t, body.front().time), body.back().time);
      return evaluation::interpolatePose(body, clamped).value() * body_from_camera;
    };

    std::optional<core::H264Encoder> encoder;
    std::optional<core::H264Decoder> decoder;
    if (o.h264_kbit > 0) {
      core::H264EncoderConfig ec_config;  // the simulator's: Baseline, superfast, an IDR per second, 640x368
      ec_config.width = config.intrinsics.width;
      ec_config.height = config.intrinsics.height;
      ec_config.fps = o.fps;
      ec_config.bitrate = static_cast<std::int64_t>(o.h264_kbit) * 1000;
      encoder.emplace(ec_config);
      if (!encoder->ok()) return fail("H.264 encoder: " + encoder->initError().message);
      decoder.emplace();
      if (!decoder->ok()) return fail("H.264 decoder: " + decoder->initError().message);
    }

    evaluation::CameraCalibration calibration;
    calibration.camera_name = "ardrone_front";
    calibration.width = config.intrinsics.width;
    calibration.height = config.intrinsics.height;
    calibration.fx = config.intrinsics.fx;
    calibration.fy = config.intrinsics.fy;
    calibration.cx = config.intrinsics.cx;
    calibration.cy = config.intrinsics.cy;
    calibration.distortion_model = "plumb_bob";
    calibration.distortion = {config.intrinsics.k1, config.intrinsics.k2, config.intrinsics.p1, config.intrinsics.p2,
                              config.intrinsics.k3};
    if (auto e = evaluation::writeCameraYaml((fs::path(o.out) / "camera.yaml").string(), calibration)) {
      return fail(e->message);
    }

    std::cout << "render_sequence: " << frames << " frames at " << o.fps << " fps from " << stamp(t0) << " s, "
              << "rolling shutter " << (o.rolling_shutter ? "on" : "off") << ", motion blur "
              << (o.motion_blur ? "on" : "off") << ", "
              << (o.h264_kbit > 0 ? "H.264 " + std::to_string(o.h264_kbit) + " kbit/s" : std::string("no codec"))
              << " -> " << o.out << std::endl;

    std::string list = "# rendered by render_sequence from " + o.trajectory + " in " + o.world +
                       "\n# timestamp filename\n";
    evaluation::Trajectory truth;
    cv::Mat rendered, decoded;
    double render_s = 0.0, codec_s = 0.0, write_s = 0.0;
    std::uint64_t bytes = 0;
    const std::size_t report_every = std::max<std::size_t>(1, (frames + 9) / 10);
    using Clock = std::chrono::steady_clock;
    const auto seconds = [](Clock::time_point a, Clock::time_point b) {
      return std::chrono::duration<double>(b - a).count();
    };
    for (std::size_t k = 0; k < frames; ++k) {
      const double t = t0 + static_cast<double>(k) * period;
      const auto a = Clock::now();
      renderer.renderGrey(camera, t, rendered);
      const auto b = Clock::now();
      const cv::Mat* image = &rendered;
      if (encoder) {
        auto frame = encoder->encode(rendered);
        if (!frame) return fail("H.264 encoder, frame " + std::to_string(k) + ": " + frame.error().message);
        bytes += frame.value().data.size();
        core::H264FrameInfo info;
        info.frame_number = static_cast<std::uint32_t>(frame.value().index);
        info.frame_type = frame.value().pave.frame_type;
        info.display_width = static_cast<std::uint16_t>(config.intrinsics.width);
        info.display_height = static_cast<std::uint16_t>(config.intrinsics.height);
        auto status = decoder->decode(frame.value().data.data(), frame.value().data.size(), info);
        if (!status) return fail("H.264 decoder, frame " + std::to_string(k) + ": " + status.error().message);
        if (status.value() != core::H264DecodeStatus::kPicture || !decoder->grey(decoded)) {
          return fail("H.264 decoder, frame " + std::to_string(k) + ": no picture (" + core::toString(status.value()) +
                      ")");
        }
        image = &decoded;
      }
      const auto c = Clock::now();
      const std::string name = "rgb/" + stamp(t) + ".png";
      if (!cv::imwrite((fs::path(o.out) / name).string(), *image)) return fail("cannot write " + o.out + "/" + name);
      const auto d = Clock::now();
      render_s += seconds(a, b);
      codec_s += seconds(b, c);
      write_s += seconds(c, d);
      list += stamp(t) + " " + name + "\n";
      truth.push_back({t, camera(t)});
      if ((k + 1) % report_every == 0 || k + 1 == frames) {
        std::cout << "render_sequence: " << k + 1 << "/" << frames << " frames (" << (100 * (k + 1)) / frames
                  << " %)" << std::endl;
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
    std::snprintf(summary, sizeof summary,
                  "render_sequence: %zu frames in %s, %.1f ms per frame (render %.1f, H.264 %.1f, PNG %.1f)", frames,
                  o.out.c_str(), 1e3 * (render_s + codec_s + write_s) / n, 1e3 * render_s / n, 1e3 * codec_s / n,
                  1e3 * write_s / n);
    std::cout << summary;
    if (encoder) std::cout << ", stream " << std::lround(static_cast<double>(bytes) * 8.0 * o.fps / n / 1000.0) << " kbit/s";
    std::cout << std::endl;
  } catch (const std::exception& e) {
    return fail(e.what());
  }
  return 0;
}
