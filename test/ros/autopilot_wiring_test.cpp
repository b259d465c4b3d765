// Wiring rostest of the Autopilot nodelet, loaded alone in a manager: this node plays the estimator (a toy drone
// integrating cmd_vel, published as estimator/predicted) and the driver (ardrone/navdata, ardrone/link_status,
// ardrone/takeoff and ardrone/land), and checks the topics, the services and the fallbacks as a user sees them.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <std_msgs/Empty.h>
#include <std_srvs/Trigger.h>
#include <visualization_msgs/Marker.h>

#include "ardrone_nav/AutopilotCommand.h"
#include "ardrone_nav/AutopilotConfig.h"
#include "ardrone_nav/AutopilotStatus.h"
#include "ardrone_nav/Goto.h"
#include "ardrone_nav/LinkStatus.h"
#include "ardrone_nav/LoadPlan.h"
#include "ardrone_nav/Navdata.h"
#include "ardrone_nav/TrackerState.h"
#include "ardrone_nav/ros/autopilot_ros.h"

using namespace ardrone_nav;

namespace {

// How long a wait for something that must happen soon (a status field, a command reaching the fake driver) may
// take: the status comes at its own rate through the ROS graph, and CI shares two cores with other tests (1 s
// waits missed there, at a load average of 3). Where promptness itself matters the test measures it (a land within
// 0.1 s of the call).
constexpr double kEventually = 3.0;  // s

/// The estimator and the driver, faked: the drone takes off to 0.8 m, then follows cmd_vel crudely.
class FakeStack {
 public:
  explicit FakeStack(ros::NodeHandle& nh) {
    odom_pub_ = nh.advertise<nav_msgs::Odometry>("estimator/predicted", 1);
    navdata_pub_ = nh.advertise<Navdata>("ardrone/navdata", 1);
    link_pub_ = nh.advertise<LinkStatus>("ardrone/link_status", 1);
    cmd_sub_ = nh.subscribe<geometry_msgs::Twist>("cmd_vel", 10, [this](const geometry_msgs::Twist::ConstPtr& t) {
      std::lock_guard<std::mutex> lock(mutex_);
      cmd_ = *t;
      ++cmd_count_;
      for (double v : {t->linear.x, t->linear.y, t->linear.z, t->angular.z}) max_abs_ = std::max(max_abs_, std::fabs(v));
      last_cmd_ = ros::WallTime::now();
    });
    takeoff_sub_ = nh.subscribe<std_msgs::Empty>("ardrone/takeoff", 10, [this](const std_msgs::Empty::ConstPtr&) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++takeoffs_;
      if (state_ == 2) state_ = 6;
    });
    land_sub_ = nh.subscribe<std_msgs::Empty>("ardrone/land", 10, [this](const std_msgs::Empty::ConstPtr&) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++lands_;
      last_land_ = ros::WallTime::now();
      if (state_ != 2) state_ = 8;
    });
    timer_ = nh.createWallTimer(ros::WallDuration(0.01), [this](const ros::WallTimerEvent&) { step(); });
  }

  void step() {
    std::lock_guard<std::mutex> lock(mutex_);
    const double dt = 0.01;
    if (state_ == 6) {  // taking off
      vz_ = 0.7;
      if (z_ >= 0.8) state_ = 3;
    } else if (state_ == 8) {  // landing
      vz_ = -0.5;
      if (z_ <= 0.0) state_ = 2, z_ = 0.0, vz_ = 0.0;
    } else if (state_ == 3) {
      vx_ += (3.0 * cmd_.linear.x - 0.8 * vx_) * dt;
      vy_ += (3.0 * cmd_.linear.y - 0.8 * vy_) * dt;
      vz_ = 0.7 * cmd_.linear.z;
    }
    x_ += vx_ * dt;
    y_ += vy_ * dt;
    z_ += vz_ * dt;
    if (publish_state_) {
      nav_msgs::Odometry o;
      o.header.stamp = ros::Time::now();
      o.header.frame_id = "map";
      o.child_frame_id = "base_link";  // yaw stays 0: the body twist is the world's
      o.pose.pose.position.x = x_;
      o.pose.pose.position.y = y_;
      o.pose.pose.position.z = z_;
      o.pose.pose.orientation.w = 1.0;
      o.twist.twist.linear.x = vx_;
      o.twist.twist.linear.y = vy_;
      o.twist.twist.linear.z = vz_;
      odom_pub_.publish(o);
    }
    Navdata n;
    n.header.stamp = ros::Time::now();
    n.state = state_;
    n.batteryPercent = battery_;
    navdata_pub_.publish(n);
  }

  void setLink(std::uint8_t state) {
    LinkStatus l;
    l.header.stamp = ros::Time::now();
    l.state = state;
    link_pub_.publish(l);
  }

  std::mutex mutex_;
  ros::Publisher odom_pub_, navdata_pub_, link_pub_;
  ros::Subscriber cmd_sub_, takeoff_sub_, land_sub_;
  ros::WallTimer timer_;
  geometry_msgs::Twist cmd_;
  int cmd_count_ = 0, takeoffs_ = 0, lands_ = 0;
  double max_abs_ = 0.0;
  ros::WallTime last_cmd_, last_land_;
  std::uint32_t state_ = 2;  // landed
  float battery_ = 80.0f;
  bool publish_state_ = true;
  double x_ = 0, y_ = 0, z_ = 0, vx_ = 0, vy_ = 0, vz_ = 0;
};

