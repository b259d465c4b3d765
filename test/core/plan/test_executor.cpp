#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ardrone_nav/core/plan/executor.h"
#include "ardrone_nav/core/plan/parser.h"

using namespace ardrone_nav::core;

namespace {

constexpr double kDeg = M_PI / 180.0;

class FakeTracker : public TrackerInterface {
 public:
  bool available = true;
  bool trackerAvailable() const override { return available; }
};

Plan parse(const std::string& text) {
  const PlanResult r = parsePlan(text);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : formatErrors(r.error()));
  return r.ok() ? r.value() : Plan{};
}

/// Drives an executor with a synthetic state stream.
struct Harness {
  explicit Harness(const ExecutorOptions& o = {}, const TrackerInterface* tracker = nullptr) : ex(o, tracker) {
    in.flight_state = FlightState::Flying;  // most tests fly; those about the ground say so
  }

  void load(const std::string& text) {
    for (const auto& c : parse(text).commands) ex.enqueue(c);
  }
  ExecutorOutput step(double dt = 0.01) {
    now += dt;
    in.now = now;
    in.state.stamp = now;
    ExecutorOutput out = ex.update(in);
    for (auto a : out.actions) actions.push_back(a);
    for (auto& e : out.events) events.push_back(e);
    return out;
  }
  /// Steps until the predicate holds or `seconds` pass; true if it held.
  template <typename F>
  bool runUntil(F done, double seconds, double dt = 0.01) {
    const double end = now + seconds;
    while (now < end) {
      step(dt);
      if (done()) return true;
    }
    return false;
  }
  void at(double x, double y, double z, double yaw) { in.state.pose = {x, y, z, yaw}; }
  bool idle() const { return !ex.currentCommand() && ex.queue().empty(); }
  bool hasAction(ActionType a) const { return std::find(actions.begin(), actions.end(), a) != actions.end(); }
  bool hasEvent(Severity s, const std::string& part) const {
    return std::any_of(events.begin(), events.end(),
                       [&](const PlanEvent& e) { return e.severity == s && e.text.find(part) != std::string::npos; });
  }

  Executor ex;
  ExecutorInput in;
  double now = 0.0;
  std::vector<ActionType> actions;
  std::vector<PlanEvent> events;
};

}  // namespace

// ---- reached semantics -------------------------------------------------------------------------------------

TEST(Executor, GotoConvertsThePlanFrameToMap) {
  Harness h;
  h.load("goto 1 2 1.5 90");  // 1 right, 2 forward, yaw 90° clockwise
  const ExecutorOutput out = h.step();
  ASSERT_EQ(out.guidance.mode, GuidanceMode::Hold);
  EXPECT_DOUBLE_EQ(out.guidance.target.x, 2.0);
  EXPECT_DOUBLE_EQ(out.guidance.target.y, -1.0);
  EXPECT_DOUBLE_EQ(out.guidance.target.z, 1.5);
  EXPECT_NEAR(out.guidance.target.yaw, -M_PI / 2, 1e-12);
}

TEST(Executor, ReachedNeedsTheInitialDistanceThenTheStayTime) {
  Harness h;
  h.load("goto 0 1 1 0\nland");  // map (1, 0, 1, 0); defaults: reach 0.2, stay 0.5, 2 s
  h.at(0, 0, 0, 0);
  h.step();
  EXPECT_FALSE(h.ex.reached());
  h.at(1.0, 0.25, 1.0, 0);  // 0.25 m: within the stay distance but not the initial reach distance
  h.runUntil([] { return false; }, 3.0);
  EXPECT_FALSE(h.ex.reached());
  EXPECT_EQ(h.ex.currentCommand()->type, CommandType::Goto);
  h.at(1.0, 0.15, 1.0, 4 * kDeg);  // 0.15 m, 4°: reached
  h.step();
  EXPECT_TRUE(h.ex.reached());
  const double reached_at = h.now;
  h.at(1.0, 0.45, 1.0, -4 * kDeg);  // drifts to 0.45 m: still within the stay distance
  ASSERT_TRUE(h.runUntil([&] { return h.ex.currentCommand()->type == CommandType::Land; }, 3.0));
  EXPECT_NEAR(h.now - reached_at, 2.0, 0.015);
  EXPECT_TRUE(h.hasEvent(Severity::Info, "reached"));
}

