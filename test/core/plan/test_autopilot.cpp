#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ardrone_nav/core/plan/autopilot.h"

using namespace ardrone_nav::core;

namespace {

constexpr double kDeg = M_PI / 180.0;

/// A crude AR.Drone: the firmware's takeoff, landing and hover, tilt → acceleration with drag, gaz → climb rate,
/// yaw → yaw rate. Enough to close the loop around the autopilot, not a substitute for the simulator.
struct ToyDrone {
  Pose4 p;
  double vx = 0, vy = 0, vz = 0, yaw_rate = 0;
  FlightState state = FlightState::Landed;
  ControlCommand u;

  void act(ActionType a) {
    if (a == ActionType::Takeoff && state == FlightState::Landed) state = FlightState::TakingOff;
    if (a == ActionType::Land && state != FlightState::Landed) state = FlightState::Landing;
  }
  void step(double dt) {
    switch (state) {
      case FlightState::Landed:
        vx = vy = vz = yaw_rate = 0;
        return;
      case FlightState::TakingOff:
        vz = 0.7;
        if (p.z >= 0.8) state = FlightState::Flying;
        break;
      case FlightState::Landing:
        vz = -0.5;
        vx *= 0.9;
        vy *= 0.9;
        if (p.z <= 0.0) {
          p.z = 0.0;
          state = FlightState::Landed;
        }
        break;
      default: {
        const double c = std::cos(p.yaw), s = std::sin(p.yaw);
        double ax, ay;
        if (u.isHover()) {
          ax = -2.0 * vx;  // the firmware brakes on its bottom camera
          ay = -2.0 * vy;
        } else {
          const double abx = 3.0 * u.linear_x, aby = 3.0 * u.linear_y;
          ax = c * abx - s * aby - 0.8 * vx;
          ay = s * abx + c * aby - 0.8 * vy;
        }
        vx += ax * dt;
        vy += ay * dt;
        vz += (0.7 * u.linear_z - vz) * dt / 0.2;
        yaw_rate += (100 * kDeg * u.angular_z - yaw_rate) * dt / 0.1;
      }
    }
    p.x += vx * dt;
    p.y += vy * dt;
    p.z += vz * dt;
    p.yaw = wrapAngle(p.yaw + yaw_rate * dt);
  }
  DroneState estimate(double now) const {
    DroneState s;
    s.stamp = now;
    s.pose = p;
    s.vx = vx;
    s.vy = vy;
    s.vz = vz;
    s.yaw_rate = yaw_rate;
    return s;
  }
};

class FakeTracker : public TrackerInterface {
 public:
  bool trackerAvailable() const override { return available; }
  bool available = false;  // the nodelet: tracker/start_init and tracker/finish_init exist
};

/// The autopilot and the toy drone, ticking at 100 Hz.
struct Loop {
  explicit Loop(AutopilotOptions o = defaultOptions()) : ap(o, &tracker) {}

  static AutopilotOptions defaultOptions() {
    AutopilotOptions o;
    o.plan_directory = std::string(ARDRONE_NAV_SOURCE_DIR) + "/flightplans";
    return o;
  }

  /// One tick: the state (unless stale), navdata, the autopilot, the drone.
  AutopilotOutput tick() {
    now += 0.01;
    if (send_state) ap.onState(drone.estimate(now), now);
    ap.onFlightState(drone.state);
    ap.onBattery(battery, now);
    AutopilotOutput out = ap.tick(now);
    for (auto a : out.actions) {
      drone.act(a);
      actions.push_back(a);
    }
    for (const auto& e : out.events) events.push_back(e);
    if (out.publish) {
      drone.u = out.command;
      ++published;
      for (double v : {out.command.linear_x, out.command.linear_y, out.command.linear_z, out.command.angular_z}) {
        max_abs = std::max(max_abs, std::fabs(v));
      }
    }
    drone.step(0.01);
    return out;
  }
  template <typename F>
  bool runUntil(F done, double seconds) {
    const double end = now + seconds;
    while (now < end) {
      tick();
      if (done()) return true;
    }
    return false;
  }
  void run(double seconds) {
    runUntil([] { return false; }, seconds);
  }
  bool hasEvent(const std::string& part) const {
    return std::any_of(events.begin(), events.end(),
                       [&](const PlanEvent& e) { return e.text.find(part) != std::string::npos; });
  }
  int countEvents(const std::string& part) const {
    return static_cast<int>(std::count_if(events.begin(), events.end(), [&](const PlanEvent& e) {
      return e.text.find(part) != std::string::npos;
    }));
  }
  bool idle() const { return !ap.executor().currentCommand() && ap.executor().queue().empty(); }
  std::string dump() const {
    std::string s;
    for (const auto& e : events) s += std::string(toString(e.severity)) + ": " + e.text + "\n";
    return s;
  }

