// ardrone_nav/StateEstimator: the delay-compensating EKF (core::estimation::StateEstimator) in ROS. Wiring only:
// readEstimatorParameters() validates the parameters, the callbacks hand each input to the core under one lock
// (the manager may run them on several threads), and one timer publishes. Topics, services, parameters:
// docs/estimator.md.
#include <cmath>
#include <memory>
#include <mutex>

#include <boost/make_shared.hpp>
#include <boost/thread/recursive_mutex.hpp>

#include <dynamic_reconfigure/server.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <nodelet/nodelet.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <tf2_ros/transform_broadcaster.h>

#include "ardrone_nav/FilterState.h"
#include "ardrone_nav/LinkStatus.h"
#include "ardrone_nav/Navdata.h"
#include "ardrone_nav/StateEstimatorConfig.h"
#include "ardrone_nav/TrackerState.h"
#include "ardrone_nav/core/protocol/navdata.h"
#include "ardrone_nav/ros/estimator_ros.h"
#include "ardrone_nav/ros/tracker_ros.h"

namespace ardrone_nav {

namespace est = core::estimation;

namespace {

constexpr std::uint32_t kNavdataBootstrapBit = static_cast<std::uint32_t>(core::NavdataState::NavdataBootstrap);

geometry_msgs::TransformStamped toTransform(const Eigen::Isometry3d& T, const ros::Time& stamp,
                                            const std::string& parent, const std::string& child) {
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  t.transform.translation.x = T.translation().x();
  t.transform.translation.y = T.translation().y();
  t.transform.translation.z = T.translation().z();
  const Eigen::Quaterniond q(T.linear());
  t.transform.rotation.x = q.x();
  t.transform.rotation.y = q.y();
  t.transform.rotation.z = q.z();
  t.transform.rotation.w = q.w();
  return t;
}

Eigen::Isometry3d isometry(const Eigen::Vector3d& position, double roll, double pitch, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = est::rotationFromRollPitchYaw(roll, pitch, yaw);
  T.translation() = position;
  return T;
}

}  // namespace

class StateEstimatorNodelet : public nodelet::Nodelet {
 public:
  ~StateEstimatorNodelet() override {
    timer_.stop();
    for (ros::Subscriber* s : {&navdata_sub_, &cmd_sub_, &pose_sub_, &tracker_sub_, &link_sub_}) s->shutdown();
    reset_srv_.shutdown();
    fixpoint_srv_.shutdown();
  }

 private:
  using Lock = std::lock_guard<std::mutex>;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      params_ = readEstimatorParameters(pnh);
    } catch (const std::exception& e) {
      NODELET_FATAL("%s", e.what());
      throw;  // the manager reports the load as failed: no estimator with a bad configuration
    }
    estimator_ = std::make_unique<est::StateEstimator>(params_.core);

    state_pub_ = nh.advertise<FilterState>("estimator/state", 10);
    odometry_pub_ = nh.advertise<nav_msgs::Odometry>("estimator/odometry", 10);
    predicted_pub_ = nh.advertise<nav_msgs::Odometry>("estimator/predicted", 1);
    path_pub_ = nh.advertise<nav_msgs::Path>("estimator/path", 1);
    odometry_path_pub_ = nh.advertise<nav_msgs::Path>("estimator/odometry_only_path", 1);
    tf_ = std::make_unique<tf2_ros::TransformBroadcaster>();
    if (params_.publish_camera_tf) {
      static_tf_ = std::make_unique<tf2_ros::StaticTransformBroadcaster>();
      static_tf_->sendTransform(toTransform(params_.core.body_from_camera, ros::Time::now(), params_.base_frame,
                                            params_.camera_frame));
    }

    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<StateEstimatorConfig>>(reconfigure_mutex_, pnh);
    reconfigure_->updateConfig(configFromOptions(params_.core));
    reconfigure_->setCallback([this](StateEstimatorConfig& config, std::uint32_t) {
      Lock lock(mutex_);
      const est::EstimatorOptions options = applyConfig(config, estimator_->options());
      if (!estimator_->setOptions(options)) {
        NODELET_ERROR("StateEstimator: reconfiguration refused:\n%s", options.validate().c_str());
      }
    });

