// The StateEstimator nodelet in flight against the simulator (estimator_sim.test): take-off, 30 s of hover on
// navdata alone, a scripted sequence of cmd_vel moves, then the services. The estimate (estimator/state), its
// prediction (estimator/predicted) and the odometry-only path are compared with sim/ground_truth at their stamps;
// the figures are printed and bounded. Times are sim time (/clock).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <std_msgs/Empty.h>
#include <std_srvs/Trigger.h>

#include "ardrone_nav/FilterState.h"
#include "ardrone_nav/LinkStatus.h"
#include "ardrone_nav/Navdata.h"
#include "sim_wait.h"

namespace {

using ardrone_nav_test::waitFor;

constexpr double kDeg = M_PI / 180.0;

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

Eigen::Quaterniond quaternion(const geometry_msgs::Quaternion& q) { return Eigen::Quaterniond(q.w, q.x, q.y, q.z); }

// roll, pitch, yaw (ZYX) of a quaternion.
Eigen::Vector3d rpy(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  return Eigen::Vector3d(std::atan2(R(2, 1), R(2, 2)), std::asin(std::clamp(-R(2, 0), -1.0, 1.0)),
                         std::atan2(R(1, 0), R(0, 0)));
}

struct Truth {
  double t;
  Eigen::Vector3d position, velocity_world, rpy;
};

struct Predicted {
  double stamp;    // the time it predicts
  double arrival;  // sim time it arrived
  Eigen::Vector3d position, velocity_world, rpy;
};

class Topics {
 public:
  explicit Topics(ros::NodeHandle& nh) {
    subs_.push_back(nh.subscribe<nav_msgs::Odometry>("sim/ground_truth", 4000, [this](const auto& m) {
      Truth t;
      t.t = m->header.stamp.toSec();
      t.position = Eigen::Vector3d(m->pose.pose.position.x, m->pose.pose.position.y, m->pose.pose.position.z);
      const Eigen::Quaterniond q = quaternion(m->pose.pose.orientation);
      t.velocity_world = q * Eigen::Vector3d(m->twist.twist.linear.x, m->twist.twist.linear.y, m->twist.twist.linear.z);
      t.rpy = rpy(q);
      std::lock_guard<std::mutex> l(mutex_);
      truth_.push_back(t);
    }));
    subs_.push_back(nh.subscribe<ardrone_nav::FilterState>("estimator/state", 2000, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      states_.push_back(m);
    }));
    subs_.push_back(nh.subscribe<nav_msgs::Odometry>("estimator/predicted", 4000, [this](const auto& m) {
      Predicted p;
      p.stamp = m->header.stamp.toSec();
      p.arrival = ros::Time::now().toSec();
      p.position = Eigen::Vector3d(m->pose.pose.position.x, m->pose.pose.position.y, m->pose.pose.position.z);
      const Eigen::Quaterniond q = quaternion(m->pose.pose.orientation);
      p.velocity_world =
          q * Eigen::Vector3d(m->twist.twist.linear.x, m->twist.twist.linear.y, m->twist.twist.linear.z);
      p.rpy = rpy(q);
      std::lock_guard<std::mutex> l(mutex_);
      predicted_.push_back(p);
    }));
    subs_.push_back(nh.subscribe<nav_msgs::Path>("estimator/odometry_only_path", 1, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      odometry_path_ = m;
    }));
    subs_.push_back(nh.subscribe<ardrone_nav::LinkStatus>("ardrone/link_status", 1, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      link_ = m;
    }));
    subs_.push_back(nh.subscribe<ardrone_nav::Navdata>("ardrone/navdata", 1, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      navdata_state_ = m->state;
    }));
  }

  template <typename F>
  auto with(F f) {
    std::lock_guard<std::mutex> l(mutex_);
    return f(*this);
  }

  // The truth at t, interpolated between the 200 Hz samples around it; false outside them.
  bool truthAt(double t, Truth& out) {
    std::lock_guard<std::mutex> l(mutex_);
    auto it = std::lower_bound(truth_.begin(), truth_.end(), t, [](const Truth& a, double v) { return a.t < v; });
    if (it == truth_.end() || it == truth_.begin()) return false;
    const Truth& b = *it;
    const Truth& a = *(it - 1);
    if (b.t - a.t > 0.02) return false;
    const double f = (t - a.t) / (b.t - a.t);
    out.t = t;
    out.position = a.position + f * (b.position - a.position);
    out.velocity_world = a.velocity_world + f * (b.velocity_world - a.velocity_world);
    out.rpy = a.rpy;
    for (int i = 0; i < 3; ++i) out.rpy[i] = wrap(a.rpy[i] + f * wrap(b.rpy[i] - a.rpy[i]));
    return true;
  }

  std::mutex mutex_;
  std::vector<ros::Subscriber> subs_;
  std::deque<Truth> truth_;
  std::vector<ardrone_nav::FilterState::ConstPtr> states_;
  std::vector<Predicted> predicted_;
  nav_msgs::Path::ConstPtr odometry_path_;
  ardrone_nav::LinkStatus::ConstPtr link_;
  std::uint32_t navdata_state_ = 0;
};