  /// Takes off and holds (by the takeoff service).
  void airborne() {
    tick();
    ASSERT_TRUE(ap.takeoff(now).success);
    ASSERT_TRUE(runUntil([&] { return idle() && drone.state == FlightState::Flying; }, 10.0));
  }

  FakeTracker tracker;
  Autopilot ap;
  ToyDrone drone;
  double now = 0.0;
  bool send_state = true;
  double battery = 80.0;
  int published = 0;
  double max_abs = 0.0;
  std::vector<ActionType> actions;
  std::vector<PlanEvent> events;
};

}  // namespace

// ---- closed loop on the example plans ------------------------------------------------------------------------

TEST(Autopilot, FliesTheDefaultSquareAndLands) {
  Loop l;
  l.tick();
  const Reply r = l.ap.loadPlanFile("square.plan", false, l.now);
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_NE(r.message.find("call start"), std::string::npos);
  l.run(0.5);
  EXPECT_EQ(l.published, 0);  // stopped: nothing is sent
  ASSERT_TRUE(l.ap.start(l.now).success);
  const bool done = l.runUntil([&] { return l.idle() && l.drone.state == FlightState::Landed; }, 120.0);
  ASSERT_TRUE(done) << "still at: " << l.ap.status(l.now).current_command;
  EXPECT_EQ(l.countEvents(": reached"), 6);
  EXPECT_LE(l.max_abs, 1.0);
  EXPECT_LT(std::hypot(l.drone.p.x, l.drone.p.y), 0.3);
  EXPECT_EQ(std::count(l.actions.begin(), l.actions.end(), ActionType::Takeoff), 1);
  EXPECT_EQ(std::count(l.actions.begin(), l.actions.end(), ActionType::Land), 1);
}

TEST(Autopilot, FliesTheFigureWithYawAcross180) {
  Loop l;
  l.tick();
  ASSERT_TRUE(l.ap.loadPlanFile("figure.plan", false, l.now).success);
  ASSERT_TRUE(l.ap.start(l.now).success);
  ASSERT_TRUE(l.runUntil([&] { return l.idle() && l.drone.state == FlightState::Landed; }, 180.0))
      << l.ap.status(l.now).current_command;
  EXPECT_EQ(l.countEvents(": reached"), 9);
  EXPECT_LE(l.max_abs, 1.0);
}

TEST(Autopilot, FliesTheExtensionsPlan) {
  Loop l;
  l.tick();
  const Reply r = l.ap.loadPlanFile("extensions.plan", false, l.now);
  ASSERT_TRUE(r.success) << r.message;
  ASSERT_TRUE(l.ap.start(l.now).success);
  ASSERT_TRUE(l.runUntil([&] { return l.idle() && l.drone.state == FlightState::Landed; }, 180.0))
      << l.ap.status(l.now).current_command;
  EXPECT_EQ(l.countEvents(": reached"), 1 + 2 * 4 + 3);
  EXPECT_TRUE(l.hasEvent("lib/square_corners.plan:4:1: goto -0.5 0.5 0.3 0")) << l.dump();
}

