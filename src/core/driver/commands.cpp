#include "ardrone_nav/core/driver/commands.h"

#include <algorithm>
#include <cmath>

namespace ardrone_nav {
namespace core {

namespace {

float clampFraction(double v) { return static_cast<float>(std::clamp(v, -1.0, 1.0)); }

bool nearZero(double v) { return std::fabs(v) < kHoverEpsilon; }

}  // namespace

bool isFinite(const TwistCommand& t) {
  return std::isfinite(t.linear_x) && std::isfinite(t.linear_y) && std::isfinite(t.linear_z) &&
         std::isfinite(t.angular_x) && std::isfinite(t.angular_y) && std::isfinite(t.angular_z);
}

PcmdArgs twistToPcmd(const TwistCommand& t) {
  PcmdArgs p;  // flag 0, all zero: hover
  if (!isFinite(t)) return p;
  if (nearZero(t.linear_x) && nearZero(t.linear_y) && nearZero(t.linear_z) && nearZero(t.angular_x) &&
      nearZero(t.angular_y) && nearZero(t.angular_z)) {
    return p;
  }
  p.flag = kPcmdProgressive;
  p.roll = clampFraction(-t.linear_y);
  p.pitch = clampFraction(-t.linear_x);
  p.gaz = clampFraction(t.linear_z);
  p.yaw = clampFraction(-t.angular_z);
  return p;
}

void CommandState::setVelocity(const TwistCommand& twist, double now) {
  if (!isFinite(twist)) {
    ++counters_.rejected_commands;
  } else {
    ++counters_.velocity_commands;
  }
  pcmd_ = twistToPcmd(twist);
  have_velocity_ = true;
  velocity_time_ = now;
}

void CommandState::takeoff() {
  takeoff_ = true;
  ++counters_.takeoffs;
}

void CommandState::land() {
  takeoff_ = false;
  ++counters_.landings;
}

void CommandState::emergency(double now) {
  takeoff_ = false;
  // Each toggle needs its own 0 -> 1 edge: a toggle asked during a pulse starts after it, with a gap of clear
  // ticks in between (one queued toggle at most: more within a pulse would be undone by each other anyway).
  while (!pulses_.empty() && pulses_.front().second <= now) pulses_.pop_front();
  if (pulses_.size() >= 2) return;
  const double start = pulses_.empty() ? now : std::max(now, pulses_.back().second + options_.emergency_pulse);
  pulses_.emplace_back(start, start + options_.emergency_pulse);
  ++counters_.emergencies;
}

void CommandState::flatTrim() {
  flat_trim_pending_ = true;
  ++counters_.flat_trims;
}

void CommandState::calibrateMagnetometer() {
  calib_pending_ = true;
  ++counters_.magneto_calibrations;
}

PcmdArgs CommandState::pcmdAt(double now) const {
  if (!have_velocity_) return PcmdArgs{};
  if (options_.cmd_vel_timeout > 0.0 && now - velocity_time_ > options_.cmd_vel_timeout) return PcmdArgs{};
  return pcmd_;
}

std::uint32_t CommandState::refBitsAt(double now) const {
  std::uint32_t bits = kRefConstantBits;
  for (const auto& pulse : pulses_) {
    if (now >= pulse.first && now < pulse.second) return bits | kRefEmergencyBit;
  }
  if (takeoff_) bits |= kRefTakeoffBit;
  return bits;
}

void CommandState::writeTick(double now, AtEncoder& encoder) {
  encoder.ref(refBitsAt(now));
  const PcmdArgs p = pcmdAt(now);
  if (p.flag == 0 && have_velocity_ && pcmd_.flag != 0) ++counters_.stale_ticks;
  encoder.pcmd(p.flag, p.roll, p.pitch, p.gaz, p.yaw);
  if (flat_trim_pending_) {
    encoder.ftrim();
    flat_trim_pending_ = false;
  }
  if (calib_pending_) {
    encoder.calib(0);
    calib_pending_ = false;
  }
}

}  // namespace core
}  // namespace ardrone_nav
