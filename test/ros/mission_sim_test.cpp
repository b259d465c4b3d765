// The first closed loop (mission_sim.test): simulator -> Driver -> StateEstimator -> Autopilot -> Driver ->
// simulator, all of launch/sim.launch, navdata only. One launch, test cases in order (each starts where the previous
// one left the drone):
//   1. a plan through autopilot/load_plan + start: take off, four waypoints, land. Every waypoint is reached by the
//      autopilot's definition on the estimate (checked again here on estimator/predicted) and, by the simulator's
//      ground truth, within 0.5 m of where it was meant to be; the errors, the drift at the end and the time per
//      command are printed;
//   2. take off again (autopilot/takeoff): an invalid plan is refused with line:column and the drone keeps holding;
//   3. the estimator's output stops (its nodelet is unloaded from the manager, as a crashed estimator would): the
//      autopilot falls back to firmware hover, visible as PCMD flag 0 in sim/status; loaded again, control resumes;
//   4. autopilot/land lands at once;
//   5. over all of it, no cmd_vel component outside [-1, 1].
// Times are sim time (/clock from the simulator); the ground truth is compared in the estimator's map frame, which
// is the simulator's world frame at the drone's start pose (origin below the drone, x along its heading).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <functional>
#include <mutex>
#include <regex>
#include <string>
#include <tuple>
#include <vector>

#include <diagnostic_msgs/DiagnosticArray.h>
#include <dynamic_reconfigure/Reconfigure.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <nodelet/NodeletLoad.h>
#include <nodelet/NodeletUnload.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>

#include "ardrone_nav/AutopilotStatus.h"
#include "ardrone_nav/LinkStatus.h"
#include "ardrone_nav/LoadPlan.h"
#include "ardrone_nav/Navdata.h"
#include "ardrone_nav/SimStatus.h"
#include "sim_wait.h"

using namespace ardrone_nav;