TEST(Autopilot, TumPlanWithAutoInitIsRefusedWithoutATracker) {
  Loop l;
  l.tick();
  const Reply r = l.ap.loadPlanFile("tum_style.plan", false, l.now);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("tum_style.plan:5:1: autoInit needs the visual tracker, but no tracker is running"),
            std::string::npos)
      << r.message;
  EXPECT_TRUE(l.ap.executor().queue().empty());
}

// ---- requests -----------------------------------------------------------------------------------------------

TEST(Autopilot, StartNeedsAFreshState) {
  Loop l;
  l.send_state = false;
  l.tick();
  Reply r = l.ap.start(l.now);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("no predicted state received yet"), std::string::npos);
  EXPECT_FALSE(l.ap.takeoff(l.now).success);
  EXPECT_FALSE(l.ap.hover(l.now).success);
  EXPECT_EQ(l.ap.mode(), AutopilotMode::Stopped);
  l.send_state = true;
  l.tick();
  EXPECT_TRUE(l.ap.start(l.now).success);
  EXPECT_EQ(l.ap.mode(), AutopilotMode::Running);
}

TEST(Autopilot, InvalidPlanIsRefusedAndTheDroneKeepsHolding) {
  Loop l;
  l.airborne();
  const auto before = l.ap.status(l.now);
  ASSERT_TRUE(before.holding);
  const Reply r = l.ap.loadPlanText("goto 1 0 1 0\ngotoX 1 2 3 4\ngoto 1 2 3 4 junk\n", false, l.now);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("nothing of it runs (2 errors)"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("2:1: unknown command 'gotoX'"), std::string::npos);
  EXPECT_NE(r.message.find("3:14: goto takes 4 arguments"), std::string::npos);
  l.run(2.0);
  const auto after = l.ap.status(l.now);
  EXPECT_TRUE(after.holding);
  EXPECT_EQ(after.queue_length, 0u);
  EXPECT_DOUBLE_EQ(after.target.x, before.target.x);
  EXPECT_DOUBLE_EQ(after.target.z, before.target.z);
  EXPECT_LT(after.distance_to_target, 0.1);
  // The same through autopilot/command.
  EXPECT_FALSE(l.ap.command("goto 1 2 3", l.now).success);
  EXPECT_EQ(l.ap.executor().queue().size(), 0u);
}

TEST(Autopilot, CommandLinesWithImmediateCommandsActInOrder) {
  Loop l;
  l.airborne();
  Reply r = l.ap.command("stop\ngoto 0 1 1 0\nclearCommands\ngoto 0 0.5 1 0\nhover 3\n", l.now);
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_EQ(l.ap.mode(), AutopilotMode::Stopped);
  EXPECT_EQ(l.ap.executor().queue().size(), 2u);  // the first goto was cleared by clearCommands
  EXPECT_EQ(l.ap.executor().queue().front().str(), "goto 0 0.5 1 0");
  r = l.ap.command("start", l.now);
  ASSERT_TRUE(r.success);
  EXPECT_EQ(l.ap.mode(), AutopilotMode::Running);
}

TEST(Autopilot, GotoInMapAndTheGeofence) {
  AutopilotOptions o = Loop::defaultOptions();
  o.safety.geofence = {true, -3, 3, -3, 3, 0, 2.5, 0.5};
  Loop l(o);
  l.airborne();
  Reply r = l.ap.gotoMap({5, 0, 1, 0}, false, l.now);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("outside the geofence"), std::string::npos);
  EXPECT_TRUE(l.ap.executor().holding());
  r = l.ap.gotoMap({1.0, 0.5, 1.2, 90 * kDeg}, false, l.now);
  ASSERT_TRUE(r.success) << r.message;
  ASSERT_TRUE(l.runUntil([&] { return l.idle(); }, 20.0));
  EXPECT_NEAR(l.drone.p.x, 1.0, 0.2);
  EXPECT_NEAR(l.drone.p.y, 0.5, 0.2);
  EXPECT_NEAR(l.drone.p.yaw, 90 * kDeg, 5 * kDeg);
  // A plan target outside the fence: the plan stops there, the drone holds.
  r = l.ap.command("goto 0 0 1 0\ngoto 0 10 1 0\nland", l.now);
  ASSERT_TRUE(r.success);
  ASSERT_TRUE(l.runUntil([&] { return l.idle(); }, 20.0));
  EXPECT_TRUE(l.hasEvent("goto 0 10 1 0: the target (10.00, 0.00, 1.00) m is outside the geofence")) << l.dump();
  EXPECT_EQ(l.drone.state, FlightState::Flying);
  EXPECT_TRUE(l.ap.status(l.now).holding);
}