FakeStack* g_stack = nullptr;
AutopilotStatus::ConstPtr g_status;
std::mutex g_status_mutex;
std::atomic<int> g_markers{0};

AutopilotStatus::ConstPtr status() {
  std::lock_guard<std::mutex> lock(g_status_mutex);
  return g_status;
}

template <typename F>
bool waitFor(F pred, double seconds) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(seconds);
  while (ros::WallTime::now() < end) {
    if (pred()) return true;
    ros::WallDuration(0.01).sleep();
  }
  return false;
}

std_srvs::Trigger::Response trigger(const std::string& name) {
  std_srvs::Trigger srv;
  EXPECT_TRUE(ros::service::call(name, srv)) << name;
  return srv.response;
}

AutopilotCommand::Response command(const std::string& lines) {
  AutopilotCommand srv;
  srv.request.lines = lines;
  EXPECT_TRUE(ros::service::call("autopilot/command", srv));
  return srv.response;
}

bool statusHas(const std::vector<std::string>& list, const std::string& part) {
  return std::any_of(list.begin(), list.end(), [&](const std::string& s) { return s.find(part) != std::string::npos; });
}

/// Stopped, empty queue, a fresh state, the drone on the ground.
class AutopilotWiring : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(ros::service::waitForService("autopilot/stop", 20000));
    {
      std::lock_guard<std::mutex> lock(g_stack->mutex_);
      g_stack->publish_state_ = true;
      g_stack->battery_ = 80.0f;
    }
    g_stack->setLink(LinkStatus::CONNECTED);
    trigger("autopilot/land");  // whatever the previous test left: down, stopped, nothing queued
    ASSERT_TRUE(waitFor([] {
      std::lock_guard<std::mutex> lock(g_stack->mutex_);
      return g_stack->state_ == 2;
    }, 10.0));
    EXPECT_TRUE(trigger("autopilot/stop").success);
    EXPECT_TRUE(trigger("autopilot/clear").success);
    ASSERT_TRUE(waitFor([] {
      auto s = status();
      return s && s->mode == "stopped" && s->queue_length == 0 && s->state_age >= 0 && s->state_age < 0.1;
    }, 5.0));
  }
  int cmdCount() {
    std::lock_guard<std::mutex> lock(g_stack->mutex_);
    return g_stack->cmd_count_;
  }
};

}  // namespace