TEST(Executor, LeavingTheStayDistanceRestartsTheReach) {
  Harness h;
  h.load("setStayWithinDist 0.5\nsetStayTime 2\ngoto 0 1 1 0\nland");
  h.at(1.0, 0.0, 1.0, 0.0);
  h.step();
  EXPECT_TRUE(h.ex.reached());
  h.runUntil([] { return false; }, 1.5);
  h.at(1.0, 0.6, 1.0, 0.0);  // out of the stay distance
  h.step();
  EXPECT_FALSE(h.ex.reached());
  EXPECT_TRUE(h.hasEvent(Severity::Info, "left the stay distance"));
  h.at(1.0, 0.3, 1.0, 0.0);  // back within 0.5 but not within the initial 0.2: not reached again
  h.runUntil([] { return false; }, 3.0);
  EXPECT_FALSE(h.ex.reached());
  EXPECT_EQ(h.ex.currentCommand()->type, CommandType::Goto);
  h.at(1.0, 0.1, 1.0, 0.0);
  const double t0 = h.now;
  ASSERT_TRUE(h.runUntil([&] { return h.ex.currentCommand()->type == CommandType::Land; }, 3.0));
  EXPECT_NEAR(h.now - t0, 2.0, 0.03);
}

TEST(Executor, YawMustBeWithinFiveDegreesToReachAndToStay) {
  Harness h;
  h.load("setStayTime 1\ngoto 0 0 1 0");
  h.at(0, 0, 1, 6 * kDeg);
  h.runUntil([] { return false; }, 1.0);
  EXPECT_FALSE(h.ex.reached());
  h.at(0, 0, 1, -4.9 * kDeg);
  h.step();
  EXPECT_TRUE(h.ex.reached());
  h.at(0, 0, 1, 5.5 * kDeg);
  h.step();
  EXPECT_FALSE(h.ex.reached());
}

TEST(Executor, YawCheckIsWrappedNearPlusMinus180) {
  // Defect 4: without wrapping, a target at 180° seen from −179° is 359° away and never reached.
  for (double plan_yaw : {180.0, -180.0, 179.0, -179.0}) {
    Harness h;
    h.load("setStayTime 0.5\ngoto 0 0 1 " + std::to_string(plan_yaw) + "\nland");
    const double target = wrapAngle(-plan_yaw * kDeg);
    // The estimate sits 3° on the other side of ±180° from the target.
    const double yaw = wrapAngle(target + (target > 0 ? 3.0 : -3.0) * kDeg);
    ASSERT_LT(yaw * target, 0.0) << "the test must straddle ±180°";
    h.at(0, 0, 1, yaw);
    EXPECT_TRUE(h.runUntil([&] { return h.ex.currentCommand() && h.ex.currentCommand()->type == CommandType::Land; },
                           1.0))
        << "plan yaw " << plan_yaw;
  }
}

TEST(Executor, QueueRunningEmptyKeepsHoldingTheLastTarget) {
  Harness h;
  h.load("setStayTime 0\ngoto 1 0 1 0");
  h.at(0, -1, 1, 0);
  h.step();
  EXPECT_TRUE(h.idle());
  EXPECT_TRUE(h.ex.holding());
  for (int i = 0; i < 10; ++i) {
    const ExecutorOutput out = h.step();
    EXPECT_EQ(out.guidance.mode, GuidanceMode::Hold);
    EXPECT_DOUBLE_EQ(out.guidance.target.y, -1.0);
  }
}

// ---- macros, reference, relative moves --------------------------------------------------------------------

