// ardrone_nav/Tracker: the visual tracker (core::tracking::Tracker) in ROS. Wiring and threads only: the images
// arrive on the manager's callback threads and wait in a one-frame mailbox (the newest wins; a frame replaced
// before it was tracked is dropped and counted); the tracking thread of this nodelet takes them, builds the pose
// prior and the gravity from the estimator's odometry, its FilterState and the navdata, tracks and publishes. So
// tracking never holds a callback thread that the driver's command sender or the estimator needs. Topics,
// services, parameters: docs/tracker.md, "The Tracker nodelet".
#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <thread>

#include <boost/make_shared.hpp>
#include <boost/thread/recursive_mutex.hpp>

#include <cv_bridge/cv_bridge.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <image_transport/image_transport.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/image_encodings.h>
#include <std_srvs/Trigger.h>

#include "ardrone_nav/FilterState.h"
#include "ardrone_nav/MapFile.h"
#include "ardrone_nav/Navdata.h"
#include "ardrone_nav/TrackerConfig.h"
#include "ardrone_nav/TrackerState.h"
#include "ardrone_nav/core/protocol/navdata.h"
#include "ardrone_nav/ros/tracker_ros.h"

namespace ardrone_nav {

namespace trk = core::tracking;

namespace {

constexpr std::uint32_t kNavdataBootstrapBit = static_cast<std::uint32_t>(core::NavdataState::NavdataBootstrap);
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// A map file's path: relative ones under ROS_HOME (~/.ros by default), like rosbag's and roslaunch's files.
std::string mapPath(const std::string& given) {
  if (given.empty() || given.front() == '/') return given;
  const char* ros_home = std::getenv("ROS_HOME");
  const char* home = std::getenv("HOME");
  const std::string base = ros_home != nullptr ? ros_home : std::string(home != nullptr ? home : ".") + "/.ros";
  return base + "/" + given;
}

}  // namespace

class TrackerNodelet : public nodelet::Nodelet {
 public:
  ~TrackerNodelet() override {
    diagnostics_timer_.stop();
    camera_sub_.shutdown();
    for (ros::Subscriber* s : {&navdata_sub_, &odometry_sub_, &filter_sub_}) s->shutdown();
    for (ros::ServiceServer& s : services_) s.shutdown();
    {
      std::lock_guard<std::mutex> lock(mailbox_mutex_);
      stop_ = true;
    }
    mailbox_wake_.notify_all();
    if (worker_.joinable()) worker_.join();
  }

 private:
  using Lock = std::lock_guard<std::mutex>;

  // What the tracking thread reads of the rest of the stack (under inputs_mutex_).
  struct Inputs {
    trk::AttitudeAverager attitude;
    trk::PoseBuffer odometry;
    trk::SlamPlacement placement;
    double scale = 0.0;
    double video_delay = 0.0, navdata_delay = 0.0;
  };

  // Figures for the diagnostics (under stats_mutex_).
  struct Stats {
    std::uint64_t frames = 0, dropped = 0;
    ros::WallTime first_frame, last_frame;
    trk::TrackingState state = trk::TrackingState::Initializing;
    int keyframes = 0, map_points = 0, inliers = 0, searched = 0, relocalisations = 0;
    double track_ms = 0.0, total_ms = 0.0;
    std::string init_message, camera_error;
  };

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      params_ = readTrackerParameters(pnh);
    } catch (const std::exception& e) {
      NODELET_FATAL("%s", e.what());
      throw;  // the manager reports the load as failed: no tracker with a bad configuration
    }
    live_config_ = params_.core;