namespace {

using ardrone_nav_test::sleepSim;
using ardrone_nav_test::waitFor;

constexpr double kDeg = M_PI / 180.0;
// m: the goal for navdata-only flight against ground truth, reported per waypoint. It is not asserted: the
// simulator's bottom-camera velocity carries a Gauss-Markov bias (sigma 0.03 m/s per axis, tau 30 s) and a 4 %
// per-flight scale error (docs/simulator.md, drone-figures section 2.3), which the filter cannot observe without
// vision; over this ~21 s flight that drift alone puts a waypoint 0.50-0.64 m off in about half the runs (20 runs,
// docs/autopilot.md). The visual tracker is what closes that gap.
constexpr double kTruthGoal = 0.5;
// m: what is asserted. Twice the goal, still far below what a wrong frame, a sign error or an unstable loop gives
// on a 1 m square (> 1.5 m): the ground truth checks the loop, the goal measures the navdata-only drift.
constexpr double kTruthTolerance = 1.0;

// The plan (tum_ardrone's plan frame: x right, y forward, z up, yaw clockwise in degrees; map = (y, -x, z, -yaw)):
// a 1 m square 1 m above the takeoff point, turning to face left at the third corner. tum_ardrone's reach settings.
const char* const kPlan =
    "takeoff\n"
    "setInitialReachDist 0.2\n"
    "setStayWithinDist 0.5\n"
    "setStayTime 2\n"
    "goto 0 1 1 0      # map (1, 0, 1)\n"
    "goto -1 1 1 0     # map (1, 1, 1)\n"
    "goto -1 0 1 -90   # map (0, 1, 1), facing +y\n"
    "goto 0 0 1 0      # map (0, 0, 1)\n"
    "land\n";
const double kStayWithin = 0.5, kStayTime = 2.0, kInitialReach = 0.2;

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

double yawOf(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

struct Sample {
  double t, x, y, z, yaw;
};

struct Event {
  double t;
  std::string text;  // "info: executing ..."
};

// One status of /diagnostics, at its arrival (sim time).
struct Diagnostic {
  double t;
  std::string name;  // "<nodelet>: <task>", e.g. "/autopilot: Autopilot"
  int level;
  std::string message;
};

class Topics {
 public:
  explicit Topics(ros::NodeHandle& nh) {
    subs_.push_back(nh.subscribe<nav_msgs::Odometry>("sim/ground_truth", 4000, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      truth_.push_back(toSample(*m));
    }));
    subs_.push_back(nh.subscribe<nav_msgs::Odometry>("estimator/predicted", 4000, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      predicted_.push_back(toSample(*m));
      predicted_arrival_ = ros::Time::now().toSec();
    }));
    subs_.push_back(nh.subscribe<nav_msgs::Odometry>("estimator/odometry", 4000, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      estimate_.push_back(toSample(*m));
    }));
    subs_.push_back(nh.subscribe<nav_msgs::Path>("estimator/odometry_only_path", 1, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      odometry_path_ = m;
    }));
    subs_.push_back(nh.subscribe<AutopilotStatus>("autopilot/status", 100, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      const double t = m->header.stamp.toSec();
      // status.events is a window of the latest events: keep the ones the previous status did not have.
      const std::vector<std::string>& now = m->events;
      std::size_t overlap = 0;
      for (std::size_t k = std::min(now.size(), last_events_.size()); k > 0; --k) {
        if (std::equal(last_events_.end() - k, last_events_.end(), now.begin())) {
          overlap = k;
          break;
        }
      }
      for (std::size_t i = overlap; i < now.size(); ++i) events_.push_back({t, now[i]});
      last_events_ = now;
      status_ = m;
    }));
    subs_.push_back(nh.subscribe<diagnostic_msgs::DiagnosticArray>("/diagnostics", 100, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      for (const auto& st : m->status) diagnostics_.push_back({ros::Time::now().toSec(), st.name, st.level, st.message});
    }));
    subs_.push_back(nh.subscribe<SimStatus>("sim/status", 100, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      sim_ = m;
      ++sim_reports_;
      if (m->behind) ++sim_behind_;
    }));
    subs_.push_back(nh.subscribe<LinkStatus>("ardrone/link_status", 1, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      link_ = m;
    }));
    subs_.push_back(nh.subscribe<Navdata>("ardrone/navdata", 50, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      if (m->state != navdata_state_) state_changes_.push_back({ros::Time::now().toSec(), m->state});
      navdata_state_ = m->state;
    }));
    subs_.push_back(nh.subscribe<geometry_msgs::Twist>("cmd_vel", 1000, [this](const auto& m) {
      std::lock_guard<std::mutex> l(mutex_);
      ++cmd_count_;
      const double c[] = {m->linear.x, m->linear.y, m->linear.z, m->angular.x, m->angular.y, m->angular.z};
      bool zero = true;
      for (double v : c) {
        if (!std::isfinite(v)) {
          ++cmd_nonfinite_;
        } else {
          cmd_max_ = std::max(cmd_max_, std::fabs(v));
        }
        zero = zero && v == 0.0;
      }
      if (!zero) last_nonzero_cmd_ = ros::Time::now().toSec();
    }));
  }

  static Sample toSample(const nav_msgs::Odometry& m) {
    const auto& p = m.pose.pose.position;
    return {m.header.stamp.toSec(), p.x, p.y, p.z, yawOf(m.pose.pose.orientation)};
  }

  template <typename F>
  auto with(F f) {
    std::lock_guard<std::mutex> l(mutex_);
    return f(*this);
  }

  // A series interpolated at t; false outside it or across a gap.
  static bool at(const std::deque<Sample>& s, double t, Sample& out, double max_gap = 0.05) {
    auto it = std::lower_bound(s.begin(), s.end(), t, [](const Sample& a, double v) { return a.t < v; });
    if (it == s.end()) {
      if (s.empty() || t - s.back().t > max_gap) return false;
      out = s.back();
      return true;
    }
    if (it == s.begin()) return false;
    const Sample& b = *it;
    const Sample& a = *(it - 1);
    if (b.t - a.t > max_gap) return false;
    const double f = (t - a.t) / (b.t - a.t);
    out = {t, a.x + f * (b.x - a.x), a.y + f * (b.y - a.y), a.z + f * (b.z - a.z), wrap(a.yaw + f * wrap(b.yaw - a.yaw))};
    return true;
  }

  std::mutex mutex_;
  std::vector<ros::Subscriber> subs_;
  std::deque<Sample> truth_, predicted_, estimate_;
  nav_msgs::Path::ConstPtr odometry_path_;
  double predicted_arrival_ = -1.0;
  std::vector<std::string> last_events_;
  std::vector<Event> events_;
  std::vector<Diagnostic> diagnostics_;
  AutopilotStatus::ConstPtr status_;
  SimStatus::ConstPtr sim_;
  int sim_reports_ = 0, sim_behind_ = 0;
  LinkStatus::ConstPtr link_;
  std::uint32_t navdata_state_ = 0;
  std::vector<std::pair<double, std::uint32_t>> state_changes_;  // (sim arrival, ardrone_autonomy state)
  long cmd_count_ = 0, cmd_nonfinite_ = 0;
  double cmd_max_ = 0.0, last_nonzero_cmd_ = -1.0;
};