TEST(Executor, PoseMacroIsTheEstimateAtTheTimeTheCommandIsTaken) {
  Harness h;
  h.load("setReference $POSE$\ngoto 0 1 0 0");
  h.at(1.0, 2.0, 0.5, 90 * kDeg);  // map; in the plan frame (−2, 1, 0.5, −90)
  const ExecutorOutput out = h.step();
  const PlanPose& r = h.ex.settings().reference;
  EXPECT_NEAR(r.x, -2.0, 1e-12);
  EXPECT_NEAR(r.y, 1.0, 1e-12);
  EXPECT_NEAR(r.z, 0.5, 1e-12);
  EXPECT_NEAR(r.yaw, -90.0, 1e-12);
  // goto adds its offsets to the reference in the plan frame (1 forward = +x in map), yaw = reference yaw.
  EXPECT_NEAR(out.guidance.target.x, 2.0, 1e-12);
  EXPECT_NEAR(out.guidance.target.y, 2.0, 1e-12);
  EXPECT_NEAR(out.guidance.target.z, 0.5, 1e-12);
  EXPECT_NEAR(out.guidance.target.yaw, M_PI / 2, 1e-12);
  EXPECT_EQ(h.ex.currentCommand()->str(), "goto 0 1 0 0");
  EXPECT_TRUE(h.hasEvent(Severity::Info, "1:1: setReference -2 1 0.5 -90"));
  EXPECT_TRUE(h.hasEvent(Severity::Info, "(from $POSE$)"));
}

TEST(Executor, ReferenceMacro) {
  Harness h;
  h.load("setReference 1 2 3 10\nsetReference $REFERENCE$\nmoveByRel $REFERENCE$");
  h.at(0, 0, 0, 0);
  const ExecutorOutput out = h.step();
  EXPECT_EQ(h.ex.settings().reference.x, 1.0);  // unchanged
  EXPECT_EQ(h.ex.settings().reference.yaw, 10.0);
  // moveByRel by (1, 2, 3, 10) in the plan frame from the pose (0, 0, 0, 0).
  EXPECT_NEAR(out.guidance.target.x, 2.0, 1e-12);
  EXPECT_NEAR(out.guidance.target.y, -1.0, 1e-12);
  EXPECT_NEAR(out.guidance.target.z, 3.0, 1e-12);
  EXPECT_NEAR(out.guidance.target.yaw, -10 * kDeg, 1e-12);
}

TEST(Executor, MoveByIsRelativeToTheTargetAndMoveByRelToThePose) {
  Harness h;
  h.load("setStayTime 0\nsetInitialReachDist 10\ngoto 0 1 1 0\nmoveBy 1 0 0 -90\nmoveByRel 0 1 0 0");
  h.at(0.3, 0.3, 1.0, 0.0);  // reach distance 10: every goto completes at once, yaw permitting
  ExecutorOutput out = h.step();
  // goto → (1, 0, 1, 0); moveBy 1 right, 90° left → (1, −1, 1, +90°): not reached (yaw), still running.
  EXPECT_EQ(h.ex.currentCommand()->type, CommandType::MoveBy);
  EXPECT_NEAR(out.guidance.target.x, 1.0, 1e-12);
  EXPECT_NEAR(out.guidance.target.y, -1.0, 1e-12);
  EXPECT_NEAR(out.guidance.target.yaw, M_PI / 2, 1e-12);
  h.at(0.3, 0.3, 1.0, M_PI / 2);
  out = h.step();
  // moveByRel: 1 forward (plan y) from the estimate, not from the target.
  EXPECT_EQ(h.ex.currentCommand(), std::nullopt);
  EXPECT_NEAR(out.guidance.target.x, 1.3, 1e-12);
  EXPECT_NEAR(out.guidance.target.y, 0.3, 1e-12);
  EXPECT_NEAR(out.guidance.target.yaw, M_PI / 2, 1e-12);
}

TEST(Executor, MoveByWithoutTargetStartsFromThePose) {
  Harness h;
  h.load("moveBy 0 1 0 0");
  h.at(5, 5, 1, 0);
  const ExecutorOutput out = h.step();
  EXPECT_NEAR(out.guidance.target.x, 6.0, 1e-12);
  EXPECT_NEAR(out.guidance.target.y, 5.0, 1e-12);
}

TEST(Executor, SettingsCommands) {
  Harness h;
  h.load("setMaxControl 0.4\nsetInitialReachDist 0.1\nsetStayWithinDist 0.3\nsetStayTime 5\nsetReference 1 2 3 4");
  h.step();
  const PlanSettings& s = h.ex.settings();
  EXPECT_DOUBLE_EQ(s.max_control, 0.4);
  EXPECT_DOUBLE_EQ(s.initial_reach_dist, 0.1);
  EXPECT_DOUBLE_EQ(s.stay_within_dist, 0.3);
  EXPECT_DOUBLE_EQ(s.stay_time, 5.0);
  EXPECT_DOUBLE_EQ(s.reference.yaw, 4.0);
  EXPECT_TRUE(h.idle());
}

