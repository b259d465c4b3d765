// The Driver nodelet against the simulator (ardrone_sim), through ROS topics only, as a user of the driver sees
// it. Two launch files use this node: driver_sim.test (perfect sensors: counts, units and signs against ground
// truth, take-off and land, cmd_vel) runs the DriverSim.* cases, driver_sim_link.test (the default link with
// injected delays) runs DriverSimLink.*. Times are sim time (/clock) unless a name says wall.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <array>
#include <functional>
#include <map>
#include <mutex>
#include <vector>

#include <dynamic_reconfigure/Reconfigure.h>
#include <geometry_msgs/Twist.h>
#include <geometry_msgs/Vector3Stamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <std_msgs/Empty.h>

#include "ardrone_nav/DroneState.h"
#include "ardrone_nav/LinkStatus.h"
#include "ardrone_nav/Navdata.h"
#include "ardrone_nav/SimFrame.h"
#include "ardrone_nav/SimStatus.h"
#include "ardrone_nav/core/net/socket.h"
#include "ardrone_nav/core/protocol/navdata.h"
#include "sim_wait.h"

namespace {

using ardrone_nav_test::sleepSim;
using ardrone_nav_test::waitFor;

constexpr double kDeg = M_PI / 180.0;
constexpr double kG = 9.80665;

double yawOf(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}
double rollOf(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.x + q.y * q.z), 1.0 - 2.0 * (q.x * q.x + q.y * q.y));
}
double pitchOf(const geometry_msgs::Quaternion& q) {
  return std::asin(std::clamp(2.0 * (q.w * q.y - q.z * q.x), -1.0, 1.0));
}
double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// Everything the driver and the simulator publish, kept for the checks.
class Topics {
 public:
  explicit Topics(ros::NodeHandle& nh) {
    subs_.push_back(nh.subscribe<ardrone_nav::Navdata>("ardrone/navdata", 2000, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      navdata_.push_back(m);
    }));
    subs_.push_back(nh.subscribe<sensor_msgs::Imu>("ardrone/imu", 2000, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      imu_.push_back(m);
    }));
    subs_.push_back(nh.subscribe<geometry_msgs::Vector3Stamped>("ardrone/mag", 2000, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      mag_.push_back(m);
    }));
    subs_.push_back(nh.subscribe<nav_msgs::Odometry>("ardrone/odometry", 2000, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      odometry_.push_back(m);
    }));
    subs_.push_back(nh.subscribe<nav_msgs::Odometry>("sim/ground_truth", 2000, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      truth_.push_back(m);
    }));
    subs_.push_back(nh.subscribe<sensor_msgs::Image>("ardrone/image_raw", 100, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      images_.push_back({m->header.stamp.toSec(), ros::Time::now().toSec(), m->width, m->height, m->encoding});
    }));
    subs_.push_back(nh.subscribe<sensor_msgs::CameraInfo>("ardrone/camera_info", 10, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      camera_info_ = m;
    }));
    subs_.push_back(nh.subscribe<ardrone_nav::SimFrame>("sim/camera_frames", 200, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      frames_.push_back(m);
    }));
    subs_.push_back(nh.subscribe<ardrone_nav::LinkStatus>("ardrone/link_status", 10, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      link_ = m;
    }));
    subs_.push_back(nh.subscribe<ardrone_nav::SimStatus>("sim/status", 10, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      sim_ = m;
      if (m->behind) ++sim_behind_;
    }));
    subs_.push_back(nh.subscribe<ardrone_nav::DroneState>("ardrone/state", 10, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      state_ = m;
    }));
  }

  struct Image {
    double stamp, received;
    std::uint32_t width, height;
    std::string encoding;
  };

  template <typename F>
  auto with(F f) {
    std::lock_guard<std::mutex> l(mutex_);
    return f(*this);
  }

  std::vector<ardrone_nav::Navdata::ConstPtr> navdata_;
  std::vector<sensor_msgs::Imu::ConstPtr> imu_;
  std::vector<geometry_msgs::Vector3Stamped::ConstPtr> mag_;
  std::vector<nav_msgs::Odometry::ConstPtr> odometry_, truth_;
  std::vector<Image> images_;
  std::vector<ardrone_nav::SimFrame::ConstPtr> frames_;
  sensor_msgs::CameraInfo::ConstPtr camera_info_;
  ardrone_nav::LinkStatus::ConstPtr link_;
  ardrone_nav::SimStatus::ConstPtr sim_;
  ardrone_nav::DroneState::ConstPtr state_;
  int sim_behind_ = 0;

 private:
  std::mutex mutex_;
  std::vector<ros::Subscriber> subs_;
};