// ---- safety fallbacks ---------------------------------------------------------------------------------------

TEST(Autopilot, StaleStateFallsBackToFirmwareHoverAndFreezesThePlan) {
  Loop l;
  l.airborne();
  ASSERT_TRUE(l.ap.command("hover 1\ngoto 0 1 1 0", l.now).success);
  l.run(0.5);
  l.send_state = false;
  l.run(0.1);  // 100 ms: still within the timeout
  EXPECT_FALSE(l.hasEvent("stale_state"));
  AutopilotOutput out;
  for (int i = 0; i < 3; ++i) out = l.tick();
  EXPECT_TRUE(l.hasEvent("stale_state"));
  EXPECT_TRUE(out.publish);
  EXPECT_TRUE(out.command.isHover());
  l.run(5.0);  // far longer than the hover: the plan is frozen meanwhile
  EXPECT_EQ(l.ap.executor().currentCommand()->type, CommandType::Hover);
  const auto st = l.ap.status(l.now);
  ASSERT_FALSE(st.fallbacks.empty());
  EXPECT_EQ(st.fallbacks[0].rfind("stale_state", 0), 0u);
  l.send_state = true;
  out = l.tick();
  EXPECT_TRUE(l.hasEvent("state_fresh"));
  EXPECT_FALSE(out.command.isHover());
  ASSERT_TRUE(l.runUntil([&] {
    return l.ap.executor().currentCommand() && l.ap.executor().currentCommand()->type == CommandType::Goto;
  }, 1.0));
}

TEST(Autopilot, LinkLossPausesAndTheReturnHoldsUntilStart) {
  Loop l;
  l.airborne();
  ASSERT_TRUE(l.ap.command("goto 0 2 1 0\nland", l.now).success);
  l.run(1.0);
  l.ap.onLink(LinkStatus::Lost);
  AutopilotOutput out = l.tick();
  EXPECT_EQ(l.ap.mode(), AutopilotMode::LinkLost);
  EXPECT_TRUE(out.command.isHover());
  EXPECT_TRUE(l.hasEvent("link_lost"));
  EXPECT_FALSE(l.ap.start(l.now).success);  // nothing to start while the drone is out of reach
  l.run(2.0);
  l.ap.onLink(LinkStatus::Up);
  out = l.tick();
  EXPECT_EQ(l.ap.mode(), AutopilotMode::Holding);
  EXPECT_TRUE(l.hasEvent("link_back"));
  const Pose4 held = l.ap.status(l.now).target;
  EXPECT_NEAR(held.x, l.drone.p.x, 0.05);
  l.run(3.0);  // holds, does not resume the goto
  EXPECT_EQ(l.ap.mode(), AutopilotMode::Holding);
  EXPECT_EQ(l.ap.executor().currentCommand()->type, CommandType::Goto);
  EXPECT_NEAR(l.drone.p.x, held.x, 0.15);
  const auto st = l.ap.status(l.now);
  EXPECT_TRUE(st.holding);
  EXPECT_NE(std::find(st.fallbacks.begin(), st.fallbacks.end(),
                      "holding_after_link_loss: the plan waits for start"),
            st.fallbacks.end());
  ASSERT_TRUE(l.ap.start(l.now).success);
  ASSERT_TRUE(l.runUntil([&] { return l.drone.state == FlightState::Landed; }, 30.0));
  EXPECT_NEAR(l.drone.p.x, 2.0, 0.3);
}

