// A map saved, loaded into a new tracker and relocalised against: the map file round trip with real keyframes.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <optional>
#include <utility>
#include <vector>
#include <string>

#include "rendered_sequences.h"

using namespace rendered;

TEST(TrackerMapFile, ASavedMapLoadsAndRelocalises) {
  Sequence s = render("figure8_32s.tum", {});
  ASSERT_TRUE(s.renderer);
  const std::vector<double> all_times = s.times;
  ASSERT_GT(all_times.size(), 700u);
  // Map the first 12 s.
  s.times.resize(360);
  tracking::Tracker mapper(frontCamera(), config(s));
  const auto first = run(mapper, s);
  ASSERT_TRUE(first.map_frame.has_value());
  const std::string path = (std::filesystem::temp_directory_path() / "ardrone_nav_test.map").string();
  ASSERT_EQ(mapper.saveMap(path), "");
  const auto saved = mapper.map();

  // A new tracker loads it (LOST until it relocalises), then sees frames from later in the flight, over the same
  // room: it must find itself on the loaded map without initialising a new one.
  tracking::Tracker loaded(frontCamera(), config(s));
  ASSERT_EQ(loaded.loadMap(path), "");
  EXPECT_EQ(loaded.map()->keyframes.size(), saved->keyframes.size());
  EXPECT_EQ(loaded.map()->points.size(), saved->points.size());
  // Two seconds from 20 s on (the codec starts again with an IDR frame there).
  sequences::SequenceRenderOptions o;
  o.start = all_times[600];
  o.duration = 2.0;
  Sequence later = render("figure8_32s.tum", o);
  ASSERT_TRUE(later.renderer);
  cv::Mat grey;
  std::optional<std::size_t> back;
  std::vector<std::pair<double, Eigen::Isometry3d>> poses;
  for (std::size_t k = 0; k < later.times.size(); ++k) {
    ASSERT_TRUE(later.renderer->render(k, grey).ok());
    const auto r = loaded.track(grey, later.times[k]);
    EXPECT_NE(r.state, tracking::TrackingState::Initializing) << "a loaded map must not be initialised again";
    if (r.pose_valid) {
      if (!back) back = k;
      poses.emplace_back(later.times[k], r.world_from_camera);
    }
  }
  ASSERT_TRUE(back.has_value()) << "never relocalised on the loaded map";
  std::printf("loaded map (%zu keyframes, %zu points): relocalised after %zu frames\n", saved->keyframes.size(),
              saved->points.size(), *back);
  EXPECT_LE(*back, 10u);
  EXPECT_GE(loaded.counters().relocalisations, 1);
  // The relocalised poses are in the saved map's frame: aligned with the first run's alignment, they lie on the
  // ground truth.
  const auto ate = sequences::runAte(first, s.ground_truth);
  ASSERT_TRUE(ate.ok()) << ate.error().message;
  evaluation::Similarity align;
  align.scale = ate.value().scale;
  align.transform = ate.value().alignment;
  double worst = 0.0;
  for (const auto& [t, pose] : poses) {
    const auto gt = evaluation::interpolatePose(later.ground_truth, t);
    ASSERT_TRUE(gt.ok());
    worst = std::max(worst, (align.apply(pose.translation()) - gt.value().translation()).norm());
  }
  std::printf("loaded map: worst position after relocalisation %.1f mm\n", worst * 1e3);
  EXPECT_LE(worst, 0.05);

  // A damaged file is refused with a message and leaves the map as it was.
  {
    std::FILE* f = std::fopen(path.c_str(), "r+b");
    ASSERT_NE(f, nullptr);
    std::fseek(f, 0, SEEK_SET);
    std::fputc('X', f);
    std::fclose(f);
  }
  const std::string error = loaded.loadMap(path);
  EXPECT_NE(error.find("not a map file"), std::string::npos) << error;
  EXPECT_EQ(loaded.map()->keyframes.size(), saved->keyframes.size());
  std::filesystem::remove(path);
}