ros::NodeHandle* g_nh = nullptr;
Topics* g_topics = nullptr;

ardrone_nav::LinkStatus::ConstPtr link() {
  return g_topics->with([](Topics& t) { return t.link_; });
}
ardrone_nav::SimStatus::ConstPtr simStatus() {
  return g_topics->with([](Topics& t) { return t.sim_; });
}

bool configured() {
  auto l = link();
  return l && l->configured && l->state != ardrone_nav::LinkStatus::CONNECTING;
}

// The ground-truth message at sim time t (nearest), or null.
nav_msgs::Odometry::ConstPtr truthAt(double t) {
  return g_topics->with([t](Topics& s) -> nav_msgs::Odometry::ConstPtr {
    auto it = std::lower_bound(s.truth_.begin(), s.truth_.end(), t,
                               [](const nav_msgs::Odometry::ConstPtr& m, double v) { return m->header.stamp.toSec() < v; });
    if (it == s.truth_.end()) return nullptr;
    if (it != s.truth_.begin() && t - (*(it - 1))->header.stamp.toSec() < (*it)->header.stamp.toSec() - t) --it;
    return std::fabs((*it)->header.stamp.toSec() - t) < 0.003 ? *it : nullptr;
  });
}

void publishFor(ros::Publisher& pub, const geometry_msgs::Twist& t, double seconds) {
  const ros::Time end = ros::Time::now() + ros::Duration(seconds);
  while (ros::ok() && ros::Time::now() < end) {
    pub.publish(t);
    ros::WallDuration(0.02).sleep();
  }
}

void setSimLink(const std::vector<std::pair<std::string, double>>& doubles,
                const std::vector<std::pair<std::string, std::string>>& strings = {}) {
  dynamic_reconfigure::Reconfigure srv;
  for (const auto& [name, value] : doubles) {
    dynamic_reconfigure::DoubleParameter p;
    p.name = name;
    p.value = value;
    srv.request.config.doubles.push_back(p);
  }
  for (const auto& [name, value] : strings) {
    dynamic_reconfigure::StrParameter p;
    p.name = name;
    p.value = value;
    srv.request.config.strs.push_back(p);
  }
  ASSERT_TRUE(ros::service::waitForService("sim/set_parameters", ros::Duration(10.0)));
  ASSERT_TRUE(ros::service::call("sim/set_parameters", srv));
}

}  // namespace

// ================================================================================================================
// driver_sim.test: perfect sensors, so that every published value can be compared with the truth.

