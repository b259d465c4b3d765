// The visual tracker on flights rendered in the default room (the simulator's front camera, as the real one by
// default: rolling shutter, motion blur, H.264 at 1000 kbit/s), checked against the renderer's ground truth:
// the accuracy, robustness and relocalisation figures of docs/tracker.md. The mapper runs synchronously (its work
// between frames) so that every run gives the same map; tracker_tsan covers the threaded mapper.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/features2d.hpp>

#include "ardrone_nav/core/evaluation/alignment.h"
#include "rendered_sequences.h"

using namespace rendered;

TEST(TrackerSequences, DefaultMissionWithTheRealCamerasEffects) {
  Sequence s = render("square_mission.tum", {});
  ASSERT_TRUE(s.renderer);
  tracking::Tracker tracker(frontCamera(), config(s));
  const auto r = run(tracker, s);
  ASSERT_TRUE(r.map_frame.has_value());
  const auto ate = sequences::runAte(r, s.ground_truth);
  ASSERT_TRUE(ate.ok()) << ate.error().message;
  std::printf("default mission, real camera: ATE %.2f mm over %zu poses (map at frame %zu of %zu), %zu keyframes\n",
              ate.value().rmse * 1e3, ate.value().pairs, *r.map_frame, r.frames.size(), r.keyframes);
  EXPECT_LE(ate.value().rmse, 0.020);
  EXPECT_EQ(lostAfterMap(r), 0);
}

TEST(TrackerSequences, DefaultMissionClean) {
  Sequence s = render("square_mission.tum", sequences::SequenceRenderOptions::clean());
  ASSERT_TRUE(s.renderer);
  tracking::Tracker tracker(frontCamera(), config(s));
  const auto r = run(tracker, s);
  ASSERT_TRUE(r.map_frame.has_value());
  const auto ate = sequences::runAte(r, s.ground_truth);
  ASSERT_TRUE(ate.ok()) << ate.error().message;
  std::printf("default mission, clean: ATE %.2f mm over %zu poses\n", ate.value().rmse * 1e3, ate.value().pairs);
  EXPECT_LE(ate.value().rmse, 0.010);
  EXPECT_EQ(lostAfterMap(r), 0);
}

TEST(TrackerSequences, FastFlight) {
  Sequence s = render("fast.tum", {});
  ASSERT_TRUE(s.renderer);
  tracking::Tracker tracker(frontCamera(), config(s));
  const auto r = run(tracker, s);
  const auto ate = sequences::runAte(r, s.ground_truth);
  ASSERT_TRUE(ate.ok()) << ate.error().message;
  std::printf("fast flight (1 m/s, 60 deg/s): %.1f %% of frames tracked, ATE %.2f mm\n", 100.0 * trackedShare(r),
              ate.value().rmse * 1e3);
  EXPECT_GE(trackedShare(r), 0.90);
  // Issue 10's bound, 5 cm. The flight starts from a hover, then accelerates and turns; the map the automatic
  // initialisation takes there (2-4 deg of parallax) has depths that the first keyframes with a wider baseline
  // correct by tens of %, which used to drift the unit (this render: ~170 mm). The mapper now holds the unit at
  // the first keyframe's median depth (MapMakerConfig::hold_scale): ~34 mm here, 19-52 mm over four render seeds
  // (docs/tracker.md, "Figures"). Without the rolling-shutter model this flight gives ~490 mm.
  EXPECT_LE(ate.value().rmse, 0.050);
}

TEST(TrackerSequences, RelocalisesWhenATexturelessViewEnds) {
  Sequence s = render("textureless_turn.tum", {});
  ASSERT_TRUE(s.renderer);
  // The view without texture, checked: below 20 FAST corners (threshold 20, non-maximum suppression) for 2 s.
  std::vector<int> corners;
  {
    cv::Mat grey;
    const auto body = evaluation::readTum(kSource + "/test/data/trajectories/textureless_turn.tum");
    ASSERT_TRUE(body.ok());
    auto counter = sequences::SequenceRenderer::create(room(), body.value(), sequences::SequenceRenderOptions{});
    ASSERT_TRUE(counter.ok());
    for (std::size_t k = 0; k < counter.value()->frames(); ++k) {
      ASSERT_TRUE(counter.value()->render(k, grey).ok());
      std::vector<cv::KeyPoint> kp;
      cv::FAST(grey, kp, 20, true);
      corners.push_back(static_cast<int>(kp.size()));
    }
  }
  std::size_t blank_begin = corners.size(), blank_end = 0;
  for (std::size_t k = 0; k < corners.size(); ++k) {
    if (corners[k] < 20) {
      blank_begin = std::min(blank_begin, k);
      blank_end = k + 1;
    }
  }
  ASSERT_LT(blank_begin, blank_end);
  ASSERT_GE(s.times[blank_end - 1] - s.times[blank_begin], 2.0) << "the blank view must last 2 s";

  tracking::Tracker tracker(frontCamera(), config(s));
  const auto r = run(tracker, s);
  ASSERT_TRUE(r.map_frame.has_value());
  ASSERT_LT(*r.map_frame, blank_begin) << "the map must exist before the blank view";
  // Lost during the blank view, back on the same map within 10 frames of the view's return.
  std::optional<std::size_t> back;
  for (std::size_t k = blank_end; k < r.frames.size(); ++k) {
    if (r.frames[k].result.pose_valid) {
      back = k;
      break;
    }
  }
  ASSERT_TRUE(back.has_value()) << "never relocalised";
  std::printf("textureless view: frames %zu-%zu below 20 corners, tracking back at frame %zu (%zu frames later)\n",
              blank_begin, blank_end - 1, *back, *back - blank_end);
  EXPECT_LE(*back - blank_end, 10u);
  EXPECT_GE(r.counters.relocalisations, 1);
  // The poses after relocalisation lie on the ground truth's path (the whole trajectory's Sim(3) alignment).
  const auto ate = sequences::runAte(r, s.ground_truth);
  ASSERT_TRUE(ate.ok()) << ate.error().message;
  evaluation::Similarity align;
  align.scale = ate.value().scale;
  align.transform = ate.value().alignment;
  double worst = 0.0;
  for (const auto& p : r.trajectory) {
    if (p.time < s.times[*back]) continue;
    const auto gt = evaluation::interpolatePose(s.ground_truth, p.time);
    ASSERT_TRUE(gt.ok());
    worst = std::max(worst, (align.apply(p.pose.translation()) - gt.value().translation()).norm());
  }
  std::printf("textureless view: worst position after relocalisation %.1f mm (ATE %.1f mm)\n", worst * 1e3,
              ate.value().rmse * 1e3);
  EXPECT_LE(worst, 0.05);
}