TEST(AutopilotConfigDefaults, AreTheCoreDefaults) {
  const ardrone_nav::core::ControllerGains g = gainsFromConfig(AutopilotConfig::__getDefault__());
  const ardrone_nav::core::ControllerGains d;
  for (auto [a, b] : {std::make_pair(g.roll_pitch, d.roll_pitch), std::make_pair(g.gaz, d.gaz),
                      std::make_pair(g.yaw, d.yaw)}) {
    EXPECT_NEAR(a.kp, b.kp, 1e-12);
    EXPECT_NEAR(a.ki, b.ki, 1e-12);
    EXPECT_NEAR(a.kd, b.kd, 1e-12);
    EXPECT_NEAR(a.integral_limit, b.integral_limit, 1e-12);
    EXPECT_NEAR(a.output_min, b.output_min, 1e-12);
    EXPECT_NEAR(a.output_max, b.output_max, 1e-12);
  }
  const AutopilotConfig back = configFromGains(d);
  EXPECT_NEAR(back.yaw_kp_per_deg, 0.05, 1e-12);
}

// The launch file's second autopilot (namespace deferred) was given visual_hover.plan, which starts with autoInit,
// while no tracker runs: the nodelets of a launch file load at once, so the tracker's services may come later. It
// stays up with an empty queue, and loads the plan (its 10 commands) once they exist.
TEST(DeferredPlan, APlanWithAutoInitWaitsForTheTrackersServices) {
  ros::NodeHandle nh;
  std::mutex mutex;
  AutopilotStatus::ConstPtr last;
  ros::Subscriber sub = nh.subscribe<AutopilotStatus>(
      "deferred/autopilot/status", 5, boost::function<void(const AutopilotStatus::ConstPtr&)>(
                                          [&](const AutopilotStatus::ConstPtr& m) {
                                            std::lock_guard<std::mutex> lock(mutex);
                                            last = m;
                                          }));
  const auto latest = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return last;
  };
  ASSERT_TRUE(waitFor([&] { return latest() != nullptr; }, 10.0)) << "the deferred autopilot is not up";
  ros::WallDuration(1.5).sleep();  // more than its 1 s check for the tracker's services
  EXPECT_EQ(latest()->queue_length, 0u) << "the plan was loaded with no tracker";

  const auto serve = [&](const std::string& name) {
    const boost::function<bool(std_srvs::Trigger::Request&, std_srvs::Trigger::Response&)> ok =
        [](std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
          res.success = true;
          return true;
        };
    return nh.advertiseService<std_srvs::Trigger::Request, std_srvs::Trigger::Response>(name, ok);
  };
  ros::ServiceServer a = serve("deferred/tracker/start_init"), b = serve("deferred/tracker/finish_init");
  EXPECT_TRUE(waitFor([&] { return latest()->queue_length == 10u; }, 5.0))
      << "queue " << latest()->queue_length << " after the tracker's services appeared";
}

TEST_F(AutopilotWiring, EveryServiceExists) {
  for (const char* s : {"autopilot/command", "autopilot/load_plan", "autopilot/goto", "autopilot/start",
                        "autopilot/stop", "autopilot/clear", "autopilot/takeoff", "autopilot/land",
                        "autopilot/hover"}) {
    EXPECT_TRUE(ros::service::exists(s, false)) << s;
  }
}

TEST_F(AutopilotWiring, StoppedPublishesNothing) {
  const int before = cmdCount();
  ros::WallDuration(0.5).sleep();
  EXPECT_LE(cmdCount() - before, 1);  // at most the one hover of the stop
}