TEST(DriverSim, ConfiguresAndPublishesEveryNavdataPacketAndEveryFrame) {
  ASSERT_TRUE(waitFor(configured, 30.0)) << "the driver did not finish its configuration";
  for (const auto& c : link()->config) {
    EXPECT_EQ(c.outcome, ardrone_nav::ConfigKeyResult::ACKNOWLEDGED) << c.key << " " << c.outcome_name;
  }
  // Give the video its first IDR, then count over 5 s of sim time.
  sleepSim(2.0);
  const std::size_t n0 = g_topics->with([](Topics& t) { return t.navdata_.size(); });
  const double t0 = ros::Time::now().toSec();
  const auto link0 = link();
  sleepSim(5.0);
  const double t1 = ros::Time::now().toSec();
  sleepSim(0.5);  // frames still in flight at t1 arrive
  const auto nav = g_topics->with([&](Topics& t) {
    return std::vector<ardrone_nav::Navdata::ConstPtr>(t.navdata_.begin() + static_cast<long>(n0), t.navdata_.end());
  });
  ASSERT_GT(nav.size(), 900u) << "full mode is 200 Hz";
  // Every packet the simulator built (its sequence numbers) was published, once and in order.
  for (std::size_t i = 1; i < nav.size(); ++i) {
    ASSERT_EQ(nav[i]->sequence, nav[i - 1]->sequence + 1) << "a navdata packet is missing or repeated";
    ASSERT_EQ(nav[i]->options_present, 0x0FFFFFFFu) << "not full mode";
  }
  const auto sim = simStatus();
  ASSERT_TRUE(sim);
  EXPECT_EQ(sim->navdata_link_dropped, 0u);  // so every packet built was sent
  EXPECT_EQ(sim->navdata_mode, 3u);          // full
  const auto l = link();
  EXPECT_EQ(l->navdata_lost, 0u);
  EXPECT_EQ(l->navdata_malformed, 0u);
  EXPECT_EQ(l->navdata_out_of_order, 0u);
  EXPECT_EQ(l->navdata_spoofed, 0u);

  // Every frame the simulator sent in [t0, t1] was decoded and published, 640x360, stamped near its capture.
  const auto frames = g_topics->with([](Topics& t) { return t.frames_; });
  const auto images = g_topics->with([](Topics& t) { return t.images_; });
  std::vector<double> captures;
  for (const auto& f : frames) {
    if (f->sent && f->header.stamp.toSec() >= t0 && f->header.stamp.toSec() <= t1) captures.push_back(f->header.stamp.toSec());
  }
  ASSERT_GT(captures.size(), 120u) << "30 fps for 5 s";
  std::vector<double> offsets;
  for (double c : captures) {
    double best = 1e9;
    for (const auto& im : images) {
      if (std::fabs(im.stamp - c) < std::fabs(best)) best = im.stamp - c;
    }
    offsets.push_back(best);
  }
  std::vector<double> sorted = offsets;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
  const double bias = sorted[sorted.size() / 2];
  EXPECT_LT(std::fabs(bias), 0.030) << "images are stamped " << bias * 1e3 << " ms from their capture";
  std::printf("navdata: %zu packets in 5 s, sequences contiguous; video: %zu frames sent, all published, stamped "
              "%.1f ms after capture (median)\n", nav.size(), captures.size(), bias * 1e3);
  // The driver's own account over the window: nothing dropped waiting for an IDR, nothing undecodable.
  const auto link1 = link();
  EXPECT_EQ(link1->video_waiting_for_idr, link0->video_waiting_for_idr);
  EXPECT_EQ(link1->video_decode_errors, 0u);
  EXPECT_EQ(link1->video_published - link0->video_published, link1->video_decoded - link0->video_decoded);
  // Received: an image within three quarters of a frame period (25 ms at 30 fps) of the capture's usual stamp; a
  // lost frame leaves its nearest image a whole period (33 ms) away. Stamped accurately: 90 % of the frames within
  // 12 ms of it. (Under load a run of ~10 frames can be stamped 15-17 ms off, the navdata mapping a little ahead:
  // 1 of 7 runs in a loop, and once in CI at a load average of 3, against the half period this bound was; it is
  // what the 90 % bound is for, not a lost frame.)
  std::vector<double> deviations;
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    deviations.push_back(std::fabs(offsets[i] - bias));
    EXPECT_LT(deviations.back(), 0.75 / 30.0)
        << "the frame captured at " << captures[i] << " was sent but not received (nearest image "
        << offsets[i] * 1e3 << " ms away; window " << t0 << " .. " << t1 << "; the driver decoded "
        << link1->video_decoded - link0->video_decoded << " and published "
        << link1->video_published - link0->video_published << " frames in it)";
  }
  std::sort(deviations.begin(), deviations.end());
  const double p90 = deviations[static_cast<std::size_t>(0.9 * static_cast<double>(deviations.size() - 1))];
  std::printf("video stamps: 90 %% of the frames within %.1f ms of the median offset, the worst %.1f ms\n", p90 * 1e3,
              deviations.back() * 1e3);
  EXPECT_LT(p90, 0.012) << "image stamps jitter around their capture";
  for (const auto& im : images) {
    EXPECT_EQ(im.width, 640u);
    EXPECT_EQ(im.height, 360u);
    EXPECT_EQ(im.encoding, "mono8");
  }
  EXPECT_EQ(l->video_decode_errors, 0u);
  // The shipped calibration goes with the images.
  const auto info = g_topics->with([](Topics& t) { return t.camera_info_; });
  ASSERT_TRUE(info);
  EXPECT_EQ(info->width, 640u);
  EXPECT_EQ(info->height, 360u);
  EXPECT_DOUBLE_EQ(info->K[0], 570.0);
  EXPECT_DOUBLE_EQ(info->K[2], 320.0);
  EXPECT_DOUBLE_EQ(info->K[5], 180.0);
  EXPECT_DOUBLE_EQ(info->D[0], -0.52);
}

