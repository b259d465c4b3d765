/**
 * @file driver_link.h
 * @brief The Link the Driver nodelet uses, from its parameters: live sockets to ~drone_ip, or a replay of
 * ~replay_file, either one recorded to ~record_file when that is set.
 */
#pragma once

#include <functional>
#include <memory>

#include "ardrone_nav/core/driver/link.h"
#include "ardrone_nav/ros/driver_parameters.h"

namespace ardrone_nav {

/**
 * @brief Opens the link.
 * @param stamp_clock the arrival clock (ROS time), also used to start a replay at "now"
 * @throws DriverParameterError naming the parameter whose socket, file or capture could not be opened
 */
std::unique_ptr<core::Link> openDriverLink(const DriverParameters& params, const std::function<double()>& stamp_clock);

}  // namespace ardrone_nav
