// The Driver nodelet's parameters, without a drone: a bad value stops the load with a message naming the
// parameter and its range (the manager survives); a good load comes up, publishes its link status, and unloads
// cleanly (its threads are joined); two drivers under two namespaces do not collide.
#include <gtest/gtest.h>

#include <algorithm>
#include <mutex>
#include <string>
#include <vector>

#include <nodelet/NodeletLoad.h>
#include <nodelet/NodeletUnload.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Log.h>

#include "ardrone_nav/LinkStatus.h"

namespace {

std::mutex g_mutex;
std::vector<std::string> g_log;  // every /rosout message text

bool load(const std::string& name) {
  nodelet::NodeletLoad srv;
  srv.request.name = name;
  srv.request.type = "ardrone_nav/Driver";
  if (!ros::service::waitForService("manager/load_nodelet", ros::Duration(20.0))) return false;
  return ros::service::call("manager/load_nodelet", srv) && srv.response.success;
}

bool unload(const std::string& name) {
  nodelet::NodeletUnload srv;
  srv.request.name = name;
  return ros::service::call("manager/unload_nodelet", srv) && srv.response.success;
}

// True once a /rosout message contains every one of `parts`.
bool logged(const std::vector<std::string>& parts, double seconds) {
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(seconds);
  while (ros::WallTime::now() < end) {
    {
      std::lock_guard<std::mutex> lock(g_mutex);
      for (const auto& line : g_log) {
        bool all = true;
        for (const auto& p : parts) all = all && line.find(p) != std::string::npos;
        if (all) return true;
      }
    }
    ros::WallDuration(0.05).sleep();
  }
  return false;
}

// A driver towards a port where nobody listens: it loads, publishes its status, and waits for a drone.
void quietDriver(const std::string& name, int navdata_port) {
  ros::param::set(name + "/drone_ip", std::string("127.0.0.1"));
  ros::param::set(name + "/at_port", navdata_port + 2);
  ros::param::set(name + "/navdata_port", navdata_port);
  ros::param::set(name + "/video_port", navdata_port + 1);
}

}  // namespace

TEST(DriverParameters, OutOfRangeValueStopsTheLoadNamingTheParameter) {
  ros::param::set("/bad_tilt/euler_angle_max", 0.9);
  EXPECT_FALSE(load("/bad_tilt"));
  EXPECT_TRUE(logged({"/bad_tilt/euler_angle_max", "0.9", "[0.05, 0.52]"}, 5.0));
}

TEST(DriverParameters, EveryBadParameterIsReportedAtOnce) {
  ros::param::set("/bad_many/drone_ip", std::string("localhost"));
  ros::param::set("/bad_many/image_encoding", std::string("rgb8"));
  ros::param::set("/bad_many/navdata_port", 70000);
  ros::param::set("/bad_many/owner_mac", std::string("01:23:45"));
  EXPECT_FALSE(load("/bad_many"));
  EXPECT_TRUE(logged({"/bad_many/drone_ip", "/bad_many/image_encoding", "/bad_many/navdata_port"}, 5.0));
}

TEST(DriverParameters, CrossChecksAndFormats) {
  ros::param::set("/bad_alt/altitude_max", 1000.0);
  ros::param::set("/bad_alt/altitude_min", 2000.0);
  EXPECT_FALSE(load("/bad_alt"));
  EXPECT_TRUE(logged({"/bad_alt/altitude_min", "altitude_max"}, 5.0));
  ros::param::set("/bad_mac/owner_mac", std::string("01:23:45"));
  EXPECT_FALSE(load("/bad_mac"));
  EXPECT_TRUE(logged({"/bad_mac/owner_mac", "MAC"}, 5.0));
  ros::param::set("/bad_cal/camera_info_url", std::string("file:///nonexistent/calibration.yaml"));
  EXPECT_FALSE(load("/bad_cal"));
  EXPECT_TRUE(logged({"camera_info_url", "could not be loaded"}, 5.0));
}

TEST(DriverParameters, GoodDriversLoadSideBySideAndUnloadCleanly) {
  ros::NodeHandle nh;
  // Two drones, two namespaces: each driver's topics are relative to its own.
  quietDriver("/drone1/driver", 29554);
  quietDriver("/drone2/driver", 29564);
  std::mutex m;
  std::vector<std::string> seen;
  auto watch = [&](const std::string& topic) {
    const boost::function<void(const ardrone_nav::LinkStatus::ConstPtr&)> cb =
        [&m, &seen, topic](const ardrone_nav::LinkStatus::ConstPtr& s) {
          std::lock_guard<std::mutex> lock(m);
          if (s->state == ardrone_nav::LinkStatus::CONNECTING) seen.push_back(topic);
        };
    return nh.subscribe<ardrone_nav::LinkStatus>(topic, 1, cb);
  };
  auto s1 = watch("/drone1/ardrone/link_status");
  auto s2 = watch("/drone2/ardrone/link_status");
  ASSERT_TRUE(load("/drone1/driver"));
  ASSERT_TRUE(load("/drone2/driver"));
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(10.0);
  bool both = false;
  while (!both && ros::WallTime::now() < end) {
    ros::WallDuration(0.05).sleep();
    std::lock_guard<std::mutex> lock(m);
    both = std::count(seen.begin(), seen.end(), "/drone1/ardrone/link_status") > 0 &&
           std::count(seen.begin(), seen.end(), "/drone2/ardrone/link_status") > 0;
  }
  EXPECT_TRUE(both) << "each driver publishes its link status under its own namespace";
  const ros::WallTime t0 = ros::WallTime::now();
  EXPECT_TRUE(unload("/drone1/driver"));
  EXPECT_TRUE(unload("/drone2/driver"));
  EXPECT_LT((ros::WallTime::now() - t0).toSec(), 3.0) << "unloading waits for the driver's threads: they must stop";
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "driver_params_test");
  ros::NodeHandle nh;
  const boost::function<void(const rosgraph_msgs::Log::ConstPtr&)> on_log = [](const rosgraph_msgs::Log::ConstPtr& l) {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_log.push_back(l->msg);
  };
  ros::Subscriber log = nh.subscribe<rosgraph_msgs::Log>("/rosout", 1000, on_log);
  ros::AsyncSpinner spinner(2);
  spinner.start();
  ros::WallDuration(0.5).sleep();  // let /rosout connect
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  return result;
}