namespace {

// Compares every navdata sample in [t0, t1] with the truth at its drone time (perfect sensors: the drone clock is
// sim time), and the imu, mag and odometry of the same packets. Returns the number of samples compared.
int compareWithTruth(double t0, double t1, const char* phase) {
  SCOPED_TRACE(phase);
  const auto nav = g_topics->with([](Topics& t) { return t.navdata_; });
  const auto imu = g_topics->with([](Topics& t) { return t.imu_; });
  const auto odo = g_topics->with([](Topics& t) { return t.odometry_; });
  int compared = 0;
  std::size_t imu_i = 0, odo_i = 0;
  for (const auto& n : nav) {
    if (n->drone_time < t0 || n->drone_time > t1) continue;
    const auto gt = truthAt(n->drone_time);
    if (!gt) continue;
    const auto& q = gt->pose.pose.orientation;
    const double roll = rollOf(q), pitch = pitchOf(q), yaw = yawOf(q);
    // ardrone_autonomy's degrees and signs: rotX = roll, rotY = pitch, rotZ = yaw (REP 103).
    EXPECT_NEAR(n->rotX * kDeg, roll, 0.01) << "rotX at " << n->drone_time;
    EXPECT_NEAR(n->rotY * kDeg, pitch, 0.01) << "rotY at " << n->drone_time;
    EXPECT_NEAR(wrap(n->rotZ * kDeg - yaw), 0.0, 0.01) << "rotZ at " << n->drone_time;
    // Velocities in mm/s in the heading frame (x forward, y left), vz up.
    const auto& vb = gt->twist.twist.linear;  // body frame: tilt it back to the heading frame
    const double c = std::cos(pitch), s = std::sin(pitch);
    const double v_heading_x = c * vb.x + s * (std::sin(roll) * vb.y + std::cos(roll) * vb.z);
    const double v_heading_y = std::cos(roll) * vb.y - std::sin(roll) * vb.z;
    EXPECT_NEAR(n->vx, v_heading_x * 1000.0, 80.0) << "vx at " << n->drone_time;
    EXPECT_NEAR(n->vy, v_heading_y * 1000.0, 80.0) << "vy at " << n->drone_time;
    // Altitude in mm over the floor (the sonar samples at 25 Hz: up to 40 ms old).
    EXPECT_NEAR(n->altd, gt->pose.pose.position.z * 1000.0, 60.0) << "altd at " << n->drone_time;
    EXPECT_NEAR(n->batteryPercent, simStatus()->battery * 100.0, 2.0);
    // Accelerations in g (ardrone_autonomy): the specific force, ~ +1 g on z when level.
    const double a_norm = std::sqrt(n->ax * n->ax + n->ay * n->ay + n->az * n->az);
    EXPECT_NEAR(a_norm, 1.0, 0.15);
    EXPECT_GT(n->az, 0.8);
    // The same packet's imu, odometry (published right after it, same stamp).
    while (imu_i < imu.size() && imu[imu_i]->header.stamp < n->header.stamp) ++imu_i;
    if (imu_i < imu.size() && imu[imu_i]->header.stamp == n->header.stamp) {
      const auto& m = *imu[imu_i];
      EXPECT_NEAR(rollOf(m.orientation), roll, 0.01);
      EXPECT_NEAR(pitchOf(m.orientation), pitch, 0.01);
      EXPECT_NEAR(wrap(yawOf(m.orientation) - yaw), 0.0, 0.01);
      EXPECT_NEAR(m.angular_velocity.x, gt->twist.twist.angular.x, 0.05);
      EXPECT_NEAR(m.angular_velocity.y, gt->twist.twist.angular.y, 0.05);
      EXPECT_NEAR(m.angular_velocity.z, gt->twist.twist.angular.z, 0.05);
      EXPECT_NEAR(m.linear_acceleration.x, n->ax * kG, 1e-3);  // m/s^2, same signs as ax..az
      EXPECT_NEAR(m.linear_acceleration.z, n->az * kG, 1e-3);
    }
    while (odo_i < odo.size() && odo[odo_i]->header.stamp < n->header.stamp) ++odo_i;
    if (odo_i < odo.size() && odo[odo_i]->header.stamp == n->header.stamp) {
      const auto& o = *odo[odo_i];
      EXPECT_NEAR(o.pose.pose.position.z, n->altd * 1e-3, 1e-6);
      EXPECT_NEAR(wrap(yawOf(o.pose.pose.orientation) - yaw), 0.0, 0.01);
      EXPECT_NEAR(o.twist.twist.linear.x, n->vx * 1e-3, 1e-6);
      EXPECT_NEAR(o.twist.twist.linear.y, n->vy * 1e-3, 1e-6);
    }
    ++compared;
  }
  return compared;
}

// ardrone/mag is ardrone_autonomy's: the raw magnetometer in the drone's frame (x forward, y right, z down),
// normalised. The Earth's field in the world is found from the first sample (the drone on the ground), then
// every sample must be that field seen from the true orientation. Returns the number of samples compared.
int compareMagWithTruth() {
  const auto nav = g_topics->with([](Topics& t) { return t.navdata_; });
  const auto mag = g_topics->with([](Topics& t) { return t.mag_; });
  std::map<std::int64_t, double> drone_time;  // navdata stamp (ns) -> drone time
  for (const auto& n : nav) drone_time[static_cast<std::int64_t>(n->header.stamp.toNSec())] = n->drone_time;
  auto rotate = [](const geometry_msgs::Quaternion& q, double x, double y, double z, bool inverse) {
    // v' = q v q* (or q* v q), by the rotation matrix of q.
    const double w = q.w, a = inverse ? -q.x : q.x, b = inverse ? -q.y : q.y, c = inverse ? -q.z : q.z;
    return std::array<double, 3>{
        (1 - 2 * (b * b + c * c)) * x + 2 * (a * b - w * c) * y + 2 * (a * c + w * b) * z,
        2 * (a * b + w * c) * x + (1 - 2 * (a * a + c * c)) * y + 2 * (b * c - w * a) * z,
        2 * (a * c - w * b) * x + 2 * (b * c + w * a) * y + (1 - 2 * (a * a + b * b)) * z};
  };
  bool have_field = false;
  std::array<double, 3> field{};
  int compared = 0;
  for (const auto& m : mag) {
    auto it = drone_time.find(static_cast<std::int64_t>(m->header.stamp.toNSec()));
    if (it == drone_time.end()) continue;
    const auto gt = truthAt(it->second);
    if (!gt) continue;
    // Drone frame -> ROS body frame: flip y and z.
    const double bx = m->vector.x, by = -m->vector.y, bz = -m->vector.z;
    EXPECT_NEAR(bx * bx + by * by + bz * bz, 1.0, 1e-6);
    if (!have_field) {
      field = rotate(gt->pose.pose.orientation, bx, by, bz, false);
      have_field = true;
      continue;
    }
    const auto expected = rotate(gt->pose.pose.orientation, field[0], field[1], field[2], true);
    const double dot = bx * expected[0] + by * expected[1] + bz * expected[2];
    EXPECT_GT(dot, std::cos(0.03)) << "ardrone/mag at " << it->second;
    ++compared;
  }
  return compared;
}

// The first navdata at or after sim time t (by its drone time, which is sim time with perfect sensors).
ardrone_nav::Navdata::ConstPtr navdataAfter(double t) {
  return g_topics->with([t](Topics& s) -> ardrone_nav::Navdata::ConstPtr {
    ardrone_nav::Navdata::ConstPtr found;
    for (auto it = s.navdata_.rbegin(); it != s.navdata_.rend() && (*it)->drone_time >= t; ++it) found = *it;
    return found;
  });
}

}  // namespace

