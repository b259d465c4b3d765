// Waiting on the simulator's clock in the rostest nodes that fly ardrone_sim (driver_sim, estimator_sim,
// mission_sim): the simulator owns /clock, so waits are bounded in sim time, with a wall-time bound too should the
// clock stop.
#pragma once

#include <functional>

#include <ros/ros.h>

namespace ardrone_nav_test {

// Waits until pred() holds, for at most `sim_seconds` of sim time (counted from the first non-zero clock) and
// `wall_seconds` of wall time; returns pred() at the end.
inline bool waitFor(const std::function<bool()>& pred, double sim_seconds, double wall_seconds = 120.0) {
  const ros::WallTime wall_end = ros::WallTime::now() + ros::WallDuration(wall_seconds);
  ros::Time sim_end;
  while (ros::ok() && ros::WallTime::now() < wall_end) {
    if (pred()) return true;
    const ros::Time now = ros::Time::now();
    if (!now.isZero()) {
      if (sim_end.isZero()) sim_end = now + ros::Duration(sim_seconds);
      if (now > sim_end) break;
    }
    ros::WallDuration(0.005).sleep();
  }
  return pred();
}

// Sleeps `seconds` of sim time.
inline void sleepSim(double seconds) {
  const ros::Time end = ros::Time::now() + ros::Duration(seconds);
  waitFor([&] { return ros::Time::now() >= end; }, seconds + 1.0, 10.0 * seconds + 30.0);
}

}  // namespace ardrone_nav_test
