// ardrone_nav/Autopilot: the flight language and the position controller in ROS. Wiring only: the parameters are
// read and validated by readAutopilotParameters(), everything else is core::Autopilot's (plan/autopilot.h), whose
// methods are called under one lock from every callback (the manager may run them on several threads). Tracker
// and estimator services are called by the ServiceWorker's own thread. Topics, services, parameters:
// docs/autopilot.md.
#include <memory>
#include <mutex>

#include <boost/make_shared.hpp>

#include <diagnostic_updater/diagnostic_updater.h>
#include <dynamic_reconfigure/server.h>
#include <nav_msgs/Odometry.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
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
#include "ardrone_nav/core/plan/parser.h"
#include "ardrone_nav/ros/autopilot_ros.h"

namespace ardrone_nav {

class AutopilotNodelet : public nodelet::Nodelet {
 public:
  ~AutopilotNodelet() override {
    // Nothing new comes in, then the worker (which reports into the autopilot) is joined, then the rest goes.
    control_timer_.stop();
    status_timer_.stop();
    for (ros::Subscriber* s : {&state_sub_, &navdata_sub_, &link_sub_, &tracker_sub_}) s->shutdown();
    plan_timer_.stop();
    for (ros::ServiceServer& s : services_) s.shutdown();
    worker_.reset();
  }

 private:
  using Lock = std::lock_guard<std::mutex>;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    try {
      params_ = readAutopilotParameters(pnh);
    } catch (const std::exception& e) {
      NODELET_FATAL("%s", e.what());
      throw;  // the manager reports the load as failed: no autopilot with a bad configuration
    }
    worker_ = std::make_unique<ServiceWorker>(nh, params_.service_check_period,
                                              [this](core::Severity s, const std::string& text) {
                                                Lock lock(mutex_);
                                                if (autopilot_) autopilot_->report(s, text);
                                              });
    {
      Lock lock(mutex_);  // the worker's thread may already be reporting
      autopilot_ = std::make_unique<core::Autopilot>(params_.core, worker_.get());
    }
    if (!params_.plan.empty()) {
      // A plan with autoInit needs the tracker's services, and the launch file loads the tracker into the manager
      // at the same time as this nodelet: its services may not exist yet. Such a plan is checked now (a bad plan
      // still fails the load) and loaded as soon as the ServiceWorker sees the tracker (planLoadTick).
      const core::PlanResult parsed = core::parsePlanFile(autopilot_->planPath(params_.plan));
      bool wants_tracker = false;
      if (parsed) {
        for (const core::Command& c : parsed.value().commands) wants_tracker = wants_tracker || core::needsTracker(c.type);
      }
      if (parsed && wants_tracker && !worker_->trackerAvailable()) {
        plan_wait_deadline_ = ros::WallTime::now() + ros::WallDuration(kPlanTrackerWait);
        plan_timer_ = nh.createWallTimer(ros::WallDuration(0.2), [this](const ros::WallTimerEvent&) { planLoadTick(); });
        NODELET_INFO("~plan %s needs the visual tracker: loaded once its services exist (up to %.0f s)",
                     params_.plan.c_str(), kPlanTrackerWait);
      } else {
        core::Reply r;
        {
          Lock lock(mutex_);
          r = autopilot_->loadPlanFile(params_.plan, false, ros::Time::now().toSec());
        }
        if (!r.success) {
          NODELET_FATAL("~plan %s: %s", params_.plan.c_str(), r.message.c_str());
          throw std::runtime_error("~plan is not a valid plan");
        }
      }
    }

    cmd_vel_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 1);
    takeoff_pub_ = nh.advertise<std_msgs::Empty>("ardrone/takeoff", 1);
    land_pub_ = nh.advertise<std_msgs::Empty>("ardrone/land", 1);
    status_pub_ = nh.advertise<AutopilotStatus>("autopilot/status", 1);
    target_pub_ = nh.advertise<visualization_msgs::Marker>("autopilot/target", 2);