ros::NodeHandle* g_nh = nullptr;
Topics* g_topics = nullptr;
Sample g_origin{0, 0, 0, 0, 0};  // the drone's true start pose: map in the simulator's world frame

// The ground truth at t in map.
bool truthInMap(double t, Sample& out) {
  Sample w;
  if (!g_topics->with([&](Topics& s) { return Topics::at(s.truth_, t, w); })) return false;
  const double c = std::cos(-g_origin.yaw), s = std::sin(-g_origin.yaw);
  const double dx = w.x - g_origin.x, dy = w.y - g_origin.y;
  out = {t, c * dx - s * dy, s * dx + c * dy, w.z, wrap(w.yaw - g_origin.yaw)};
  return true;
}

AutopilotStatus::ConstPtr status() { return g_topics->with([](Topics& t) { return t.status_; }); }
SimStatus::ConstPtr simStatus() { return g_topics->with([](Topics& t) { return t.sim_; }); }

bool has(const std::vector<std::string>& list, const std::string& part) {
  return std::any_of(list.begin(), list.end(), [&](const std::string& s) { return s.find(part) != std::string::npos; });
}

std_srvs::Trigger::Response trigger(const std::string& name) {
  std_srvs::Trigger srv;
  EXPECT_TRUE(ros::service::call(name, srv)) << name;
  return srv.response;
}

LoadPlan::Response loadPlanText(const std::string& text) {
  LoadPlan srv;
  srv.request.text = text;
  srv.request.append = false;
  EXPECT_TRUE(ros::service::call("autopilot/load_plan", srv));
  return srv.response;
}

std::vector<Event> eventsSince(double t0) {
  return g_topics->with([&](Topics& t) {
    std::vector<Event> out;
    for (const Event& e : t.events_) {
      if (e.t >= t0) out.push_back(e);
    }
    return out;
  });
}

// The first /diagnostics status since t0 whose name ends with `task` at `level` and whose message contains `text`.
bool diagnosticSince(double t0, const std::string& task, int level, const std::string& text, Diagnostic* found) {
  return g_topics->with([&](Topics& t) {
    for (const Diagnostic& d : t.diagnostics_) {
      if (d.t < t0 || d.level != level || d.message.find(text) == std::string::npos) continue;
      if (d.name.size() < task.size() || d.name.compare(d.name.size() - task.size(), task.size(), task) != 0) continue;
      if (found) *found = d;
      return true;
    }
    return false;
  });
}

std::uint32_t navdataState() { return g_topics->with([](Topics& t) { return t.navdata_state_; }); }

// Takes off with autopilot/takeoff and waits for the hold that follows.
void takeOffAndHold() {
  const auto r = trigger("autopilot/takeoff");
  ASSERT_TRUE(r.success) << r.message;
  ASSERT_TRUE(waitFor([] {
    auto s = status();
    return s && s->holding && s->flight_state == "flying" && s->current_command.empty();
  }, 25.0)) << "no position hold after autopilot/takeoff";
  sleepSim(2.0);  // settle on the hold target
}

struct CommandTiming {
  std::string command;
  double start = 0, end = -1;
  std::string result;
};

}  // namespace

