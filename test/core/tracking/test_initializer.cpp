// The two-view initialiser on images of the default simulated room (worlds/room.yaml rendered by the simulator's
// CameraRenderer, sensor noise included): no motion, a pure rotation and a blank view each give their named reason;
// a sideways translation gives a map whose points are the room's up to scale, gravity-aligned with the given
// attitude, with median depth 1 in the first camera. Never NaN, never an exception.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/SVD>
#include <opencv2/core.hpp>

#include "ardrone_nav/core/sim/camera_renderer.h"
#include "ardrone_nav/core/sim/world.h"
#include "ardrone_nav/core/tracking/camera.h"
#include "ardrone_nav/core/tracking/frame.h"
#include "ardrone_nav/core/tracking/initializer.h"

using namespace ardrone_nav::core;
using namespace ardrone_nav::core::tracking;

namespace {

constexpr double kDeg = M_PI / 180.0;

// The room with its textures, extracted once (as scripts/setup does) into a scratch directory.
class InitializerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    char tmpl[] = "/tmp/test_tracking_initializer_XXXXXX";
    const char* dir = mkdtemp(tmpl);
    ASSERT_NE(dir, nullptr);
    const std::string textures = std::string(dir) + "/textures";
    const std::string cmd = "/usr/bin/python3 " + std::string(ARDRONE_NAV_SOURCE_DIR) +
                            "/scripts/extract_textures.py --out " + textures + " > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0)
        << "scripts/extract_textures.py failed (are the texture packages installed?)";
    sim::WorldLoadOptions options;
    options.variables["textures"] = textures;
    auto world = sim::World::load(std::string(ARDRONE_NAV_SOURCE_DIR) + "/worlds/room.yaml", options);
    ASSERT_TRUE(world.ok()) << world.error().message;
    world_ = new sim::World(std::move(world.value()));
    renderer_ = new sim::CameraRenderer(*world_, sim::CameraRendererConfig::ardroneFront());
    std::filesystem::remove_all(dir);  // the world holds its textures in memory
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete world_;
    renderer_ = nullptr;
    world_ = nullptr;
  }

  // The optical frame of a camera at @p position with yaw (about the world's z, REP 103), pitch (nose down) and
  // roll (about the optical axis) in degrees: world <- camera.
  static Eigen::Isometry3d cameraPose(const Eigen::Vector3d& position, double yaw, double pitch, double roll) {
    Eigen::Matrix3d body_from_optical;
    body_from_optical << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = (Eigen::AngleAxisd(yaw * kDeg, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(pitch * kDeg, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(roll * kDeg, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix() *
                  body_from_optical;
    T.translation() = position;
    return T;
  }

  // A rendered frame (each time its own sensor noise).
  static std::shared_ptr<const Frame> render(const Eigen::Isometry3d& world_from_camera, double time) {
    cv::Mat grey;
    renderer_->renderGrey(world_from_camera, time, grey);
    return Frame::create(grey, time);
  }

  static void expectFinite(const InitResult& r) {
    EXPECT_TRUE(r.first_from_world.matrix().allFinite());
    EXPECT_TRUE(r.second_from_world.matrix().allFinite());
    EXPECT_TRUE(std::isfinite(r.score_ratio));
    for (const InitialPoint& p : r.points) {
      EXPECT_TRUE(p.position.allFinite());
      EXPECT_TRUE(std::isfinite(p.parallax_deg));
    }
  }

  static sim::World* world_;
  static sim::CameraRenderer* renderer_;
  const Camera camera_{CameraParameters::ardroneFront()};
};

sim::World* InitializerTest::world_ = nullptr;
sim::CameraRenderer* InitializerTest::renderer_ = nullptr;

}  // namespace

TEST_F(InitializerTest, NotStartedAndBlankView) {
  Initializer init(camera_);
  InitResult r;
  EXPECT_NO_THROW(r = init.attempt());
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.reason, InitReason::NotStarted);
  EXPECT_STREQ(initReasonName(r.reason), "not_started");
  EXPECT_EQ(init.track(render(cameraPose({1.5, 0, 1}, 0, 5, 0), 0.0)), 0);  // nothing to track yet

  const auto blank = Frame::create(cv::Mat(360, 640, CV_8UC1, cv::Scalar(128)), 0.0);
  InitResult why;
  EXPECT_FALSE(init.start(blank, Eigen::Matrix3d::Identity(), &why));
  EXPECT_FALSE(init.started());
  EXPECT_EQ(why.reason, InitReason::BlankView);
  EXPECT_STREQ(initReasonName(why.reason), "blank_view");
  EXPECT_NE(why.message.find("0 corners"), std::string::npos) << why.message;
  // A view of the plain white ceiling paint: a few corners at most, also a blank view.
  const auto ceiling = render(cameraPose({0.0, 0.0, 1.2}, 0, -89, 0), 0.0);
  EXPECT_FALSE(init.start(ceiling, Eigen::Matrix3d::Identity(), &why));
  EXPECT_EQ(why.reason, InitReason::BlankView) << why.message;
  EXPECT_EQ(init.attempt().reason, InitReason::NotStarted);
}

TEST_F(InitializerTest, NoMotionIsTooLittleMotion) {
  Initializer init(camera_);
  const Eigen::Isometry3d pose = cameraPose({1.5, 0.2, 1.0}, 15, 8, 0);
  ASSERT_TRUE(init.start(render(pose, 0.0), pose.linear()));
  EXPECT_TRUE(init.started());
  for (int i = 1; i <= 10; ++i) EXPECT_GT(init.track(render(pose, i / 30.0)), 500) << i;
  EXPECT_EQ(init.framesSinceStart(), 10);
  EXPECT_LT(init.medianDisparity(), 0.5);
  InitResult r;
  EXPECT_NO_THROW(r = init.attempt());
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.reason, InitReason::TooLittleMotion) << r.message;
  EXPECT_STREQ(initReasonName(r.reason), "too_little_motion");
  EXPECT_NE(r.message.find("too little motion"), std::string::npos) << r.message;
  expectFinite(r);
}