    // Queue 1 and no Nagle on the predicted state: only the newest one is worth controlling on.
    state_sub_ = nh.subscribe<nav_msgs::Odometry>(
        "estimator/predicted", 1,
        [this](const nav_msgs::Odometry::ConstPtr& m) {
          const core::DroneState s = droneStateFromOdometry(*m);
          Lock lock(mutex_);
          autopilot_->onState(s, ros::Time::now().toSec());
        },
        ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
    navdata_sub_ = nh.subscribe<Navdata>("ardrone/navdata", 1, [this](const Navdata::ConstPtr& m) {
      Lock lock(mutex_);
      autopilot_->onFlightState(flightStateFromNavdata(*m));
      autopilot_->onBattery(m->batteryPercent, ros::Time::now().toSec());
    });
    link_sub_ = nh.subscribe<LinkStatus>("ardrone/link_status", 1, [this](const LinkStatus::ConstPtr& m) {
      Lock lock(mutex_);
      autopilot_->onLink(linkStatusFromMessage(*m));
    });
    // The tracker's state drives autoInit (initializing after the first keyframe, good after the second); whether a
    // tracker runs at all is the ServiceWorker's check of its services.
    tracker_sub_ = nh.subscribe<TrackerState>("tracker/state", 5, [this](const TrackerState::ConstPtr& m) {
      const core::TrackerState state = trackerStateFromMessage(m->state);
      Lock lock(mutex_);
      autopilot_->onTrackerState(state, ros::Time::now().toSec());
    });

    services_.push_back(nh.advertiseService<AutopilotCommand::Request, AutopilotCommand::Response>(
        "autopilot/command", [this](AutopilotCommand::Request& req, AutopilotCommand::Response& res) {
          return answer(res, [&](double now) { return autopilot_->command(req.lines, now); });
        }));
    services_.push_back(nh.advertiseService<LoadPlan::Request, LoadPlan::Response>(
        "autopilot/load_plan", [this](LoadPlan::Request& req, LoadPlan::Response& res) {
          if (req.path.empty() == req.text.empty()) {
            res.success = false;
            res.message = "give exactly one of path and text";
            return true;
          }
          return answer(res, [&](double now) {
            return req.path.empty() ? autopilot_->loadPlanText(req.text, req.append, now)
                                    : autopilot_->loadPlanFile(req.path, req.append, now);
          });
        }));
    services_.push_back(nh.advertiseService<Goto::Request, Goto::Response>(
        "autopilot/goto", [this](Goto::Request& req, Goto::Response& res) {
          return answer(res, [&](double now) {
            return autopilot_->gotoMap({req.x, req.y, req.z, req.yaw}, req.append, now);
          });
        }));
    trigger("autopilot/start", &core::Autopilot::start);
    trigger("autopilot/stop", &core::Autopilot::stop);
    trigger("autopilot/clear", &core::Autopilot::clear);
    trigger("autopilot/takeoff", &core::Autopilot::takeoff);
    trigger("autopilot/land", &core::Autopilot::land);
    trigger("autopilot/hover", &core::Autopilot::hover);

    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<AutopilotConfig>>(reconfigure_mutex_, pnh);
    reconfigure_->setCallback([this](AutopilotConfig& config, std::uint32_t) {
      Lock lock(mutex_);
      autopilot_->setGains(gainsFromConfig(config));
    });

    control_timer_ = nh.createTimer(ros::Duration(1.0 / params_.rate), [this](const ros::TimerEvent&) { tick(); });
    // diagnostics (~diagnostic_period, 1 s), named after this nodelet; the status timer's thread alone uses them.
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("none");
    updater_->add("Autopilot", [this](diagnostic_updater::DiagnosticStatusWrapper& stat) {
      diagnoseAutopilot(last_status_, stat);
    });
    status_timer_ = nh.createTimer(ros::Duration(1.0 / params_.status_rate),
                                   [this](const ros::TimerEvent&) { publishStatus(); });
    NODELET_INFO("autopilot ready (stopped): %.0f Hz, state timeout %.0f ms, geofence %s",
                 params_.rate, 1e3 * params_.core.safety.state_timeout,
                 params_.core.safety.geofence.describe().c_str());
  }

  /// A request to the core under the lock; the reply becomes the response (and the log line).
  template <typename Response, typename F>
  bool answer(Response& res, F request) {
    core::Reply r;
    {
      Lock lock(mutex_);
      r = request(ros::Time::now().toSec());
    }
    res.success = r.success;
    res.message = r.message;
    if (!r.success) NODELET_WARN("refused: %s", r.message.c_str());
    return true;
  }