ros::NodeHandle* g_nh = nullptr;
Topics* g_topics = nullptr;

// Publishes `twist` at 50 Hz for `seconds` of sim time (all zero: the driver's hover).
void fly(ros::Publisher& pub, double x, double y, double z, double yaw, double seconds) {
  geometry_msgs::Twist t;
  t.linear.x = x;
  t.linear.y = y;
  t.linear.z = z;
  t.angular.z = yaw;
  const ros::Time end = ros::Time::now() + ros::Duration(seconds);
  waitFor([&] {
    if (ros::Time::now() >= end) return true;
    pub.publish(t);
    ros::WallDuration(0.02).sleep();
    return false;
  }, seconds + 1.0, 20.0 * seconds + 30.0);
}

struct Errors {
  int samples = 0;
  double velocity_rms = 0, velocity_max = 0, tilt_rms = 0, tilt_max = 0, yaw_rms = 0, yaw_max = 0, z_rms = 0;
  // The 99th percentile of the velocity error: the bound that holds the whole run. The maximum is one sample of the
  // transient at a move's onset and moves with the wall-clock timing of the commands (0.33-0.50 m/s over runs).
  double velocity_p99 = 0;
  double position_final = 0, horizontal_final = 0;
  std::vector<double> velocity_errors;
};

void accumulate(Errors& e, const Eigen::Vector3d& dv, double droll, double dpitch, double dyaw, double dz) {
  ++e.samples;
  e.velocity_rms += dv.squaredNorm();
  e.velocity_max = std::max(e.velocity_max, dv.norm());
  e.velocity_errors.push_back(dv.norm());
  e.tilt_rms += 0.5 * (droll * droll + dpitch * dpitch);
  e.tilt_max = std::max({e.tilt_max, std::fabs(droll), std::fabs(dpitch)});
  e.yaw_rms += dyaw * dyaw;
  e.yaw_max = std::max(e.yaw_max, std::fabs(dyaw));
  e.z_rms += dz * dz;
}

void finish(Errors& e) {
  if (e.samples == 0) return;
  e.velocity_rms = std::sqrt(e.velocity_rms / e.samples);
  e.tilt_rms = std::sqrt(e.tilt_rms / e.samples);
  e.yaw_rms = std::sqrt(e.yaw_rms / e.samples);
  e.z_rms = std::sqrt(e.z_rms / e.samples);
  std::vector<double>& v = e.velocity_errors;
  const auto k = v.begin() + static_cast<std::ptrdiff_t>(0.99 * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), k, v.end());
  e.velocity_p99 = *k;
}