    // Every navdata packet is a measurement the filter fuses at its own time (the delays are modelled), so none
    // is dropped: a queue, not 1. The latency-critical output, estimator/predicted, has queue 1 at its consumer.
    navdata_sub_ = nh.subscribe<Navdata>("ardrone/navdata", 50, [this](const Navdata::ConstPtr& m) {
      // A bootstrap packet (state bit 11, before the driver's configuration) carries no options: its zeros are no
      // measurement, and as the first one they would start the filter's yaw baseline and the odometry-only path's
      // alignment on yaw 0 (the path then turned by the navdata yaw's offset).
      if (m->ardrone_state & kNavdataBootstrapBit) return;
      Lock lock(mutex_);
      last_navdata_arrival_ = ros::Time::now();
      est::NavdataMeasurement measurement = toMeasurement(*m);
      if (!params_.delay_compensation) measurement.stamp = last_navdata_arrival_.toSec();
      estimator_->addNavdata(measurement);
    });
    // cmd_vel has no stamp: it is stamped at arrival, which is when the driver takes it for its next PCMD.
    cmd_sub_ = nh.subscribe<geometry_msgs::Twist>("cmd_vel", 10, [this](const geometry_msgs::Twist::ConstPtr& m) {
      const double now = ros::Time::now().toSec();
      Lock lock(mutex_);
      estimator_->addCommand(toCommand(*m, now));
    });
    pose_sub_ = nh.subscribe<geometry_msgs::PoseWithCovarianceStamped>(
        "tracker/pose", 5, [this](const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& m) {
          Lock lock(mutex_);
          const std::uint64_t fused = estimator_->counters().visual_fused;
          est::VisualPose pose = toVisualPose(*m);
          if (!params_.delay_compensation) pose.stamp = ros::Time::now().toSec();
          estimator_->addVisualPose(pose);
          if (estimator_->counters().visual_fused > fused) {  // for the capture-to-command latency (FilterState)
            last_visual_capture_ = m->header.stamp;
            last_visual_fused_ = ros::Time::now();
          }
        });
    tracker_sub_ = nh.subscribe<TrackerState>("tracker/state", 5, [this](const TrackerState::ConstPtr& m) {
      Lock lock(mutex_);
      estimator_->setTrackerStatus(toTrackerStatus(m->state), m->header.stamp.toSec());
      const auto& q = m->map_origin.orientation;
      const double norm = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
      if (!m->map_origin_stamp.isZero() && std::abs(norm - 1.0) < 0.1) {
        estimator_->setMapOrigin(m->map_origin_stamp.toSec(), isometryOf(m->map_origin));
      }
    });
    link_sub_ = nh.subscribe<LinkStatus>("ardrone/link_status", 1, [this](const LinkStatus::ConstPtr& m) {
      Lock lock(mutex_);
      estimator_->setRoundTrip(m->round_trip_valid ? m->round_trip : -1.0);
    });

    reset_srv_ = nh.advertiseService<std_srvs::Trigger::Request, std_srvs::Trigger::Response>(
        "estimator/reset", [this](std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
          Lock lock(mutex_);
          estimator_->reset();
          path_.poses.clear();
          odometry_path_.poses.clear();
          res.success = true;
          res.message = "estimator reset: the next navdata defines the map frame";
          NODELET_INFO("StateEstimator: %s", res.message.c_str());
          return true;
        });
    fixpoint_srv_ = nh.advertiseService<std_srvs::Trigger::Request, std_srvs::Trigger::Response>(
        "estimator/lock_scale_fixpoint", [this](std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
          Lock lock(mutex_);
          res.success = estimator_->lockScaleFixpoint();
          res.message = res.success ? "scale fixpoint locked at the latest visual pose's camera position"
                                    : "no visual pose accepted yet: nothing to lock";
          return true;
        });