TEST(DriverSim, FlightThroughTheTopicsMatchesGroundTruth) {
  ASSERT_TRUE(waitFor(configured, 30.0));
  ros::Publisher takeoff = g_nh->advertise<std_msgs::Empty>("ardrone/takeoff", 1);
  ros::Publisher land = g_nh->advertise<std_msgs::Empty>("ardrone/land", 1);
  ros::Publisher cmd = g_nh->advertise<geometry_msgs::Twist>("cmd_vel", 1);
  ASSERT_TRUE(waitFor([&] { return takeoff.getNumSubscribers() > 0 && cmd.getNumSubscribers() > 0; }, 10.0));

  // On the ground.
  double t = ros::Time::now().toSec();
  sleepSim(1.0);
  EXPECT_GT(compareWithTruth(t, t + 1.0, "landed"), 150);
  auto state = g_topics->with([](Topics& s) { return s.state_; });
  ASSERT_TRUE(state);
  EXPECT_EQ(state->state, ardrone_nav::DroneState::LANDED);
  EXPECT_FALSE(state->flying);

  // Take off through the topic: the drone's state changes.
  takeoff.publish(std_msgs::Empty());
  ASSERT_TRUE(waitFor([] {
    auto s = g_topics->with([](Topics& x) { return x.state_; });
    return s && s->state == ardrone_nav::DroneState::HOVERING;
  }, 15.0)) << "no hovering after take-off";
  EXPECT_TRUE(g_topics->with([](Topics& s) { return s.state_->flying; }));
  sleepSim(2.0);
  t = ros::Time::now().toSec();
  sleepSim(1.0);
  EXPECT_GT(compareWithTruth(t, t + 1.0, "hovering"), 150);

  // A known cmd_vel: the drone tilts by the commanded fraction of euler_angle_max (0.2094 rad) with
  // ardrone_autonomy's signs (forward = nose down = REP 103 pitch > 0; left = roll < 0).
  geometry_msgs::Twist forward;
  forward.linear.x = 0.3;
  publishFor(cmd, forward, 1.5);
  // ... and it arrived at the simulator as the expected PCMD: progressive, pitch = -linear.x, the rest zero.
  ASSERT_TRUE(waitFor([] { return simStatus() && simStatus()->pcmd_flag == 1; }, 3.0));
  EXPECT_FLOAT_EQ(simStatus()->pcmd_pitch, -0.3f);
  EXPECT_FLOAT_EQ(simStatus()->pcmd_roll, 0.0f);
  EXPECT_FLOAT_EQ(simStatus()->pcmd_gaz, 0.0f);
  EXPECT_FLOAT_EQ(simStatus()->pcmd_yaw, 0.0f);
  auto gt = truthAt(navdataAfter(ros::Time::now().toSec() - 0.1)->drone_time);
  ASSERT_TRUE(gt);
  EXPECT_NEAR(pitchOf(gt->pose.pose.orientation), 0.3 * 0.2094, 0.02);
  EXPECT_NEAR(rollOf(gt->pose.pose.orientation), 0.0, 0.02);
  EXPECT_GT(gt->twist.twist.linear.x, 0.1);
  t = ros::Time::now().toSec();
  publishFor(cmd, forward, 1.0);
  EXPECT_GT(compareWithTruth(t, t + 1.0, "forward"), 150);

  geometry_msgs::Twist left;
  left.linear.y = 0.3;
  publishFor(cmd, left, 1.5);
  EXPECT_TRUE(waitFor([] { return simStatus()->pcmd_roll == -0.3f; }, 3.0)) << "roll = -linear.y on the wire";
  gt = truthAt(navdataAfter(ros::Time::now().toSec() - 0.1)->drone_time);
  ASSERT_TRUE(gt);
  EXPECT_NEAR(rollOf(gt->pose.pose.orientation), -0.3 * 0.2094, 0.02);
  t = ros::Time::now().toSec();
  publishFor(cmd, left, 1.0);
  EXPECT_GT(compareWithTruth(t, t + 1.0, "left"), 150);

  // Yaw rate: a fraction of control_yaw (1.745 rad/s), counter-clockwise for angular.z > 0.
  geometry_msgs::Twist turn;
  turn.angular.z = 0.4;
  publishFor(cmd, turn, 1.5);
  gt = truthAt(navdataAfter(ros::Time::now().toSec() - 0.1)->drone_time);
  ASSERT_TRUE(gt);
  EXPECT_NEAR(gt->twist.twist.angular.z, 0.4 * 1.745, 0.1);
  t = ros::Time::now().toSec();
  publishFor(cmd, turn, 0.5);
  EXPECT_GT(compareWithTruth(t, t + 0.5, "turning"), 70);
  EXPECT_GT(compareMagWithTruth(), 500) << "ardrone/mag against the truth";

  // Climb: a fraction of control_vz_max (0.7 m/s).
  geometry_msgs::Twist up;
  up.linear.z = 0.5;
  publishFor(cmd, up, 1.0);
  gt = truthAt(navdataAfter(ros::Time::now().toSec() - 0.1)->drone_time);
  ASSERT_TRUE(gt);
  EXPECT_NEAR(gt->twist.twist.linear.z, 0.5 * 0.7, 0.12);
  const auto n = navdataAfter(ros::Time::now().toSec() - 0.1);
  EXPECT_GT(n->vz, 200.0);  // mm/s, up positive (ardrone_autonomy's -vz)

  // All zero: the firmware hovers.
  publishFor(cmd, geometry_msgs::Twist(), 2.0);
  gt = truthAt(navdataAfter(ros::Time::now().toSec() - 0.1)->drone_time);
  ASSERT_TRUE(gt);
  EXPECT_LT(std::hypot(gt->twist.twist.linear.x, gt->twist.twist.linear.y), 0.15);

  // Dead reckoning with perfect sensors: the odometry follows the true displacement since the take-off.
  const auto odo = g_topics->with([](Topics& s) { return s.odometry_.back(); });
  const auto truth_now = truthAt(navdataAfter(odo->header.stamp.toSec() - 0.05)->drone_time);
  const auto truth_start = g_topics->with([](Topics& s) { return s.truth_.front(); });
  ASSERT_TRUE(truth_now);
  EXPECT_NEAR(odo->pose.pose.position.x, truth_now->pose.pose.position.x - truth_start->pose.pose.position.x, 0.25);
  EXPECT_NEAR(odo->pose.pose.position.y, truth_now->pose.pose.position.y - truth_start->pose.pose.position.y, 0.25);

  // Land through the topic.
  land.publish(std_msgs::Empty());
  ASSERT_TRUE(waitFor([] {
    auto s = g_topics->with([](Topics& x) { return x.state_; });
    return s && s->state == ardrone_nav::DroneState::LANDED;
  }, 15.0)) << "not landed";
  EXPECT_TRUE(waitFor([] { return simStatus()->ctrl_state_major == 2u; }, 3.0));  // sim/status comes at 2 Hz
  EXPECT_EQ(link()->cmd_vel_rejected, 0u);
}