// The estimate against the truth over [t0, t1].
Errors estimateErrors(double t0, double t1) {
  const auto states = g_topics->with([](Topics& t) { return t.states_; });
  Errors e;
  Eigen::Vector3d last = Eigen::Vector3d::Zero();
  for (const auto& s : states) {
    const double t = s->header.stamp.toSec();
    Truth truth;
    if (t < t0 || t > t1 || !g_topics->truthAt(t, truth)) continue;
    const Eigen::Vector3d v(s->vx, s->vy, s->vz);
    accumulate(e, v - truth.velocity_world, s->roll - truth.rpy[0], s->pitch - truth.rpy[1],
               wrap(s->yaw - truth.rpy[2]), s->z - truth.position.z());
    last = Eigen::Vector3d(s->x, s->y, s->z) - truth.position;
  }
  finish(e);
  e.position_final = last.norm();
  e.horizontal_final = last.head<2>().norm();
  return e;
}

// The prediction (estimator/predicted) against the truth at the time it predicts, over stamps in [t0, t1].
Errors predictedErrors(double t0, double t1, double* mean_lead) {
  const auto predicted = g_topics->with([](Topics& t) { return t.predicted_; });
  Errors e;
  double lead = 0.0;
  for (const Predicted& p : predicted) {
    Truth truth;
    if (p.stamp < t0 || p.stamp > t1 || !g_topics->truthAt(p.stamp, truth)) continue;
    accumulate(e, p.velocity_world - truth.velocity_world, p.rpy[0] - truth.rpy[0], p.rpy[1] - truth.rpy[1],
               wrap(p.rpy[2] - truth.rpy[2]), p.position.z() - truth.position.z());
    lead += p.stamp - p.arrival;
  }
  finish(e);
  *mean_lead = e.samples ? lead / e.samples : 0.0;
  return e;
}

// The odometry-only path's latest pose against the truth: its horizontal drift.
double odometryOnlyDrift() {
  const auto path = g_topics->with([](Topics& t) { return t.odometry_path_; });
  if (!path || path->poses.empty()) return -1.0;
  const auto& p = path->poses.back();
  Truth truth;
  if (!g_topics->truthAt(p.header.stamp.toSec(), truth)) return -1.0;
  return (Eigen::Vector2d(p.pose.position.x, p.pose.position.y) - truth.position.head<2>()).norm();
}

// The estimate against the truth every 0.5 s over [t0, t1], with the filter's jump counters: printed when a bound
// fails, so a failure shows when and how the estimate left the truth.
void printTimeline(double t0, double t1) {
  const auto states = g_topics->with([](Topics& t) { return t.states_; });
  double next = t0;
  for (const auto& s : states) {
    const double t = s->header.stamp.toSec();
    Truth truth;
    if (t < next || t > t1 || !g_topics->truthAt(t, truth)) continue;
    next = t + 0.5;
    std::printf("estimator_sim t %6.1f s: estimate (%.2f, %.2f, %.3f) truth (%.2f, %.2f, %.3f) m, vz %.3f truth %.3f "
                "m/s, altitude jumps %lu, yaw jumps %lu\n", t - t0, s->x, s->y, s->z, truth.position.x(),
                truth.position.y(), truth.position.z(), s->vz, truth.velocity_world.z(),
                static_cast<unsigned long>(s->altitude_jumps), static_cast<unsigned long>(s->yaw_jumps));
  }
}

void print(const char* what, const Errors& e) {
  std::printf("estimator_sim %s (%d samples): velocity RMS %.3f m/s (99th percentile %.3f, max %.3f), roll/pitch RMS %.2f deg (max %.2f), "
              "yaw RMS %.2f deg (max %.2f), z RMS %.3f m, position error at the end %.3f m (horizontal %.3f)\n",
              what, e.samples, e.velocity_rms, e.velocity_p99, e.velocity_max, e.tilt_rms / kDeg, e.tilt_max / kDeg, e.yaw_rms / kDeg,
              e.yaw_max / kDeg, e.z_rms, e.position_final, e.horizontal_final);
}

}  // namespace

