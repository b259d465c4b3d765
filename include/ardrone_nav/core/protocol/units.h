/**
 * @file units.h
 * @brief The one place where navdata wire units become SI units, and where ardrone_autonomy's sign conventions
 *        are applied.
 *
 * The navdata structs (navdata_options.h) keep the drone's units: millidegrees, mm, mm/s, mg, deg/s and the
 * packed 11/21-bit clock. Everything downstream (the ROS layer, the filter) should convert here, so that a
 * unit or a sign is decided once.
 *
 * ardrone_autonomy, whose topics a compatible driver reproduces, publishes the drone's body frame with y and z
 * flipped (a ROS frame: x forward, y left, z up): rotX = phi, rotY = -theta, rotZ = -psi, vy = -vy, vz = -vz,
 * ay = -ay, az = -az.
 */
#pragma once

#include <array>
#include <cstdint>

#include "ardrone_nav/core/protocol/navdata_options.h"

namespace ardrone_nav {
namespace core {

constexpr double kPi = 3.14159265358979323846;
/// Standard gravity, m/s^2: what the accelerometers' "g" means.
constexpr double kStandardGravity = 9.80665;

// ----- scalar conversions ------------------------------------------------------------------------------------

/// Millidegrees (demo theta/phi/psi, euler_angles) to radians.
constexpr double millidegreesToRadians(double millidegrees) { return millidegrees * (kPi / 180000.0); }
/// Degrees to radians.
constexpr double degreesToRadians(double degrees) { return degrees * (kPi / 180.0); }
/// Millimetres (demo altitude, alt_temp_raw) to metres.
constexpr double millimetresToMetres(double millimetres) { return millimetres * 1e-3; }
/// mm/s (demo vx/vy/vz) to m/s.
constexpr double mmPerSecondToMetresPerSecond(double mm_per_second) { return mm_per_second * 1e-3; }
/// Milli-g (phys_accs) to m/s^2.
constexpr double milliGToMetresPerSecondSquared(double milli_g) { return milli_g * (1e-3 * kStandardGravity); }
/// deg/s (phys_gyros) to rad/s.
constexpr double degreesPerSecondToRadiansPerSecond(double degrees_per_second) {
  return degrees_per_second * (kPi / 180.0);
}

// ----- the navdata clock (NavdataTime::time, NavdataVision::time_capture) ----------------------------------

/// Bits of the clock's microsecond part (the low 21 bits); the high 11 bits are seconds, wrapping at 2048 s.
constexpr unsigned kNavdataTimeMicrosecondBits = 21;
constexpr std::uint32_t kNavdataTimeMicrosecondMask = (std::uint32_t{1} << kNavdataTimeMicrosecondBits) - 1;

/// Whole seconds of a clock word (0..2047).
constexpr std::uint32_t navdataTimeSeconds(std::uint32_t time) { return time >> kNavdataTimeMicrosecondBits; }
/// Microseconds of a clock word (the field holds up to 2^21 - 1; the drone keeps it below 10^6).
constexpr std::uint32_t navdataTimeMicroseconds(std::uint32_t time) { return time & kNavdataTimeMicrosecondMask; }
/// A clock word as seconds.
constexpr double navdataTimeToSeconds(std::uint32_t time) {
  return static_cast<double>(navdataTimeSeconds(time)) + static_cast<double>(navdataTimeMicroseconds(time)) * 1e-6;
}
/// A clock word from seconds (taken modulo 2048, as the 11-bit field wraps) and microseconds (masked to 21 bits).
constexpr std::uint32_t makeNavdataTime(std::uint32_t seconds, std::uint32_t microseconds) {
  return ((seconds & 0x7FFu) << kNavdataTimeMicrosecondBits) | (microseconds & kNavdataTimeMicrosecondMask);
}
/// A clock word from a time in seconds (the simulator's clock); negative or NaN gives 0, the seconds wrap.
constexpr std::uint32_t navdataTimeFromSeconds(double seconds) {
  if (!(seconds > 0.0)) return 0;  // also catches NaN
  // 2^53 us keeps the conversion exact-or-defined; a larger clock only wraps the seconds differently.
  const double micros = seconds * 1e6 + 0.5;
  const std::uint64_t total_us = micros < 9.007199254740992e15 ? static_cast<std::uint64_t>(micros) : 0;
  return makeNavdataTime(static_cast<std::uint32_t>((total_us / 1000000u) & 0x7FFu),
                         static_cast<std::uint32_t>(total_us % 1000000u));
}

// ----- ardrone_autonomy conventions ---------------------------------------------------------------------------

/// ardrone_autonomy's rotX, rotY, rotZ in degrees: (phi, -theta, -psi) / 1000.
constexpr std::array<double, 3> autonomyRotationDegrees(const NavdataDemo& demo) {
  return {static_cast<double>(demo.phi) / 1000.0, -static_cast<double>(demo.theta) / 1000.0,
          -static_cast<double>(demo.psi) / 1000.0};
}
/// The same angles in radians: roll, pitch, yaw in the ROS body frame (x forward, y left, z up).
constexpr std::array<double, 3> autonomyRotationRadians(const NavdataDemo& demo) {
  return {millidegreesToRadians(demo.phi), -millidegreesToRadians(demo.theta), -millidegreesToRadians(demo.psi)};
}
/// ardrone_autonomy's vx, vy, vz in mm/s: (vx, -vy, -vz).
constexpr std::array<double, 3> autonomyVelocityMmPerSecond(const NavdataDemo& demo) {
  return {static_cast<double>(demo.vx), -static_cast<double>(demo.vy), -static_cast<double>(demo.vz)};
}
/// The same velocity in m/s.
constexpr std::array<double, 3> autonomyVelocityMetresPerSecond(const NavdataDemo& demo) {
  return {mmPerSecondToMetresPerSecond(demo.vx), -mmPerSecondToMetresPerSecond(demo.vy),
          -mmPerSecondToMetresPerSecond(demo.vz)};
}
/// ardrone_autonomy's altd: the demo altitude in mm, unchanged.
constexpr std::int32_t autonomyAltitudeMillimetres(const NavdataDemo& demo) { return demo.altitude; }
/// ardrone_autonomy's state: the major control state (ctrl_state >> 16).
constexpr std::uint32_t autonomyState(const NavdataDemo& demo) { return demo.ctrl_state >> 16; }
/// ardrone_autonomy's ax, ay, az in g: (ax, -ay, -az) / 1000 of phys_accs (mg).
constexpr std::array<double, 3> autonomyAccelerationG(const NavdataPhysMeasures& phys) {
  return {static_cast<double>(phys.phys_accs[0]) / 1000.0, -static_cast<double>(phys.phys_accs[1]) / 1000.0,
          -static_cast<double>(phys.phys_accs[2]) / 1000.0};
}
/// The same acceleration in m/s^2.
constexpr std::array<double, 3> autonomyAccelerationMetresPerSecondSquared(const NavdataPhysMeasures& phys) {
  return {milliGToMetresPerSecondSquared(phys.phys_accs[0]), -milliGToMetresPerSecondSquared(phys.phys_accs[1]),
          -milliGToMetresPerSecondSquared(phys.phys_accs[2])};
}
/// Angular rates in rad/s with the same y/z flips: (gx, -gy, -gz) of phys_gyros (deg/s).
constexpr std::array<double, 3> autonomyAngularVelocityRadiansPerSecond(const NavdataPhysMeasures& phys) {
  return {degreesPerSecondToRadiansPerSecond(phys.phys_gyros[0]),
          -degreesPerSecondToRadiansPerSecond(phys.phys_gyros[1]),
          -degreesPerSecondToRadiansPerSecond(phys.phys_gyros[2])};
}

}  // namespace core
}  // namespace ardrone_nav