    pose_pub_ = nh.advertise<geometry_msgs::PoseWithCovarianceStamped>("tracker/pose", 10);
    state_pub_ = nh.advertise<TrackerState>("tracker/state", 10);
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("tracker/map_points", 1, true);
    cloud_slam_pub_ = nh.advertise<sensor_msgs::PointCloud2>("tracker/map_points_slam", 1, true);
    keyframes_pub_ = nh.advertise<visualization_msgs::MarkerArray>("tracker/keyframes", 1, true);
    image_transport_ = std::make_unique<image_transport::ImageTransport>(nh);
    debug_pub_ = image_transport_->advertise("tracker/debug_image", 1);

    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<TrackerConfig>>(reconfigure_mutex_, pnh);
    reconfigure_->updateConfig(configFromThresholds(params_.core));
    reconfigure_->setCallback([this](TrackerConfig& config, std::uint32_t) {
      Lock lock(tracker_mutex_);
      const trk::TrackerConfig wanted = applyConfig(config, live_config_);
      const std::string error = tracker_ ? tracker_->setThresholds(wanted) : std::string();
      if (!error.empty()) {
        NODELET_ERROR("Tracker: reconfiguration refused: %s", error.c_str());
        config = configFromThresholds(live_config_);
        return;
      }
      live_config_ = wanted;
    });

    // Navdata: the attitude for gravity. A bootstrap packet carries no options (zeros, no measurement).
    navdata_sub_ = nh.subscribe<Navdata>("ardrone/navdata", 50, [this](const Navdata::ConstPtr& m) {
      if (m->ardrone_state & kNavdataBootstrapBit) return;
      Lock lock(inputs_mutex_);
      inputs_.attitude.add(m->header.stamp.toSec() - inputs_.navdata_delay, kDegToRad * m->rotX, kDegToRad * m->rotY);
    });
    // estimator/odometry, not estimator/predicted: the filter at its measurements, not ~140 ms ahead.
    odometry_sub_ = nh.subscribe<nav_msgs::Odometry>("estimator/odometry", 20, [this](const nav_msgs::Odometry::ConstPtr& m) {
      Lock lock(inputs_mutex_);
      inputs_.odometry.add(m->header.stamp.toSec(), isometryOf(m->pose.pose));
    });
    filter_sub_ = nh.subscribe<FilterState>("estimator/state", 5, [this](const FilterState::ConstPtr& m) {
      Lock lock(inputs_mutex_);
      trk::SlamPlacement& p = inputs_.placement;
      p.oriented = m->slam_oriented;
      p.placed = m->slam_placed && m->slam_scale > 0.0;
      p.scale = m->slam_scale;
      p.yaw = m->slam_yaw;
      p.translation = Eigen::Vector3d(m->slam_translation.x, m->slam_translation.y, m->slam_translation.z);
      inputs_.scale = m->scale_valid ? m->scale : 0.0;
      inputs_.video_delay = m->video_delay;
      inputs_.navdata_delay = m->navdata_delay;
    });

    // The front camera with its camera_info (camera_info_manager in the driver), queue 1: the mailbox below is
    // the queue.
    camera_sub_ = image_transport_->subscribeCamera(
        "ardrone/front/image_raw", 1,
        [this](const sensor_msgs::ImageConstPtr& image, const sensor_msgs::CameraInfoConstPtr& info) {
          onImage(image, info);
        });

