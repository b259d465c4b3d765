#include "ardrone_nav/core/control/pid.h"

#include <algorithm>
#include <cmath>

namespace ardrone_nav {
namespace core {

namespace {
// tum_ardrone's choice: an integral of the wrong sign is worth removing quickly, so it shrinks 2.5 times faster
// than it grows (and stops at zero rather than overshooting into the other sign in one step).
constexpr double kUnwindFactor = 2.5;
}  // namespace

void Pid::setGains(const PidGains& gains) {
  gains_ = gains;
  if (gains_.ki <= 0.0) {
    integral_ = 0.0;
  } else {
    const double cap = gains_.integral_limit / gains_.ki;
    integral_ = std::clamp(integral_, -cap, cap);
  }
}

double Pid::update(double error, double error_rate, double dt, double max_abs, bool may_grow) {
  max_abs = std::max(0.0, max_abs);
  const double hi = std::max(0.0, std::min(gains_.output_max, max_abs));
  const double lo = std::min(0.0, std::max(gains_.output_min, -max_abs));

  terms_.p = gains_.kp * error;
  terms_.d = gains_.kd * error_rate;

  if (gains_.ki > 0.0 && dt > 0.0 && std::isfinite(error)) {
    const bool unwinding = integral_ * error < 0.0;
    double candidate = integral_ + (unwinding ? kUnwindFactor : 1.0) * error * dt;
    if (unwinding && candidate * integral_ < 0.0) candidate = 0.0;
    if (!unwinding) {
      // It does not grow when the owner says so (its speed gate), nor while the output is already pinned at the
      // limit the error pushes towards (conditional integration): more integral only stores up an overshoot.
      const double unsaturated = terms_.p + terms_.d + gains_.ki * candidate;
      const bool pinned = (unsaturated > hi && error > 0.0) || (unsaturated < lo && error < 0.0);
      if (!may_grow || pinned) candidate = integral_;
    }
    const double cap = std::max(0.0, gains_.integral_limit) / gains_.ki;
    integral_ = std::clamp(candidate, -cap, cap);
  } else if (gains_.ki <= 0.0) {
    integral_ = 0.0;
  }
  terms_.i = gains_.ki * integral_;

  const double u = terms_.p + terms_.i + terms_.d;
  terms_.saturated = u > hi || u < lo;
  terms_.output = std::isfinite(u) ? std::clamp(u, lo, hi) : 0.0;
  return terms_.output;
}

}  // namespace core
}  // namespace ardrone_nav
