// The map initialisation on rendered views: what must end in a named reason (no motion, pure rotation, a blank
// wall) and what must give a map (tum_ardrone's autoInit climb, explicitly; a hand-picked pair; Castle-simu with
// automatic initialisation, whose ATE is also checked against PTAM's figure).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "ardrone_nav/core/evaluation/camera_yaml.h"
#include "ardrone_nav/core/evaluation/tum_folder.h"
#include "rendered_sequences.h"

using namespace rendered;

namespace {

// Runs automatic initialisation over a rendered sequence; returns the run (the map_frame says if a map came).
sequences::TrackerRunResult initialise(const std::string& trajectory, const sequences::SequenceRenderOptions& o = {}) {
  Sequence s = render(trajectory, o);
  EXPECT_TRUE(s.renderer);
  if (!s.renderer) return {};
  tracking::Tracker tracker(frontCamera(), config(s));
  return run(tracker, s);
}

bool allFinite(const sequences::TrackerRunResult& r) {
  for (const auto& f : r.frames)
    if (!f.result.world_from_camera.matrix().allFinite() || !f.result.covariance.allFinite()) return false;
  return true;
}

}  // namespace

TEST(TrackerInit, NoMotionGivesANamedReasonNotAMap) {
  const auto r = initialise("static.tum");
  ASSERT_FALSE(r.frames.empty());
  EXPECT_FALSE(r.map_frame.has_value());
  EXPECT_EQ(r.frames.back().result.state, tracking::TrackingState::Initializing);
  EXPECT_EQ(r.frames.back().result.init_reason, tracking::InitReason::TooLittleMotion)
      << r.frames.back().result.init_message;
  EXPECT_TRUE(allFinite(r));
}

TEST(TrackerInit, PureRotationGivesANamedReasonNotAMap) {
  const auto r = initialise("pure_rotation.tum");
  ASSERT_FALSE(r.frames.empty());
  EXPECT_FALSE(r.map_frame.has_value());
  int pure_rotation = 0;
  for (const auto& f : r.frames) pure_rotation += f.result.init_reason == tracking::InitReason::PureRotation ? 1 : 0;
  std::printf("pure rotation: %d of %zu frames answered pure_rotation (last: %s)\n", pure_rotation, r.frames.size(),
              r.frames.back().result.init_message.c_str());
  EXPECT_GT(pure_rotation, 0);
  EXPECT_TRUE(allFinite(r));
}

TEST(TrackerInit, ABlankWallGivesANamedReasonNotAMap) {
  // The plain white wall 0.79 m away, held for 2 s in textureless_turn.tum (4.4-6.4 s): render only that part.
  sequences::SequenceRenderOptions o;
  o.start = 4.5;
  o.duration = 1.5;
  const auto r = initialise("textureless_turn.tum", o);
  ASSERT_FALSE(r.frames.empty());
  EXPECT_FALSE(r.map_frame.has_value());
  for (const auto& f : r.frames) {
    EXPECT_EQ(f.result.init_reason, tracking::InitReason::BlankView) << f.result.init_message;
  }
  std::printf("blank wall: %s\n", r.frames.back().result.init_message.c_str());
}

TEST(TrackerInit, TheAutoInitClimbGivesAMapExplicitly) {
  // tum_ardrone's autoInit: the first keyframe in the hover, the second after the 0.25 m climb (1-3 deg of
  // parallax), the map only at finishInit.
  Sequence s = render("autoinit_climb.tum", {});
  ASSERT_TRUE(s.renderer);
  tracking::TrackerConfig c = config(s);
  c.init_mode = tracking::InitMode::Explicit;
  tracking::Tracker tracker(frontCamera(), c);
  std::size_t first = 0, second = 0;
  for (std::size_t k = 0; k < s.times.size(); ++k) {
    if (s.times[k] <= 1.5) first = k;     // hovering
    if (s.times[k] <= 4.0) second = k;    // after the climb
  }
  sequences::TrackerRunOptions o;
  o.init_frames = std::make_pair(first, second);
  const auto r = run(tracker, s, o);
  ASSERT_FALSE(r.init_reasons.empty());
  std::printf("autoInit climb: finishInit at frame %zu answered '%s'\n", second, r.init_reasons.front().c_str());
  EXPECT_EQ(r.init_reasons.size(), 1u) << "finishInit right after the climb must succeed";
  ASSERT_TRUE(r.map_frame.has_value());
  EXPECT_GE(r.keyframes, 2u);
  // Tracking on the new map until the end.
  EXPECT_EQ(r.frames.back().result.state, tracking::TrackingState::Good);
  // Before the climb, finishInit answers no with a reason and leaves the tracker initialising.
  tracking::Tracker early(frontCamera(), c);
  sequences::TrackerRunOptions too_soon;
  too_soon.init_frames = std::make_pair(first, first + 3);
  Sequence hover = render("autoinit_climb.tum", {});
  std::vector<double> times(hover.times.begin(), hover.times.begin() + static_cast<std::ptrdiff_t>(first + 6));
  hover.times = times;
  const auto e = run(early, hover, too_soon);
  ASSERT_FALSE(e.init_reasons.empty());
  EXPECT_EQ(e.init_reasons.front().rfind("ok", 0), std::string::npos) << e.init_reasons.front();
  EXPECT_FALSE(e.map_frame.has_value());
  EXPECT_EQ(e.frames.back().result.state, tracking::TrackingState::Initializing);
}

