// tracker_eval: runs the visual tracker over a TUM RGB-D-style folder (rgb.txt and its images; groundtruth.txt
// when there is one) and writes what it did (docs/tracker.md, "tracker_eval").
//
//   tracker_eval DIR [--camera camera.yaml] --out OUT [--init-frames I J] [--realtime] [--readout-ms MS]
//                [--max-frames N] [--no-gravity] [--synchronous-mapping] [--quiet]
//
// The frames are preloaded, then fed flat out (the first map built before the next frame, as PTAM builds it in its
// tracking thread), or at their timestamps with --realtime, so that the mapping thread gets only the time it would
// get in flight. Initialisation is automatic (the second keyframe as soon as the parallax suffices) unless
// --init-frames gives the two keyframes (startInit before frame I, finishInit after frame J, retried on each later
// frame while it answers no). --readout-ms: the camera's rolling-shutter readout (40 for the AR.Drone 2.0's front
// camera and render_sequence's default; 0, the default, for a global shutter).
// The first keyframe's gravity comes from groundtruth.txt's attitude when the folder has one (--no-gravity: the
// camera is taken to look horizontally). --synchronous-mapping: the mapper's work done between frames, so that
// the result does not depend on timing (for comparisons; not how it flies).
//
// OUT gets trajectory.txt (the camera optical frame in the SLAM map, TUM format, one line per tracked frame),
// timings.csv (one line per frame: state, points, stage times) and summary.json (counts, per-frame ms
// median/p95/p99/max, mapping ms per keyframe, the initialisation, the ATE). With a ground truth the Sim(3)-aligned
// ATE is printed.
// Exit status: 0 done, 1 unreadable input or output, 2 bad arguments.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "ardrone_nav/core/evaluation/camera_yaml.h"
#include "ardrone_nav/core/evaluation/tum_folder.h"
#include "ardrone_nav/core/sequences/tracker_run.h"
#include "ardrone_nav/core/tracking/tracker.h"
#include "ardrone_nav/core/util/json_writer.h"
#include "cli_args.h"

namespace core = ardrone_nav::core;
namespace evaluation = ardrone_nav::core::evaluation;
namespace sequences = ardrone_nav::core::sequences;
namespace tracking = ardrone_nav::core::tracking;
namespace fs = std::filesystem;

