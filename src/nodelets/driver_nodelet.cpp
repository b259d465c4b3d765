// ardrone_nav/Driver: the AR.Drone 2.0 link in ROS. Wiring only: the parameters are read and validated by
// readDriverParameters(), the link, the handshake, the clock mapping and the decoding are the core Driver's
// (core/driver/driver.h, which owns and joins its threads), the messages are DriverOutputs'. Topics, services
// and parameters: docs/driver.md.
#include <memory>

#include <geometry_msgs/Twist.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_msgs/Empty.h>
#include <std_srvs/Empty.h>
#include <std_srvs/Trigger.h>

#include "ardrone_nav/CamSelect.h"
#include "ardrone_nav/core/driver/driver.h"
#include "ardrone_nav/ros/driver_link.h"
#include "ardrone_nav/ros/driver_outputs.h"
#include "ardrone_nav/ros/driver_parameters.h"

namespace ardrone_nav {

class DriverNodelet : public nodelet::Nodelet {
 public:
  ~DriverNodelet() override {
    // First nothing new comes in (callbacks hold a pointer to the driver), then the core's threads, which
    // publish through outputs_, are joined; only then do the members go.
    status_timer_.stop();
    for (ros::Subscriber* s : {&cmd_vel_sub_, &takeoff_sub_, &land_sub_, &reset_sub_}) s->shutdown();
    for (ros::ServiceServer* s : {&flattrim_srv_, &togglecam_srv_, &setcamchannel_srv_, &calibrate_srv_}) {
      s->shutdown();
    }
    if (driver_) driver_->stop();
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    DriverParameters params;
    try {
      params = readDriverParameters(pnh);
      outputs_ = std::make_unique<DriverOutputs>(nh, pnh, getName(), params);
      // Stamps and round trips are ROS time (sim time under the simulator); link timing is the core's steady clock.
      const auto stamp_clock = [] { return ros::Time::now().toSec(); };
      driver_ = std::make_unique<core::Driver>(openDriverLink(params, stamp_clock), params.core, stamp_clock);
    } catch (const std::exception& e) {
      NODELET_FATAL("%s", e.what());
      throw;  // the manager reports the load as failed: no driver with a bad configuration
    }
    drone_ = params.drone;

    DriverOutputs* out = outputs_.get();
    driver_->setNavdataSink([out](const core::NavdataSample& s) { out->publishNavdata(s); });
    driver_->setVideoAllocator([out](int w, int h, int type) { return out->allocateImage(w, h, type); });
    driver_->setVideoSink([out](const core::VideoFrameInfo& i, const cv::Mat& m) { out->publishImage(i, m); });

    core::Driver* d = driver_.get();
    // Queue 1 with TCP_NODELAY: only the newest command matters, and it must not wait behind Nagle.
    cmd_vel_sub_ = nh.subscribe<geometry_msgs::Twist>(
        "cmd_vel", 1,
        [d](const geometry_msgs::Twist::ConstPtr& t) {
          core::TwistCommand c;
          c.linear_x = t->linear.x;
          c.linear_y = t->linear.y;
          c.linear_z = t->linear.z;
          c.angular_x = t->angular.x;
          c.angular_y = t->angular.y;
          c.angular_z = t->angular.z;
          d->setVelocity(c);
        },
        ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
    takeoff_sub_ = nh.subscribe<std_msgs::Empty>("ardrone/takeoff", 1, [d](const std_msgs::Empty::ConstPtr&) {
      d->takeoff();
    });
    land_sub_ = nh.subscribe<std_msgs::Empty>("ardrone/land", 1, [d](const std_msgs::Empty::ConstPtr&) { d->land(); });
    reset_sub_ = nh.subscribe<std_msgs::Empty>("ardrone/reset", 1, [d](const std_msgs::Empty::ConstPtr&) {
      d->emergency();
    });

    flattrim_srv_ = nh.advertiseService<std_srvs::Empty::Request, std_srvs::Empty::Response>(
        "ardrone/flattrim", [d](std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
          d->flatTrim();
          return true;
        });
    togglecam_srv_ = nh.advertiseService<std_srvs::Empty::Request, std_srvs::Empty::Response>(
        "ardrone/togglecam", [d](std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
          d->toggleCamera();
          return true;
        });
    setcamchannel_srv_ = nh.advertiseService<CamSelect::Request, CamSelect::Response>(
        "ardrone/setcamchannel", [d](CamSelect::Request& req, CamSelect::Response& res) {
          res.result = d->setCameraChannel(req.channel);
          return true;
        });
    calibrate_srv_ = nh.advertiseService<std_srvs::Trigger::Request, std_srvs::Trigger::Response>(
        "ardrone/calibrate_magnetometer", [d](std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
          res.success = d->calibrateMagnetometer(&res.message);
          return true;
        });

    // Wall time: link status and diagnostics keep coming when sim time stalls.
    status_timer_ = nh.createWallTimer(ros::WallDuration(1.0 / params.status_rate), [this](const ros::WallTimerEvent&) {
      outputs_->publishStatus(driver_->status(), drone_);
    });

    driver_->start();
    NODELET_INFO("AR.Drone driver: %s %s (AT udp %u, navdata udp %u, video tcp %u), %s navdata, %s video",
                 params.replay_file.empty() ? "drone at" : "replaying", params.replay_file.empty()
                     ? core::ipv4ToString(params.drone.address).c_str() : params.replay_file.c_str(),
                 params.drone.at_port, params.drone.navdata_port, params.drone.video_port,
                 params.core.settings.navdata_demo ? "demo (15 Hz)" : "full (200 Hz)",
                 params.core.enable_video ? params.image_encoding.c_str() : "no");
  }

  // Declared before driver_: destroyed after it, so that no core thread publishes into a destroyed object.
  std::unique_ptr<DriverOutputs> outputs_;
  std::unique_ptr<core::Driver> driver_;
  core::DroneEndpoints drone_;
  ros::Subscriber cmd_vel_sub_, takeoff_sub_, land_sub_, reset_sub_;
  ros::ServiceServer flattrim_srv_, togglecam_srv_, setcamchannel_srv_, calibrate_srv_;
  ros::WallTimer status_timer_;
};

}  // namespace ardrone_nav

PLUGINLIB_EXPORT_CLASS(ardrone_nav::DriverNodelet, nodelet::Nodelet)
