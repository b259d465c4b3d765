#include "ardrone_nav/core/control/safety.h"

#include <cmath>
#include <cstdio>

namespace ardrone_nav {
namespace core {

namespace {

std::string format(const char* fmt, double a = 0, double b = 0, double c = 0, double d = 0) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), fmt, a, b, c, d);
  return buf;
}

}  // namespace

bool Geofence::contains(const Pose4& p, double margin) const {
  if (!enabled) return true;
  return p.x >= min_x - margin && p.x <= max_x + margin && p.y >= min_y - margin && p.y <= max_y + margin &&
         p.z >= min_z - margin && p.z <= max_z + margin;
}

std::string Geofence::describe() const {
  if (!enabled) return "disabled";
  char buf[160];
  std::snprintf(buf, sizeof(buf), "x [%g, %g] y [%g, %g] z [%g, %g] m", min_x, max_x, min_y, max_y, min_z, max_z);
  return buf;
}

std::string Geofence::validate() const {
  const double v[] = {min_x, max_x, min_y, max_y, min_z, max_z, breach_margin};
  for (double x : v) {
    if (!std::isfinite(x)) return "the geofence has a bound that is not a finite number";
  }
  if (min_x >= max_x) return format("geofence: min_x %g is not below max_x %g", min_x, max_x);
  if (min_y >= max_y) return format("geofence: min_y %g is not below max_y %g", min_y, max_y);
  if (min_z >= max_z) return format("geofence: min_z %g is not below max_z %g", min_z, max_z);
  if (breach_margin < 0.0) return format("geofence: breach_margin %g is negative", breach_margin);
  return {};
}

void SafetySupervisor::onState(const DroneState& state, double now) {
  state_ = state;
  state_arrival_ = now;
  has_state_ = true;
}

void SafetySupervisor::onLink(LinkStatus status) { link_ = status; }

void SafetySupervisor::onBattery(double percent, double now) {
  if (!std::isfinite(percent)) return;
  battery_ = percent;
  if (percent < options_.low_battery_percent) {
    if (battery_below_since_ < 0.0) battery_below_since_ = now;
    if (now - battery_below_since_ >= options_.low_battery_hold) battery_low_ = true;
  } else {
    battery_below_since_ = -1.0;
    // Hysteresis: a reading just above the threshold is noise, a much higher one is a new battery.
    if (percent >= options_.low_battery_percent + options_.battery_recovered_margin) battery_low_ = false;
  }
}

void SafetySupervisor::onFlightState(FlightState state) { flight_state_ = state; }

SafetyVerdict SafetySupervisor::evaluate(double now, bool in_control) {
  SafetyVerdict v;
  v.state_fresh = stateFresh(now);
  if (in_control) {
    if (!v.state_fresh && (was_fresh_ || !was_in_control_)) {
      v.events.push_back(has_state_ ? format("stale_state: no new predicted state for %.0f ms (timeout %.0f ms): "
                                             "firmware hover",
                                             1e3 * (now - state_arrival_), 1e3 * options_.state_timeout)
                                    : std::string("stale_state: no predicted state received yet: firmware hover"));
    } else if (v.state_fresh && !was_fresh_ && was_in_control_) {
      v.events.push_back("state_fresh: predicted state flowing again: control resumes");
    }
  }
  was_fresh_ = v.state_fresh;
  was_in_control_ = in_control;

  v.link_lost = link_ == LinkStatus::Lost;
  if (v.link_lost && reported_link_ != LinkStatus::Lost) {
    v.events.push_back(in_control ? "link_lost: the drone is out of reach (its firmware hovers, then lands): "
                                    "plan paused"
                                  : "link_lost: the drone is out of reach");
  } else if (!v.link_lost && reported_link_ == LinkStatus::Lost) {
    v.link_returned = true;
    v.events.push_back(in_control ? "link_back: the drone is reachable again: holding position, the plan waits "
                                    "for start"
                                  : "link_back: the drone is reachable again");
  }
  reported_link_ = link_;

  // Each cause lands once per flight; a landing (or, without navdata, coming back inside the box) re-arms it.
  if (flight_state_ == FlightState::Landed) {
    breach_landed_ = false;
    battery_landed_ = false;
  }
  const Geofence& fence = options_.geofence;
  const bool outside = has_state_ && !fence.contains(state_.pose, fence.breach_margin);
  if (has_state_ && fence.contains(state_.pose, fence.breach_margin)) breach_landed_ = false;
  if (battery_below_since_ >= 0.0 && now - battery_below_since_ >= options_.low_battery_hold) battery_low_ = true;

  if (in_control && mayBeAirborne(flight_state_)) {
    if (outside && v.state_fresh && !breach_landed_) {
      v.land = true;
      breach_landed_ = true;
      v.events.push_back(format("geofence_breach: the estimate (%.2f, %.2f, %.2f) m is outside the geofence "
                                "grown by %.2f m: landing, plan cleared",
                                state_.pose.x, state_.pose.y, state_.pose.z, fence.breach_margin) +
                         " (" + fence.describe() + ")");
    }
    if (battery_low_ && !battery_landed_) {
      v.land = true;
      battery_landed_ = true;
      v.events.push_back(format("low_battery: %.0f %% is below %.0f %%: landing, plan cleared", battery_,
                                options_.low_battery_percent));
    }
  }

  active_.clear();
  if (in_control && !v.state_fresh) {
    active_.push_back(has_state_ ? format("stale_state: last predicted state %.0f ms ago: firmware hover",
                                          1e3 * (now - state_arrival_))
                                 : std::string("stale_state: no predicted state yet: firmware hover"));
  }
  if (v.link_lost) active_.push_back("link_lost: plan paused");
  if (outside) active_.push_back("geofence_breach: outside the geofence");
  if (battery_low_) active_.push_back(format("low_battery: %.0f %%", battery_));
  return v;
}

std::optional<std::string> SafetySupervisor::checkTarget(const Pose4& t) const {
  if (!std::isfinite(t.x) || !std::isfinite(t.y) || !std::isfinite(t.z) || !std::isfinite(t.yaw)) {
    return std::string("the target is not finite");
  }
  if (!options_.geofence.contains(t)) {
    return format("the target (%.2f, %.2f, %.2f) m is outside the geofence ", t.x, t.y, t.z) + "(" +
           options_.geofence.describe() + ")";
  }
  return std::nullopt;
}

std::optional<std::string> SafetySupervisor::checkTakeoff() const {
  if (battery_low_) {
    return format("the battery is low (%.0f %% < %.0f %%)", battery_, options_.low_battery_percent);
  }
  return std::nullopt;
}

}  // namespace core
}  // namespace ardrone_nav
