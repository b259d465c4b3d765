/**
 * @file plan_frame.h
 * @brief tum_ardrone's plan frame and REP 103's `map`: the one place where one becomes the other.
 *
 * Plan files are written in tum_ardrone's frame so that its plans fly the same figure: x right, y forward, z up,
 * yaw clockwise in degrees, all relative to the drone's heading at initialisation. `map` (REP 103) is x forward,
 * y left, z up, yaw counter-clockwise in radians. So
 *
 *     map_x = plan_y    map_y = −plan_x    map_z = plan_z    map_yaw = −plan_yaw · π/180
 *
 * which is a rotation by −90° about z (no mirror: both frames are right-handed once yaw is read in each frame's
 * own sense), so differences (moveBy offsets) convert with the same formula.
 */
#pragma once

#include "ardrone_nav/core/control/types.h"

namespace ardrone_nav {
namespace core {

/// A pose in tum_ardrone's plan frame: metres, yaw in degrees clockwise.
struct PlanPose {
  double x = 0.0;    ///< right
  double y = 0.0;    ///< forward
  double z = 0.0;    ///< up
  double yaw = 0.0;  ///< degrees, clockwise seen from above
};

/// Plan frame → `map` (REP 103). The yaw is wrapped to (−π, π].
Pose4 planToMap(const PlanPose& p);
/// `map` → plan frame. The yaw is wrapped to (−180°, 180°].
PlanPose mapToPlan(const Pose4& m);

}  // namespace core
}  // namespace ardrone_nav
