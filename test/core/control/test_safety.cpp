#include <gtest/gtest.h>

#include <algorithm>

#include "ardrone_nav/core/control/safety.h"

using namespace ardrone_nav::core;

namespace {

DroneState at(double x, double y, double z) {
  DroneState s;
  s.pose = {x, y, z, 0.0};
  return s;
}

bool hasEvent(const SafetyVerdict& v, const std::string& prefix) {
  return std::any_of(v.events.begin(), v.events.end(), [&](const std::string& e) { return e.rfind(prefix, 0) == 0; });
}

}  // namespace

TEST(Safety, StaleStateAfterTheTimeout) {
  SafetySupervisor s;
  SafetyVerdict v = s.evaluate(0.0, true);
  EXPECT_FALSE(v.state_fresh);
  EXPECT_TRUE(hasEvent(v, "stale_state"));  // in control with no state at all: announced once
  EXPECT_FALSE(hasEvent(s.evaluate(0.01, true), "stale_state"));
  s.onState(at(0, 0, 1), 1.0);
  v = s.evaluate(1.0, true);
  EXPECT_TRUE(v.state_fresh);
  EXPECT_TRUE(hasEvent(v, "state_fresh"));
  EXPECT_TRUE(s.evaluate(1.109, true).state_fresh);
  v = s.evaluate(1.111, true);  // 111 ms > 110 ms
  EXPECT_FALSE(v.state_fresh);
  ASSERT_TRUE(hasEvent(v, "stale_state"));
  EXPECT_NE(v.events[0].find("firmware hover"), std::string::npos);
  EXPECT_EQ(s.activeFallbacks().size(), 1u);
  s.onState(at(0, 0, 1), 1.2);
  v = s.evaluate(1.2, true);
  EXPECT_TRUE(v.state_fresh);
  EXPECT_TRUE(hasEvent(v, "state_fresh"));
  EXPECT_TRUE(s.activeFallbacks().empty());
}

TEST(Safety, StaleStateIsNoFallbackWhenNotInControl) {
  SafetySupervisor s;
  const SafetyVerdict v = s.evaluate(5.0, false);
  EXPECT_FALSE(v.state_fresh);
  EXPECT_TRUE(v.events.empty());
  EXPECT_TRUE(s.activeFallbacks().empty());
}

TEST(Safety, LinkLossAndReturnAreEdges) {
  SafetySupervisor s;
  s.onState(at(0, 0, 1), 0.0);
  s.onLink(LinkStatus::Up);
  EXPECT_FALSE(s.evaluate(0.0, true).link_lost);
  s.onLink(LinkStatus::Lost);
  SafetyVerdict v = s.evaluate(0.01, true);
  EXPECT_TRUE(v.link_lost);
  EXPECT_TRUE(hasEvent(v, "link_lost"));
  v = s.evaluate(0.02, true);
  EXPECT_TRUE(v.link_lost);
  EXPECT_FALSE(hasEvent(v, "link_lost"));  // announced once
  s.onLink(LinkStatus::Up);
  v = s.evaluate(0.03, true);
  EXPECT_FALSE(v.link_lost);
  EXPECT_TRUE(v.link_returned);
  EXPECT_TRUE(hasEvent(v, "link_back"));
  EXPECT_FALSE(s.evaluate(0.04, true).link_returned);
}

TEST(Safety, TargetsOutsideTheGeofenceAreRefused) {
  SafetyOptions o;
  o.geofence = {true, -2, 2, -3, 3, 0, 2.5, 0.5};
  SafetySupervisor s(o);
  EXPECT_FALSE(s.checkTarget({1, 1, 1, 0}).has_value());
  EXPECT_FALSE(s.checkTarget({2, -3, 2.5, 0}).has_value());  // on the edge: inside
  const auto why = s.checkTarget({2.1, 0, 1, 0});
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("outside the geofence"), std::string::npos);
  EXPECT_NE(why->find("x [-2, 2]"), std::string::npos);
  EXPECT_TRUE(s.checkTarget({0, 0, 3, 0}).has_value());
  EXPECT_TRUE(s.checkTarget({0, 0, -0.1, 0}).has_value());
  EXPECT_TRUE(s.checkTarget({0, 0, std::nan(""), 0}).has_value());
  o.geofence.enabled = false;
  s.setOptions(o);
  EXPECT_FALSE(s.checkTarget({100, 0, 1, 0}).has_value());
  EXPECT_TRUE(s.checkTarget({0, 0, std::nan(""), 0}).has_value());
}