// ---- takeoff, land, hover, wait, lockScaleFP ---------------------------------------------------------------

TEST(Executor, TakeoffHoversFiveSecondsThenHoldsThePose) {
  Harness h;
  h.load("takeoff\nhover 1");
  h.in.flight_state = FlightState::Landed;
  ExecutorOutput out = h.step();
  EXPECT_EQ(out.actions, std::vector<ActionType>{ActionType::Takeoff});
  EXPECT_EQ(out.guidance.mode, GuidanceMode::FirmwareHover);
  h.in.flight_state = FlightState::TakingOff;
  h.at(0, 0, 0.8, 0.1);
  h.runUntil([] { return false; }, 3.0);
  h.in.flight_state = FlightState::Flying;
  EXPECT_TRUE(h.runUntil([&] { return h.ex.currentCommand()->type == CommandType::Hover; }, 3.0));
  EXPECT_NEAR(h.now, 5.0, 0.02);
  EXPECT_EQ(h.ex.guidance().mode, GuidanceMode::Hold);
  EXPECT_DOUBLE_EQ(h.ex.guidance().target.z, 0.8);
  EXPECT_EQ(std::count(h.actions.begin(), h.actions.end(), ActionType::Takeoff), 1);
}

TEST(Executor, TakeoffThatNeverLeavesTheGroundFails) {
  Harness h;
  h.load("takeoff\ngoto 0 0 1 0\nland");
  h.in.flight_state = FlightState::Landed;
  EXPECT_TRUE(h.runUntil([&] { return h.idle(); }, 20.0));
  EXPECT_NEAR(h.now, 15.0, 0.02);
  EXPECT_TRUE(h.hasEvent(Severity::Error, "still landed"));
  EXPECT_TRUE(h.hasEvent(Severity::Error, "2 queued command(s) dropped"));
  EXPECT_EQ(h.ex.guidance().mode, GuidanceMode::FirmwareHover);  // on the ground: nothing to hold
}

TEST(Executor, TakeoffWhenAlreadyFlyingHoldsAtOnce) {
  Harness h;
  h.load("takeoff");
  h.in.flight_state = FlightState::Flying;
  h.at(1, 1, 1, 0);
  const ExecutorOutput out = h.step();
  EXPECT_TRUE(out.actions.empty());
  EXPECT_EQ(out.guidance.mode, GuidanceMode::Hold);
  EXPECT_TRUE(h.idle());
}

TEST(Executor, LandWaitsForTheDroneToSayLanded) {
  Harness h;
  h.load("land\ntakeoff");
  h.in.flight_state = FlightState::Flying;
  ExecutorOutput out = h.step();
  EXPECT_EQ(out.actions, std::vector<ActionType>{ActionType::Land});
  EXPECT_EQ(out.guidance.mode, GuidanceMode::FirmwareHover);
  EXPECT_TRUE(h.ex.landing());
  h.in.flight_state = FlightState::Landing;
  h.runUntil([] { return false; }, 2.0);
  EXPECT_EQ(h.ex.currentCommand()->type, CommandType::Land);
  h.in.flight_state = FlightState::Landed;
  h.step();
  EXPECT_EQ(h.ex.currentCommand()->type, CommandType::Takeoff);  // only now the next command
}

TEST(Executor, LandWithoutFlightStateWaitsTheTimeout) {
  ExecutorOptions o;
  o.land_timeout = 4.0;
  Harness h(o);
  h.load("land\ntakeoff");
  h.in.flight_state = FlightState::Unknown;  // no navdata
  h.step();
  ASSERT_TRUE(h.runUntil([&] { return h.ex.currentCommand()->type == CommandType::Takeoff; }, 5.0));
  EXPECT_NEAR(h.now, 4.01, 0.02);
  EXPECT_TRUE(h.hasEvent(Severity::Warning, "no flight state from ardrone/navdata"));
}

