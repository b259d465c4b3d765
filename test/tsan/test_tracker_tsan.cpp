// The tracker's threads under ThreadSanitizer: the tracking module is compiled again with -fsanitize=thread for this
// test (CMakeLists.txt), the frames are rendered first (the simulator's renderer, not instrumented), then tracked
// with the mapping thread running while another thread calls the API the nodelet's services call (map snapshots,
// counters, save, reset, explicit initialisation). ViSP and OpenCV run single-threaded here; what TSan reports
// inside them (their OpenMP and pools) is in tsan.supp.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "ardrone_nav/core/evaluation/tum.h"
#include "ardrone_nav/core/sim/camera_renderer.h"
#include "ardrone_nav/core/sim/world.h"
#include "ardrone_nav/core/tracking/tracker.h"

namespace evaluation = ardrone_nav::core::evaluation;
namespace sim = ardrone_nav::core::sim;
namespace tracking = ardrone_nav::core::tracking;

namespace {

const std::string kSource = ARDRONE_NAV_SOURCE_DIR;

std::vector<cv::Mat> renderFrames(const std::string& trajectory, std::size_t count, std::vector<double>& times) {
  sim::WorldLoadOptions o;
  std::string textures = sim::defaultTextureDir();
  if (textures.empty() || !std::filesystem::exists(textures + "/books1.jpg")) {
    textures = (std::filesystem::temp_directory_path() / "ardrone_nav_test_textures").string();
    const std::string cmd =
        "/usr/bin/python3 " + kSource + "/scripts/extract_textures.py --out " + textures + " > /dev/null";
    EXPECT_EQ(std::system(cmd.c_str()), 0);
  }
  o.variables["textures"] = textures;
  auto world = sim::World::load(kSource + "/worlds/room.yaml", o);
  EXPECT_TRUE(world.ok()) << world.error().message;
  auto body = evaluation::readTum(kSource + "/test/data/trajectories/" + trajectory);
  EXPECT_TRUE(body.ok());
  std::vector<cv::Mat> frames;
  if (!world || !body) return frames;
  sim::CameraRenderer renderer(world.value(), sim::CameraRendererConfig::ardroneFront());
  const auto& b = body.value();
  for (std::size_t k = 0; k < count; ++k) {
    const double t = b.front().time + 0.05 + k / 30.0;
    if (t >= b.back().time - 0.05) break;
    const Eigen::Isometry3d pose = evaluation::interpolatePose(b, t).value() * renderer.bodyFromCamera();
    cv::Mat grey;
    renderer.renderGrey(pose, t, grey);
    frames.push_back(grey);
    times.push_back(t);
  }
  return frames;
}

}  // namespace

TEST(TrackerThreads, MappingThreadAndApiCallsRaceFree) {
  cv::setNumThreads(0);
  std::vector<double> times;
  const std::vector<cv::Mat> frames = renderFrames("figure8_32s.tum", 160, times);
  ASSERT_GE(frames.size(), 150u);
  tracking::TrackerConfig config;  // the threaded mapper, as in flight
  tracking::Tracker tracker(tracking::Camera(tracking::CameraParameters::ardroneFront()), config);
  std::atomic<bool> done{false};
  std::atomic<int> snapshots{0};
  const std::string path = (std::filesystem::temp_directory_path() / "ardrone_nav_tsan.map").string();
  // What the nodelet's other threads do meanwhile: read the map for rviz, counters for diagnostics, save the map.
  std::thread reader([&] {
    int k = 0;
    while (!done) {
      const auto map = tracker.map();
      std::size_t observed = 0;
      for (const auto& p : map->points) observed += p.id >= 0 ? 1 : 0;
      (void)observed;
      (void)tracker.counters();
      (void)tracker.mappingStats();
      if (++k % 50 == 0 && !map->keyframes.empty()) tracker.saveMap(path);
      ++snapshots;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  int good = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const auto r = tracker.track(frames[k], times[k]);
    good += r.state == tracking::TrackingState::Good ? 1 : 0;
  }
  // A reset and an explicit start while the mapper may still be working.
  tracker.reset();
  tracker.startInit();
  for (std::size_t k = 0; k < 20; ++k) tracker.track(frames[k], times[k] + 100.0);
  (void)tracker.finishInit();
  done = true;
  reader.join();
  EXPECT_TRUE(tracker.waitForMapping(30.0));
  std::printf("threads: %d of %zu frames good, %d map snapshots read meanwhile\n", good, frames.size(),
              snapshots.load());
  EXPECT_GT(good, 60);
  EXPECT_GT(snapshots.load(), 10);
  std::filesystem::remove(path);
}