// ================================================================================================================
// driver_sim_link.test: the default simulated link, delays injected through the simulator's dynamic_reconfigure.

TEST(DriverSimLink, RoundTripMatchesTheInjectedDelays) {
  ASSERT_TRUE(waitFor(configured, 30.0));
  struct Case {
    double command, navdata;
  };
  for (const Case c : {Case{0.015, 0.015}, Case{0.030, 0.050}}) {
    setSimLink({{"command_delay", c.command}, {"navdata_delay", c.navdata}, {"command_jitter", 0.0},
                {"navdata_jitter", 0.0}});
    const std::uint64_t before = link()->round_trip_samples;
    // A whole window of probes after the change (the driver probes every ~round_trip_period, 0.25 s here).
    ASSERT_TRUE(waitFor([&] { return link()->round_trip_samples >= before + 20; }, 30.0));
    const auto l = link();
    const double injected = c.command + c.navdata;
    std::printf("round trip: injected %.1f ms, measured median %.1f ms (min %.1f, max %.1f, %llu samples)\n",
                injected * 1e3, l->round_trip * 1e3, l->round_trip_min * 1e3, l->round_trip_max * 1e3,
                static_cast<unsigned long long>(l->round_trip_samples));
    // The simulator steps in 5 ms ticks: a command waits for the next tick to be read and a packet for the next
    // tick to be sent, so up to one tick adds to the injected delays.
    EXPECT_GE(l->round_trip, injected - 0.004) << "injected " << injected;
    EXPECT_LE(l->round_trip, injected + 0.008) << "injected " << injected;
    EXPECT_EQ(simStatus()->behind, false) << "the simulator fell behind: the figure is not a measurement";
  }
  setSimLink({{"command_delay", 0.015}, {"navdata_delay", 0.015}, {"command_jitter", 0.005}, {"navdata_jitter", 0.005}});
}

