// The tracker's inputs in flight (flight_inputs.h): gravity from the averaged navdata attitude, the estimator's
// poses interpolated at an image's time, and the SLAM frame's placement in the metric world.
#include <cmath>

#include <gtest/gtest.h>

#include "ardrone_nav/core/estimation/slam_transform.h"
#include "ardrone_nav/core/tracking/flight_inputs.h"

namespace trk = ardrone_nav::core::tracking;
namespace est = ardrone_nav::core::estimation;

TEST(AttitudeAverager, MeansOverTheWindowOnly) {
  trk::AttitudeAverager a;
  for (int i = 0; i <= 400; ++i) {
    const double t = 0.005 * i;  // 200 Hz, 2 s
    a.add(t, t < 1.0 ? 0.5 : 0.1, t < 1.0 ? -0.5 : 0.2);
  }
  double roll = 0.0, pitch = 0.0;
  ASSERT_TRUE(a.mean(2.0, 0.9, roll, pitch));
  EXPECT_NEAR(roll, 0.1, 1e-12);
  EXPECT_NEAR(pitch, 0.2, 1e-12);
  ASSERT_TRUE(a.mean(2.0, 2.0, roll, pitch));
  EXPECT_NEAR(roll, 0.3, 0.01);
}

TEST(AttitudeAverager, RefusesAWindowItDoesNotCover) {
  trk::AttitudeAverager a;
  for (int i = 0; i < 100; ++i) a.add(10.0 + 0.005 * i, 0.0, 0.0);  // 0.5 s of samples
  double roll = 0.0, pitch = 0.0;
  EXPECT_FALSE(a.mean(10.5, 1.0, roll, pitch));
  EXPECT_TRUE(a.mean(10.5, 0.5, roll, pitch));
  EXPECT_FALSE(a.mean(5.0, 1.0, roll, pitch));
  a.add(1.0, 0.0, 0.0);  // a clock reset starts over
  EXPECT_FALSE(a.mean(10.5, 0.5, roll, pitch));
}

TEST(GravityFromCamera, LevelDroneLooksHorizontallyAndPitchTiltsTheAxisDown) {
  const Eigen::Isometry3d mount = est::ardroneFrontCameraMount();
  const Eigen::Matrix3d level = trk::gravityFromCamera(0.0, 0.0, mount);
  EXPECT_TRUE(level.col(2).isApprox(Eigen::Vector3d::UnitX(), 1e-12));    // optical axis forward
  EXPECT_TRUE(level.col(1).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));   // image down is down
  const Eigen::Matrix3d nose_down = trk::gravityFromCamera(0.0, 0.2, mount);  // REP 103: pitch > 0 nose down
  EXPECT_NEAR(nose_down.col(2).z(), -std::sin(0.2), 1e-12);
  const Eigen::Matrix3d right_down = trk::gravityFromCamera(0.2, 0.0, mount);  // roll > 0 right side down
  EXPECT_NEAR(right_down.col(0).z(), -std::sin(0.2), 1e-12);                // image right (body -y) goes down
}

TEST(PoseBuffer, InterpolatesHoldsAndRefuses) {
  trk::PoseBuffer b;
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity(), c = Eigen::Isometry3d::Identity();
  c.translation() = Eigen::Vector3d(1.0, 2.0, 3.0);
  c.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  b.add(1.0, a);
  b.add(1.1, c);
  Eigen::Isometry3d out;
  ASSERT_TRUE(b.at(1.025, out));
  EXPECT_TRUE(out.translation().isApprox(Eigen::Vector3d(0.25, 0.5, 0.75), 1e-12));
  EXPECT_NEAR(Eigen::AngleAxisd(out.linear()).angle(), 0.1, 1e-12);
  ASSERT_TRUE(b.at(1.13, out, 0.05));  // newer than the newest: held
  EXPECT_TRUE(out.translation().isApprox(c.translation()));
  EXPECT_FALSE(b.at(1.2, out, 0.05));  // too far ahead
  EXPECT_FALSE(b.at(0.9, out));        // before the oldest
  b.add(2.0, a);                       // a gap of 0.9 s
  EXPECT_FALSE(b.at(1.5, out, 0.05, 0.25));
}

TEST(SlamPlacement, CameraInSlamIsTheInverseOfToWorld) {
  trk::SlamPlacement p;
  p.oriented = p.placed = true;
  p.scale = 2.5;
  p.yaw = 0.7;
  p.translation = Eigen::Vector3d(0.3, -1.0, 0.2);
  Eigen::Isometry3d world_from_body = Eigen::Isometry3d::Identity();
  world_from_body.translation() = Eigen::Vector3d(1.0, 2.0, 1.2);
  world_from_body.linear() = est::rotationFromRollPitchYaw(0.05, -0.03, 1.1);
  const Eigen::Isometry3d mount = est::ardroneFrontCameraMount();
  const Eigen::Isometry3d slam_from_camera = p.cameraInSlam(world_from_body, mount);
  const Eigen::Isometry3d world_from_camera = world_from_body * mount;
  EXPECT_TRUE(p.toWorld(slam_from_camera.translation()).isApprox(world_from_camera.translation(), 1e-12));
  EXPECT_TRUE(p.cameraRotationInSlam(world_from_body, mount).isApprox(slam_from_camera.linear(), 1e-12));
  // The estimator's own geometry agrees: the body pose it infers from this camera pose is the one we started from.
  est::SlamToWorld t;
  t.orient(0.7, 0.0);
  t.placeBody(p.scale, slam_from_camera, mount, world_from_body.translation());
  EXPECT_TRUE(t.translation().isApprox(p.translation, 1e-9));
}