TEST(Autopilot, LandLandsAtOnceEvenWithAStaleState) {
  Loop l;
  l.airborne();
  ASSERT_TRUE(l.ap.command("goto 0 2 1 0", l.now).success);
  l.run(0.5);
  l.send_state = false;
  l.run(0.5);
  ASSERT_TRUE(l.ap.land(l.now).success);
  const AutopilotOutput out = l.tick();
  EXPECT_EQ(out.actions, std::vector<ActionType>{ActionType::Land});
  EXPECT_TRUE(l.ap.executor().queue().empty());
}

TEST(Autopilot, LandFromStopped) {
  Loop l;
  l.airborne();
  ASSERT_TRUE(l.ap.stop(l.now).success);
  l.run(0.5);
  ASSERT_TRUE(l.ap.land(l.now).success);
  EXPECT_EQ(l.tick().actions, std::vector<ActionType>{ActionType::Land});
  EXPECT_TRUE(l.runUntil([&] { return l.drone.state == FlightState::Landed; }, 10.0));
}

TEST(Autopilot, StopSendsOneHoverThenNothing) {
  Loop l;
  l.airborne();
  ASSERT_TRUE(l.ap.stop(l.now).success);
  AutopilotOutput out = l.tick();
  EXPECT_TRUE(out.publish);
  EXPECT_TRUE(out.command.isHover());
  const int published = l.published;
  l.run(1.0);
  EXPECT_EQ(l.published, published);
}

TEST(Autopilot, LowBatteryLandsAndClearsThePlan) {
  Loop l;
  l.airborne();
  ASSERT_TRUE(l.ap.command("goto 0 2 1 0\ngoto 0 0 1 0", l.now).success);
  l.run(0.5);
  l.battery = 12;
  ASSERT_TRUE(l.runUntil([&] { return l.hasEvent("low_battery"); }, 2.0));
  EXPECT_GE(std::count(l.actions.begin(), l.actions.end(), ActionType::Land), 1);
  EXPECT_TRUE(l.ap.executor().queue().empty());
  ASSERT_TRUE(l.runUntil([&] { return l.drone.state == FlightState::Landed; }, 10.0));
  const Reply r = l.ap.takeoff(l.now);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("battery is low"), std::string::npos);
  EXPECT_FALSE(l.ap.loadPlanText("takeoff\nland", false, l.now).success);
}

TEST(Autopilot, GeofenceBreachLands) {
  AutopilotOptions o = Loop::defaultOptions();
  o.safety.geofence = {true, -1, 1, -1, 1, 0, 2.5, 0.3};
  Loop l(o);
  l.airborne();
  ASSERT_TRUE(l.ap.stop(l.now).success);
  l.drone.p.x = 2.0;  // the drone ends up outside while a human flies it: no fallback, not in control
  l.run(2.0);
  EXPECT_FALSE(l.hasEvent("geofence_breach"));
  ASSERT_TRUE(l.ap.hover(l.now).success);  // the autopilot takes over outside the box: it lands
  l.tick();
  EXPECT_TRUE(l.hasEvent("geofence_breach"));
  EXPECT_TRUE(l.ap.executor().landing());
  EXPECT_TRUE(l.runUntil([&] { return l.drone.state == FlightState::Landed; }, 10.0));
}

TEST(Autopilot, CommandsStayWithinTheLimitsAndSetMaxControl) {
  Loop l;
  l.airborne();
  ASSERT_TRUE(l.ap.command("setMaxControl 0.2\ngoto 0 8 1 180", l.now).success);
  l.max_abs = 0.0;
  l.run(5.0);
  EXPECT_LE(l.max_abs, 0.2 + 1e-12);
  EXPECT_GT(l.max_abs, 0.19);
  EXPECT_DOUBLE_EQ(l.ap.status(l.now).settings.max_control, 0.2);
}

