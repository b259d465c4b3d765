// Wire units to SI, the navdata clock, and ardrone_autonomy's sign conventions.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ardrone_nav/core/protocol/units.h"

namespace ardrone_nav {
namespace core {
namespace {

TEST(NavdataUnits, ScalarConversions) {
  EXPECT_DOUBLE_EQ(millidegreesToRadians(90000.0), kPi / 2);
  EXPECT_DOUBLE_EQ(millidegreesToRadians(-180000.0), -kPi);
  EXPECT_DOUBLE_EQ(degreesToRadians(180.0), kPi);
  EXPECT_DOUBLE_EQ(millimetresToMetres(1234.0), 1.234);
  EXPECT_DOUBLE_EQ(mmPerSecondToMetresPerSecond(-700.0), -0.7);
  EXPECT_DOUBLE_EQ(milliGToMetresPerSecondSquared(1000.0), 9.80665);
  EXPECT_DOUBLE_EQ(milliGToMetresPerSecondSquared(-500.0), -4.903325);
  EXPECT_DOUBLE_EQ(degreesPerSecondToRadiansPerSecond(100.0), 100.0 * kPi / 180.0);
  static_assert(millimetresToMetres(1000.0) == 1.0, "usable in constant expressions");
}

TEST(NavdataUnits, Clock) {
  const std::uint32_t t = (3u << 21) | 500000u;
  EXPECT_EQ(navdataTimeSeconds(t), 3u);
  EXPECT_EQ(navdataTimeMicroseconds(t), 500000u);
  EXPECT_DOUBLE_EQ(navdataTimeToSeconds(t), 3.5);
  EXPECT_EQ(makeNavdataTime(3, 500000), t);
  EXPECT_EQ(makeNavdataTime(2048 + 3, 500000), t) << "the 11-bit seconds wrap at 2048";
  EXPECT_EQ(navdataTimeFromSeconds(3.5), t);
  EXPECT_EQ(navdataTimeFromSeconds(2051.5), t);
  EXPECT_EQ(navdataTimeFromSeconds(0.000001), 1u);
  EXPECT_EQ(navdataTimeFromSeconds(-1.0), 0u);
  EXPECT_EQ(navdataTimeFromSeconds(std::numeric_limits<double>::quiet_NaN()), 0u);
  EXPECT_EQ(navdataTimeFromSeconds(std::numeric_limits<double>::infinity()), 0u);
  EXPECT_DOUBLE_EQ(navdataTimeToSeconds(makeNavdataTime(2047, 999999)), 2047.999999);
}

TEST(NavdataUnits, AutonomyConventions) {
  NavdataDemo demo;
  demo.phi = 1000.0f;      // roll 1 degree
  demo.theta = -2000.0f;   // pitch -2 degrees
  demo.psi = 90000.0f;     // yaw 90 degrees
  demo.vx = 100.0f;
  demo.vy = 200.0f;
  demo.vz = -300.0f;
  demo.altitude = 1500;
  demo.ctrl_state = (4u << 16) | 7u;
  const auto rot = autonomyRotationDegrees(demo);
  EXPECT_DOUBLE_EQ(rot[0], 1.0);
  EXPECT_DOUBLE_EQ(rot[1], 2.0);
  EXPECT_DOUBLE_EQ(rot[2], -90.0);
  const auto rad = autonomyRotationRadians(demo);
  EXPECT_DOUBLE_EQ(rad[0], kPi / 180.0);
  EXPECT_DOUBLE_EQ(rad[1], 2.0 * kPi / 180.0);
  EXPECT_DOUBLE_EQ(rad[2], -kPi / 2);
  const auto v = autonomyVelocityMmPerSecond(demo);
  EXPECT_DOUBLE_EQ(v[0], 100.0);
  EXPECT_DOUBLE_EQ(v[1], -200.0);
  EXPECT_DOUBLE_EQ(v[2], 300.0);
  const auto vm = autonomyVelocityMetresPerSecond(demo);
  EXPECT_DOUBLE_EQ(vm[0], 0.1);
  EXPECT_DOUBLE_EQ(vm[1], -0.2);
  EXPECT_DOUBLE_EQ(vm[2], 0.3);
  EXPECT_EQ(autonomyAltitudeMillimetres(demo), 1500);
  EXPECT_EQ(autonomyState(demo), 4u);

  NavdataPhysMeasures phys;
  phys.phys_accs = {10.0f, 20.0f, -1000.0f};
  phys.phys_gyros = {180.0f, -90.0f, 45.0f};
  const auto g = autonomyAccelerationG(phys);
  EXPECT_DOUBLE_EQ(g[0], 0.01);
  EXPECT_DOUBLE_EQ(g[1], -0.02);
  EXPECT_DOUBLE_EQ(g[2], 1.0);
  const auto a = autonomyAccelerationMetresPerSecondSquared(phys);
  EXPECT_DOUBLE_EQ(a[2], 9.80665);
  EXPECT_DOUBLE_EQ(a[1], -0.02 * 9.80665);
  const auto w = autonomyAngularVelocityRadiansPerSecond(phys);
  EXPECT_DOUBLE_EQ(w[0], kPi);
  EXPECT_DOUBLE_EQ(w[1], kPi / 2);
  EXPECT_DOUBLE_EQ(w[2], -kPi / 4);
}

}  // namespace
}  // namespace core
}  // namespace ardrone_nav
