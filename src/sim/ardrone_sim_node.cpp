// ardrone_sim: the simulated AR.Drone 2.0 as a ROS node. Everything it simulates lives in the ROS-free core
// (ardrone_nav::core::sim::Simulator); this file reads parameters, owns the clock, and publishes ground truth.
//
// It speaks the real AR.Drone 2.0 protocol on ~address (UDP ~at_port and ~navdata_port, TCP ~video_port), so
// the driver under test is the one that flies a real drone. Simulated time is published on /clock (with
// ~publish_clock, the default; set /use_sim_time for the other nodes) at ~real_time_factor.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include <boost/thread/recursive_mutex.hpp>
#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <tf2_ros/transform_broadcaster.h>
#include <opencv2/core.hpp>
#include <visualization_msgs/MarkerArray.h>

#include "ardrone_nav/CoverCamera.h"
#include "ardrone_nav/Push.h"
#include "ardrone_nav/SimFrame.h"
#include "ardrone_nav/SimLinkConfig.h"
#include "ardrone_nav/SimStatus.h"
#include "ardrone_nav/core/sim/simulator.h"
#include "ardrone_nav/ros/parameters.h"

namespace sim = ardrone_nav::core::sim;

namespace {

struct NodeOptions {
  double real_time_factor = 1.0;
  bool publish_clock = true;
  std::string world_file;
  std::string map_frame = "map";
  std::string body_frame = "sim/base_link";
  std::string trajectory_file;
  double ground_truth_rate = 200.0;
};

std::string defaultTrajectoryFile() {
  const char* home = std::getenv("ROS_HOME");
  std::string dir = home ? home : (std::string(std::getenv("HOME") ? std::getenv("HOME") : "/tmp") + "/.ros");
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
  return dir + "/ardrone_sim_" + stamp + ".tum";
}

// Reads and validates every parameter; a bad one stops the node with a message naming it.
bool readParameters(ros::NodeHandle& pnh, sim::SimulatorConfig& cfg, NodeOptions& opt, std::string& error) {
  ardrone_nav::ParameterReader p(pnh);
  cfg.address = p.text("address", "127.0.0.1");
  cfg.at_port = static_cast<std::uint16_t>(p.integer("at_port", 5556, 0, 65535));
  cfg.navdata_port = static_cast<std::uint16_t>(p.integer("navdata_port", 5554, 0, 65535));
  cfg.video_port = static_cast<std::uint16_t>(p.integer("video_port", 5555, 0, 65535));
  opt.real_time_factor = p.number("real_time_factor", 1.0, 0.01, 10.0);
  opt.publish_clock = p.boolean("publish_clock", true);
  opt.world_file = p.text("world", ros::package::getPath("ardrone_nav") + "/worlds/room.yaml");
  opt.map_frame = p.text("map_frame", "map");
  opt.body_frame = p.text("body_frame", "sim/base_link");
  opt.trajectory_file = p.text("trajectory_file", defaultTrajectoryFile());
  opt.ground_truth_rate = p.number("ground_truth_rate", 200.0, 1.0, 1000.0);
  cfg.start_position.x() = p.number("start_x", 0.0, -1000.0, 1000.0);
  cfg.start_position.y() = p.number("start_y", 0.0, -1000.0, 1000.0);
  cfg.start_yaw = p.number("start_yaw", 0.0, -M_PI, M_PI);
  cfg.start_battery = p.number("battery", 1.0, 0.0, 1.0);
  cfg.seed = static_cast<std::uint64_t>(p.integer("seed", 1, 0, 1 << 30));
  cfg.video = p.boolean("video", true);
  if (p.boolean("perfect_sensors", false)) cfg.sensors = sim::SensorParams::perfect();
  cfg.front_camera.noise_sigma = p.number("image_noise", cfg.front_camera.noise_sigma, 0.0, 50.0);
  cfg.front_camera.motion_blur = p.boolean("motion_blur", false);
  cfg.front_camera.rolling_shutter = p.boolean("rolling_shutter", false);
  cfg.wind.mean.x() = p.number("wind_x", 0.0, -20.0, 20.0);
  cfg.wind.mean.y() = p.number("wind_y", 0.0, -20.0, 20.0);
  const double gust = p.number("wind_gust_sigma", 0.0, 0.0, 10.0);
  cfg.wind.gust_sigma = Eigen::Vector3d(gust, gust, 0.3 * gust);
  cfg.wind.seed = cfg.seed + 17;
  cfg.link.navdata_delay = p.number("navdata_delay", cfg.link.navdata_delay, 0.0, 2.0);
  cfg.link.navdata_jitter = p.number("navdata_jitter", cfg.link.navdata_jitter, 0.0, 2.0);
  cfg.link.command_delay = p.number("command_delay", cfg.link.command_delay, 0.0, 2.0);
  cfg.link.command_jitter = p.number("command_jitter", cfg.link.command_jitter, 0.0, 2.0);
  cfg.link.video_delay = p.number("video_delay", cfg.link.video_delay, 0.0, 2.0);
  cfg.link.video_jitter = p.number("video_jitter", cfg.link.video_jitter, 0.0, 2.0);
  cfg.link.navdata_loss = p.number("navdata_loss", 0.0, 0.0, 1.0);
  cfg.link.command_loss = p.number("command_loss", 0.0, 0.0, 1.0);
  auto outages = sim::parseLinkOutages(p.text("outages", ""));
  if (outages) {
    cfg.link.outages = outages.value();
  } else {
    p.fail("outages", outages.error().message);
  }
  auto stalls = sim::parseVideoStalls(p.text("video_stalls", ""));
  if (stalls) {
    cfg.link.video_stalls = stalls.value();
  } else {
    p.fail("video_stalls", stalls.error().message);
  }
  error = p.report();
  return p.ok();
}

geometry_msgs::Pose toPose(const Eigen::Vector3d& t, const Eigen::Quaterniond& q) {
  geometry_msgs::Pose pose;
  pose.position.x = t.x();
  pose.position.y = t.y();
  pose.position.z = t.z();
  pose.orientation.x = q.x();
  pose.orientation.y = q.y();
  pose.orientation.z = q.z();
  pose.orientation.w = q.w();
  return pose;
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "ardrone_sim");
  ros::NodeHandle nh, pnh("~");
  sim::SimulatorConfig cfg;
  NodeOptions opt;
  std::string error;
  if (!readParameters(pnh, cfg, opt, error)) {
    ROS_FATAL("ardrone_sim: invalid parameters:\n%s", error.c_str());
    return 1;
  }
  auto world = sim::World::load(opt.world_file);
  if (!world) {
    ROS_FATAL("ardrone_sim: cannot load the world: %s", world.error().message.c_str());
    return 1;
  }
  const auto shared_world = std::make_shared<sim::World>(std::move(world).value());
  auto created = sim::Simulator::create(cfg, shared_world);
  if (!created) {
    ROS_FATAL("ardrone_sim: %s", created.error().c_str());
    return 1;
  }
  std::unique_ptr<sim::Simulator> simulator = std::move(created).value();
  // The flight's optical-flow scale errors (drawn from the seed), for reports that judge a scale against them.
  pnh.setParam("flow_scale_error_x", simulator->sensors().flowScaleError(0));
  pnh.setParam("flow_scale_error_y", simulator->sensors().flowScaleError(1));
  ROS_INFO("ardrone_sim: AR.Drone 2.0 on %s (AT udp %u, navdata udp %u, video tcp %u), world %s, real-time factor %.2f",
           cfg.address.c_str(), simulator->atEndpoint().port, simulator->navdataEndpoint().port,
           simulator->videoEndpoint().port, opt.world_file.c_str(), opt.real_time_factor);