TEST(Safety, GeofenceValidation) {
  Geofence g;
  EXPECT_TRUE(g.validate().empty());
  g.min_x = 3;
  g.max_x = 1;
  EXPECT_NE(g.validate().find("min_x"), std::string::npos);
  g = Geofence{};
  g.breach_margin = -1;
  EXPECT_FALSE(g.validate().empty());
}

TEST(Safety, BreachLandsOncePerFlight) {
  SafetyOptions o;
  o.geofence = {true, -2, 2, -2, 2, -0.5, 2.5, 0.5};
  SafetySupervisor s(o);
  s.onFlightState(FlightState::Flying);
  s.onState(at(2.4, 0, 1), 0.0);  // outside the box but within the margin: no breach
  EXPECT_FALSE(s.evaluate(0.0, true).land);
  s.onState(at(2.6, 0, 1), 0.01);
  SafetyVerdict v = s.evaluate(0.01, true);
  EXPECT_TRUE(v.land);
  EXPECT_TRUE(hasEvent(v, "geofence_breach"));
  s.onState(at(2.7, 0, 1), 0.02);
  EXPECT_FALSE(s.evaluate(0.02, true).land);  // already landing
  s.onFlightState(FlightState::Landed);
  s.onState(at(2.7, 0, 0), 0.03);
  EXPECT_FALSE(s.evaluate(0.03, true).land);  // on the ground: nothing to do
  s.onFlightState(FlightState::Flying);       // someone took off out there: it lands again
  s.onState(at(2.7, 0, 1), 0.04);
  EXPECT_TRUE(s.evaluate(0.04, true).land);
}

TEST(Safety, BreachMattersOnlyInControl) {
  SafetySupervisor s;
  s.onFlightState(FlightState::Flying);
  s.onState(at(50, 0, 1), 0.0);
  EXPECT_FALSE(s.evaluate(0.0, false).land);
  EXPECT_TRUE(s.evaluate(0.01, true).land);
}

TEST(Safety, LowBatteryLandsAfterTheHoldTime) {
  SafetySupervisor s;  // 20 %, 1 s
  s.onFlightState(FlightState::Flying);
  s.onState(at(0, 0, 1), 0.0);
  s.onBattery(50, 0.0);
  EXPECT_FALSE(s.evaluate(0.0, true).land);
  s.onBattery(19, 1.0);
  EXPECT_FALSE(s.evaluate(1.5, true).land);  // below for 0.5 s only
  s.onBattery(25, 1.6);                      // a noisy dip: forgotten
  s.onBattery(19, 2.0);
  s.onState(at(0, 0, 1), 2.9);
  EXPECT_FALSE(s.evaluate(2.9, true).land);
  s.onState(at(0, 0, 1), 3.0);
  SafetyVerdict v = s.evaluate(3.0, true);
  EXPECT_TRUE(v.land);
  EXPECT_TRUE(hasEvent(v, "low_battery"));
  EXPECT_TRUE(s.batteryLow());
  EXPECT_FALSE(s.evaluate(3.01, true).land);  // once
  EXPECT_TRUE(s.checkTakeoff().has_value());
  s.onFlightState(FlightState::Landed);
  EXPECT_FALSE(s.evaluate(3.02, true).land);
  s.onBattery(22, 4.0);  // just above the threshold: still low (hysteresis)
  EXPECT_TRUE(s.batteryLow());
  s.onBattery(90, 5.0);  // a new battery
  EXPECT_FALSE(s.batteryLow());
  EXPECT_FALSE(s.checkTakeoff().has_value());
}

TEST(Safety, LowBatteryOnTheGroundDoesNotLandButRefusesTakeoff) {
  SafetySupervisor s;
  s.onFlightState(FlightState::Landed);
  s.onBattery(10, 0.0);
  s.onBattery(10, 2.0);
  EXPECT_FALSE(s.evaluate(2.0, true).land);
  EXPECT_TRUE(s.checkTakeoff().has_value());
}
