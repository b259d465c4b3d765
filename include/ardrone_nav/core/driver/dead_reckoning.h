/**
 * @file dead_reckoning.h
 * @brief Navdata dead reckoning: the horizontal position integrated from the drone's velocity estimate and yaw,
 * the altitude from its sonar. One function, deadReckonNavdata(), used for ardrone/odometry and by the state
 * estimator's odometry-only path, so that both integrate the same way.
 *
 * Frames (REP 103): the odometry frame has z up and its origin where integration started; the velocity input is
 * the drone's horizontal velocity in its heading frame (x forward, y left), which is what the firmware's
 * optical-flow estimate (demo vx, vy with ardrone_autonomy's y flip) is: the firmware compensates tilt, so only
 * the yaw rotates it into the odometry frame. Integration is trapezoidal in the odometry frame.
 */
#pragma once

#include <cstdint>

#include "ardrone_nav/core/protocol/navdata.h"

namespace ardrone_nav {
namespace core {

/// One navdata sample as dead reckoning needs it, in SI units and REP 103 signs.
struct DeadReckoningInput {
  double stamp = 0.0;     ///< s
  double roll = 0.0;      ///< rad
  double pitch = 0.0;     ///< rad
  double yaw = 0.0;       ///< rad (the drone's heading, counter-clockwise positive)
  double vx = 0.0;        ///< m/s, forward, heading frame
  double vy = 0.0;        ///< m/s, left, heading frame
  double vz = 0.0;        ///< m/s, up
  double altitude = 0.0;  ///< m above the ground below (sonar)
};

/// The input from a navdata packet (demo option, ardrone_autonomy's signs, units.h conversions).
DeadReckoningInput deadReckoningInput(const NavdataPacket& packet, double stamp);

/// Settings of the integration.
struct DeadReckoningOptions {
  /// A step longer than this (s) is a gap: the position holds and integration restarts from the new sample.
  double max_step = 0.5;
};

/// The integrator's memory; default-constructed = start at the origin with the next sample.
struct DeadReckoningState {
  bool initialized = false;
  double stamp = 0.0;         ///< of the last sample integrated
  double x = 0.0, y = 0.0;    ///< m, odometry frame
  double vx_odom = 0.0, vy_odom = 0.0;  ///< m/s, the last sample's velocity in the odometry frame
  std::uint64_t samples = 0;  ///< samples integrated
  std::uint64_t gaps = 0;     ///< steps longer than max_step
  std::uint64_t rejected = 0; ///< samples older than the last one, or non-finite (skipped)
};

/// The dead-reckoned pose and twist after one sample.
struct DeadReckoningOutput {
  double x = 0.0, y = 0.0, z = 0.0;           ///< m, odometry frame (z = altitude)
  double roll = 0.0, pitch = 0.0, yaw = 0.0;  ///< rad
  double vx = 0.0, vy = 0.0, vz = 0.0;        ///< m/s, heading frame (as given)
  double vx_odom = 0.0, vy_odom = 0.0;        ///< m/s, odometry frame
  bool integrated = false;                    ///< false for the first sample, after a gap, or a rejected one
};

/**
 * @brief Integrates one sample into `state` and returns the pose.
 *
 * The first sample (and the first after a gap) only sets the start; a sample that is older than or as old as
 * the last integrated one, or has a non-finite value, changes nothing (counted in state.rejected).
 */
DeadReckoningOutput deadReckonNavdata(DeadReckoningState& state, const DeadReckoningInput& input,
                                      const DeadReckoningOptions& options = {});

}  // namespace core
}  // namespace ardrone_nav