  // With /clock the stamps are simulated time; without, wall time from the start plus simulated time.
  const ros::Time wall_origin = ros::Time::now();
  auto stampOf = [&](double sim_time) {
    return opt.publish_clock ? ros::Time(sim_time) : wall_origin + ros::Duration(sim_time);
  };

  ros::Publisher clock_pub = opt.publish_clock ? nh.advertise<rosgraph_msgs::Clock>("/clock", 10) : ros::Publisher();
  ros::Publisher truth_pub = nh.advertise<nav_msgs::Odometry>("sim/ground_truth", 10);
  // Where the drone truly went, for rviz beside estimator/path and estimator/odometry_only_path: a pose every
  // 0.1 s of simulated time (the newest 10 min), published twice a second.
  ros::Publisher truth_path_pub = nh.advertise<nav_msgs::Path>("sim/ground_truth_path", 1);
  nav_msgs::Path truth_path;
  truth_path.header.frame_id = opt.map_frame;
  constexpr double kTruthPathPeriod = 0.1, kTruthPathPublishPeriod = 0.5;
  constexpr std::size_t kTruthPathLength = 6000;
  double next_truth_path = 0.0, next_truth_path_publish = 0.0;
  ros::Publisher frame_pub = nh.advertise<ardrone_nav::SimFrame>("sim/camera_frames", 30);
  ros::Publisher status_pub = nh.advertise<ardrone_nav::SimStatus>("sim/status", 1);
  tf2_ros::TransformBroadcaster tf;
  // The room for rviz (latched, once): every surface but the ceiling as two triangles in its material's mean colour, so that a
  // map the tracker builds can be judged against the walls and furniture it was built from.
  ros::Publisher world_pub = nh.advertise<visualization_msgs::MarkerArray>("sim/world", 1, true);
  {
    visualization_msgs::Marker m;
    m.header.stamp = stampOf(0.0);
    m.header.frame_id = opt.map_frame;
    m.ns = "world";
    m.type = visualization_msgs::Marker::TRIANGLE_LIST;
    m.action = visualization_msgs::Marker::ADD;
    m.pose.orientation.w = 1.0;
    m.scale.x = m.scale.y = m.scale.z = 1.0;
    m.color.a = 1.0f;
    for (const sim::Surface& surface : shared_world->surfaces()) {
      if (surface.name == "ceiling") continue;  // rviz looks from above: a ceiling would veil the map and the paths
      const cv::Mat& image = shared_world->materials()[static_cast<std::size_t>(surface.material)].image;
      const cv::Scalar mean = image.empty() ? cv::Scalar(128, 128, 128) : cv::mean(image);
      std_msgs::ColorRGBA colour;
      colour.b = static_cast<float>(mean[0] / 255.0);
      colour.g = static_cast<float>(mean[1] / 255.0);
      colour.r = static_cast<float>(mean[2] / 255.0);
      colour.a = surface.name == "floor" ? 0.5f : 0.35f;  // see-through: the map points behind stay visible
      const Eigen::Vector3d c[4] = {surface.corner, surface.corner + surface.u, surface.corner + surface.u + surface.v,
                                    surface.corner + surface.v};
      for (int k : {0, 1, 2, 0, 2, 3}) {
        geometry_msgs::Point p;
        p.x = c[k].x();
        p.y = c[k].y();
        p.z = c[k].z();
        m.points.push_back(p);
        m.colors.push_back(colour);
      }
    }
    visualization_msgs::MarkerArray world_markers;
    world_markers.markers.push_back(m);
    world_pub.publish(world_markers);
  }