TEST_F(AutopilotWiring, BadRequestsAreRefusedAndChangeNothing) {
  AutopilotCommand::Response r = command("takeoff\ngotoX 1 2 3 4\ngoto 1 2 3 4 junk\n");
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("2:1: unknown command 'gotoX'"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("3:14: goto takes 4 arguments"), std::string::npos) << r.message;

  r = command("autoInit 500 800");
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("no tracker is running"), std::string::npos) << r.message;

  LoadPlan lp;
  lp.request.path = "square.plan";
  lp.request.text = "land";
  ASSERT_TRUE(ros::service::call("autopilot/load_plan", lp));
  EXPECT_FALSE(lp.response.success);
  EXPECT_NE(lp.response.message.find("exactly one of path and text"), std::string::npos);
  lp.request.text = "";
  lp.request.path = "no_such.plan";
  ASSERT_TRUE(ros::service::call("autopilot/load_plan", lp));
  EXPECT_FALSE(lp.response.success);
  EXPECT_NE(lp.response.message.find("no_such.plan: cannot read"), std::string::npos) << lp.response.message;

  Goto g;
  g.request.x = 100.0;
  g.request.z = 1.0;
  ASSERT_TRUE(ros::service::call("autopilot/goto", g));
  EXPECT_FALSE(g.response.success);
  EXPECT_NE(g.response.message.find("outside the geofence"), std::string::npos);
  g.request.x = std::nan("");
  ASSERT_TRUE(ros::service::call("autopilot/goto", g));
  EXPECT_FALSE(g.response.success);

  ros::WallDuration(0.3).sleep();
  const auto s = status();
  ASSERT_TRUE(s);
  EXPECT_EQ(s->queue_length, 0u);
  EXPECT_EQ(s->mode, "stopped");
}

TEST_F(AutopilotWiring, LoadPlanByPathAndByText) {
  LoadPlan lp;
  lp.request.path = "square.plan";  // relative to ~plan_directory
  ASSERT_TRUE(ros::service::call("autopilot/load_plan", lp));
  EXPECT_TRUE(lp.response.success) << lp.response.message;
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->queue_length == 11; }, 2.0));
  lp.request.path = "";
  lp.request.text = "hover 1\nwait 2\n";
  lp.request.append = true;
  ASSERT_TRUE(ros::service::call("autopilot/load_plan", lp));
  EXPECT_TRUE(lp.response.success) << lp.response.message;
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->queue_length == 13; }, 2.0));
  EXPECT_EQ(status()->queue.back(), "2:1: wait 2");
  lp.request.append = false;
  lp.request.text = "land";
  ASSERT_TRUE(ros::service::call("autopilot/load_plan", lp));
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->queue_length == 1; }, 2.0));
}

TEST_F(AutopilotWiring, TakeoffCommandsAt100HzWithinLimits) {
  ASSERT_TRUE(trigger("autopilot/takeoff").success);
  ASSERT_TRUE(waitFor([] {
    std::lock_guard<std::mutex> lock(g_stack->mutex_);
    return g_stack->takeoffs_ > 0;
  }, kEventually));
  // Holding after the 5 s takeoff hover; cmd_vel flows at the control rate.
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->holding && s->has_target; }, 10.0));
  const int before = cmdCount();
  ros::WallDuration(1.0).sleep();
  const int n = cmdCount() - before;
  EXPECT_GT(n, 80);
  EXPECT_LT(n, 120);
  std::lock_guard<std::mutex> lock(g_stack->mutex_);
  EXPECT_LE(g_stack->max_abs_, 1.0);
}

TEST_F(AutopilotWiring, GotoFliesInMap) {
  ASSERT_TRUE(trigger("autopilot/takeoff").success);
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->holding; }, 10.0));
  Goto g;
  g.request.x = 0.5;
  g.request.y = -0.3;
  g.request.z = 1.0;
  ASSERT_TRUE(ros::service::call("autopilot/goto", g));
  ASSERT_TRUE(g.response.success) << g.response.message;
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->current_command.find("goto(map)") == 0; }, kEventually));
  EXPECT_NEAR(status()->target.x, 0.5, 1e-9);
  EXPECT_NEAR(status()->target.y, -0.3, 1e-9);
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->holding && s->distance_to_target < 0.2; }, 20.0));
  EXPECT_GT(g_markers.load(), 0);
}