TEST(Executor, HoverHoldsThePoseForItsTime) {
  Harness h;
  h.load("setStayTime 0\ngoto 0 0 1 0\nhover 2\nland");
  h.at(0.05, 0.0, 1.0, 0.0);
  h.step();
  EXPECT_EQ(h.ex.currentCommand()->type, CommandType::Hover);
  EXPECT_DOUBLE_EQ(h.ex.guidance().target.x, 0.05);  // the pose when hover began, not the goto's target
  const double t0 = h.now;
  ASSERT_TRUE(h.runUntil([&] { return h.ex.currentCommand()->type == CommandType::Land; }, 3.0));
  EXPECT_NEAR(h.now - t0, 2.0, 0.011);
}

TEST(Executor, WaitKeepsTheCurrentTarget) {
  Harness h;
  h.load("setStayTime 0\ngoto 0 0 1 0\nwait 1.5\nland");
  h.at(0.05, 0.0, 1.0, 0.0);
  h.step();
  EXPECT_EQ(h.ex.currentCommand()->type, CommandType::Wait);
  EXPECT_DOUBLE_EQ(h.ex.guidance().target.x, 0.0);
  const double t0 = h.now;
  ASSERT_TRUE(h.runUntil([&] { return h.ex.currentCommand()->type == CommandType::Land; }, 3.0));
  EXPECT_NEAR(h.now - t0, 1.5, 0.011);
}

TEST(Executor, LockScaleFixpointIsAnAction) {
  Harness h;
  h.load("lockScaleFP");
  EXPECT_EQ(h.step().actions, std::vector<ActionType>{ActionType::LockScaleFixpoint});
}

// ---- autoInit / autoTakeover --------------------------------------------------------------------------------

TEST(Executor, AutoInitWithoutATrackerFailsWithAClearMessage) {
  FakeTracker tracker;
  tracker.available = false;
  Harness h({}, &tracker);
  const Plan p = parse("takeoff\nautoInit 500 800\nautoTakeover\n");
  const auto errors = h.ex.checkRunnable(p);
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_EQ(errors[0].str(),
            "2:1: autoInit needs the visual tracker, but no tracker is running (the services tracker/start_init and "
            "tracker/finish_init do not exist): use takeoff for a navdata-only flight");
  EXPECT_EQ(errors[1].where.line, 3);
  // Without any tracker interface at all, the same.
  Harness none;
  EXPECT_EQ(none.ex.checkRunnable(p).size(), 2u);
  // Executed anyway (the tracker vanished after the check): it fails before taking off.
  h.load("autoInit\nland");
  h.in.flight_state = FlightState::Landed;
  h.step();
  EXPECT_TRUE(h.idle());
  EXPECT_TRUE(h.actions.empty());
  EXPECT_TRUE(h.hasEvent(Severity::Error, "no tracker is running"));
}

TEST(Executor, AutoInitOnTheGroundTakesTheFirstKeyframeBeforeTheTakeoff) {
  FakeTracker tracker;
  Harness h({}, &tracker);
  h.load("autoInit 500 800 4000 0.5\nland");
  h.in.flight_state = FlightState::Landed;
  ExecutorOutput out = h.step();
  EXPECT_EQ(out.actions, std::vector<ActionType>{ActionType::TrackerStartInit});
  h.in.tracker_state = TrackerState::Initializing;
  ASSERT_TRUE(h.runUntil([&] { return h.hasAction(ActionType::Takeoff); }, 1.0));
  EXPECT_NEAR(h.now, 0.5, 0.02);
  h.in.flight_state = FlightState::Flying;
  h.at(0, 0, 0.9, 0);
  // riseMs 4 s of firmware hover, then the second keyframe at the hover: no climb of its own.
  ASSERT_TRUE(h.runUntil([&] { return h.hasAction(ActionType::TrackerFinishInit); }, 5.0));
  EXPECT_NEAR(h.now, 4.5, 0.05);
  EXPECT_EQ(std::count(h.actions.begin(), h.actions.end(), ActionType::TrackerStartInit), 1);
  h.in.tracker_state = TrackerState::Good;
  ASSERT_TRUE(h.runUntil([&] { return h.ex.currentCommand()->type == CommandType::Land; }, 1.0));
  EXPECT_TRUE(h.hasEvent(Severity::Info, "map initialised (attempt 1)"));
}