namespace {

void usage() {
  std::cerr << "usage: tracker_eval DIR [--camera camera.yaml] --out OUT [--init-frames I J] [--realtime]\n"
               "                    [--readout-ms MS] [--max-frames N] [--no-gravity] [--synchronous-mapping]\n"
               "                    [--quiet]\n";
}

[[noreturn]] void badArgument(const std::string& what) {
  std::cerr << "tracker_eval: " << what << "\n";
  usage();
  std::exit(2);
}

int fail(const std::string& what) {
  std::cerr << "tracker_eval: " << what << "\n";
  return 1;
}

struct Options {
  std::string dir, camera, out;
  std::optional<std::pair<std::size_t, std::size_t>> init_frames;
  bool realtime = false, gravity = true, synchronous = false, quiet = false;
  double readout_ms = 0.0;
  std::size_t max_frames = 0;
};

std::size_t unsignedArg(const char* flag, const char* text) {
  std::uint64_t v = 0;
  if (!ardrone_nav::tools::parseUnsigned(text, 100000000, v)) {
    badArgument(std::string(flag) + ": '" + text + "' is not a whole number");
  }
  return static_cast<std::size_t>(v);
}

Options parseArguments(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto need = [&](int n) {
      if (i + n >= argc) badArgument(a + " needs " + std::to_string(n) + " value(s)");
    };
    if (a == "-h" || a == "--help") {
      usage();
      std::exit(0);
    } else if (a == "--camera") {
      need(1);
      o.camera = argv[++i];
    } else if (a == "--out") {
      need(1);
      o.out = argv[++i];
    } else if (a == "--init-frames") {
      need(2);
      const std::size_t first = unsignedArg("--init-frames", argv[i + 1]);
      const std::size_t second = unsignedArg("--init-frames", argv[i + 2]);
      if (first >= second) badArgument("--init-frames: I must be before J");
      o.init_frames = std::make_pair(first, second);
      i += 2;
    } else if (a == "--realtime") {
      o.realtime = true;
    } else if (a == "--readout-ms") {
      need(1);
      char* end = nullptr;
      o.readout_ms = std::strtod(argv[++i], &end);
      if (end == argv[i] || *end != '\0' || !(o.readout_ms >= 0.0 && o.readout_ms <= 200.0)) {
        badArgument("--readout-ms: '" + std::string(argv[i]) + "' is not a time in 0..200 ms");
      }
    } else if (a == "--max-frames") {
      need(1);
      o.max_frames = unsignedArg("--max-frames", argv[++i]);
    } else if (a == "--no-gravity") {
      o.gravity = false;
    } else if (a == "--synchronous-mapping") {
      o.synchronous = true;
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (!a.empty() && a[0] == '-') {
      badArgument("unknown option " + a);
    } else if (o.dir.empty()) {
      o.dir = a;
    } else {
      badArgument("one folder only (got " + o.dir + " and " + a + ")");
    }
  }
  if (o.dir.empty()) badArgument("no folder given");
  if (o.out.empty()) badArgument("--out is required");
  if (o.camera.empty()) o.camera = (fs::path(o.dir) / "camera.yaml").string();
  return o;
}

const char* stateName(tracking::TrackingState s) { return tracking::toString(s); }

void statistics(core::JsonWriter& j, const std::string& name, const std::vector<double>& v) {
  j.key(name).beginObject();
  j.member("count", v.size());
  j.member("median", sequences::quantile(v, 0.5));
  j.member("p95", sequences::quantile(v, 0.95));
  j.member("p99", sequences::quantile(v, 0.99));
  j.member("max", v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()));
  j.endObject();
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parseArguments(argc, argv);
  auto folder = evaluation::readTumFolder(o.dir);
  if (!folder) return fail(folder.error().message);
  auto calibration = evaluation::readCameraYaml(o.camera);
  if (!calibration) return fail(calibration.error().message);
  const evaluation::CameraCalibration& c = calibration.value();
  tracking::CameraParameters cp;
  cp.width = c.width;
  cp.height = c.height;
  cp.fx = c.fx;
  cp.fy = c.fy;
  cp.cx = c.cx;
  cp.cy = c.cy;
  if (!c.distortion.empty() && c.distortion_model != "plumb_bob") {
    return fail(o.camera + ": distortion model '" + c.distortion_model + "' (the tracker has plumb_bob)");
  }
  const auto d = [&](std::size_t i) { return i < c.distortion.size() ? c.distortion[i] : 0.0; };
  cp.k1 = d(0);
  cp.k2 = d(1);
  cp.p1 = d(2);
  cp.p2 = d(3);
  cp.k3 = d(4);
  const std::string bad_camera = tracking::Camera::validate(cp);
  if (!bad_camera.empty()) return fail(o.camera + ": " + bad_camera);