TEST(Autopilot, StatusDescribesTheFlight) {
  Loop l;
  l.airborne();
  ASSERT_TRUE(l.ap.command("goto 0 1 1 0\ngoto 0 0 1 0", l.now).success);
  l.tick();
  const AutopilotStatus st = l.ap.status(l.now);
  EXPECT_EQ(st.mode, AutopilotMode::Running);
  EXPECT_EQ(st.current_command, "1:1: goto 0 1 1 0");
  ASSERT_EQ(st.queue.size(), 1u);
  EXPECT_EQ(st.queue[0], "2:1: goto 0 0 1 0");
  EXPECT_TRUE(st.has_target);
  EXPECT_DOUBLE_EQ(st.target.x, 1.0);
  EXPECT_GT(st.distance_to_target, 0.5);
  EXPECT_FALSE(st.reached);
  EXPECT_GE(st.state_age, 0.0);
  EXPECT_EQ(st.flight_state, FlightState::Flying);
  EXPECT_FALSE(st.events.empty());
}

TEST(Autopilot, TrackerStateIsForgottenWhenItStopsComing) {
  Loop l;
  l.tick();
  EXPECT_EQ(l.ap.status(l.now).tracker_state, TrackerState::Unknown);
  l.ap.onTrackerState(TrackerState::Good, l.now);
  l.tick();
  EXPECT_EQ(l.ap.status(l.now).tracker_state, TrackerState::Good);
  EXPECT_TRUE(l.hasEvent("tracker: tracker/state received (good)"));
  l.run(0.45);
  EXPECT_EQ(l.ap.status(l.now).tracker_state, TrackerState::Good);
  l.run(0.1);  // past tracker_state_timeout (0.5 s)
  EXPECT_EQ(l.ap.status(l.now).tracker_state, TrackerState::Unknown);
  EXPECT_EQ(l.countEvents("tracker: no tracker/state for 0.5 s"), 1);
  l.ap.onTrackerState(TrackerState::Dodgy, l.now);
  EXPECT_EQ(l.ap.status(l.now).tracker_state, TrackerState::Dodgy);
  l.tick();
  EXPECT_EQ(l.countEvents("tracker/state received"), 2);
}

// autoInit through the autopilot with a tracker that answers on tracker/state: the first keyframe makes it
// initialising, the second good; the map is then initialised and the pose held.
TEST(Autopilot, AutoInitFollowsTheTrackerState) {
  Loop l;
  l.tracker.available = true;
  l.tick();
  ASSERT_TRUE(l.ap.command("autoInit 500 800 1000 0.5\nstart", l.now).success);
  TrackerState tracker = TrackerState::Unknown;  // none until the first keyframe
  bool finish_called = false;
  ASSERT_TRUE(l.runUntil([&] {
    for (ActionType a : l.actions) {
      if (a == ActionType::TrackerStartInit && tracker == TrackerState::Unknown) tracker = TrackerState::Initializing;
      if (a == ActionType::TrackerFinishInit && !finish_called) finish_called = true;
    }
    if (finish_called) tracker = TrackerState::Good;
    if (tracker != TrackerState::Unknown) l.ap.onTrackerState(tracker, l.now);  // at the frame rate, here 100 Hz
    return l.hasEvent("map initialised (attempt 1)");
  }, 20.0)) << l.dump();
  EXPECT_TRUE(l.idle());
  EXPECT_EQ(l.drone.state, FlightState::Flying);
}

// A tracker whose services exist but whose state never comes (no images): autoInit retries with a message that
// says what is missing, then fails.
TEST(Autopilot, AutoInitWithoutTrackerStateSaysSo) {
  AutopilotOptions o = Loop::defaultOptions();
  o.executor.init_max_attempts = 2;
  Loop l(o);
  l.tracker.available = true;
  l.tick();
  ASSERT_TRUE(l.ap.command("autoInit 200 200 1000 0.5\nstart", l.now).success);
  ASSERT_TRUE(l.runUntil([&] { return l.hasEvent("the map initialisation failed 2 times"); }, 30.0)) << l.dump();
  EXPECT_TRUE(l.hasEvent("no tracker/state from the tracker after the first keyframe")) << l.dump();
}