TEST(EstimatorSim, NavdataOnlyHoverAndScriptedMovesMatchGroundTruth) {
  ASSERT_TRUE(waitFor([] {
    return g_topics->with([](Topics& t) { return t.link_ && t.link_->configured && !t.states_.empty(); });
  }, 30.0)) << "no configured driver or no estimator/state";
  ros::Publisher takeoff = g_nh->advertise<std_msgs::Empty>("ardrone/takeoff", 1);
  ros::Publisher cmd = g_nh->advertise<geometry_msgs::Twist>("cmd_vel", 1);
  ASSERT_TRUE(waitFor([&] { return takeoff.getNumSubscribers() > 0 && cmd.getNumSubscribers() > 0; }, 10.0))
      << "no subscriber to ardrone/takeoff or cmd_vel (one connection: the manager holds driver and estimator)";
  takeoff.publish(std_msgs::Empty());
  ASSERT_TRUE(waitFor([] { return g_topics->with([](Topics& t) { return t.navdata_state_ == 4u; }); }, 20.0))
      << "no hovering after take-off";
  const double hover_start = ros::Time::now().toSec() + 1.0;
  ASSERT_TRUE(waitFor([&] { return ros::Time::now().toSec() > hover_start + 30.0; }, 33.0, 400.0));
  const Errors hover = estimateErrors(hover_start, hover_start + 30.0);
  print("30 s hover, navdata only", hover);
  const double hover_odometry_drift = odometryOnlyDrift();
  std::printf("estimator_sim 30 s hover: odometry-only horizontal drift %.3f m\n", hover_odometry_drift);
  ASSERT_GT(hover.samples, 1000);  // 50 Hz of estimator/state over 30 s
  // Bounds: the bottom camera's velocity (2 cm/s noise, a 3 cm/s bias) and the attitude (0.5 deg per-flight bias)
  // of the simulator's sensor model, with margin; yaw drifts with the gyro bias (~1 deg/min).
  EXPECT_LT(hover.velocity_rms, 0.10);
  EXPECT_LT(hover.velocity_max, 0.30);
  EXPECT_LT(hover.tilt_rms, 1.5 * kDeg);
  EXPECT_LT(hover.yaw_rms, 3.0 * kDeg);
  EXPECT_LT(hover.z_rms, 0.10);
  if (::testing::Test::HasFailure()) printTimeline(hover_start, hover_start + 30.0);

  // The scripted moves: forward, right, climb, turn, back, left, descend, with hovers between. Right before left:
  // the room's couch is 2.2 m to the left of the take-off point, and the sonar reads its edge's slant range as soon
  // as the edge enters the 40 deg cone; the estimate follows that echo (docs/estimator.md, "Altitude"). The moves
  // stay over the open floor so that z is compared where the sonar sees the floor.
  const double moves_start = ros::Time::now().toSec();
  fly(cmd, 0.3, 0, 0, 0, 2.0);
  fly(cmd, 0, 0, 0, 0, 2.0);
  fly(cmd, 0, -0.3, 0, 0, 2.0);
  fly(cmd, 0, 0, 0, 0, 2.0);
  fly(cmd, 0, 0, 0.5, 0, 1.5);
  fly(cmd, 0, 0, 0, 0, 2.0);
  fly(cmd, 0, 0, 0, 0.5, 2.0);
  fly(cmd, 0, 0, 0, 0, 2.0);
  fly(cmd, -0.3, 0, 0, 0, 2.0);
  fly(cmd, 0, 0.3, 0, 0, 2.0);
  fly(cmd, 0, 0, -0.5, 0, 1.5);
  fly(cmd, 0, 0, 0, 0, 3.0);
  const double moves_end = ros::Time::now().toSec() - 0.2;
  const Errors moves = estimateErrors(moves_start, moves_end);
  print("scripted cmd_vel moves", moves);
  const double drift = odometryOnlyDrift();
  std::printf("estimator_sim after the moves (%.0f s of flight): odometry-only horizontal drift %.3f m\n",
              moves_end - hover_start, drift);
  double lead = 0.0;
  const Errors predicted = predictedErrors(moves_start, moves_end, &lead);
  print("scripted moves, estimator/predicted at its stamp", predicted);
  std::printf("estimator_sim estimator/predicted leads its arrival by %.0f ms on average\n", 1e3 * lead);
  EXPECT_GT(moves.samples, 1000);
  // Over 12 runs: velocity RMS 0.079-0.124 m/s, 99th percentile 0.23-0.29, maximum 0.33-0.51 (the lag of the
  // bottom camera's velocity at a move's onset). A wrong frame or sign gives errors of the flown speed, ~1 m/s.
  EXPECT_LT(moves.velocity_rms, 0.18);
  EXPECT_LT(moves.velocity_p99, 0.40);
  EXPECT_LT(moves.velocity_max, 0.75);
  EXPECT_LT(moves.tilt_rms, 2.0 * kDeg);
  EXPECT_LT(moves.yaw_rms, 3.0 * kDeg);
  EXPECT_LT(moves.z_rms, 0.10);
  if (moves.z_rms >= 0.10 || moves.velocity_p99 >= 0.40 || moves.velocity_max >= 0.75) printTimeline(moves_start, moves_end);
  EXPECT_GT(predicted.samples, 1000);
  EXPECT_LT(predicted.velocity_rms, 0.20);
  EXPECT_LT(predicted.tilt_rms, 3.0 * kDeg);
  EXPECT_GT(lead, 0.0);    // the prediction is for the time the next command acts: ahead of now
  EXPECT_LT(lead, 0.25);
  EXPECT_GE(drift, 0.0) << "no odometry-only path";

  // Nothing was rejected or recovered on a clean link.
  const auto last = g_topics->with([](Topics& t) { return t.states_.back(); });
  EXPECT_EQ(last->navdata_invalid, 0u);
  EXPECT_EQ(last->navdata_too_old, 0u);
  EXPECT_EQ(last->numerical_recoveries, 0u);
  EXPECT_EQ(last->commands_invalid, 0u);
  EXPECT_FALSE(last->vision_active);
  EXPECT_GT(last->navdata_fused, static_cast<std::uint64_t>(150 * (moves_end - hover_start)));
  EXPECT_GT(last->round_trip, 0.0) << "the delays were not adapted from the driver's round trip";
  std::printf("estimator_sim delays in use: navdata %.1f ms, video %.1f ms, control %.1f ms (round trip %.1f ms); "
              "%lu navdata fused, %lu replays\n", 1e3 * last->navdata_delay, 1e3 * last->video_delay,
              1e3 * last->control_delay, 1e3 * last->round_trip, static_cast<unsigned long>(last->navdata_fused),
              static_cast<unsigned long>(last->replays));
}

TEST(EstimatorSim, ServicesRespond) {
  std_srvs::Trigger lock;
  ASSERT_TRUE(ros::service::waitForService("estimator/lock_scale_fixpoint", ros::Duration(10.0)));
  ASSERT_TRUE(ros::service::call("estimator/lock_scale_fixpoint", lock));
  EXPECT_FALSE(lock.response.success) << "no visual pose was ever accepted";
  std_srvs::Trigger reset;
  ASSERT_TRUE(ros::service::call("estimator/reset", reset));
  EXPECT_TRUE(reset.response.success);
  const double after = ros::Time::now().toSec() + 0.5;
  ASSERT_TRUE(waitFor([&] {
    return g_topics->with([&](Topics& t) { return !t.states_.empty() && t.states_.back()->header.stamp.toSec() > after; });
  }, 3.0));
  // The map frame starts again where the drone is.
  const auto s = g_topics->with([](Topics& t) { return t.states_.back(); });
  EXPECT_LT(std::hypot(s->x, s->y), 0.5);
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "estimator_sim_test");
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(3);
  spinner.start();
  Topics topics(nh);
  g_nh = &nh;
  g_topics = &topics;
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  return result;
}