// Turning about the optical centre by 6.4 degrees in 12 frames: the trails move ~60 px but one rotation explains
// them, so nothing can be triangulated. Every attempt once they moved 8 px says so.
TEST_F(InitializerTest, PureRotationIsRecognised) {
  Initializer init(camera_);
  const Eigen::Vector3d centre(1.5, 0.2, 1.0);
  ASSERT_TRUE(init.start(render(cameraPose(centre, 15, 8, 0), 0.0), cameraPose(centre, 15, 8, 0).linear()));
  InitResult r;
  int recognised = 0;
  for (int i = 1; i <= 12; ++i) {
    const Eigen::Isometry3d pose = cameraPose(centre, 15 + 0.5 * i, 8 + 0.2 * i, 0.1 * i);
    init.track(render(pose, i / 30.0));
    EXPECT_NO_THROW(r = init.attempt());
    EXPECT_FALSE(r.ok) << "frame " << i << ": " << r.message;
    expectFinite(r);
    if (init.medianDisparity() >= InitializerConfig{}.rotation_min_disparity_px) {
      EXPECT_EQ(r.reason, InitReason::PureRotation) << "frame " << i << ": " << r.message;
      recognised += r.reason == InitReason::PureRotation;
    }
  }
  EXPECT_GT(init.medianDisparity(), 50.0);
  EXPECT_GE(recognised, 10);
  EXPECT_STREQ(initReasonName(r.reason), "pure_rotation");
  EXPECT_NE(r.message.find("pure rotation"), std::string::npos) << r.message;
}