TEST_F(AutopilotWiring, StaleStateFallsBackToFirmwareHover) {
  ASSERT_TRUE(trigger("autopilot/takeoff").success);
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->holding; }, 10.0));
  {
    std::lock_guard<std::mutex> lock(g_stack->mutex_);
    g_stack->publish_state_ = false;
  }
  ros::WallDuration(0.3).sleep();
  {
    std::lock_guard<std::mutex> lock(g_stack->mutex_);
    const auto& c = g_stack->cmd_;
    EXPECT_EQ(c.linear.x, 0.0);
    EXPECT_EQ(c.linear.y, 0.0);
    EXPECT_EQ(c.linear.z, 0.0);
    EXPECT_EQ(c.angular.z, 0.0);
    EXPECT_LT((ros::WallTime::now() - g_stack->last_cmd_).toSec(), 0.05);  // hover is still sent at the rate
  }
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && statusHas(s->fallbacks, "stale_state"); }, kEventually));
  {
    std::lock_guard<std::mutex> lock(g_stack->mutex_);
    g_stack->publish_state_ = true;
  }
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->fallbacks.empty(); }, kEventually));
}

TEST_F(AutopilotWiring, LandLandsAtOnce) {
  ASSERT_TRUE(trigger("autopilot/takeoff").success);
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->holding; }, 10.0));
  ASSERT_TRUE(command("goto 0 1 1 0\ngoto 0 0 1 0").success);
  int lands_before;
  {
    std::lock_guard<std::mutex> lock(g_stack->mutex_);
    lands_before = g_stack->lands_;
  }
  const ros::WallTime asked = ros::WallTime::now();
  ASSERT_TRUE(trigger("autopilot/land").success);
  ASSERT_TRUE(waitFor([&] {
    std::lock_guard<std::mutex> lock(g_stack->mutex_);
    return g_stack->lands_ > lands_before;
  }, kEventually));
  {
    std::lock_guard<std::mutex> lock(g_stack->mutex_);
    EXPECT_LT((g_stack->last_land_ - asked).toSec(), 0.1);
  }
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->queue_length == 0; }, kEventually));
}

TEST_F(AutopilotWiring, LinkLossPausesAndTheReturnHolds) {
  ASSERT_TRUE(trigger("autopilot/takeoff").success);
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->holding; }, 10.0));
  ASSERT_TRUE(command("goto 0 1 1 0").success);
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->current_command == "1:1: goto 0 1 1 0"; }, kEventually));
  g_stack->setLink(LinkStatus::LOST);
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->mode == "link_lost"; }, kEventually));
  EXPECT_FALSE(trigger("autopilot/start").success);
  g_stack->setLink(LinkStatus::CONNECTED);
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->mode == "holding"; }, kEventually));
  EXPECT_TRUE(statusHas(status()->fallbacks, "holding_after_link_loss"));
  EXPECT_EQ(status()->current_command, "1:1: goto 0 1 1 0");
  ASSERT_TRUE(trigger("autopilot/start").success);
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->mode == "running"; }, kEventually));
}

TEST_F(AutopilotWiring, LowBatteryLands) {
  ASSERT_TRUE(trigger("autopilot/takeoff").success);
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && s->holding; }, 10.0));
  {
    std::lock_guard<std::mutex> lock(g_stack->mutex_);
    g_stack->battery_ = 10.0f;
  }
  ASSERT_TRUE(waitFor([] {
    std::lock_guard<std::mutex> lock(g_stack->mutex_);
    return g_stack->state_ == 8 || g_stack->state_ == 2;
  }, 3.0));
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && statusHas(s->events, "low_battery"); }, kEventually));
  const auto r = trigger("autopilot/takeoff");
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("battery is low"), std::string::npos);
}