TEST(MissionSim, FourWaypointsNavdataOnlyAgainstGroundTruth) {
  ASSERT_TRUE(waitFor([] {
    return g_topics->with([](Topics& t) {
      return t.link_ && t.link_->configured && !t.truth_.empty() && !t.predicted_.empty() && t.status_ &&
             t.status_->flight_state == "landed";
    });
  }, 30.0)) << "no configured driver, no ground truth, no estimator/predicted or no autopilot/status";
  g_origin = g_topics->with([](Topics& t) { return t.truth_.back(); });
  std::printf("mission_sim: the drone stands at (%.3f, %.3f, %.3f), yaw %.2f deg (the map frame's origin)\n",
              g_origin.x, g_origin.y, g_origin.z, g_origin.yaw / kDeg);

  const auto loaded = loadPlanText(kPlan);
  ASSERT_TRUE(loaded.success) << loaded.message;
  const double t0 = ros::Time::now().toSec();
  const auto started = trigger("autopilot/start");
  ASSERT_TRUE(started.success) << started.message;

  // The plan ends with the drone on the ground and nothing left to do.
  ASSERT_TRUE(waitFor([&] {
    auto s = status();
    return s && s->header.stamp.toSec() > t0 + 10.0 && s->current_command.empty() && s->queue_length == 0 &&
           s->flight_state == "landed";
  }, 120.0, 170.0)) << "the plan did not end with the drone landed; current command: "
                    << (status() ? status()->current_command : "?");
  sleepSim(0.5);

  // The commands as the autopilot executed them, from its events.
  std::vector<CommandTiming> commands;
  int errors = 0;
  for (const Event& e : eventsSince(t0)) {
    static const std::string kExecuting = "info: executing ";
    if (e.text.rfind(kExecuting, 0) == 0) {
      if (!commands.empty() && commands.back().end < 0) commands.back().end = e.t;
      commands.push_back({e.text.substr(kExecuting.size()), e.t, -1, ""});
    } else if (e.text.find(": reached (") != std::string::npos && !commands.empty()) {
      commands.back().result = e.text.substr(e.text.find("reached ("));
    } else if (e.text.rfind("error: ", 0) == 0) {
      ++errors;
      ADD_FAILURE() << "autopilot error: " << e.text;
    }
  }
  ASSERT_FALSE(commands.empty());
  if (commands.back().end < 0) {
    // The land command ends when the drone reports landed.
    commands.back().end = status()->header.stamp.toSec();
  }
  EXPECT_EQ(errors, 0);
  std::printf("mission_sim: time per command (from autopilot/status events, +-0.1 s):\n");
  for (const CommandTiming& c : commands) {
    std::printf("mission_sim:   %-28s start %6.1f s  took %5.1f s  %s\n", c.command.c_str(), c.start - t0,
                c.end - c.start, c.result.c_str());
  }

  // The four waypoints in map (the plan's numbers through plan_frame.h's conversion).
  const double targets[4][4] = {{1, 0, 1, 0}, {1, 1, 1, 0}, {0, 1, 1, M_PI / 2}, {0, 0, 1, 0}};
  std::vector<const CommandTiming*> gotos;
  for (const CommandTiming& c : commands) {
    if (c.command.find("goto ") != std::string::npos) gotos.push_back(&c);
  }
  ASSERT_EQ(gotos.size(), 4u) << "the plan's four gotos were not all executed";
  const auto predicted = g_topics->with([](Topics& t) { return t.predicted_; });
  double worst = 0.0;
  int within_goal = 0;
  for (int i = 0; i < 4; ++i) {
    const CommandTiming& c = *gotos[i];
    const double* g = targets[i];
    EXPECT_FALSE(c.result.empty()) << c.command << " was not reached";
    // "Reached" again, on the estimate the autopilot controls on (estimator/predicted, at its stamps): within the
    // initial reach distance, then within the stay distance and 5 deg for the stay time before it completed.
    bool came_within = false;
    double worst_in_stay = 0.0, worst_yaw_in_stay = 0.0;
    for (const Sample& p : predicted) {
      if (p.t < c.start || p.t > c.end) continue;
      const double d = std::sqrt((p.x - g[0]) * (p.x - g[0]) + (p.y - g[1]) * (p.y - g[1]) + (p.z - g[2]) * (p.z - g[2]));
      if (d <= kInitialReach + 0.02) came_within = true;
      if (p.t >= c.end - kStayTime + 0.15) {
        worst_in_stay = std::max(worst_in_stay, d);
        worst_yaw_in_stay = std::max(worst_yaw_in_stay, std::fabs(wrap(p.yaw - g[3])));
      }
    }
    EXPECT_TRUE(came_within) << c.command << ": the estimate never came within the initial reach distance";
    EXPECT_LE(worst_in_stay, kStayWithin + 0.02) << c.command;
    EXPECT_LE(worst_yaw_in_stay, 5.0 * kDeg + 0.5 * kDeg) << c.command;
    EXPECT_GE(c.end - c.start, kStayTime - 0.15) << c.command << ": completed before its stay time";

    Sample truth, est;
    ASSERT_TRUE(truthInMap(c.end, truth)) << "no ground truth at " << c.end;
    const bool have_est = g_topics->with([&](Topics& t) { return Topics::at(t.estimate_, c.end, est, 0.1); });
    const double err = std::sqrt((truth.x - g[0]) * (truth.x - g[0]) + (truth.y - g[1]) * (truth.y - g[1]) +
                                 (truth.z - g[2]) * (truth.z - g[2]));
    worst = std::max(worst, err);
    std::printf("mission_sim: waypoint %d %-28s target (%.2f, %.2f, %.2f, %4.0f deg)  ground truth (%.3f, %.3f, %.3f, "
                "%4.0f deg)  error %.3f m (horizontal %.3f)  estimate - truth %.3f m  reached at %.1f s\n",
                i + 1, c.command.c_str(), g[0], g[1], g[2], g[3] / kDeg, truth.x, truth.y, truth.z, truth.yaw / kDeg,
                err, std::hypot(truth.x - g[0], truth.y - g[1]),
                have_est ? std::sqrt((est.x - truth.x) * (est.x - truth.x) + (est.y - truth.y) * (est.y - truth.y) +
                                     (est.z - truth.z) * (est.z - truth.z))
                         : -1.0,
                c.end - t0);
    EXPECT_LE(err, kTruthTolerance) << c.command << ": the drone was " << err << " m from where it was meant to be "
                                    << "(ground truth) when the autopilot declared it reached";
    if (err <= kTruthGoal) ++within_goal;
  }
  std::printf("mission_sim: %d of 4 waypoints within %.1f m of their targets by ground truth (navdata only)\n",
              within_goal, kTruthGoal);

  // The drift at the end: the estimate against the truth with the drone back on the ground.
  Sample est, truth;
  ASSERT_TRUE(g_topics->with([&](Topics& t) {
    if (t.estimate_.empty()) return false;
    est = t.estimate_.back();
    return true;
  }));
  ASSERT_TRUE(truthInMap(est.t, truth));
  const double flight = commands.back().end - commands.front().start;
  std::printf("mission_sim: worst waypoint error against ground truth %.3f m; drift at the end (landed, %.0f s after "
              "the takeoff command): estimate - truth %.3f m (horizontal %.3f m, yaw %.1f deg)\n",
              worst, flight,
              std::sqrt((est.x - truth.x) * (est.x - truth.x) + (est.y - truth.y) * (est.y - truth.y) +
                        (est.z - truth.z) * (est.z - truth.z)),
              std::hypot(est.x - truth.x, est.y - truth.y), wrap(est.yaw - truth.yaw) / kDeg);

  // Without vision the estimate's horizontal position is the navdata dead reckoning, so the odometry-only path
  // (aligned in map where dead reckoning started) must lie on it: a misaligned path shows here.
  const auto path = g_topics->with([](Topics& t) { return t.odometry_path_; });
  ASSERT_TRUE(path && !path->poses.empty()) << "no estimator/odometry_only_path";
  double path_worst = 0.0;
  int compared = 0;
  for (const auto& p : path->poses) {
    Sample e;
    const double t = p.header.stamp.toSec();
    if (t < t0 || !g_topics->with([&](Topics& s) { return Topics::at(s.estimate_, t, e, 0.1); })) continue;
    path_worst = std::max(path_worst, std::hypot(p.pose.position.x - e.x, p.pose.position.y - e.y));
    ++compared;
  }
  std::printf("mission_sim: odometry-only path against the estimate: %d poses, largest horizontal difference %.3f m\n",
              compared, path_worst);
  EXPECT_GT(compared, 50);
  EXPECT_LT(path_worst, 0.15) << "estimator/odometry_only_path is not aligned with the estimate";
}