// A sideways translation of 0.36 m (with a little turn) in front of the bookcase and the chest of drawers: a map
// whose points are the room's, seen from the first camera, up to one scale; gravity-aligned (z up) with the yaw
// of the first camera removed; the first camera at the origin; median depth 1 in it.
TEST_F(InitializerTest, TranslationGivesTheRoomUpToScale) {
  Initializer init(camera_);
  const double yaw = 20.0;
  const Eigen::Isometry3d first = cameraPose({1.5, 0.2, 1.0}, yaw, 16, 2);
  ASSERT_TRUE(init.start(render(first, 0.0), first.linear()));
  InitResult r;
  Eigen::Isometry3d second = first;
  int frames = 0;
  for (int i = 1; i <= 20 && !r.ok; ++i) {
    // Sideways (to the camera's right), slightly up, turning left by a little: parallax ~1 deg per 6 frames.
    const Eigen::Vector3d right = first.linear().col(0);
    second = cameraPose(first.translation() + 0.03 * i * right + Eigen::Vector3d(0, 0, 0.004 * i), yaw + 0.15 * i,
                        16, 2);
    init.track(render(second, i / 30.0));
    EXPECT_NO_THROW(r = init.attempt());
    expectFinite(r);
    frames = i;
    if (!r.ok) {
      // Before enough parallax only the reasons of an early attempt.
      EXPECT_TRUE(r.reason == InitReason::TooLittleMotion || r.reason == InitReason::TooLittleParallax ||
                  r.reason == InitReason::Ambiguous)
          << "frame " << i << ": " << initReasonName(r.reason) << ": " << r.message;
    }
  }
  ASSERT_TRUE(r.ok) << r.message;
  std::printf("[figures] initialised after %d frames (%.2f m): %s\n", frames,
              (second.translation() - first.translation()).norm(), r.message.c_str());
  EXPECT_EQ(r.reason, InitReason::None);
  EXPECT_EQ(r.first, init.first());
  EXPECT_GE(r.points.size(), 200u);

  // The first camera: at the origin, its attitude the given one without its yaw.
  const Eigen::Matrix3d unyaw = Eigen::AngleAxisd(-yaw * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_LT(r.first_from_world.translation().norm(), 1e-12);
  EXPECT_LT((r.first_from_world.linear() - (unyaw * first.linear()).transpose()).norm(), 1e-9);
  // Median depth 1 in the first camera.
  std::vector<double> depths;
  for (const InitialPoint& p : r.points) depths.push_back((r.first_from_world * p.position).z());
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  EXPECT_NEAR(depths[depths.size() / 2], 1.0, 1e-9);

  // The true points: the rays of the first-frame pixels cast into the room. In the map's frame a true point X is
  // s * unyaw * (X - first centre): compare after finding s.
  std::vector<Eigen::Vector3d> truth, estimate;
  for (const InitialPoint& p : r.points) {
    const Eigen::Vector3d ray = first.linear() * camera_.ray(p.pixel_first);
    const auto hit = world_->castRay(first.translation(), ray);
    if (!hit) continue;
    truth.push_back(unyaw * (hit->point - first.translation()));
    estimate.push_back(p.position);
  }
  ASSERT_GT(truth.size(), 0.9 * r.points.size());
  std::vector<double> ratios;
  for (std::size_t i = 0; i < truth.size(); ++i) ratios.push_back(estimate[i].norm() / truth[i].norm());
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  const double s = ratios[ratios.size() / 2];
  std::vector<double> errors;
  for (std::size_t i = 0; i < truth.size(); ++i)
    errors.push_back((estimate[i] / s - truth[i]).norm() / truth[i].norm());
  std::sort(errors.begin(), errors.end());
  const double median_error = errors[errors.size() / 2], p90 = errors[errors.size() * 9 / 10];
  // The scale is the true median depth's inverse.
  std::printf("[figures] initial map: %zu points, scale %.4f (1 / %.3f m), relative error median %.4f, 90th "
              "percentile %.4f\n", truth.size(), s, 1.0 / s, median_error, p90);
  EXPECT_LT(median_error, 0.03);
  EXPECT_LT(p90, 0.08);
  // Gravity: the map's z is the room's up, and its yaw that of the first camera's axis. The rotation that best
  // maps the true points onto the map's (Kabsch, both seen from the first camera) is the identity.
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < truth.size(); ++i) M += estimate[i] * truth[i].transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d truth_to_map = svd.matrixU() * D * svd.matrixV().transpose();
  const double tilt = std::acos(std::clamp((truth_to_map * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0));
  std::printf("[figures] initial map against the room: tilt %.3f deg, rotation %.3f deg\n", tilt / kDeg,
              Eigen::AngleAxisd(truth_to_map).angle() / kDeg);
  EXPECT_LT(tilt, 0.3 * kDeg);
  EXPECT_LT(Eigen::AngleAxisd(truth_to_map).angle(), 0.5 * kDeg);
  // The second camera: roughly where it went. The motion is the chosen model's RANSAC estimate, not refined (the
  // two-view bundle adjustment is the caller's); with little parallax in front of a nearly planar wall it trades
  // rotation against translation (measured here 2.5 degrees off in direction, 0.2 in rotation; looking 8 instead
  // of 16 degrees down, 11 and 0.4, while its points reproject to the trails better than the true motion does).
  const Eigen::Vector3d moved = unyaw * (second.translation() - first.translation());
  const Eigen::Vector3d estimated_move = r.second_from_world.inverse().translation() / s;
  const double direction_error = std::acos(std::clamp(estimated_move.normalized().dot(moved.normalized()), -1.0, 1.0));
  const double rotation_error =
      Eigen::AngleAxisd(r.second_from_world.linear() * (unyaw * second.linear())).angle();
  std::printf("[figures] initial motion: %.2f m (true %.2f m), direction %.1f deg off, rotation %.2f deg off\n",
              estimated_move.norm(), moved.norm(), direction_error / kDeg, rotation_error / kDeg);
  EXPECT_NEAR(estimated_move.norm(), moved.norm(), 0.25 * moved.norm());
  EXPECT_LT(direction_error, 15.0 * kDeg);
  EXPECT_LT(rotation_error, 1.0 * kDeg);
  // Each point projects back to its pixels in both views.
  std::vector<double> reprojection;
  for (const InitialPoint& p : r.points) {
    reprojection.push_back((camera_.project(r.first_from_world * p.position) - p.pixel_first).norm());
    reprojection.push_back((camera_.project(r.second_from_world * p.position) - p.pixel_second).norm());
    EXPECT_GE(p.parallax_deg, 0.3 * InitializerConfig{}.min_parallax_deg);
  }
  std::sort(reprojection.begin(), reprojection.end());
  EXPECT_LT(reprojection[reprojection.size() / 2], 0.3);
  EXPECT_LT(reprojection[reprojection.size() * 49 / 50], 3.0);
}

// Trails lost: the camera turns 64 degrees (4 per frame), more than its field of view, so the first keyframe's
// corners all leave the image.
TEST_F(InitializerTest, LostTrailsAreNamed) {
  Initializer init(camera_);
  const Eigen::Isometry3d pose = cameraPose({1.5, 0.2, 1.0}, 15, 8, 0);
  ASSERT_TRUE(init.start(render(pose, 0.0), pose.linear()));
  int alive = 0;
  for (int i = 1; i <= 16; ++i) alive = init.track(render(cameraPose({1.5, 0.2, 1.0}, 15 + 4 * i, 8, 0), i / 30.0));
  EXPECT_LT(alive, InitializerConfig{}.min_trails);
  InitResult r;
  EXPECT_NO_THROW(r = init.attempt());
  EXPECT_FALSE(r.ok);
  expectFinite(r);
  EXPECT_EQ(r.reason, InitReason::TrailsLost) << initReasonName(r.reason) << ": " << r.message;
  EXPECT_STREQ(initReasonName(r.reason), "trails_lost");
  // reset() forgets the first keyframe.
  init.reset();
  EXPECT_FALSE(init.started());
  EXPECT_EQ(init.framesSinceStart(), 0);
  EXPECT_EQ(init.attempt().reason, InitReason::NotStarted);
}

// The view changes completely (turning to the other side of the room in three jumps): KLT keeps a couple of
// hundred trails, but they are whatever it slid onto, and no model has a consensus among them.
TEST_F(InitializerTest, UnrelatedViewsHaveNoModel) {
  Initializer init(camera_);
  const Eigen::Isometry3d pose = cameraPose({1.5, 0.2, 1.0}, 15, 8, 0);
  ASSERT_TRUE(init.start(render(pose, 0.0), pose.linear()));
  int alive = 0;
  for (int i = 1; i <= 3; ++i) alive = init.track(render(cameraPose({1.5, 0.2, 1.0}, 15 + 60 * i, 8, 0), i / 30.0));
  ASSERT_GE(alive, InitializerConfig{}.min_trails);  // else it would be trails_lost
  InitResult r;
  EXPECT_NO_THROW(r = init.attempt());
  EXPECT_FALSE(r.ok);
  expectFinite(r);
  EXPECT_EQ(r.reason, InitReason::NoModel) << initReasonName(r.reason) << ": " << r.message;
  EXPECT_STREQ(initReasonName(r.reason), "no_model");
  EXPECT_NE(r.message.find("no model"), std::string::npos) << r.message;
}

TEST(InitializerReasons, EveryReasonHasAName) {
  for (InitReason r : {InitReason::None, InitReason::BlankView, InitReason::TrailsLost, InitReason::TooLittleMotion,
                       InitReason::PureRotation, InitReason::NoModel, InitReason::TooLittleParallax,
                       InitReason::Ambiguous, InitReason::TimedOut, InitReason::NotStarted}) {
    const std::string name = initReasonName(r);
    EXPECT_FALSE(name.empty());
    EXPECT_NE(name, "unknown");
    EXPECT_EQ(name.find(' '), std::string::npos);
  }
  EXPECT_STREQ(initReasonName(InitReason::TooLittleParallax), "too_little_parallax");
}
