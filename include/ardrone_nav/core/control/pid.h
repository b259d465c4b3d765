/**
 * @file pid.h
 * @brief One PID axis: u = Kp·e + Kd·ė + Ki·∫e, with the derivative supplied by the caller (minus the estimated
 * velocity, never a difference of errors) and an integral that cannot wind up.
 */
#pragma once

namespace ardrone_nav {
namespace core {

/// Gains and limits of one axis. Units: output per unit of error (m or rad), per unit/s, per unit·s.
struct PidGains {
  double kp = 0.0;
  double ki = 0.0;
  double kd = 0.0;
  /// Largest |Ki·∫e| (the integral's share of the output); the integral state is clamped to it.
  double integral_limit = 0.0;
  double output_min = -1.0;  ///< the output is clamped to [output_min, output_max]
  double output_max = 1.0;
};

/// The parts of the latest output, for diagnostics and tests.
struct PidTerms {
  double p = 0.0;
  double i = 0.0;
  double d = 0.0;
  double output = 0.0;     ///< after clamping
  bool saturated = false;  ///< p + i + d was outside the limits
};

/**
 * @brief A PID on one axis.
 *
 * Anti-windup is twofold: the integral stops growing while the output is saturated in the direction the error
 * pushes it (conditional integration), and its contribution is clamped to ±integral_limit. As in tum_ardrone,
 * the integral unwinds 2.5 times faster than it grows once the error has changed sign, and the owner may kill it
 * when the error first crosses zero after a new target (resetIntegral()).
 */
class Pid {
 public:
  explicit Pid(const PidGains& gains = {}) : gains_(gains) {}

  void setGains(const PidGains& gains);
  const PidGains& gains() const { return gains_; }

  /**
   * @brief The output for this step.
   * @param error       target − estimate
   * @param error_rate  d(error)/dt = −(estimated velocity) for a fixed target
   * @param dt          seconds since the previous update (0: no integration)
   * @param max_abs     an extra symmetric cap on the output (setMaxControl); ≥ 0
   * @param may_grow    false: the integral may only unwind this step (PositionController's speed gate)
   */
  double update(double error, double error_rate, double dt, double max_abs = 1.0, bool may_grow = true);

  void resetIntegral() { integral_ = 0.0; }
  double integral() const { return integral_; }  ///< ∫e dt, in error·s
  const PidTerms& terms() const { return terms_; }

 private:
  PidGains gains_;
  double integral_ = 0.0;
  PidTerms terms_;
};

}  // namespace core
}  // namespace ardrone_nav