    state_every_ = std::max(1, static_cast<int>(std::lround(params_.publish_rate / params_.state_rate)));
    path_every_ = std::max(1, static_cast<int>(std::lround(params_.publish_rate / params_.path_rate)));
    path_.header.frame_id = params_.map_frame;
    odometry_path_.header.frame_id = params_.map_frame;
    // diagnostics (~diagnostic_period, 1 s), named after this nodelet, not the manager; only the timer's thread
    // touches the updater and the state it reads.
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("none");
    updater_->add("State", [this](diagnostic_updater::DiagnosticStatusWrapper& stat) {
      diagnoseEstimator(last_state_.get(), stat);
    });
    timer_ = nh.createTimer(ros::Duration(1.0 / params_.publish_rate), [this](const ros::TimerEvent&) { publish(); });
    if (!params_.delay_compensation) {
      NODELET_WARN("StateEstimator: ~delay_compensation is off: measurements are fused at their arrival, nothing is "
                   "predicted ahead (for comparison only)");
    }
    NODELET_INFO("StateEstimator: c1..c8 = %.3g %.3g %.3g %.3g %.3g %.3g %.3g %.3g, delays navdata %.0f ms, video "
                 "%.0f ms, control %.0f ms%s", params_.core.model.c1, params_.core.model.c2, params_.core.model.c3,
                 params_.core.model.c4, params_.core.model.c5, params_.core.model.c6, params_.core.model.c7,
                 params_.core.model.c8, 1e3 * params_.core.delays.navdata, 1e3 * params_.core.delays.video,
                 1e3 * params_.core.delays.control,
                 params_.core.delays.adapt_from_round_trip ? " (+ round trip)" : "");
  }

  // The timer: the prediction every tick, the state, odometry and tf every state_every_ ticks, the paths every
  // path_every_. Messages are built under the lock and published after it.
  void publish() {
    const ros::Time now = ros::Time::now();
    auto predicted = boost::make_shared<nav_msgs::Odometry>();
    boost::shared_ptr<FilterState> state;
    boost::shared_ptr<nav_msgs::Odometry> odometry;
    std::vector<geometry_msgs::TransformStamped> transforms;
    bool paths = false;
    ++tick_;
    {
      Lock lock(mutex_);
      const est::EstimateSnapshot estimate = estimator_->estimate();
      if (!estimate.valid) {
        updater_->update();  // "no estimate yet"
        return;
      }
      // Without navdata the prediction would be flown blind on the commands alone: stop it, so that the
      // autopilot's stale-state timeout hands the drone to the firmware's hover (docs/estimator.md).
      const bool navdata_stale = !last_navdata_arrival_.isZero() && now >= last_navdata_arrival_ &&
                                 (now - last_navdata_arrival_).toSec() > params_.navdata_timeout;
      if (navdata_stale != navdata_stale_) {
        navdata_stale_ = navdata_stale;
        diagnostics_due_ = true;
        if (navdata_stale) {
          NODELET_WARN("StateEstimator: no navdata for %.0f ms: estimator/predicted stops until navdata returns",
                       1e3 * params_.navdata_timeout);
        } else {
          NODELET_INFO("StateEstimator: navdata is back: estimator/predicted resumes");
        }
      }
      if (navdata_stale) {
        predicted.reset();
      } else {
        toOdometry(estimator_->predictAhead(now.toSec()), params_.map_frame, params_.base_frame, *predicted);
      }
      if (tick_ % state_every_ == 0) {
        state = boost::make_shared<FilterState>();
        toFilterState(*estimator_, params_.map_frame, *state);
        state->navdata_stale = navdata_stale;
        state->last_visual_capture = last_visual_capture_;
        state->last_visual_fused = last_visual_fused_;
        odometry = boost::make_shared<nav_msgs::Odometry>();
        toOdometry(estimate, params_.map_frame, params_.base_frame, *odometry);
        core::DeadReckoningOutput dr;
        if (params_.publish_tf && estimator_->odometryAt(estimate.time, dr)) {
          // REP 105: odom -> base_link is the continuous navdata dead reckoning, map -> odom what the filter
          // adds to it, so that map -> base_link is the estimate.
          const ros::Time stamp(std::max(0.0, estimate.time));
          const Eigen::Isometry3d map_base = isometry(estimate.x.head<3>(), estimate.x[est::kRoll],
                                                      estimate.x[est::kPitch], estimate.x[est::kYaw]);
          const Eigen::Isometry3d odom_base = isometry(Eigen::Vector3d(dr.x, dr.y, dr.z), dr.roll, dr.pitch, dr.yaw);
          transforms.push_back(toTransform(map_base * odom_base.inverse(), stamp, params_.map_frame,
                                           params_.odom_frame));
          transforms.push_back(toTransform(odom_base, stamp, params_.odom_frame, params_.base_frame));
        }
        warnAboutRejections(estimator_->counters());
      }
      if (tick_ % path_every_ == 0) {
        paths = true;
        appendPose(path_, toPose(estimate, params_.map_frame));
        if (estimator_->haveOdometry()) {
          // The odometry-only path in map, aligned where dead reckoning started (the paper's drift comparison).
          const core::DeadReckoningOutput& dr = estimator_->odometry();
          const double a = estimator_->odometryAlignmentYaw();
          const Eigen::Vector3d p = est::yawRotation(a) * Eigen::Vector3d(dr.x, dr.y, 0.0) +
                                    estimator_->odometryAlignmentTranslation() + Eigen::Vector3d(0.0, 0.0, dr.z);
          est::EstimateSnapshot pose;
          pose.time = estimator_->odometryTime();
          pose.x.head<3>() = p;
          pose.x[est::kRoll] = dr.roll;
          pose.x[est::kPitch] = dr.pitch;
          pose.x[est::kYaw] = est::wrapAngle(dr.yaw + a);
          appendPose(odometry_path_, toPose(pose, params_.map_frame));
        }
      }
    }
    if (predicted) predicted_pub_.publish(predicted);
    if (state) {
      state_pub_.publish(state);
      last_state_ = state;
    }
    if (state && diagnostics_due_) {
      updater_->force_update();  // a change of the stale flag is announced with the state that shows it
      diagnostics_due_ = false;
    } else {
      updater_->update();
    }
    if (odometry) odometry_pub_.publish(odometry);
    if (!transforms.empty()) tf_->sendTransform(transforms);
    if (paths) {
      // Paths are copied per publication (they grow): only when someone looks.
      if (path_pub_.getNumSubscribers() > 0) path_pub_.publish(path_);
      if (odometry_path_pub_.getNumSubscribers() > 0) odometry_path_pub_.publish(odometry_path_);
    }
  }

  void appendPose(nav_msgs::Path& path, const geometry_msgs::PoseStamped& pose) {
    path.header.stamp = pose.header.stamp;
    path.poses.push_back(pose);
    if (static_cast<int>(path.poses.size()) > params_.path_length) path.poses.erase(path.poses.begin());
  }

  // Rejected input is reported loudly (throttled), naming the counter and what to check.
  void warnAboutRejections(const est::EstimatorCounters& c) {
    const ros::WallTime now = ros::WallTime::now();
    if ((now - last_warning_).toSec() < params_.warn_period) return;
    const std::uint64_t too_old = c.navdata_too_old + c.visual_too_old + c.commands_too_old;
    const std::uint64_t invalid = c.navdata_invalid + c.visual_invalid + c.commands_invalid;
    const std::uint64_t jumps = c.time_jumps;
    if (too_old > warned_too_old_) {
      NODELET_WARN("StateEstimator: %lu inputs older than the %.1f s buffer rejected since the last report (navdata "
                   "%lu, visual %lu, commands %lu in total): stamps late by more than the buffer, or delays too large",
                   static_cast<unsigned long>(too_old - warned_too_old_), params_.core.buffer_duration,
                   static_cast<unsigned long>(c.navdata_too_old), static_cast<unsigned long>(c.visual_too_old),
                   static_cast<unsigned long>(c.commands_too_old));
      last_warning_ = now;
    }
    if (invalid > warned_invalid_) {
      NODELET_WARN("StateEstimator: %lu non-finite or out-of-range inputs rejected since the last report (navdata "
                   "%lu, visual %lu, commands %lu in total)",
                   static_cast<unsigned long>(invalid - warned_invalid_), static_cast<unsigned long>(c.navdata_invalid),
                   static_cast<unsigned long>(c.visual_invalid), static_cast<unsigned long>(c.commands_invalid));
      last_warning_ = now;
    }
    if (jumps > warned_jumps_) {
      NODELET_WARN("StateEstimator: %lu inputs stamped more than %.1f s ahead rejected (%lu clock resets)",
                   static_cast<unsigned long>(jumps - warned_jumps_), params_.core.max_time_jump,
                   static_cast<unsigned long>(c.clock_resets));
      last_warning_ = now;
    }
    warned_too_old_ = too_old;
    warned_invalid_ = invalid;
    warned_jumps_ = jumps;
  }

  EstimatorParameters params_;
  std::mutex mutex_;  // guards estimator_, the paths, the warning counters and the navdata arrival
  ros::Time last_navdata_arrival_;  // ROS time of the latest ardrone/navdata message (zero: none yet)
  bool navdata_stale_ = false;
  std::unique_ptr<est::StateEstimator> estimator_;
  boost::recursive_mutex reconfigure_mutex_;  // the server's own: updateConfig() from onInit cannot deadlock
  std::unique_ptr<dynamic_reconfigure::Server<StateEstimatorConfig>> reconfigure_;
  ros::Publisher state_pub_, odometry_pub_, predicted_pub_, path_pub_, odometry_path_pub_;
  std::unique_ptr<tf2_ros::TransformBroadcaster> tf_;
  std::unique_ptr<tf2_ros::StaticTransformBroadcaster> static_tf_;
  ros::Subscriber navdata_sub_, cmd_sub_, pose_sub_, tracker_sub_, link_sub_;
  ros::ServiceServer reset_srv_, fixpoint_srv_;
  ros::Timer timer_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  boost::shared_ptr<const FilterState> last_state_;  // the latest estimator/state, for the diagnostics
  bool diagnostics_due_ = false;  // the stale flag changed: publish the diagnostics with the next state
  std::uint64_t tick_ = 0;  // only the timer's thread touches it
  int state_every_ = 1, path_every_ = 1;
  ros::Time last_visual_capture_, last_visual_fused_;  // the newest visual pose fused: its stamp, when
  nav_msgs::Path path_, odometry_path_;
  ros::WallTime last_warning_;
  std::uint64_t warned_too_old_ = 0, warned_invalid_ = 0, warned_jumps_ = 0;
};

}  // namespace ardrone_nav

PLUGINLIB_EXPORT_CLASS(ardrone_nav::StateEstimatorNodelet, nodelet::Nodelet)