TEST(DriverSimLink, SpoofedNavdataFromAnotherPortIsDropped) {
  ASSERT_TRUE(waitFor(configured, 30.0));
  const auto l = link();
  const std::uint64_t spoofed_before = l->navdata_spoofed;
  auto socket = ardrone_nav::core::UdpSocket::bind(ardrone_nav::core::Endpoint::loopback(0));
  ASSERT_TRUE(socket.ok());
  ardrone_nav::core::NavdataPacket p;
  p.sequence = 4000000000u;  // would win the sequence rule if it got in
  p.demo.altitude = 7777777;
  std::vector<std::uint8_t> bytes;
  ardrone_nav::core::encodeNavdata(p, ardrone_nav::core::kNavdataFullMask, bytes);
  const ardrone_nav::core::Endpoint driver(0x7f000001u, l->navdata_local_port);
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE(socket.value().sendTo(driver, bytes).ok());
    ros::WallDuration(0.002).sleep();
  }
  ASSERT_TRUE(waitFor([&] { return link()->navdata_spoofed >= spoofed_before + 50; }, 5.0));
  const std::size_t n = g_topics->with([](Topics& t) { return t.navdata_.size(); });
  sleepSim(0.5);
  const auto nav = g_topics->with([](Topics& t) { return t.navdata_; });
  EXPECT_GT(nav.size(), n + 50) << "the drone is still heard";
  for (const auto& m : nav) ASSERT_NE(m->altd, 7777777) << "a spoofed packet was published";
  for (std::size_t i = n + 1; i < nav.size(); ++i) ASSERT_EQ(nav[i]->sequence, nav[i - 1]->sequence + 1);
}

