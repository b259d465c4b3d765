/**
 * @file safety.h
 * @brief The autopilot's safety state machine: stale state, link loss and return, the geofence box, low battery.
 *
 * It decides, it does not act: every evaluation says whether the state is fresh enough to control on, whether
 * the link is lost or just came back, and whether the drone must land now, with the reason in words. The
 * autopilot (plan/autopilot.h) turns that into firmware hover, a paused plan, position hold or a landing.
 * Time is an input (seconds), so every transition is tested with synthetic times.
 */
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "ardrone_nav/core/control/types.h"

namespace ardrone_nav {
namespace core {

/// A box in `map` that targets must lie in and the drone must stay in.
struct Geofence {
  bool enabled = true;
  double min_x = -10.0, max_x = 10.0;  ///< m
  double min_y = -10.0, max_y = 10.0;  ///< m
  double min_z = -0.5, max_z = 4.0;    ///< m (0 = the height of the takeoff point)
  /// A breach is the estimate outside the box grown by this much (m): a target on the edge, overshot by a few
  /// centimetres, must not land the drone.
  double breach_margin = 0.5;

  /// Inside the box grown by `margin` (always true when disabled).
  bool contains(const Pose4& p, double margin = 0.0) const;
  /// "x [-10, 10] y [-10, 10] z [-0.5, 4] m".
  std::string describe() const;
  /// Empty when the box is well formed, else what is wrong with it.
  std::string validate() const;
};

struct SafetyOptions {
  double state_timeout = 0.110;  ///< s without a new predicted state: firmware hover (tum_ardrone's 110 ms)
  double low_battery_percent = 20.0;  ///< land below this (the firmware refuses to take off below 20 %)
  double low_battery_hold = 1.0;      ///< s the battery must stay below the threshold (one noisy sample is not enough)
  double battery_recovered_margin = 5.0;  ///< percent above the threshold at which a low battery counts as swapped
  Geofence geofence;
};

/// The driver's view of the link (ardrone_nav/LinkStatus), as far as the autopilot cares.
enum class LinkStatus {
  Unknown,  ///< no link status heard: the link counts as up
  Up,       ///< connecting, connected or degraded
  Lost,     ///< no navdata for the driver's lost timeout: the drone hovers on its own, then lands
};

/// One evaluation of the supervisor.
struct SafetyVerdict {
  bool state_fresh = false;    ///< a predicted state arrived within state_timeout
  bool link_lost = false;      ///< the link is lost now
  bool link_returned = false;  ///< the link came back since the previous evaluation
  bool land = false;           ///< land now: a breach or a low battery (reported once per flight and cause)
  std::vector<std::string> events;  ///< what changed since the previous evaluation, in words
};

class SafetySupervisor {
 public:
  explicit SafetySupervisor(const SafetyOptions& options = {}) : options_(options) {}

  void setOptions(const SafetyOptions& options) { options_ = options; }
  const SafetyOptions& options() const { return options_; }

  /// A predicted state arrived at `now` (s, the clock evaluate() is called with).
  void onState(const DroneState& state, double now);
  void onLink(LinkStatus status);
  void onBattery(double percent, double now);
  void onFlightState(FlightState state);

  /**
   * @brief The verdict at `now`.
   * @param in_control whether the autopilot is controlling the drone: stale state, geofence and battery matter
   *                   only then (a stopped autopilot has handed the drone to someone else).
   */
  SafetyVerdict evaluate(double now, bool in_control);

  /// Why a target may not be flown to (outside the geofence, not finite), or nothing when it may.
  std::optional<std::string> checkTarget(const Pose4& target) const;
  /// Why the drone may not take off now (low battery), or nothing.
  std::optional<std::string> checkTakeoff() const;

  bool hasState() const { return has_state_; }
  const DroneState& latestState() const { return state_; }
  bool stateFresh(double now) const { return has_state_ && now - state_arrival_ <= options_.state_timeout; }
  double stateAge(double now) const { return has_state_ ? now - state_arrival_ : -1.0; }
  FlightState flightState() const { return flight_state_; }
  LinkStatus linkStatus() const { return link_; }
  double batteryPercent() const { return battery_; }  ///< < 0: unknown
  bool batteryLow() const { return battery_low_; }

  /// The fallbacks in force at the last evaluation, in words ("stale_state: ...").
  const std::vector<std::string>& activeFallbacks() const { return active_; }

 private:
  SafetyOptions options_;
  bool has_state_ = false;
  DroneState state_;
  double state_arrival_ = 0.0;
  LinkStatus link_ = LinkStatus::Unknown;
  LinkStatus reported_link_ = LinkStatus::Unknown;
  FlightState flight_state_ = FlightState::Unknown;
  double battery_ = -1.0;
  double battery_below_since_ = -1.0;
  bool battery_low_ = false;
  bool was_fresh_ = false;
  bool was_in_control_ = false;
  bool breach_landed_ = false;   // a breach landing was asked for this flight
  bool battery_landed_ = false;  // a low-battery landing was asked for this flight
  std::vector<std::string> active_;
};

}  // namespace core
}  // namespace ardrone_nav