  simulator->setFrameObserver([&](const sim::SimFrameRecord& rec) {
    ardrone_nav::SimFrame msg;  // published from the render thread: roscpp publishers are thread-safe
    msg.header.stamp = stampOf(rec.capture_time);
    msg.header.frame_id = opt.map_frame;
    msg.frame_number = rec.frame_number;
    msg.channel = static_cast<std::uint8_t>(rec.channel);
    msg.sent = rec.sent;
    msg.camera_pose = toPose(rec.world_from_camera.translation(), Eigen::Quaterniond(rec.world_from_camera.linear()));
    frame_pub.publish(msg);
  });

  // The link can change while running.
  boost::recursive_mutex reconfigure_mutex;  // ours, so that updateConfig() below cannot deadlock with a callback
  dynamic_reconfigure::Server<ardrone_nav::SimLinkConfig> reconfigure(reconfigure_mutex, pnh);
  ardrone_nav::SimLinkConfig initial;
  const auto& l = cfg.link;
  initial.navdata_delay = l.navdata_delay;
  initial.navdata_jitter = l.navdata_jitter;
  initial.command_delay = l.command_delay;
  initial.command_jitter = l.command_jitter;
  initial.video_delay = l.video_delay;
  initial.video_jitter = l.video_jitter;
  initial.navdata_loss = l.navdata_loss;
  initial.command_loss = l.command_loss;
  pnh.param<std::string>("outages", initial.outages, "");
  pnh.param<std::string>("video_stalls", initial.video_stalls, "");
  reconfigure.updateConfig(initial);
  reconfigure.setCallback([&](ardrone_nav::SimLinkConfig& c, std::uint32_t) {
    sim::LinkParams p = simulator->linkParams();
    p.navdata_delay = c.navdata_delay;
    p.navdata_jitter = c.navdata_jitter;
    p.command_delay = c.command_delay;
    p.command_jitter = c.command_jitter;
    p.video_delay = c.video_delay;
    p.video_jitter = c.video_jitter;
    p.navdata_loss = c.navdata_loss;
    p.command_loss = c.command_loss;
    auto outages = sim::parseLinkOutages(c.outages);
    auto stalls = sim::parseVideoStalls(c.video_stalls);
    if (!outages || !stalls) {
      ROS_ERROR("ardrone_sim: link reconfiguration refused: %s",
                (!outages ? outages.error().message : stalls.error().message).c_str());
      return;
    }
    p.outages = outages.value();
    p.video_stalls = stalls.value();
    if (auto e = sim::validateLinkParams(p)) {
      ROS_ERROR("ardrone_sim: link reconfiguration refused: %s", e->message.c_str());
      return;
    }
    simulator->setLinkParams(p);
    ROS_INFO("ardrone_sim: link now navdata %.0f ms, commands %.0f ms, video %.0f ms, %zu outages",
             p.navdata_delay * 1e3, p.command_delay * 1e3, p.video_delay * 1e3, p.outages.size());
  });

