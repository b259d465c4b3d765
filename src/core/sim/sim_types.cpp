#include "ardrone_nav/core/sim/sim_types.h"

#include <algorithm>
#include <cmath>

namespace ardrone_nav {
namespace core {
namespace sim {

Eigen::Vector3d DroneTruth::rollPitchYaw() const {
  const Eigen::Matrix3d r = orientation.toRotationMatrix();
  // R = Rz(yaw) Ry(pitch) Rx(roll): r(2,0) = -sin(pitch). Clamp against rounding just outside [-1, 1].
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return Eigen::Vector3d(roll, pitch, yaw);
}

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