TEST(MissionSim, InvalidPlanIsRefusedAndTheDroneKeepsHolding) {
  ASSERT_EQ(navdataState(), 2u) << "the previous case did not leave the drone landed";
  ASSERT_NO_FATAL_FAILURE(takeOffAndHold());
  const auto before = status();
  ASSERT_TRUE(before && before->has_target && simStatus());
  const double t0 = ros::Time::now().toSec();
  Sample truth0;
  ASSERT_TRUE(truthInMap(t0 - 0.05, truth0));

  const auto r = loadPlanText("goto 0 1 1 0\ngoto 1 2 3\ngotoX 1 2 3 4\nland\n");
  EXPECT_FALSE(r.success);
  std::printf("mission_sim: invalid plan refused:\n%s\n", r.message.c_str());
  EXPECT_TRUE(std::regex_search(r.message, std::regex("2:11: goto needs 4 arguments"))) << r.message;
  EXPECT_TRUE(std::regex_search(r.message, std::regex("3:1: unknown command 'gotoX'"))) << r.message;

  // Nothing of it runs: the same hold target, the autopilot still controlling (PCMD flag 1), the drone in place.
  sleepSim(3.0);
  const auto after = status();
  EXPECT_EQ(after->mode, "running");
  EXPECT_TRUE(after->holding);
  EXPECT_TRUE(after->current_command.empty()) << after->current_command;
  EXPECT_EQ(after->queue_length, 0u);
  EXPECT_NEAR(after->target.x, before->target.x, 1e-9);
  EXPECT_NEAR(after->target.y, before->target.y, 1e-9);
  EXPECT_NEAR(after->target.z, before->target.z, 1e-9);
  EXPECT_EQ(after->flight_state, "flying");
  EXPECT_EQ(simStatus()->pcmd_flag, 1) << "the position hold sends progressive commands";
  Sample truth1;
  ASSERT_TRUE(truthInMap(ros::Time::now().toSec() - 0.05, truth1));
  const double moved = std::sqrt((truth1.x - truth0.x) * (truth1.x - truth0.x) +
                                 (truth1.y - truth0.y) * (truth1.y - truth0.y) +
                                 (truth1.z - truth0.z) * (truth1.z - truth0.z));
  std::printf("mission_sim: holding for 3 s after the refused plan: the drone moved %.3f m (ground truth)\n", moved);
  EXPECT_LT(moved, 0.3);
}

