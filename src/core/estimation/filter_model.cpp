#include "ardrone_nav/core/estimation/filter_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ardrone_nav {
namespace core {
namespace estimation {

double wrapAngle(double angle) {
  if (!std::isfinite(angle)) return angle;
  if (angle > -kPiValue && angle <= kPiValue) return angle;  // the common case, exact
  double a = std::fmod(angle + kPiValue, 2.0 * kPiValue);
  if (a <= 0.0) a += 2.0 * kPiValue;
  return a - kPiValue;
}

ModelConstants ModelConstants::fromLimits(double euler_angle_max, double control_vz_max, double control_yaw) {
  ModelConstants c;
  c.c4 = euler_angle_max * kRadToDeg;
  c.c6 = control_yaw * kRadToDeg;
  c.c8 = control_vz_max;
  return c;
}

ModelConstants ModelConstants::tumFitted() {
  ModelConstants c;
  c.c1 = 0.58;
  c.c2 = 17.5;
  c.c3 = 7.0;
  c.c4 = 24.0;
  c.c5 = 25.0;
  c.c6 = 90.0;
  c.c7 = 0.8;
  c.c8 = 0.6;
  c.tilt_command_clamp = 0.5;
  c.descent_factor = 2.0;
  return c;
}

const char* ModelConstants::invalidReason() const {
  // Ranges wide enough for any quadrotor the firmware can be configured for, narrow enough that a typo
  // (a constant in the wrong unit) is caught: the rates must keep h * c < 1 at the 10 ms step.
  auto bad = [](double v, double lo, double hi) { return !std::isfinite(v) || v < lo || v > hi; };
  if (bad(c1, 0.01, 50.0)) return "c1 (1/s) must be in [0.01, 50]";
  if (bad(c2, 0.1, 100.0)) return "c2 (m/s) must be in [0.1, 100]";
  if (bad(c3, 0.1, 90.0)) return "c3 (1/s) must be in [0.1, 90]";
  if (bad(c4, 0.1, 60.0)) return "c4 (deg) must be in [0.1, 60]";
  if (bad(c5, 0.1, 90.0)) return "c5 (1/s) must be in [0.1, 90]";
  if (bad(c6, 1.0, 720.0)) return "c6 (deg/s) must be in [1, 720]";
  if (bad(c7, 0.05, 90.0)) return "c7 (1/s) must be in [0.05, 90]";
  if (bad(c8, 0.01, 5.0)) return "c8 (m/s) must be in [0.01, 5]";
  if (bad(tilt_command_clamp, 0.05, 1.0)) return "tilt_command_clamp must be in [0.05, 1]";
  if (bad(descent_factor, 0.1, 5.0)) return "descent_factor must be in [0.1, 5]";
  return "";
}

ControlTargets controlTargets(const ControlInput& u, const ModelConstants& c) {
  const double clamp = c.tilt_command_clamp;
  ControlTargets t;
  t.roll = -c.tiltGain() * std::clamp(u.linear_y, -clamp, clamp);
  t.pitch = c.tiltGain() * std::clamp(u.linear_x, -clamp, clamp);
  t.yaw_rate = c.yawRateGain() * u.angular_z;
  t.climb_rate = c.c8 * u.linear_z * (u.linear_z < 0.0 ? c.descent_factor : 1.0);
  return t;
}

ThrustDirection thrustDirection(double roll, double pitch, double yaw) {
  const double sr = std::sin(roll), cr = std::cos(roll);
  const double sp = std::sin(pitch), cp = std::cos(pitch);
  const double sy = std::sin(yaw), cy = std::cos(yaw);
  ThrustDirection d;
  // Third column of Rz(yaw) Ry(pitch) Rx(roll).
  d.r13 = cy * sp * cr + sy * sr;
  d.r23 = sy * sp * cr - cy * sr;
  d.dr13_droll = -cy * sp * sr + sy * cr;
  d.dr13_dpitch = cy * cp * cr;
  d.dr13_dyaw = -sy * sp * cr + cy * sr;
  d.dr23_droll = -sy * sp * sr - cy * cr;
  d.dr23_dpitch = sy * cp * cr;
  d.dr23_dyaw = cy * sp * cr + sy * sr;
  return d;
}

StateVector predictStep(const StateVector& x, const ControlInput& u, double h, const ModelConstants& c) {
  const ControlTargets t = controlTargets(u, c);
  const ThrustDirection d = thrustDirection(x[kRoll], x[kPitch], x[kYaw]);
  const double ax = c.c1 * (c.c2 * d.r13 - x[kVx]);
  const double ay = c.c1 * (c.c2 * d.r23 - x[kVy]);
  const double az = c.c7 * (t.climb_rate - x[kVz]);
  const double ar = c.c5 * (t.yaw_rate - x[kYawRate]);
  const double hh = 0.5 * h * h;
  StateVector n;
  n[kX] = x[kX] + h * x[kVx] + hh * ax;
  n[kY] = x[kY] + h * x[kVy] + hh * ay;
  n[kZ] = x[kZ] + h * x[kVz] + hh * az;
  n[kVx] = x[kVx] + h * ax;
  n[kVy] = x[kVy] + h * ay;
  n[kVz] = x[kVz] + h * az;
  n[kRoll] = x[kRoll] + h * c.c3 * (t.roll - x[kRoll]);
  n[kPitch] = x[kPitch] + h * c.c3 * (t.pitch - x[kPitch]);
  n[kYaw] = wrapAngle(x[kYaw] + h * x[kYawRate] + hh * ar);
  n[kYawRate] = x[kYawRate] + h * ar;
  return n;
}

StateMatrix predictJacobian(const StateVector& x, const ControlInput&, double h, const ModelConstants& c) {
  const ThrustDirection d = thrustDirection(x[kRoll], x[kPitch], x[kYaw]);
  const double hh = 0.5 * h * h;
  const double k = c.c1 * c.c2;
  StateMatrix F = StateMatrix::Identity();
  F(kX, kVx) = h - hh * c.c1;
  F(kX, kRoll) = hh * k * d.dr13_droll;
  F(kX, kPitch) = hh * k * d.dr13_dpitch;
  F(kX, kYaw) = hh * k * d.dr13_dyaw;
  F(kY, kVy) = h - hh * c.c1;
  F(kY, kRoll) = hh * k * d.dr23_droll;
  F(kY, kPitch) = hh * k * d.dr23_dpitch;
  F(kY, kYaw) = hh * k * d.dr23_dyaw;
  F(kZ, kVz) = h - hh * c.c7;
  F(kVx, kVx) = 1.0 - h * c.c1;
  F(kVx, kRoll) = h * k * d.dr13_droll;
  F(kVx, kPitch) = h * k * d.dr13_dpitch;
  F(kVx, kYaw) = h * k * d.dr13_dyaw;
  F(kVy, kVy) = 1.0 - h * c.c1;
  F(kVy, kRoll) = h * k * d.dr23_droll;
  F(kVy, kPitch) = h * k * d.dr23_dpitch;
  F(kVy, kYaw) = h * k * d.dr23_dyaw;
  F(kVz, kVz) = 1.0 - h * c.c7;
  F(kRoll, kRoll) = 1.0 - h * c.c3;
  F(kPitch, kPitch) = 1.0 - h * c.c3;
  F(kYaw, kYawRate) = h - hh * c.c5;
  F(kYawRate, kYawRate) = 1.0 - h * c.c5;
  return F;
}

StateMatrix processNoiseCovariance(double h, const ProcessNoise& q) {
  StateMatrix Q = StateMatrix::Zero();
  addProcessNoise(Q, h, q);
  return Q;
}

void addProcessNoise(StateMatrix& P, double h, const ProcessNoise& q) {
  const double h2 = h * h / 2.0, h3 = h * h * h / 3.0;
  const int pos[3] = {kX, kY, kZ};
  const int vel[3] = {kVx, kVy, kVz};
  for (int i = 0; i < 3; ++i) {
    const double qa = i < 2 ? q.acceleration_xy : q.acceleration_z;
    P(pos[i], pos[i]) += qa * h3;
    P(pos[i], vel[i]) += qa * h2;
    P(vel[i], pos[i]) += qa * h2;
    P(vel[i], vel[i]) += qa * h;
  }
  P(kRoll, kRoll) += q.attitude_rate * h;
  P(kPitch, kPitch) += q.attitude_rate * h;
  P(kYaw, kYaw) += q.yaw_acceleration * h3;
  P(kYaw, kYawRate) += q.yaw_acceleration * h2;
  P(kYawRate, kYaw) += q.yaw_acceleration * h2;
  P(kYawRate, kYawRate) += q.yaw_acceleration * h;
}

namespace {

// The non-zero columns of each row of predictJacobian() (the diagonal included).
struct SparseRow {
  int count;
  int cols[5];
};
constexpr SparseRow kJacobianPattern[kStateSize] = {
    {5, {kX, kVx, kRoll, kPitch, kYaw}},  {5, {kY, kVy, kRoll, kPitch, kYaw}},
    {2, {kZ, kVz, 0, 0, 0}},              {4, {kVx, kRoll, kPitch, kYaw, 0}},
    {4, {kVy, kRoll, kPitch, kYaw, 0}},   {1, {kVz, 0, 0, 0, 0}},
    {1, {kRoll, 0, 0, 0, 0}},             {1, {kPitch, 0, 0, 0, 0}},
    {2, {kYaw, kYawRate, 0, 0, 0}},       {1, {kYawRate, 0, 0, 0, 0}},
};

}  // namespace

void propagateCovariance(StateMatrix& P, const StateMatrix& F) {
  // FP = F P row by row over F's non-zeros, then P' = FP F^T on the lower triangle, mirrored: ~30 % of the
  // dense product's work, and P' is exactly symmetric.
  StateMatrix FP;
  for (int i = 0; i < kStateSize; ++i) {
    const SparseRow& r = kJacobianPattern[i];
    FP.row(i) = F(i, r.cols[0]) * P.row(r.cols[0]);
    for (int k = 1; k < r.count; ++k) FP.row(i) += F(i, r.cols[k]) * P.row(r.cols[k]);
  }
  for (int i = 0; i < kStateSize; ++i) {
    for (int j = 0; j <= i; ++j) {
      const SparseRow& r = kJacobianPattern[j];
      double s = 0.0;
      for (int k = 0; k < r.count; ++k) s += FP(i, r.cols[k]) * F(j, r.cols[k]);
      P(i, j) = s;
      P(j, i) = s;
    }
  }
}

NavdataObservation navdataObservation(const StateVector& x) {
  const double c = std::cos(x[kYaw]), s = std::sin(x[kYaw]);
  NavdataObservation z;
  z[kObsVxBody] = c * x[kVx] + s * x[kVy];
  z[kObsVyBody] = -s * x[kVx] + c * x[kVy];
  z[kObsVz] = x[kVz];
  z[kObsRoll] = x[kRoll];
  z[kObsPitch] = x[kPitch];
  z[kObsHeight] = x[kZ];
  z[kObsYaw] = x[kYaw];
  return z;
}

NavdataJacobian navdataJacobian(const StateVector& x) {
  const double c = std::cos(x[kYaw]), s = std::sin(x[kYaw]);
  NavdataJacobian H = NavdataJacobian::Zero();
  H(kObsVxBody, kVx) = c;
  H(kObsVxBody, kVy) = s;
  H(kObsVxBody, kYaw) = -s * x[kVx] + c * x[kVy];
  H(kObsVyBody, kVx) = -s;
  H(kObsVyBody, kVy) = c;
  H(kObsVyBody, kYaw) = -c * x[kVx] - s * x[kVy];
  H(kObsVz, kVz) = 1.0;
  H(kObsRoll, kRoll) = 1.0;
  H(kObsPitch, kPitch) = 1.0;
  H(kObsHeight, kZ) = 1.0;
  H(kObsYaw, kYaw) = 1.0;
  return H;
}

VisualObservation visualObservation(const StateVector& x) {
  VisualObservation z;
  z << x[kX], x[kY], x[kZ], x[kRoll], x[kPitch], x[kYaw];
  return z;
}

VisualJacobian visualJacobian(const StateVector&) {
  VisualJacobian H = VisualJacobian::Zero();
  H(0, kX) = 1.0;
  H(1, kY) = 1.0;
  H(2, kZ) = 1.0;
  H(3, kRoll) = 1.0;
  H(4, kPitch) = 1.0;
  H(5, kYaw) = 1.0;
  return H;
}

namespace {

// Regularised lower incomplete gamma P(a, x) (series below a + 1, Lentz continued fraction above).
double regularizedGammaP(double a, double x) {
  if (x <= 0.0) return 0.0;
  const double log_prefix = -x + a * std::log(x) - std::lgamma(a);
  if (x < a + 1.0) {
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 1000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::fabs(term) < std::fabs(sum) * 1e-16) break;
    }
    return sum * std::exp(log_prefix);
  }
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, f = d;
  for (int n = 1; n < 1000; ++n) {
    const double an = -n * (n - a);
    b += 2.0;
    d = an * d + b;
    if (std::fabs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    f *= delta;
    if (std::fabs(delta - 1.0) < 1e-16) break;
  }
  return 1.0 - std::exp(log_prefix) * f;
}

}  // namespace

double chiSquareQuantile(double p, int dof) {
  if (dof <= 0 || !(p > 0.0) || !(p < 1.0)) return std::numeric_limits<double>::quiet_NaN();
  const double a = 0.5 * dof;
  double lo = 0.0, hi = std::max(1.0, 2.0 * dof);
  while (regularizedGammaP(a, 0.5 * hi) < p) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (regularizedGammaP(a, 0.5 * mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace estimation
}  // namespace core
}  // namespace ardrone_nav