  // A covered camera on demand (tracking loss for tests, issue 13's faults): dark frames for a while.
  ros::ServiceServer cover_srv = nh.advertiseService<ardrone_nav::CoverCamera::Request, ardrone_nav::CoverCamera::Response>(
      "sim/cover_camera", [&](ardrone_nav::CoverCamera::Request& req, ardrone_nav::CoverCamera::Response& res) {
        if (!std::isfinite(req.duration) || req.duration < 0.0 || req.duration > 600.0) {
          res.success = false;
          res.message = "duration " + std::to_string(req.duration) + " s is not in 0..600 s: nothing changed";
          return true;
        }
        const double now = simulator->time();
        simulator->coverCamerasUntil(req.duration > 0.0 ? now + req.duration : -1.0);
        res.success = true;
        char text[128];
        if (req.duration > 0.0) {
          std::snprintf(text, sizeof text, "cameras covered from %.3f s to %.3f s (sim time)", now, now + req.duration);
        } else {
          std::snprintf(text, sizeof text, "cameras uncovered at %.3f s (sim time)", now);
        }
        res.message = text;
        ROS_INFO("ardrone_sim: %s", text);
        return true;
      });

  // A hand's push on demand (the seed's "displaced by hand" experiment, scripts/experiments).
  ros::ServiceServer push_srv = nh.advertiseService<ardrone_nav::Push::Request, ardrone_nav::Push::Response>(
      "sim/push", [&](ardrone_nav::Push::Request& req, ardrone_nav::Push::Response& res) {
        res.success = false;
        const std::pair<const char*, double> axes[] = {{"x", req.x}, {"y", req.y}, {"z", req.z}};
        for (const auto& a : axes) {
          if (!std::isfinite(a.second) || std::abs(a.second) > 5.0) {
            res.message = std::string(a.first) + " " + std::to_string(a.second) + " m is not within ±5 m: nothing changed";
            return true;
          }
        }
        if (!std::isfinite(req.duration) || req.duration < 0.2 || req.duration > 10.0) {
          res.message = "duration " + std::to_string(req.duration) + " s is not in 0.2..10 s: nothing changed";
          return true;
        }
        const double now = simulator->time();
        const Eigen::Vector3d d(req.x, req.y, req.z);
        simulator->push(d, req.duration, now);
        res.success = true;
        char text[160];
        std::snprintf(text, sizeof text, "push of (%.2f, %.2f, %.2f) m over %.2f s from %.3f s (sim time), peak %.2f N",
                      d.x(), d.y(), d.z(), req.duration, now,
                      sim::handPushForce(cfg.physics.mass, d, req.duration, 0.25 * req.duration).norm());
        res.message = text;
        ROS_INFO("ardrone_sim: %s", text);
        return true;
      });