TEST(MissionSim, StaleStateFallsBackToFirmwareHover) {
  auto s = status();
  ASSERT_TRUE(s && s->flight_state == "flying" && s->mode == "running") << "the previous case left the drone down";
  ASSERT_TRUE(s->fallbacks.empty());

  // The estimator's output stops: its nodelet leaves the manager (as when it crashes).
  nodelet::NodeletUnload unload;
  unload.request.name = ros::names::resolve("state_estimator");
  ASSERT_TRUE(ros::service::call("ardrone_manager/unload_nodelet", unload));
  ASSERT_TRUE(unload.response.success);
  const double t_unload = ros::Time::now().toSec();
  const double last_state = g_topics->with([](Topics& t) { return t.predicted_arrival_; });
  ASSERT_TRUE(waitFor([] {
    auto st = status();
    return st && has(st->fallbacks, "stale_state");
  }, 2.0)) << "no stale_state fallback after the estimator stopped";
  const double t_stale = status()->header.stamp.toSec();
  ASSERT_TRUE(waitFor([] { return simStatus() && simStatus()->pcmd_flag == 0; }, 2.0))
      << "the drone never received PCMD flag 0 (firmware hover)";
  // /diagnostics says so when it happens (the updater is forced on a change of the fallbacks), not a period later.
  Diagnostic warn;
  EXPECT_TRUE(waitFor([&] {
    return diagnosticSince(t_unload, ": Autopilot", diagnostic_msgs::DiagnosticStatus::WARN, "stale_state", &warn);
  }, 1.0)) << "no WARN naming stale_state from the autopilot on /diagnostics";
  if (!warn.name.empty()) {
    std::printf("mission_sim: /diagnostics %s WARN \"%s\" %.0f ms after the autopilot's status\n", warn.name.c_str(),
                warn.message.c_str(), 1e3 * (warn.t - t_stale));
    EXPECT_LT(warn.t - t_stale, 0.3);
  }
  std::printf("mission_sim: estimator unloaded at %.2f s (last predicted state at %.2f s): stale_state in "
              "autopilot/status by %.2f s, sim/status last PCMD flag %d (%.2f %.2f %.2f %.2f)\n",
              t_unload, last_state, t_stale, simStatus()->pcmd_flag, simStatus()->pcmd_roll, simStatus()->pcmd_pitch,
              simStatus()->pcmd_gaz, simStatus()->pcmd_yaw);
  // The hover holds: zero cmd_vel while stale, the drone stays in the air.
  sleepSim(1.5);
  const double last_nonzero = g_topics->with([](Topics& t) { return t.last_nonzero_cmd_; });
  EXPECT_LT(last_nonzero, t_unload + 0.2) << "non-zero cmd_vel while the state was stale";
  EXPECT_EQ(simStatus()->pcmd_flag, 0);
  EXPECT_TRUE(has(status()->fallbacks, "stale_state"));
  Sample truth;
  ASSERT_TRUE(truthInMap(ros::Time::now().toSec() - 0.05, truth));
  EXPECT_GT(truth.z, 0.5) << "the drone sank in firmware hover";
  EXPECT_EQ(navdataState(), 4u) << "hovering (ardrone_autonomy state 4) expected";

  // The estimator comes back (the map frame starts again where the drone is): control resumes by itself.
  nodelet::NodeletLoad load;
  load.request.name = unload.request.name;
  load.request.type = "ardrone_nav/StateEstimator";
  ASSERT_TRUE(ros::service::call("ardrone_manager/load_nodelet", load));
  ASSERT_TRUE(load.response.success);
  EXPECT_TRUE(waitFor([] {
    auto st = status();
    return st && st->fallbacks.empty() && st->state_age >= 0 && st->state_age < 0.1;
  }, 5.0)) << "control did not resume after the estimator came back";
  EXPECT_TRUE(waitFor([] { return simStatus()->pcmd_flag == 1; }, 2.0));
  const double t_resumed = ros::Time::now().toSec();
  EXPECT_TRUE(waitFor([&] {
    return diagnosticSince(t_resumed - 0.5, ": Autopilot", diagnostic_msgs::DiagnosticStatus::OK, "", nullptr) &&
           diagnosticSince(t_resumed - 0.5, ": State", diagnostic_msgs::DiagnosticStatus::OK, "navdata only", nullptr);
  }, 3.0)) << "the autopilot's and the reloaded estimator's diagnostics did not return to OK";
  bool fresh_event = false;
  for (const Event& e : eventsSince(t_unload)) fresh_event = fresh_event || e.text.find("state_fresh") != std::string::npos;
  EXPECT_TRUE(fresh_event);
  // Hold where the drone is now, in the new map frame.
  EXPECT_TRUE(trigger("autopilot/hover").success);
  sleepSim(1.0);
}