TEST(Executor, AutoInitOnTheGroundThatFailsRetriesWithTumsClimb) {
  FakeTracker tracker;
  Harness h({}, &tracker);
  h.load("autoInit 500 800 4000 0.5\nland");
  h.in.flight_state = FlightState::Landed;
  h.step();
  h.in.tracker_state = TrackerState::Initializing;
  ASSERT_TRUE(h.runUntil([&] { return h.hasAction(ActionType::Takeoff); }, 1.0));
  h.in.flight_state = FlightState::Flying;
  h.at(0, 0, 0.9, 0);
  ASSERT_TRUE(h.runUntil([&] { return h.hasAction(ActionType::TrackerFinishInit); }, 5.0));
  // The map does not come: after init_good_timeout the hover attempt starts, climbing.
  ASSERT_TRUE(h.runUntil([&] { return h.hasAction(ActionType::TrackerReset); }, 3.0));
  EXPECT_TRUE(h.hasEvent(Severity::Warning, "retrying climbing (attempt 2 of 5)"));
  const auto starts = [&] { return std::count(h.actions.begin(), h.actions.end(), ActionType::TrackerStartInit); };
  ASSERT_TRUE(h.runUntil([&] { return starts() == 2; }, 2.0));
  const ExecutorOutput out = h.step();
  EXPECT_EQ(out.guidance.mode, GuidanceMode::Direct);
  EXPECT_DOUBLE_EQ(out.guidance.direct.linear_z, 0.3);
}

TEST(Executor, AutoInitDrivesTheMapInitialisation) {
  FakeTracker tracker;
  ExecutorOptions tum;
  tum.init_on_ground = false;  // tum_ardrone's sequence: the first keyframe at the hover
  Harness h(tum, &tracker);
  EXPECT_TRUE(h.ex.checkRunnable(parse("autoInit 500 800")).empty());
  h.load("autoInit 500 800 4000 0.5\nland");
  h.in.flight_state = FlightState::Landed;
  ExecutorOutput out = h.step();
  EXPECT_EQ(out.actions, std::vector<ActionType>{ActionType::Takeoff});
  h.in.flight_state = FlightState::Flying;
  h.at(0, 0, 1, 0);
  // riseMs 4 s, then 1 s, then the first keyframe.
  ASSERT_TRUE(h.runUntil([&] { return h.hasAction(ActionType::TrackerStartInit); }, 6.0));
  EXPECT_NEAR(h.now, 5.01, 0.02);
  h.in.tracker_state = TrackerState::Initializing;
  // Climb for moveMs 0.5 s at 0.6 × speed 0.5.
  out = h.step();
  EXPECT_EQ(out.guidance.mode, GuidanceMode::Direct);
  EXPECT_DOUBLE_EQ(out.guidance.direct.linear_z, 0.3);
  EXPECT_DOUBLE_EQ(out.guidance.direct.linear_x, 0.0);
  h.runUntil([] { return false; }, 0.5);
  EXPECT_EQ(h.ex.guidance().mode, GuidanceMode::FirmwareHover);  // waitMs 0.8 s
  ASSERT_TRUE(h.runUntil([&] { return h.hasAction(ActionType::TrackerFinishInit); }, 1.0));
  h.in.tracker_state = TrackerState::Good;
  h.at(0, 0, 1.2, 0.05);
  ASSERT_TRUE(h.runUntil([&] { return h.ex.currentCommand()->type == CommandType::Land; }, 1.0));
  EXPECT_TRUE(h.hasEvent(Severity::Info, "map initialised"));
  EXPECT_FALSE(h.hasAction(ActionType::TrackerReset));
}

TEST(Executor, AutoInitRetriesDescendingThenFails) {
  FakeTracker tracker;
  ExecutorOptions o;
  o.init_max_attempts = 3;
  Harness h(o, &tracker);
  h.load("autoTakeover 500 800 4000 0.5\nland");
  h.in.flight_state = FlightState::Flying;
  h.in.tracker_state = TrackerState::Lost;  // the tracker never initialises
  h.at(0, 0, 1, 0);
  h.step();
  EXPECT_FALSE(h.hasAction(ActionType::Takeoff));  // autoTakeover: already flying
  ASSERT_TRUE(h.runUntil([&] { return h.hasAction(ActionType::TrackerReset); }, 3.0));
  EXPECT_TRUE(h.hasEvent(Severity::Warning, "retrying descending"));
  // Second attempt: after the first keyframe, the move goes down at 0.3 × 0.5.
  const auto starts = [&] { return std::count(h.actions.begin(), h.actions.end(), ActionType::TrackerStartInit); };
  ASSERT_TRUE(h.runUntil([&] { return starts() == 2; }, 3.0));
  const ExecutorOutput out = h.step();
  EXPECT_EQ(out.guidance.mode, GuidanceMode::Direct);
  EXPECT_DOUBLE_EQ(out.guidance.direct.linear_z, -0.15);
  ASSERT_TRUE(h.runUntil([&] { return h.idle(); }, 10.0));
  EXPECT_TRUE(h.hasEvent(Severity::Error, "failed 3 times"));
  EXPECT_EQ(h.ex.guidance().mode, GuidanceMode::Hold);  // airborne: holds where it is
}

