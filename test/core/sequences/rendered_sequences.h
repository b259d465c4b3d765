// Shared by the tracker's tests on rendered sequences: the default world, flights rendered in memory along the
// trajectories of test/data/trajectories, the tracker run over them.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "ardrone_nav/core/evaluation/tum.h"
#include "ardrone_nav/core/sequences/sequence_renderer.h"
#include "ardrone_nav/core/sequences/tracker_run.h"
#include "ardrone_nav/core/sim/world.h"
#include "ardrone_nav/core/tracking/tracker.h"

namespace rendered {

namespace evaluation = ardrone_nav::core::evaluation;
namespace sequences = ardrone_nav::core::sequences;
namespace sim = ardrone_nav::core::sim;
namespace tracking = ardrone_nav::core::tracking;


inline const std::string kSource = ARDRONE_NAV_SOURCE_DIR;

// The default world, with its textures from the workspace (scripts/test extracts them there) or extracted now.
inline const sim::World& room() {
  static const std::unique_ptr<sim::World> world = [] {
    sim::WorldLoadOptions o;
    std::string textures = sim::defaultTextureDir();
    if (textures.empty() || !std::filesystem::exists(textures + "/books1.jpg")) {
      textures = (std::filesystem::temp_directory_path() / "ardrone_nav_test_textures").string();
      const std::string cmd = "/usr/bin/python3 " + kSource + "/scripts/extract_textures.py --out " + textures +
                              " > /dev/null";
      if (std::system(cmd.c_str()) != 0) return std::unique_ptr<sim::World>();
    }
    o.variables["textures"] = textures;
    auto r = sim::World::load(kSource + "/worlds/room.yaml", o);
    if (!r) std::fprintf(stderr, "%s\n", r.error().message.c_str());
    return r ? std::make_unique<sim::World>(std::move(r.value())) : std::unique_ptr<sim::World>();
  }();
  if (!world) {
    std::fprintf(stderr, "the default world does not load (are the texture packages installed?)\n");
    std::abort();
  }
  return *world;
}

struct Sequence {
  std::unique_ptr<sequences::SequenceRenderer> renderer;
  std::vector<double> times;
  evaluation::Trajectory ground_truth;  // camera optical frame in the map
};

inline Sequence render(const std::string& trajectory, const sequences::SequenceRenderOptions& options) {
  Sequence s;
  auto body = evaluation::readTum(kSource + "/test/data/trajectories/" + trajectory);
  EXPECT_TRUE(body.ok()) << body.error().message;
  if (!body) return s;
  auto r = sequences::SequenceRenderer::create(room(), body.value(), options);
  EXPECT_TRUE(r.ok()) << r.error().message;
  if (!r) return s;
  s.renderer = std::move(r.value());
  for (std::size_t k = 0; k < s.renderer->frames(); ++k) {
    s.times.push_back(s.renderer->time(k));
    s.ground_truth.push_back({s.renderer->time(k), s.renderer->cameraPose(k)});
  }
  return s;
}

inline tracking::TrackerConfig config(const Sequence& s) {
  tracking::TrackerConfig c;
  c.readout_time = s.renderer->readoutTime();
  c.mapping.synchronous = true;
  return c;
}

inline sequences::TrackerRunResult run(tracking::Tracker& tracker, Sequence& s,
                                const sequences::TrackerRunOptions& options = {}) {
  auto r = sequences::runTracker(
      tracker, s.times, [&](std::size_t k, cv::Mat& grey) { return s.renderer->render(k, grey); }, s.ground_truth,
      options);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return r ? r.value() : sequences::TrackerRunResult{};
}

inline tracking::Camera frontCamera() { return tracking::Camera(tracking::CameraParameters::ardroneFront()); }

inline int lostAfterMap(const sequences::TrackerRunResult& r) {
  int lost = 0;
  for (std::size_t k = r.map_frame.value_or(r.frames.size()); k < r.frames.size(); ++k)
    if (r.frames[k].result.state == tracking::TrackingState::Lost) ++lost;
  return lost;
}

inline double trackedShare(const sequences::TrackerRunResult& r) {
  int tracked = 0;
  for (const auto& f : r.frames) tracked += f.result.pose_valid ? 1 : 0;
  return r.frames.empty() ? 0.0 : double(tracked) / double(r.frames.size());
}


}  // namespace rendered