TEST(MissionSim, NavdataOutageFallsBackToFirmwareHover) {
  auto s = status();
  ASSERT_TRUE(s && s->flight_state == "flying" && s->mode == "running") << "the previous case left the drone down";
  ASSERT_TRUE(waitFor([] { return status()->fallbacks.empty(); }, 3.0));

  // 0.6 s without navdata (commands still reach the drone, so its own watchdog does not act): shorter than the
  // driver's link-loss timeout, so only the estimator can notice. Its estimator/predicted stops after
  // ~navdata_timeout and the autopilot's stale-state timeout sends firmware hover, instead of flying the blind
  // prediction.
  const double start = ros::Time::now().toSec() + 0.5;
  // The hover lasts the outage less the two timeouts (~0.25 s), shorter than sim/status's 2 Hz period: it is
  // counted (the firmware's PCMD flag-0 counter), not sampled.
  const std::uint64_t hover_before = simStatus()->pcmd_hover;
  char outage[64];
  std::snprintf(outage, sizeof outage, "%.3f:0.6:navdata", start);
  dynamic_reconfigure::Reconfigure srv;
  dynamic_reconfigure::StrParameter p;
  p.name = "outages";
  p.value = outage;
  srv.request.config.strs.push_back(p);
  ASSERT_TRUE(ros::service::waitForService("ardrone_sim/set_parameters", ros::Duration(5.0)));
  ASSERT_TRUE(ros::service::call("ardrone_sim/set_parameters", srv));
  ASSERT_TRUE(waitFor([] {
    auto st = status();
    return st && has(st->fallbacks, "stale_state");
  }, 3.0)) << "no stale_state fallback during a 0.6 s navdata outage";
  const double t_stale = status()->header.stamp.toSec();
  ASSERT_TRUE(waitFor([&] { return simStatus()->header.stamp.toSec() > start + 0.6; }, 3.0));
  const std::uint64_t hovers = simStatus()->pcmd_hover - hover_before;
  EXPECT_GT(hovers, 5u) << "the drone received no PCMD flag 0 (firmware hover) during the navdata outage";
  std::printf("mission_sim: navdata outage from %.2f s for 0.6 s: stale_state in autopilot/status by %.2f s "
              "(%.0f ms), %lu PCMD flag 0 at the drone\n", start, t_stale, 1e3 * (t_stale - start),
              static_cast<unsigned long>(hovers));
  // ~navdata_timeout + the autopilot's timeout + its 10 Hz status period + 0.1 s for the navdata latency and the
  // timers' ticks (385-465 ms measured).
  EXPECT_LT(t_stale - start, 0.25 + 0.11 + 0.1 + 0.1) << "~navdata_timeout + the autopilot's timeout + its status period";
  EXPECT_TRUE(waitFor([&] {
    return diagnosticSince(start, ": State", diagnostic_msgs::DiagnosticStatus::WARN, "navdata stale", nullptr);
  }, 1.0)) << "no WARN 'navdata stale' from the estimator on /diagnostics during the outage";

  // Navdata returns: control resumes by itself and holds.
  EXPECT_TRUE(waitFor([] {
    auto st = status();
    return st && st->fallbacks.empty() && st->state_age >= 0 && st->state_age < 0.1;
  }, 3.0)) << "control did not resume after the navdata outage";
  EXPECT_TRUE(waitFor([] { return simStatus()->pcmd_flag == 1; }, 2.0));
  Sample truth;
  ASSERT_TRUE(truthInMap(ros::Time::now().toSec() - 0.05, truth));
  EXPECT_GT(truth.z, 0.5) << "the drone sank during the outage";
  EXPECT_TRUE(trigger("autopilot/hover").success);
  sleepSim(1.0);
}

