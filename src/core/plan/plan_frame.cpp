#include "ardrone_nav/core/plan/plan_frame.h"

#include <cmath>

namespace ardrone_nav {
namespace core {

Pose4 planToMap(const PlanPose& p) {
  Pose4 m;
  m.x = p.y;
  m.y = -p.x + 0.0;  // + 0.0: no −0 to print as "-0.00"
  m.z = p.z;
  m.yaw = wrapAngle(-p.yaw * M_PI / 180.0);
  return m;
}

PlanPose mapToPlan(const Pose4& m) {
  PlanPose p;
  p.x = -m.y + 0.0;
  p.y = m.x;
  p.z = m.z;
  p.yaw = -wrapAngle(m.yaw) * 180.0 / M_PI;
  if (p.yaw <= -180.0) p.yaw += 360.0;  // −wrap(·) lies in [−180, 180): keep the (−180, 180] convention
  return p;
}

}  // namespace core
}  // namespace ardrone_nav