TEST(TrackerInit, AHandPickedPairGivesAMap) {
  // The figure-eight's climb, frames 10 and 70 picked by hand (tracker_eval --init-frames 10 70).
  Sequence s = render("figure8_32s.tum", {});
  ASSERT_TRUE(s.renderer);
  s.times.resize(120);
  tracking::TrackerConfig c = config(s);
  c.init_mode = tracking::InitMode::Explicit;
  tracking::Tracker tracker(frontCamera(), c);
  sequences::TrackerRunOptions o;
  o.init_frames = std::make_pair<std::size_t, std::size_t>(10, 70);
  const auto r = run(tracker, s, o);
  ASSERT_TRUE(r.map_frame.has_value()) << (r.init_reasons.empty() ? "" : r.init_reasons.back());
  EXPECT_EQ(*r.map_frame, 70u) << "finishInit at the picked frame must succeed";
  const auto ate = sequences::runAte(r, s.ground_truth);
  ASSERT_TRUE(ate.ok()) << ate.error().message;
  std::printf("hand-picked pair: ATE %.2f mm over %zu poses\n", ate.value().rmse * 1e3, ate.value().pairs);
  EXPECT_LE(ate.value().rmse, 0.02);
}

TEST(TrackerInit, CastleSimuWithAutomaticInitialisation) {
  // ViSP's Castle-simu (Debian's visp-images-data), converted by scripts/castle_to_tum.py into a TUM folder.
  const std::string dir = (std::filesystem::temp_directory_path() / "ardrone_nav_test_castle").string();
  std::filesystem::remove_all(dir);
  const std::string cmd = "/usr/bin/python3 " + kSource + "/scripts/castle_to_tum.py --out " + dir + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "scripts/castle_to_tum.py failed (is visp-images-data installed?)";
  const auto folder = evaluation::readTumFolder(dir);
  ASSERT_TRUE(folder.ok()) << folder.error().message;
  const auto cal = evaluation::readCameraYaml(dir + "/camera.yaml");
  ASSERT_TRUE(cal.ok()) << cal.error().message;
  tracking::CameraParameters p;
  p.width = cal.value().width;
  p.height = cal.value().height;
  p.fx = cal.value().fx;
  p.fy = cal.value().fy;
  p.cx = cal.value().cx;
  p.cy = cal.value().cy;
  tracking::TrackerConfig c;
  c.mapping.synchronous = true;
  tracking::Tracker tracker(tracking::Camera(p), c);
  std::vector<double> times;
  std::vector<cv::Mat> images;
  for (const auto& e : folder.value().images) {
    times.push_back(e.time);
    images.push_back(cv::imread(e.path, cv::IMREAD_GRAYSCALE));
    ASSERT_FALSE(images.back().empty()) << e.path;
  }
  const evaluation::Trajectory& gt = *folder.value().ground_truth;
  auto run_result = sequences::runTracker(
      tracker, times,
      [&](std::size_t k, cv::Mat& grey) -> ardrone_nav::core::Result<bool, evaluation::EvaluationError> {
        grey = images[k];
        return true;
      },
      gt);
  ASSERT_TRUE(run_result.ok()) << run_result.error().message;
  const auto& r = run_result.value();
  ASSERT_TRUE(r.map_frame.has_value());
  const auto ate = sequences::runAte(r, gt);
  ASSERT_TRUE(ate.ok()) << ate.error().message;
  std::printf("Castle-simu: map at frame %zu, ATE %.2f mm over %zu poses (PTAM, hand-picked pair: 3.0-4.0 mm)\n",
              *r.map_frame, ate.value().rmse * 1e3, ate.value().pairs);
  EXPECT_LE(ate.value().rmse, 0.0030);
  for (std::size_t k = *r.map_frame + 1; k < r.frames.size(); ++k) {
    EXPECT_TRUE(r.frames[k].result.pose_valid) << "frame " << k << " after the map was not tracked";
  }
}
