/**
 * @file driver_conversions.h
 * @brief The driver core's samples as ROS messages, with ardrone_autonomy's conventions where it has one.
 *
 * ardrone_autonomy (src/ardrone_driver.cpp): rotX = phi / 1000, rotY = -theta / 1000, rotZ = -psi / 1000 (deg),
 * altd in mm, vx = vx, vy = -vy, vz = -vz (mm/s), accelerations in g with the same flips, state =
 * ctrl_state >> 16, tm in microseconds; sensor_msgs/Imu with the orientation from (rotX, rotY, rotZ), gyros with
 * the y/z flips; ardrone/mag the raw magnetometer normalised. The unit conversions themselves are the core's
 * (core/protocol/units.h), so a unit or sign is decided in one place.
 */
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include <geometry_msgs/Quaternion.h>
#include <geometry_msgs/Vector3Stamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/time.h>
#include <sensor_msgs/Imu.h>

#include "ardrone_nav/DroneState.h"
#include "ardrone_nav/LinkStatus.h"
#include "ardrone_nav/Navdata.h"
#include "ardrone_nav/core/driver/dead_reckoning.h"
#include "ardrone_nav/core/driver/driver.h"
#include "ardrone_nav/core/driver/navdata_receiver.h"

namespace ardrone_nav {

/// Seconds as ros::Time; anything before the epoch (sim time not started yet) becomes time zero.
ros::Time toRosTime(double seconds);

/// The quaternion of roll, pitch, yaw (rad, REP 103: R = Rz(yaw) Ry(pitch) Rx(roll)).
geometry_msgs::Quaternion quaternionFromRollPitchYaw(double roll, double pitch, double yaw);

/// Fills every field of ardrone_nav/Navdata from one sample.
void toNavdataMsg(const core::NavdataSample& sample, const std::string& frame_id, Navdata& msg);

/// sensor_msgs/Imu: orientation, angular velocity (rad/s), linear acceleration (m/s^2) in the ROS body frame.
void toImuMsg(const core::NavdataSample& sample, const std::string& frame_id,
              const std::array<double, 9>& orientation_covariance,
              const std::array<double, 9>& angular_velocity_covariance,
              const std::array<double, 9>& linear_acceleration_covariance, sensor_msgs::Imu& msg);

/// ardrone/mag as ardrone_autonomy publishes it: the raw magnetometer (drone frame) normalised to unit length.
/// False when its magnitude is zero (no magnetometer data): nothing to publish.
bool toMagMsg(const core::NavdataSample& sample, const std::string& frame_id, geometry_msgs::Vector3Stamped& msg);

/// nav_msgs/Odometry of the dead reckoning: pose in `odom_frame`, twist in `base_frame` (REP 105).
void toOdometryMsg(const core::DeadReckoningOutput& dr, const core::NavdataSample& sample,
                   const std::string& odom_frame, const std::string& base_frame, nav_msgs::Odometry& msg);

/// The name of a major control state ("landed", "hovering", ...; "unknown" beyond 9).
const char* droneStateName(std::uint32_t major_state);

/// ardrone_nav/DroneState from a packet's state word and demo option.
void toDroneStateMsg(const core::NavdataSample& sample, const std::string& frame_id, DroneState& msg);

/// What of a packet DroneState shows, as one word to compare packets by (the ACK bit and the watchdog flag,
/// which change with every handshake and every late datagram, are left out).
std::uint64_t droneStateKey(const core::NavdataPacket& packet);

/// ardrone_nav/LinkStatus from the driver's status snapshot.
void toLinkStatusMsg(const core::DriverStatus& status, const core::DroneEndpoints& drone, const ros::Time& stamp,
                     LinkStatus& msg);

}  // namespace ardrone_nav