TEST(Executor, AutoTakeoverOnTheGroundFails) {
  FakeTracker tracker;
  Harness h({}, &tracker);
  h.load("autoTakeover");
  h.in.flight_state = FlightState::Landed;
  h.step();
  EXPECT_TRUE(h.idle());
  EXPECT_TRUE(h.hasEvent(Severity::Error, "already flying"));
}

// ---- failures, clear, land now, suspension ------------------------------------------------------------------

TEST(Executor, TargetRefusedByTheGeofenceAbortsThePlan) {
  Harness h;
  h.ex.setTargetCheck([](const Pose4& p) -> std::optional<std::string> {
    if (p.x > 3) return std::string("outside the geofence");
    return std::nullopt;
  });
  h.load("setStayTime 0\ngoto 0 1 1 0\ngoto 0 5 1 0\ngoto 0 0 1 0\nland");
  h.in.flight_state = FlightState::Flying;
  h.at(1, 0, 1, 0);
  h.step();
  EXPECT_TRUE(h.idle());
  EXPECT_TRUE(h.hasEvent(Severity::Error, "3:1: goto 0 5 1 0: outside the geofence; the plan is aborted (2 queued"));
  EXPECT_EQ(h.ex.guidance().mode, GuidanceMode::Hold);
  EXPECT_DOUBLE_EQ(h.ex.guidance().target.x, 1.0);
}

TEST(Executor, ClearHoldsOrFallsBackToFirmwareHover) {
  Harness h;
  h.load("goto 0 1 1 0\nland");
  h.step();
  h.ex.clear(Pose4{2, 3, 1, 0}, h.now);
  ExecutorOutput out = h.step();
  EXPECT_TRUE(h.idle());
  EXPECT_EQ(out.guidance.mode, GuidanceMode::Hold);
  EXPECT_DOUBLE_EQ(out.guidance.target.x, 2.0);
  EXPECT_TRUE(h.hasEvent(Severity::Info, "cleared 2 command(s)"));
  h.ex.clear(std::nullopt, h.now);
  EXPECT_EQ(h.step().guidance.mode, GuidanceMode::FirmwareHover);
}

TEST(Executor, LandNowActsEvenWhileSuspended) {
  Harness h;
  h.load("goto 0 1 1 0\ngoto 0 2 1 0");
  h.step();
  h.ex.suspend(h.now);
  h.ex.landNow(h.now);
  std::vector<ActionType> actions;
  std::vector<PlanEvent> events;
  h.ex.takePending(&actions, &events);
  EXPECT_EQ(actions, std::vector<ActionType>{ActionType::Land});
  EXPECT_TRUE(h.ex.queue().empty());
  EXPECT_EQ(h.ex.currentCommand()->type, CommandType::Land);
  EXPECT_TRUE(h.ex.landing());
  h.ex.reissueLand();
  h.ex.takePending(&actions, &events);
  EXPECT_EQ(actions.size(), 2u);
}

TEST(Executor, SuspensionFreezesTimers) {
  Harness h;
  h.load("hover 2\nland");
  h.step();
  h.runUntil([] { return false; }, 1.0);
  h.ex.suspend(h.now);
  h.now += 10.0;  // ten seconds of stale state: no updates
  h.ex.resume(h.now);
  h.runUntil([] { return false; }, 0.9);
  EXPECT_EQ(h.ex.currentCommand()->type, CommandType::Hover);
  EXPECT_TRUE(h.runUntil([&] { return h.ex.currentCommand()->type == CommandType::Land; }, 0.2));
}