  void trigger(const std::string& name, core::Reply (core::Autopilot::*method)(double)) {
    services_.push_back(nh().advertiseService<std_srvs::Trigger::Request, std_srvs::Trigger::Response>(
        name, [this, method](std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
          return answer(res, [&](double now) { return (autopilot_.get()->*method)(now); });
        }));
  }

  ros::NodeHandle& nh() { return getNodeHandle(); }

  /// The deferred ~plan: loaded when the tracker's services exist, refused (logged, no plan) after kPlanTrackerWait.
  void planLoadTick() {
    const bool available = worker_->trackerAvailable();
    if (!available && ros::WallTime::now() < plan_wait_deadline_) return;
    plan_timer_.stop();
    core::Reply r;
    {
      Lock lock(mutex_);
      r = autopilot_->loadPlanFile(params_.plan, false, ros::Time::now().toSec());
    }
    if (r.success) {
      NODELET_INFO("~plan %s loaded: %s", params_.plan.c_str(), r.message.c_str());
    } else {
      NODELET_ERROR("~plan %s not loaded after %.0f s: %s", params_.plan.c_str(), kPlanTrackerWait, r.message.c_str());
    }
  }

  void tick() {
    core::AutopilotOutput out;
    {
      Lock lock(mutex_);
      out = autopilot_->tick(ros::Time::now().toSec());
    }
    for (const core::PlanEvent& e : out.events) {
      switch (e.severity) {
        case core::Severity::Info: NODELET_INFO("%s", e.text.c_str()); break;
        case core::Severity::Warning: NODELET_WARN("%s", e.text.c_str()); break;
        case core::Severity::Error: NODELET_ERROR("%s", e.text.c_str()); break;
      }
    }
    for (core::ActionType a : out.actions) {
      if (a == core::ActionType::Takeoff) {
        takeoff_pub_.publish(std_msgs::Empty());
      } else if (a == core::ActionType::Land) {
        land_pub_.publish(std_msgs::Empty());
      } else {
        worker_->call(a);
      }
    }
    if (out.publish) cmd_vel_pub_.publish(boost::make_shared<geometry_msgs::Twist>(toTwist(out.command)));
  }

  void publishStatus() {
    core::AutopilotStatus s;
    {
      Lock lock(mutex_);
      s = autopilot_->status(ros::Time::now().toSec());
    }
    const ros::Time stamp = ros::Time::now();
    auto m = boost::make_shared<AutopilotStatus>();
    m->header.stamp = stamp;
    m->header.frame_id = params_.map_frame;
    toMessage(s, m.get());
    // A fallback that starts or ends is announced at once, not at the next diagnostics period.
    const bool fallbacks_changed = m->fallbacks != last_status_.fallbacks;
    last_status_ = *m;
    if (fallbacks_changed) {
      updater_->force_update();
    } else {
      updater_->update();
    }
    if (status_pub_.getNumSubscribers() > 0) status_pub_.publish(m);
    if (target_pub_.getNumSubscribers() > 0) {
      for (const auto& marker : targetMarkers(s, params_.map_frame, stamp)) target_pub_.publish(marker);
    }
  }

  AutopilotParameters params_;
  std::mutex mutex_;  // guards autopilot_: timers, subscribers, services and the worker all reach it
  std::unique_ptr<ServiceWorker> worker_;
  std::unique_ptr<core::Autopilot> autopilot_;
  ros::Publisher cmd_vel_pub_, takeoff_pub_, land_pub_, status_pub_, target_pub_;
  ros::Subscriber state_sub_, navdata_sub_, link_sub_, tracker_sub_;
  std::vector<ros::ServiceServer> services_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<AutopilotConfig>> reconfigure_;
  ros::Timer control_timer_, status_timer_;
  static constexpr double kPlanTrackerWait = 30.0;  ///< s (wall) a ~plan with autoInit waits for the tracker
  ros::WallTimer plan_timer_;
  ros::WallTime plan_wait_deadline_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  AutopilotStatus last_status_;  // the latest autopilot/status, for the diagnostics (status timer only)
};

}  // namespace ardrone_nav

PLUGINLIB_EXPORT_CLASS(ardrone_nav::AutopilotNodelet, nodelet::Nodelet)