    const auto trigger = [&](const std::string& name, std::function<void(std_srvs::Trigger::Response&)> f) {
      services_.push_back(nh.advertiseService<std_srvs::Trigger::Request, std_srvs::Trigger::Response>(
          name, [this, name, f](std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
            f(res);
            NODELET_INFO("Tracker: %s: %s%s", name.c_str(), res.success ? "" : "refused: ", res.message.c_str());
            return true;
          }));
    };
    trigger("tracker/reset", [this](std_srvs::Trigger::Response& res) {
      std::shared_ptr<trk::Tracker> tracker = currentTracker();
      if (!tracker) {
        res.success = false;
        res.message = "no camera_info received yet: nothing to reset";
        return;
      }
      tracker->reset();
      dropped_ = 0;
      publishInitializingOnce();
      res.success = true;
      res.message = params_.core.init_mode == trk::InitMode::Explicit
                        ? "map dropped: INITIALIZING, waiting for tracker/start_init"
                        : "map dropped: INITIALIZING, the next view with enough parallax makes a new map";
    });
    trigger("tracker/start_init", [this](std_srvs::Trigger::Response& res) {
      std::shared_ptr<trk::Tracker> tracker;
      {
        Lock lock(tracker_mutex_);
        tracker = tracker_;
        // Before the first image (the video stream starts a moment after the services): the first frame will be
        // the first keyframe, as the caller asked, not an error it would have to retry.
        if (!tracker) start_pending_ = true;
      }
      if (!tracker) {
        publishInitializingOnce();
        res.success = true;
        res.message = "no image yet: the first frame will be the first keyframe";
        return;
      }
      if (params_.core.init_mode == trk::InitMode::Explicit) {
        tracker->startInit();
        res.message = "the next frame is the first keyframe";
      } else {
        tracker->reset();
        res.message = "automatic init: map dropped, the next frames make a new one";
      }
      publishInitializingOnce();
      res.success = true;
    });
    trigger("tracker/finish_init", [this](std_srvs::Trigger::Response& res) {
      std::shared_ptr<trk::Tracker> tracker = currentTracker();
      if (!tracker) {
        res.success = false;
        res.message = "no camera_info received yet";
        return;
      }
      if (params_.core.init_mode != trk::InitMode::Explicit) {
        res.success = false;
        res.message = "init_mode is automatic: the map completes by itself";
        return;
      }
      const trk::InitResult r = tracker->finishInit();
      res.success = r.ok;
      res.message = r.ok ? "map made: " + r.message : std::string(trk::initReasonName(r.reason)) + ": " + r.message;
    });
    services_.push_back(nh.advertiseService<MapFile::Request, MapFile::Response>(
        "tracker/save_map", [this](MapFile::Request& req, MapFile::Response& res) {
          std::shared_ptr<trk::Tracker> tracker = currentTracker();
          const std::string path = mapPath(req.path);
          const std::string error = path.empty() ? "no path given" : !tracker ? "no camera_info received yet"
                                                                              : tracker->saveMap(path);
          res.success = error.empty();
          res.message = error.empty() ? "map saved to " + path : error;
          NODELET_INFO("Tracker: save_map: %s", res.message.c_str());
          return true;
        }));
    services_.push_back(nh.advertiseService<MapFile::Request, MapFile::Response>(
        "tracker/load_map", [this](MapFile::Request& req, MapFile::Response& res) {
          std::shared_ptr<trk::Tracker> tracker = currentTracker();
          const std::string path = mapPath(req.path);
          const std::string error = path.empty() ? "no path given" : !tracker ? "no camera_info received yet"
                                                                              : tracker->loadMap(path);
          res.success = error.empty();
          res.message = error.empty() ? "map loaded from " + path + ": LOST until it relocalises" : error;
          if (res.success) publishInitializingOnce();  // the estimator forgets the old map's transform
          NODELET_INFO("Tracker: load_map: %s", res.message.c_str());
          return true;
        }));

    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("none");
    updater_->add("State", [this](diagnostic_updater::DiagnosticStatusWrapper& stat) { diagnose(stat); });
    diagnostics_timer_ = nh.createWallTimer(ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) {
      updater_->update();
    });

    worker_ = std::thread([this] { run(); });
    NODELET_INFO("Tracker: init %s, readout %.0f ms, prior %s, waiting for ardrone/front/image_raw",
                 params_.core.init_mode == trk::InitMode::Explicit ? "explicit (tracker/start_init, finish_init)"
                                                                   : "automatic",
                 1e3 * params_.core.readout_time, params_.use_prior ? "estimator/odometry" : "motion model");
  }

  std::shared_ptr<trk::Tracker> currentTracker() {
    Lock lock(tracker_mutex_);
    return tracker_;
  }

  // Manager thread: a camera change makes a new tracker (the map's camera is fixed), then the frame goes to
  // the mailbox.
  void onImage(const sensor_msgs::ImageConstPtr& image, const sensor_msgs::CameraInfoConstPtr& info) {
    {
      Lock lock(tracker_mutex_);
      if (!camera_info_ || camera_info_->K != info->K || camera_info_->D != info->D ||
          camera_info_->width != info->width || camera_info_->height != info->height) {
        try {
          const trk::CameraParameters camera = cameraFromInfo(*info);
          if (camera.width != static_cast<int>(image->width) || camera.height != static_cast<int>(image->height)) {
            throw std::invalid_argument("camera_info is " + std::to_string(camera.width) + "x" +
                                        std::to_string(camera.height) + ", the image " + std::to_string(image->width) +
                                        "x" + std::to_string(image->height));
          }
          if (tracker_) NODELET_WARN("Tracker: the camera calibration changed: the map is dropped");
          tracker_ = std::make_shared<trk::Tracker>(trk::Camera(camera), live_config_);
          camera_info_ = info;
          if (start_pending_) {
            if (params_.core.init_mode == trk::InitMode::Explicit) tracker_->startInit();
            start_pending_ = false;
          }
          setCameraError("");
          NODELET_INFO("Tracker: camera %dx%d fx %.1f fy %.1f k1 %.3f k2 %.3f", camera.width, camera.height, camera.fx,
                       camera.fy, camera.k1, camera.k2);
        } catch (const std::exception& e) {
          setCameraError(e.what());
          NODELET_ERROR_THROTTLE(5.0, "Tracker: %s: frames ignored", e.what());
          return;
        }
      }
    }
    bool replaced = false;
    {
      Lock lock(mailbox_mutex_);
      replaced = static_cast<bool>(mailbox_);
      mailbox_ = image;
    }
    if (replaced) ++dropped_;
    mailbox_wake_.notify_one();
  }

  void setCameraError(const std::string& e) {
    Lock lock(stats_mutex_);
    stats_.camera_error = e;
  }

  // The tracking thread.
  void run() {
    while (true) {
      sensor_msgs::ImageConstPtr image;
      {
        std::unique_lock<std::mutex> lock(mailbox_mutex_);
        mailbox_wake_.wait(lock, [this] { return stop_ || mailbox_; });
        if (stop_) return;
        image.swap(mailbox_);
      }
      std::shared_ptr<trk::Tracker> tracker = currentTracker();
      if (tracker) trackImage(*tracker, image);
    }
  }

  void trackImage(trk::Tracker& tracker, const sensor_msgs::ImageConstPtr& image) {
    const ros::WallTime arrival = ros::WallTime::now();
    cv_bridge::CvImageConstPtr grey;
    try {
      grey = cv_bridge::toCvShare(image, sensor_msgs::image_encodings::MONO8);  // no copy for mono8
    } catch (const cv_bridge::Exception& e) {
      NODELET_ERROR_THROTTLE(5.0, "Tracker: image encoding %s: %s", image->encoding.c_str(), e.what());
      return;
    }
    const double stamp = image->header.stamp.toSec();
    trk::TrackInput input;
    trk::SlamPlacement placement;
    {
      Lock lock(inputs_mutex_);
      placement = inputs_.placement;
      input.metric_scale = inputs_.scale;
      // The filter's times are measurement times: the image was taken video_delay before its stamp.
      const double t = stamp - inputs_.video_delay;
      double roll = 0.0, pitch = 0.0;
      if (inputs_.attitude.mean(t, params_.gravity_window, roll, pitch)) {
        input.has_gravity = true;
        input.gravity_from_camera = trk::gravityFromCamera(roll, pitch, params_.body_from_camera);
      }
      Eigen::Isometry3d world_from_body;
      const bool have_odometry = inputs_.odometry.at(t, world_from_body, params_.prior_max_ahead);
      if (have_odometry) {
        input.has_attitude = true;
        input.attitude_from_camera = world_from_body.linear() * params_.body_from_camera.linear();
      }
      if (params_.use_prior && placement.oriented && have_odometry) {
        if (placement.placed) {
          input.has_prior = true;
          input.world_from_camera_prior = placement.cameraInSlam(world_from_body, params_.body_from_camera);
        } else {
          input.has_rotation_prior = true;
          input.world_from_camera_rotation = placement.cameraRotationInSlam(world_from_body, params_.body_from_camera);
        }
      }
    }
    input.collect_features = debug_pub_.getNumSubscribers() > 0;
    const trk::TrackResult r = tracker.track(grey->image, stamp, input);
    const trk::TrackerCounters counters = tracker.counters();

    if (r.pose_valid) {
      auto pose = boost::make_shared<geometry_msgs::PoseWithCovarianceStamped>();
      toPoseMessage(r, image->header.stamp, params_.slam_frame, *pose);
      pose_pub_.publish(pose);
    }
    auto state = boost::make_shared<TrackerState>();
    toStateMessage(r, counters, dropped_.load(), image->header.stamp, (ros::WallTime::now() - arrival).toSec() * 1e3,
                   *state);
    const std::shared_ptr<const trk::MapSnapshot> map = tracker.map();
    if (r.state != trk::TrackingState::Initializing && !map->keyframes.empty() && map->keyframes.front().frame) {
      // The first keyframe (the fixed one, never culled) is the map's origin.
      const trk::KeyFrameView& first = map->keyframes.front();
      state->map_origin_stamp = ros::Time(std::max(0.0, first.frame->time()));
      state->map_origin = poseMessage(first.camera_from_world.inverse());
    } else {
      state->map_origin.orientation.w = 1.0;
    }
    state_pub_.publish(state);
    if (input.collect_features) {
      cv_bridge::CvImage debug(image->header, sensor_msgs::image_encodings::BGR8, drawDebugImage(grey->image, r));
      debug_pub_.publish(debug.toImageMsg());
    }
    publishMap(*map, placement, image->header.stamp);
    if (r.map_created) {
      NODELET_INFO("Tracker: map made from the frames at %.3f and %.3f s: %d points", r.map_first_time,
                   r.map_second_time, r.map_points);
    }
    if (r.relocalised) NODELET_INFO("Tracker: relocalised (%d inliers)", r.inliers);

    Lock lock(stats_mutex_);
    if (stats_.frames == 0) stats_.first_frame = arrival;
    ++stats_.frames;
    stats_.last_frame = arrival;
    stats_.dropped = dropped_.load();
    stats_.state = r.state;
    stats_.keyframes = r.keyframes;
    stats_.map_points = r.map_points;
    stats_.inliers = r.inliers;
    stats_.searched = r.searched;
    stats_.relocalisations = counters.relocalisations;
    stats_.track_ms = r.timings.total;
    stats_.total_ms = state->total_ms;
    stats_.init_message = r.init_message;
  }

  // The map at map_rate when it changed (or its placement did): in the metric map frame once the estimator has
  // placed it, and in the SLAM frame.
  void publishMap(const trk::MapSnapshot& map, const trk::SlamPlacement& placement, const ros::Time& stamp) {
    const ros::WallTime now = ros::WallTime::now();
    if ((now - last_map_publication_).toSec() < 1.0 / params_.map_rate) return;
    const bool moved = placement.placed != last_placement_.placed || placement.scale != last_placement_.scale ||
                       placement.yaw != last_placement_.yaw || placement.translation != last_placement_.translation;
    if (map.version == last_map_version_ && !moved) return;
    last_map_publication_ = now;
    last_map_version_ = map.version;
    last_placement_ = placement;
    if (cloud_slam_pub_.getNumSubscribers() > 0) {
      auto cloud = boost::make_shared<sensor_msgs::PointCloud2>();
      toPointCloud(map, nullptr, stamp, params_.slam_frame, *cloud);
      cloud_slam_pub_.publish(cloud);
    }
    if (!placement.placed) return;
    auto cloud = boost::make_shared<sensor_msgs::PointCloud2>();
    toPointCloud(map, &placement, stamp, params_.map_frame, *cloud);
    cloud_pub_.publish(cloud);
    auto markers = boost::make_shared<visualization_msgs::MarkerArray>();
    toKeyframeMarkers(map, placement, stamp, params_.map_frame, *markers);
    keyframes_pub_.publish(markers);
  }

  // reset, start_init and load_map: one INITIALIZING state at once, so that the estimator and the autopilot
  // know the map went (the next processed frame says the rest).
  void publishInitializingOnce() {
    auto state = boost::make_shared<TrackerState>();
    state->header.stamp = ros::Time::now();
    state->state = TrackerState::INITIALIZING;
    state->init_reason = "none";
    state->init_message = "map dropped";
    state->frames_dropped = dropped_.load();
    state_pub_.publish(state);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    using diagnostic_msgs::DiagnosticStatus;
    Stats s;
    {
      Lock lock(stats_mutex_);
      s = stats_;
    }
    const double age = s.frames > 0 ? (ros::WallTime::now() - s.last_frame).toSec() : -1.0;
    const double span = s.frames > 1 ? (s.last_frame - s.first_frame).toSec() : 0.0;
    if (!s.camera_error.empty()) {
      stat.summary(DiagnosticStatus::ERROR, s.camera_error);
    } else if (s.frames == 0) {
      stat.summary(DiagnosticStatus::WARN, "no image yet on ardrone/front/image_raw");
    } else if (age > 1.0) {
      stat.summaryf(DiagnosticStatus::WARN, "no image for %.1f s", age);
    } else if (s.state == trk::TrackingState::Lost) {
      stat.summary(DiagnosticStatus::WARN, "lost: navdata only until it relocalises");
    } else if (s.state == trk::TrackingState::Initializing) {
      stat.summary(DiagnosticStatus::OK, "initializing: " + s.init_message);
    } else {
      stat.summaryf(DiagnosticStatus::OK, "%s, %d keyframes, %d points", trk::toString(s.state), s.keyframes,
                    s.map_points);
    }
    stat.add("state", trk::toString(s.state));
    stat.add("frames", s.frames);
    stat.add("frames dropped", s.dropped);
    stat.addf("rate (Hz)", "%.1f", span > 0.0 ? (s.frames - 1) / span : 0.0);
    stat.add("keyframes", s.keyframes);
    stat.add("map points", s.map_points);
    stat.addf("inliers / searched", "%d / %d", s.inliers, s.searched);
    stat.add("relocalisations", s.relocalisations);
    stat.addf("track ms", "%.2f", s.track_ms);
    stat.addf("image to pose ms", "%.2f", s.total_ms);
  }

  TrackerParameters params_;
  std::mutex tracker_mutex_;  // guards tracker_, camera_info_, live_config_ and start_pending_
  bool start_pending_ = false;  // start_init before the first image: applied to the tracker when it is made
  trk::TrackerConfig live_config_;  // the configuration new trackers get, with the live thresholds
  std::shared_ptr<trk::Tracker> tracker_;
  sensor_msgs::CameraInfoConstPtr camera_info_;

  std::mutex inputs_mutex_;
  Inputs inputs_;

  std::mutex mailbox_mutex_;
  std::condition_variable mailbox_wake_;
  sensor_msgs::ImageConstPtr mailbox_;
  bool stop_ = false;
  std::atomic<std::uint32_t> dropped_{0};
  std::thread worker_;

  // Only the tracking thread touches these.
  ros::WallTime last_map_publication_;
  std::uint64_t last_map_version_ = 0;
  trk::SlamPlacement last_placement_;

  std::mutex stats_mutex_;
  Stats stats_;

  std::unique_ptr<image_transport::ImageTransport> image_transport_;
  image_transport::CameraSubscriber camera_sub_;
  image_transport::Publisher debug_pub_;
  ros::Publisher pose_pub_, state_pub_, cloud_pub_, cloud_slam_pub_, keyframes_pub_;
  ros::Subscriber navdata_sub_, odometry_sub_, filter_sub_;
  std::vector<ros::ServiceServer> services_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<TrackerConfig>> reconfigure_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer diagnostics_timer_;
};

}  // namespace ardrone_nav

PLUGINLIB_EXPORT_CLASS(ardrone_nav::TrackerNodelet, nodelet::Nodelet)