// A tracker played by this node: its services appear, tracker/state follows the two keyframes (INITIALIZING after
// tracker/start_init, GOOD after tracker/finish_init), and autoInit completes. Without tracker/state (the services
// alone) the status says so. The services go away again at the end, so the other cases see no tracker.
TEST_F(AutopilotWiring, AutoInitRunsWithATrackerAndItsState) {
  ros::NodeHandle nh;
  std::atomic<int> state{-1};  // what tracker/state says (-1: nothing published)
  std::atomic<int> starts{0}, finishes{0};
  auto serve = [&](const std::string& name, std::function<void()> act) {
    return nh.advertiseService<std_srvs::Trigger::Request, std_srvs::Trigger::Response>(
        name, [act](std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
          act();
          res.success = true;
          return true;
        });
  };
  std::vector<ros::ServiceServer> services;
  services.push_back(serve("tracker/start_init", [&] { ++starts, state = TrackerState::INITIALIZING; }));
  services.push_back(serve("tracker/finish_init", [&] { ++finishes, state = TrackerState::GOOD; }));
  services.push_back(serve("tracker/reset", [&] { state = TrackerState::LOST; }));
  ros::Publisher pub = nh.advertise<TrackerState>("tracker/state", 5);
  ros::WallTimer frames = nh.createWallTimer(ros::WallDuration(1.0 / 30.0), [&](const ros::WallTimerEvent&) {
    if (state < 0) return;
    TrackerState m;
    m.header.stamp = ros::Time::now();
    m.state = static_cast<std::uint8_t>(state.load());
    pub.publish(m);
  });
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && statusHas(s->events, "the visual tracker's services are "
                                                                                "available"); }, 5.0));
  EXPECT_EQ(status()->tracker_state, "unknown");

  AutopilotCommand::Response r = command("autoInit 500 800 1000 0.5\nstart");
  ASSERT_TRUE(r.success) << r.message;
  ASSERT_TRUE(waitFor([] { auto s = status(); return s && statusHas(s->events, "map initialised (attempt 1)"); },
                      20.0)) << (status() ? status()->current_command : "");
  EXPECT_EQ(starts, 1);
  EXPECT_EQ(finishes, 1);
  EXPECT_EQ(status()->tracker_state, "good");
  EXPECT_TRUE(status()->holding);

  // The tracker stops publishing: its state is forgotten after ~tracker_state_timeout.
  frames.stop();
  EXPECT_TRUE(waitFor([] { auto s = status(); return s && s->tracker_state == "unknown"; }, 2.0));
  EXPECT_TRUE(statusHas(status()->events, "no tracker/state for"));

  // The tracker goes away: autoInit is refused again, saying why.
  for (auto& s : services) s.shutdown();
  EXPECT_TRUE(waitFor([] {
    AutopilotCommand c;
    c.request.lines = "autoInit 500 800";
    return ros::service::call("autopilot/command", c) && !c.response.success &&
           c.response.message.find("no tracker is running") != std::string::npos;
  }, 5.0));
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "autopilot_wiring_test");
  ros::NodeHandle nh;
  FakeStack stack(nh);
  g_stack = &stack;
  const boost::function<void(const AutopilotStatus::ConstPtr&)> on_status = [](const AutopilotStatus::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(g_status_mutex);
    g_status = m;
  };
  const boost::function<void(const visualization_msgs::Marker::ConstPtr&)> on_marker =
      [](const visualization_msgs::Marker::ConstPtr& m) {
        if (m->action == visualization_msgs::Marker::ADD) ++g_markers;
      };
  ros::Subscriber status_sub = nh.subscribe<AutopilotStatus>("autopilot/status", 5, on_status);
  ros::Subscriber marker_sub = nh.subscribe<visualization_msgs::Marker>("autopilot/target", 5, on_marker);
  ros::AsyncSpinner spinner(3);
  spinner.start();
  const int rc = RUN_ALL_TESTS();
  spinner.stop();
  ros::shutdown();
  return rc;
}
