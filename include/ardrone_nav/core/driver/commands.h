/**
 * @file commands.h
 * @brief The command side of the driver: cmd_vel to AT*PCMD (ardrone_autonomy's mapping), the hover rules, and
 * the REF state (take-off, land, emergency) written on every 10 ms tick.
 *
 * Times here are seconds of the steady clock: a command's age and the emergency pulse are link timing, which
 * never follows sim time.
 */
#pragma once

#include <cstdint>
#include <deque>
#include <utility>

#include "ardrone_nav/core/protocol/at_commands.h"

namespace ardrone_nav {
namespace core {

/// A velocity command as geometry_msgs/Twist carries it on cmd_vel: fractions of the drone's configured limits.
struct TwistCommand {
  double linear_x = 0.0;   ///< forward tilt fraction (> 0 flies forward)
  double linear_y = 0.0;   ///< left tilt fraction (> 0 flies left)
  double linear_z = 0.0;   ///< climb fraction (> 0 climbs)
  double angular_x = 0.0;  ///< non-zero only to keep the drone out of firmware hover when all else is zero
  double angular_y = 0.0;  ///< idem
  double angular_z = 0.0;  ///< yaw-rate fraction (> 0 turns counter-clockwise, REP 103)
};

/// Below this magnitude a cmd_vel component counts as zero for the hover rule (ardrone_autonomy's epsilon).
constexpr double kHoverEpsilon = 1e-6;

/**
 * @brief Maps cmd_vel to PCMD arguments as ardrone_autonomy does: roll = -linear.y, pitch = -linear.x,
 * gaz = linear.z, yaw = -angular.z, each clamped to [-1, 1]; when all of linear.x/y/z and angular.x/y/z are zero
 * the flag is 0 (firmware hover) and the arguments are zero, otherwise the flag is kPcmdProgressive.
 *
 * A command with a non-finite component is not a command: it maps to hover.
 */
PcmdArgs twistToPcmd(const TwistCommand& twist);

/// True when every component is finite.
bool isFinite(const TwistCommand& twist);

/// Settings of the command side.
struct CommandOptions {
  /// A cmd_vel older than this (steady seconds) no longer moves the drone: the sender sends hover instead.
  /// 0 disables the rule (ardrone_autonomy's behaviour: the last command holds until the next).
  double cmd_vel_timeout = 0.5;
  /// How long REF carries the emergency bit after ardrone/reset; the drone acts on the 0 -> 1 edge, and a pulse
  /// of several ticks survives the loss of a datagram.
  double emergency_pulse = 0.1;
};

/// Counters of the command side.
struct CommandCounters {
  std::uint64_t velocity_commands = 0;   ///< cmd_vel messages accepted
  std::uint64_t rejected_commands = 0;   ///< cmd_vel with a non-finite component (sent as hover)
  std::uint64_t stale_ticks = 0;         ///< ticks that sent hover because the last cmd_vel was too old
  std::uint64_t takeoffs = 0, landings = 0, emergencies = 0, flat_trims = 0, magneto_calibrations = 0;
};

/**
 * @brief The latest commands and what one sender tick writes from them.
 *
 * Not synchronised: the driver calls it under its command mutex (cmd_vel and the services come from ROS
 * callback threads, ticks from the sender thread).
 */
class CommandState {
 public:
  explicit CommandState(const CommandOptions& options = {}) : options_(options) {}

  void setVelocity(const TwistCommand& twist, double now);
  /// REF take-off bit on (kept until land() or emergency()).
  void takeoff();
  /// REF take-off bit off.
  void land();
  /// Emergency toggle: a pulse of the REF emergency bit, with the take-off bit off (so that the drone does not
  /// take off again when the emergency is cleared). A toggle asked during a pulse follows it after a gap.
  void emergency(double now);
  /// AT*FTRIM on the next tick.
  void flatTrim();
  /// AT*CALIB=..,0 (magnetometer) on the next tick.
  void calibrateMagnetometer();

  /// The PCMD a tick at `now` sends: hover when no cmd_vel came, when the last one is older than the timeout, or
  /// when it maps to hover.
  PcmdArgs pcmdAt(double now) const;
  /// The REF bits a tick at `now` sends.
  std::uint32_t refBitsAt(double now) const;

  /// Writes one tick's commands: REF, PCMD, then any pending FTRIM and CALIB (each sent once).
  void writeTick(double now, AtEncoder& encoder);

  bool takeoffRequested() const { return takeoff_; }
  const CommandCounters& counters() const { return counters_; }
  const CommandOptions& options() const { return options_; }

 private:
  CommandOptions options_;
  CommandCounters counters_;
  PcmdArgs pcmd_;               // the last cmd_vel, mapped
  bool have_velocity_ = false;
  double velocity_time_ = 0.0;  // steady time of the last cmd_vel
  bool takeoff_ = false;
  std::deque<std::pair<double, double>> pulses_;  // emergency pulses [start, end), the current and one queued
  bool flat_trim_pending_ = false;
  bool calib_pending_ = false;
};

}  // namespace core
}  // namespace ardrone_nav