TEST(DriverSimLink, RecoversFromAThreeSecondOutage) {
  ASSERT_TRUE(waitFor(configured, 30.0));
  ASSERT_TRUE(waitFor([] { return g_topics->with([](Topics& t) { return t.images_.size() > 30; }); }, 10.0));
  const auto before = link();
  const double start = ros::Time::now().toSec() + 1.0;
  char outage[64];
  std::snprintf(outage, sizeof outage, "%.3f:3", start);
  setSimLink({}, {{"outages", outage}});
  const double end = start + 3.0;
  ASSERT_TRUE(waitFor([&] { return link()->state == ardrone_nav::LinkStatus::LOST; }, 5.0)) << "the outage was not seen";
  ASSERT_TRUE(waitFor([&] { return ros::Time::now().toSec() >= end; }, 6.0));
  // Navdata back within 1.5 s of the link's return (sim time).
  ASSERT_TRUE(waitFor([&] {
    auto m = g_topics->with([](Topics& t) { return t.navdata_.back(); });
    return m->arrival.toSec() > end;
  }, 3.0));
  const double navdata_back = g_topics->with([&](Topics& t) {
    for (const auto& m : t.navdata_) {
      if (m->arrival.toSec() > end) return m->arrival.toSec();
    }
    return 1e9;
  });
  EXPECT_LT(navdata_back - end, 1.5) << "navdata resumed " << navdata_back - end << " s after the outage";
  std::printf("outage: navdata resumed %.3f s after the link returned\n", navdata_back - end);
  // Images back within 1.5 s plus one IDR interval (the simulator sends an IDR every second).
  ASSERT_TRUE(waitFor([&] {
    return g_topics->with([&](Topics& t) { return !t.images_.empty() && t.images_.back().received > end; });
  }, 4.0));
  const double image_back = g_topics->with([&](Topics& t) {
    for (const auto& im : t.images_) {
      if (im.received > end) return im.received;
    }
    return 1e9;
  });
  EXPECT_LT(image_back - end, 1.5 + 1.0) << "images resumed " << image_back - end << " s after the outage";
  std::printf("outage: images resumed %.3f s after the link returned\n", image_back - end);
  // The re-handshake ran and finished.
  ASSERT_TRUE(waitFor([&] { return link()->reconfigurations > before->reconfigurations && configured(); }, 10.0));
  EXPECT_GT(link()->link_losses, before->link_losses);
  EXPECT_EQ(simStatus()->behind, false) << "the simulator fell behind: the timing is not a measurement";
  setSimLink({}, {{"outages", ""}});
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "driver_sim_test");
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(4);
  spinner.start();
  Topics topics(nh);
  g_nh = &nh;
  g_topics = &topics;
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  return result;
}
