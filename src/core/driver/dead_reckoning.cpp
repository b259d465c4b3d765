#include "ardrone_nav/core/driver/dead_reckoning.h"

#include <cmath>

#include "ardrone_nav/core/protocol/units.h"

namespace ardrone_nav {
namespace core {

DeadReckoningInput deadReckoningInput(const NavdataPacket& packet, double stamp) {
  DeadReckoningInput in;
  in.stamp = stamp;
  const auto rpy = autonomyRotationRadians(packet.demo);
  in.roll = rpy[0];
  in.pitch = rpy[1];
  in.yaw = rpy[2];
  const auto v = autonomyVelocityMetresPerSecond(packet.demo);
  in.vx = v[0];
  in.vy = v[1];
  in.vz = v[2];
  in.altitude = millimetresToMetres(autonomyAltitudeMillimetres(packet.demo));
  return in;
}

DeadReckoningOutput deadReckonNavdata(DeadReckoningState& state, const DeadReckoningInput& in,
                                      const DeadReckoningOptions& options) {
  DeadReckoningOutput out;
  out.roll = in.roll;
  out.pitch = in.pitch;
  out.yaw = in.yaw;
  out.vx = in.vx;
  out.vy = in.vy;
  out.vz = in.vz;
  out.z = in.altitude;
  const bool finite = std::isfinite(in.stamp) && std::isfinite(in.yaw) && std::isfinite(in.vx) &&
                      std::isfinite(in.vy) && std::isfinite(in.altitude);
  if (!finite || (state.initialized && in.stamp <= state.stamp)) {
    ++state.rejected;
    out.x = state.x;
    out.y = state.y;
    out.vx_odom = state.vx_odom;
    out.vy_odom = state.vy_odom;
    return out;
  }
  const double c = std::cos(in.yaw), s = std::sin(in.yaw);
  const double vx_odom = c * in.vx - s * in.vy;
  const double vy_odom = s * in.vx + c * in.vy;
  if (state.initialized) {
    const double dt = in.stamp - state.stamp;
    if (dt > options.max_step) {
      ++state.gaps;  // the drone moved in ways we did not see: hold the position, restart from here
    } else {
      state.x += 0.5 * (state.vx_odom + vx_odom) * dt;
      state.y += 0.5 * (state.vy_odom + vy_odom) * dt;
      ++state.samples;
      out.integrated = true;
    }
  }
  state.initialized = true;
  state.stamp = in.stamp;
  state.vx_odom = vx_odom;
  state.vy_odom = vy_odom;
  out.x = state.x;
  out.y = state.y;
  out.vx_odom = vx_odom;
  out.vy_odom = vy_odom;
  return out;
}

}  // namespace core
}  // namespace ardrone_nav