  std::ofstream trajectory(opt.trajectory_file);
  if (!trajectory) {
    ROS_FATAL("ardrone_sim: cannot write the trajectory file %s (parameter ~trajectory_file)", opt.trajectory_file.c_str());
    return 1;
  }
  trajectory << "# ground truth of ardrone_sim, TUM format: time tx ty tz qx qy qz qw (frame " << opt.map_frame
             << " <- " << opt.body_frame << ")\n";
  trajectory.precision(9);
  ROS_INFO("ardrone_sim: ground truth in %s", opt.trajectory_file.c_str());

  ros::AsyncSpinner spinner(1);  // dynamic_reconfigure callbacks; the loop below owns the simulation
  spinner.start();
  sim::RealTimePacer pacer(opt.real_time_factor);
  const double truth_period = 1.0 / opt.ground_truth_rate;
  double next_truth = 0.0, next_status = 0.0;
  ros::WallTime last_behind_warning;
  while (ros::ok()) {
    simulator->tick();
    const double t = simulator->time();
    const ros::Time stamp = stampOf(t);
    if (opt.publish_clock) {
      rosgraph_msgs::Clock c;
      c.clock = stamp;
      clock_pub.publish(c);
    }
    const sim::DroneTruth& truth = simulator->truth();
    if (t + 1e-9 >= next_truth) {
      next_truth += truth_period;
      nav_msgs::Odometry odom;
      odom.header.stamp = stamp;
      odom.header.frame_id = opt.map_frame;
      odom.child_frame_id = opt.body_frame;
      odom.pose.pose = toPose(truth.position, truth.orientation);
      const Eigen::Vector3d v_body = truth.orientation.conjugate() * truth.velocity;  // REP 105: twist in the child frame
      odom.twist.twist.linear.x = v_body.x();
      odom.twist.twist.linear.y = v_body.y();
      odom.twist.twist.linear.z = v_body.z();
      odom.twist.twist.angular.x = truth.angular_velocity.x();
      odom.twist.twist.angular.y = truth.angular_velocity.y();
      odom.twist.twist.angular.z = truth.angular_velocity.z();
      truth_pub.publish(odom);
      geometry_msgs::TransformStamped tfm;
      tfm.header = odom.header;
      tfm.child_frame_id = opt.body_frame;
      tfm.transform.translation.x = truth.position.x();
      tfm.transform.translation.y = truth.position.y();
      tfm.transform.translation.z = truth.position.z();
      tfm.transform.rotation = odom.pose.pose.orientation;
      tf.sendTransform(tfm);
      trajectory << stamp.toSec() << ' ' << truth.position.x() << ' ' << truth.position.y() << ' '
                 << truth.position.z() << ' ' << truth.orientation.x() << ' ' << truth.orientation.y() << ' '
                 << truth.orientation.z() << ' ' << truth.orientation.w() << '\n';
    }
    if (t + 1e-9 >= next_truth_path) {
      next_truth_path += kTruthPathPeriod;
      geometry_msgs::PoseStamped p;
      p.header.stamp = stamp;
      p.header.frame_id = opt.map_frame;
      p.pose = toPose(truth.position, truth.orientation);
      truth_path.poses.push_back(p);
      if (truth_path.poses.size() > kTruthPathLength) truth_path.poses.erase(truth_path.poses.begin());
    }
    if (t + 1e-9 >= next_truth_path_publish) {
      next_truth_path_publish += kTruthPathPublishPeriod;
      if (truth_path_pub.getNumSubscribers() > 0) {
        truth_path.header.stamp = stamp;
        truth_path_pub.publish(truth_path);
      }
    }
    const double lag = pacer.waitFor(t);
    const bool behind = lag > 0.1 || pacer.achievedFactor() < 0.9 * opt.real_time_factor;
    if (behind && (ros::WallTime::now() - last_behind_warning).toSec() > 5.0) {
      last_behind_warning = ros::WallTime::now();
      ROS_WARN("ardrone_sim: cannot hold the real-time factor %.2f (achieved %.2f, %.0f ms behind): lower "
               "~real_time_factor on this machine", opt.real_time_factor, pacer.achievedFactor(), lag * 1e3);
    }
    if (t + 1e-9 >= next_status) {
      next_status += 0.5;
      const auto s = simulator->stats();
      const auto& fc = simulator->firmware().counters();
      ardrone_nav::SimStatus st;
      st.header.stamp = stamp;
      st.real_time_factor_requested = opt.real_time_factor;
      st.real_time_factor_achieved = pacer.achievedFactor();
      st.behind = behind;
      st.ctrl_state_major = ardrone_nav::core::navdataCtrlMajor(simulator->firmware().ctrlState());
      st.ctrl_state_minor = ardrone_nav::core::navdataCtrlMinor(simulator->firmware().ctrlState());
      st.ardrone_state = simulator->firmware().stateBits(t);
      st.navdata_mode = static_cast<std::uint8_t>(simulator->firmware().navdataMode());
      st.battery = truth.battery_fraction;
      const auto& pcmd = simulator->firmware().lastPcmd();
      st.pcmd_flag = pcmd.flag;
      st.pcmd_roll = pcmd.roll;
      st.pcmd_pitch = pcmd.pitch;
      st.pcmd_gaz = pcmd.gaz;
      st.pcmd_yaw = pcmd.yaw;
      st.ticks = s.ticks;
      st.navdata_sent = s.navdata_sent;
      st.navdata_link_dropped = s.navdata_link_dropped;
      st.at_datagrams = s.at_datagrams_received;
      st.at_link_dropped = s.at_link_dropped;
      st.at_commands = fc.at_commands;
      st.at_malformed = fc.at_malformed;
      st.at_unknown_commands = fc.at_unknown_commands;
      st.at_stale_sequence = fc.at_stale_sequence;
      st.at_not_owner = fc.at_not_owner;
      st.pcmd_hover = fc.pcmd_hover;
      st.config_unknown_keys = fc.config_unknown_keys;
      st.config_bad_values = fc.config_bad_values;
      st.navdata_triggers = fc.navdata_triggers;
      st.frames_captured = s.frames_captured;
      st.frames_sent = s.frames_sent;
      st.frames_link_dropped = s.frames_link_dropped;
      st.frames_render_behind = s.frames_render_behind;
      st.video_connections = s.video_connections;
      st.render_encode_ms_mean = s.frames_captured ? 1e3 * s.render_encode_seconds / s.frames_captured : 0.0;
      status_pub.publish(st);
    }
  }
  simulator->shutdown();
  return 0;
}