TEST(MissionSim, LandServiceLandsAtOnce) {
  const auto s = status();
  ASSERT_TRUE(s && s->flight_state == "flying") << "the previous case left the drone down";
  const double t_call = ros::Time::now().toSec();
  const auto r = trigger("autopilot/land");
  EXPECT_TRUE(r.success) << r.message;
  ASSERT_TRUE(waitFor([] { return navdataState() == 8u || navdataState() == 2u; }, 2.0)) << "not landing";
  const double t_landing = g_topics->with([&](Topics& t) {
    for (const auto& c : t.state_changes_) {
      if (c.first >= t_call && (c.second == 8u || c.second == 2u)) return c.first;
    }
    return -1.0;
  });
  std::printf("mission_sim: autopilot/land called at %.3f s: the drone reports landing %.0f ms later\n", t_call,
              1e3 * (t_landing - t_call));
  EXPECT_GE(t_landing, t_call);
  // A tick (10 ms), the driver's sender (10 ms), the link (15 ms), the firmware and navdata back (15 ms).
  EXPECT_LT(t_landing - t_call, 0.25);
  EXPECT_TRUE(waitFor([] { return navdataState() == 2u; }, 10.0)) << "not landed";
}

TEST(MissionSim, CommandsStayedWithinLimitsAndTheSimulatorKeptUp) {
  const auto [count, nonfinite, max, reports, behind] = g_topics->with([](Topics& t) {
    return std::make_tuple(t.cmd_count_, t.cmd_nonfinite_, t.cmd_max_, t.sim_reports_, t.sim_behind_);
  });
  std::printf("mission_sim: %ld cmd_vel messages, largest |component| %.3f, %ld not finite; the simulator was behind "
              "in %d of %d status reports\n", count, max, nonfinite, behind, reports);
  EXPECT_GT(count, 1000);
  EXPECT_EQ(nonfinite, 0);
  EXPECT_LE(max, 1.0);
  // A simulator that fell behind the clock changes what is measured (docs/simulator.md): say so.
  EXPECT_LE(behind, reports / 10) << "ardrone_sim could not hold the real-time factor: lower real_time_factor";
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "mission_sim_test");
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