  std::vector<evaluation::ImageEntry> entries = folder.value().images;
  if (o.max_frames > 0 && entries.size() > o.max_frames) entries.resize(o.max_frames);
  if (entries.empty()) return fail(o.dir + "/rgb.txt lists no images");
  if (o.init_frames && o.init_frames->second >= entries.size()) {
    return fail("--init-frames: frame " + std::to_string(o.init_frames->second) + " beyond the sequence's " +
                std::to_string(entries.size()));
  }
  // Preloaded, so that reading PNGs does not count as tracking time.
  std::vector<cv::Mat> images;
  std::vector<double> times;
  images.reserve(entries.size());
  for (const auto& e : entries) {
    cv::Mat image = cv::imread(e.path, cv::IMREAD_GRAYSCALE);
    if (image.empty()) return fail(e.path + ": not an image OpenCV can read");
    if (image.cols != cp.width || image.rows != cp.height) {
      return fail(e.path + ": " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                  " but the camera is " + std::to_string(cp.width) + "x" + std::to_string(cp.height));
    }
    images.push_back(image);
    times.push_back(e.time);
  }
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) return fail("cannot create " + o.out + ": " + ec.message());

  tracking::TrackerConfig config;
  config.readout_time = o.readout_ms / 1000.0;
  config.mapping.synchronous = o.synchronous;
  if (o.init_frames) config.init_mode = tracking::InitMode::Explicit;
  tracking::Tracker tracker(tracking::Camera(cp), config);
  const evaluation::Trajectory ground_truth =
      folder.value().ground_truth ? *folder.value().ground_truth : evaluation::Trajectory{};

  sequences::TrackerRunOptions run_options;
  run_options.realtime = o.realtime;
  run_options.wait_for_initial_map = !o.realtime;  // flat out, the first map is built before the next frame
  run_options.init_frames = o.init_frames;
  run_options.gravity_from_ground_truth = o.gravity;
  const std::size_t report_every = std::max<std::size_t>(1, images.size() / 10);
  run_options.on_frame = [&](std::size_t k, const tracking::TrackResult& r) {
    if (o.quiet || ((k + 1) % report_every != 0 && k + 1 != images.size())) return;
    std::printf("tracker_eval: %zu/%zu frames, t %.2f s, %s, %d keyframes, %d points, %d of %d found, %.2f ms\n",
                k + 1, images.size(), r.time, stateName(r.state), r.keyframes, r.map_points, r.inliers, r.searched,
                r.timings.total);
    std::fflush(stdout);
  };
  auto result = sequences::runTracker(
      tracker, times,
      [&](std::size_t k, cv::Mat& grey) -> core::Result<bool, evaluation::EvaluationError> {
        grey = images[k];
        return true;
      },
      ground_truth, run_options);
  if (!result) return fail(result.error().message);
  const sequences::TrackerRunResult& run = result.value();

  if (auto e = evaluation::writeTum((fs::path(o.out) / "trajectory.txt").string(), run.trajectory,
                                    "camera optical frame (z forward, x right, y down) in the SLAM map, tracker_eval\n"
                                    "timestamp tx ty tz qx qy qz qw")) {
    return fail(e->message);
  }
  {
    std::ofstream csv(fs::path(o.out) / "timings.csv");
    csv << "time,state,searched,found,inliers,coarse_stage,keyframes,map_points,keyframe_added,relocalised,"
           "frame_ms,init_ms,relocalise_ms,project_ms,coarse_ms,search_ms,pose_ms,total_ms\n";
    char line[512];
    for (const auto& f : run.frames) {
      const tracking::TrackResult& r = f.result;
      std::snprintf(line, sizeof line, "%.6f,%s,%d,%d,%d,%d,%d,%d,%d,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f\n",
                    f.time, stateName(r.state), r.searched, r.found, r.inliers, r.coarse_stage ? 1 : 0, r.keyframes,
                    r.map_points, r.keyframe_added ? 1 : 0, r.relocalised ? 1 : 0, r.timings.frame, r.timings.init,
                    r.timings.relocalise, r.timings.project, r.timings.coarse, r.timings.search, r.timings.pose,
                    r.timings.total);
      csv << line;
    }
    if (!csv) return fail("cannot write " + o.out + "/timings.csv");
  }

  // Per-frame figures over the frames tracked on a map (not the initialisation's).
  std::vector<double> ms, searched, found;
  int good = 0, dodgy = 0, lost = 0, initializing = 0;
  for (const auto& f : run.frames) {
    const tracking::TrackResult& r = f.result;
    switch (r.state) {
      case tracking::TrackingState::Good: ++good; break;
      case tracking::TrackingState::Dodgy: ++dodgy; break;
      case tracking::TrackingState::Lost: ++lost; break;
      case tracking::TrackingState::Initializing: ++initializing; break;
    }
    if (r.state == tracking::TrackingState::Good || r.state == tracking::TrackingState::Dodgy) {
      ms.push_back(r.timings.total);
      searched.push_back(r.searched);
      found.push_back(r.inliers);
    }
  }
  std::optional<evaluation::AteResult> ate;
  std::string ate_error;
  if (!ground_truth.empty() && !run.trajectory.empty()) {
    auto a = sequences::runAte(run, ground_truth);
    if (a) ate = a.value(); else ate_error = a.error().message;
  }
  core::JsonWriter j;
  j.beginObject();
  j.member("folder", o.dir);
  j.member("frames", run.frames.size());
  j.key("states").beginObject();
  j.member("initializing", initializing).member("good", good).member("dodgy", dodgy).member("lost", lost);
  j.endObject();
  j.member("relocalisations", run.counters.relocalisations);
  j.member("keyframes", run.keyframes);
  j.member("map_points", run.map_points);
  j.member("searched_per_frame_median", sequences::quantile(searched, 0.5));
  j.member("found_per_frame_median", sequences::quantile(found, 0.5));
  statistics(j, "frame_ms", ms);
  j.key("mapping").beginObject();
  j.member("keyframes_added", run.mapping.keyframes_added);
  j.member("keyframes_refused", run.mapping.keyframes_refused);
  j.member("keyframes_removed", run.mapping.keyframes_removed);
  j.member("points_created", run.mapping.points_created);
  j.member("points_culled", run.mapping.points_culled);
  statistics(j, "insertion_ms", run.mapping.insertion_ms);
  statistics(j, "descriptor_ms", run.mapping.descriptor_ms);
  statistics(j, "local_ba_ms", run.mapping.local_ba_ms);
  statistics(j, "global_ba_ms", run.mapping.global_ba_ms);
  j.member("global_ba_aborted", run.mapping.global_ba_aborted);
  j.member("cpu_seconds", run.mapping.cpu_seconds);
  j.endObject();
  j.key("initialisation").beginObject();
  j.member("mode", o.init_frames ? "explicit" : "automatic");
  if (run.map_frame) {
    j.member("map_frame", *run.map_frame);
    j.member("map_time", times[*run.map_frame]);
    j.member("map_message", run.frames[*run.map_frame].result.init_message);  // the model, points, parallax
  } else {
    j.key("map_frame").null();
  }
  j.member("retries", run.counters.init_retries);
  j.key("retry_reasons").beginArray();
  for (const auto& r : run.counters.init_retry_reasons) j.value(r);
  j.endArray();
  j.key("finish_init_answers").beginArray();
  for (const auto& r : run.init_reasons) j.value(r);
  j.endArray();
  j.endObject();
  j.member("wall_seconds", run.wall_seconds);
  if (ate) {
    j.key("ate").beginObject();
    j.member("pairs", ate->pairs).member("scale", ate->scale).member("rmse", ate->rmse).member("mean", ate->mean);
    j.member("median", ate->median).member("max", ate->max);
    j.member("rotation_from_orientations", ate->rotation_from_orientations);
    j.endObject();
  } else if (!ate_error.empty()) {
    j.member("ate_error", ate_error);
  }
  j.endObject();
  {
    std::ofstream out(fs::path(o.out) / "summary.json");
    out << j.str() << "\n";
    if (!out) return fail("cannot write " + o.out + "/summary.json");
  }
  std::printf("tracker_eval: %zu frames: %d good, %d dodgy, %d lost, %d initialising; %d relocalisations; map %zu "
              "keyframes, %zu points; %.0f of %.0f points found per frame (median); %.2f / %.2f / %.2f ms per frame "
              "(median / p95 / p99)\n",
              run.frames.size(), good, dodgy, lost, initializing, run.counters.relocalisations, run.keyframes,
              run.map_points, sequences::quantile(found, 0.5), sequences::quantile(searched, 0.5),
              sequences::quantile(ms, 0.5), sequences::quantile(ms, 0.95), sequences::quantile(ms, 0.99));
  if (ate) {
    std::printf("tracker_eval: ATE (Sim(3)) %.2f mm RMSE over %zu poses (max %.2f mm, scale %.4f)%s\n",
                ate->rmse * 1e3, ate->pairs, ate->max * 1e3, ate->scale,
                ate->rotation_from_orientations ? " (positions on a line: rotation aligned by the orientations)" : "");
  } else if (!ate_error.empty()) {
    std::printf("tracker_eval: no ATE: %s\n", ate_error.c_str());
  }
  return 0;
}
