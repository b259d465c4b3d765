// The command side: cmd_vel -> PCMD (ardrone_autonomy's signs and clamping), the hover rules (all zero, stale,
// non-finite), REF for take-off / land / the emergency pulse, and what one tick writes on the wire.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "ardrone_nav/core/driver/commands.h"
#include "ardrone_nav/core/protocol/at_commands.h"

using namespace ardrone_nav::core;

namespace {

TwistCommand twist(double lx, double ly, double lz, double az, double ax = 0.0, double ay = 0.0) {
  TwistCommand t;
  t.linear_x = lx;
  t.linear_y = ly;
  t.linear_z = lz;
  t.angular_x = ax;
  t.angular_y = ay;
  t.angular_z = az;
  return t;
}

// The commands of one tick as the drone parses them.
std::vector<AtCommand> parseTick(CommandState& state, double now) {
  AtEncoder enc;
  state.writeTick(now, enc);
  std::vector<AtCommand> commands;
  std::vector<AtParseError> errors;
  for (const auto& d : enc.datagrams()) parseAtDatagram(d.data(), d.size(), commands, errors);
  EXPECT_TRUE(errors.empty());
  return commands;
}

}  // namespace

TEST(TwistToPcmd, SignsFollowArdroneAutonomy) {
  // Forward, left, up, counter-clockwise: pitch < 0 (nose down), roll < 0 (bank left), gaz > 0, yaw < 0.
  const PcmdArgs p = twistToPcmd(twist(0.5, 0.25, 0.75, 0.1));
  EXPECT_EQ(p.flag, kPcmdProgressive);
  EXPECT_FLOAT_EQ(p.pitch, -0.5f);
  EXPECT_FLOAT_EQ(p.roll, -0.25f);
  EXPECT_FLOAT_EQ(p.gaz, 0.75f);
  EXPECT_FLOAT_EQ(p.yaw, -0.1f);
  const PcmdArgs q = twistToPcmd(twist(-0.2, -0.3, -0.4, -0.6));
  EXPECT_FLOAT_EQ(q.pitch, 0.2f);
  EXPECT_FLOAT_EQ(q.roll, 0.3f);
  EXPECT_FLOAT_EQ(q.gaz, -0.4f);
  EXPECT_FLOAT_EQ(q.yaw, 0.6f);
}

TEST(TwistToPcmd, ClampsToUnitRange) {
  const PcmdArgs p = twistToPcmd(twist(3.0, -2.0, 1.5, -7.0));
  EXPECT_FLOAT_EQ(p.pitch, -1.0f);
  EXPECT_FLOAT_EQ(p.roll, 1.0f);
  EXPECT_FLOAT_EQ(p.gaz, 1.0f);
  EXPECT_FLOAT_EQ(p.yaw, 1.0f);
}

TEST(TwistToPcmd, AllZeroIsFirmwareHover) {
  const PcmdArgs p = twistToPcmd(twist(0, 0, 0, 0));
  EXPECT_EQ(p.flag, 0);
  EXPECT_EQ(p.roll, 0.f);
  EXPECT_EQ(p.pitch, 0.f);
  EXPECT_EQ(p.gaz, 0.f);
  EXPECT_EQ(p.yaw, 0.f);
  // Below the epsilon counts as zero, like ardrone_autonomy.
  EXPECT_EQ(twistToPcmd(twist(1e-9, -1e-9, 0, 0)).flag, 0);
}

TEST(TwistToPcmd, AngularXOrYKeepsTheDroneOutOfHover) {
  // ardrone_autonomy: a non-zero angular.x/y disables the auto-hover even when the four axes are zero.
  const PcmdArgs p = twistToPcmd(twist(0, 0, 0, 0, 0.1, 0));
  EXPECT_EQ(p.flag, kPcmdProgressive);
  EXPECT_EQ(p.roll, 0.f);
  EXPECT_EQ(p.pitch, 0.f);
  EXPECT_EQ(twistToPcmd(twist(0, 0, 0, 0, 0, -0.1)).flag, kPcmdProgressive);
}

TEST(TwistToPcmd, NonFiniteIsHover) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(twistToPcmd(twist(nan, 0.5, 0, 0)).flag, 0);
  EXPECT_EQ(twistToPcmd(twist(0.5, 0, inf, 0)).flag, 0);
  EXPECT_EQ(twistToPcmd(twist(0.5, 0, 0, 0, 0, -inf)).flag, 0);
}

TEST(CommandState, HoversUntilTheFirstCommand) {
  CommandState s;
  EXPECT_EQ(s.pcmdAt(0.0).flag, 0);
  const auto cmds = parseTick(s, 0.0);
  ASSERT_EQ(cmds.size(), 2u);
  EXPECT_EQ(cmds[0].type, AtCommandType::Ref);
  EXPECT_EQ(cmds[0].ref_bits, kRefConstantBits);  // landed
  EXPECT_EQ(cmds[1].type, AtCommandType::Pcmd);
  EXPECT_EQ(cmds[1].pcmd.flag, 0);
}

TEST(CommandState, StaleCommandBecomesHover) {
  CommandOptions o;
  o.cmd_vel_timeout = 0.5;
  CommandState s(o);
  s.setVelocity(twist(0.4, 0, 0, 0), 10.0);
  EXPECT_EQ(s.pcmdAt(10.2).flag, kPcmdProgressive);
  EXPECT_FLOAT_EQ(s.pcmdAt(10.5).pitch, -0.4f);
  EXPECT_EQ(s.pcmdAt(10.51).flag, 0);
  const auto cmds = parseTick(s, 11.0);
  EXPECT_EQ(cmds[1].pcmd.flag, 0);
  EXPECT_EQ(s.counters().stale_ticks, 1u);
  // A fresh command moves again.
  s.setVelocity(twist(0, 0, 0.3, 0), 11.0);
  EXPECT_FLOAT_EQ(s.pcmdAt(11.1).gaz, 0.3f);
}

TEST(CommandState, ZeroTimeoutHoldsTheLastCommand) {
  CommandOptions o;
  o.cmd_vel_timeout = 0.0;
  CommandState s(o);
  s.setVelocity(twist(0.1, 0, 0, 0), 0.0);
  EXPECT_EQ(s.pcmdAt(1000.0).flag, kPcmdProgressive);
}

TEST(CommandState, RejectedCommandIsCountedAndHovers) {
  CommandState s;
  s.setVelocity(twist(0.4, 0, 0, 0), 0.0);
  s.setVelocity(twist(std::numeric_limits<double>::quiet_NaN(), 0, 0, 0), 0.1);
  EXPECT_EQ(s.pcmdAt(0.2).flag, 0);
  EXPECT_EQ(s.counters().rejected_commands, 1u);
  EXPECT_EQ(s.counters().velocity_commands, 1u);
}

TEST(CommandState, TakeoffAndLandSetTheRefBit) {
  CommandState s;
  s.takeoff();
  EXPECT_EQ(s.refBitsAt(0.0), kRefConstantBits | kRefTakeoffBit);
  auto cmds = parseTick(s, 0.0);
  EXPECT_TRUE(cmds[0].takeoff());
  // The bit stays on every tick until land.
  cmds = parseTick(s, 5.0);
  EXPECT_TRUE(cmds[0].takeoff());
  s.land();
  cmds = parseTick(s, 5.01);
  EXPECT_FALSE(cmds[0].takeoff());
  EXPECT_EQ(cmds[0].ref_bits, kRefConstantBits);
}

TEST(CommandState, EmergencyIsAPulseThatDropsTheTakeoffBit) {
  CommandOptions o;
  o.emergency_pulse = 0.1;
  CommandState s(o);
  s.takeoff();
  s.emergency(1.0);
  // During the pulse: bit 8 set, bit 9 clear; after it: bit 8 clear again (the drone acts on the 0 -> 1 edge).
  EXPECT_EQ(s.refBitsAt(1.0), kRefConstantBits | kRefEmergencyBit);
  EXPECT_EQ(s.refBitsAt(1.09), kRefConstantBits | kRefEmergencyBit);
  EXPECT_EQ(s.refBitsAt(1.1), kRefConstantBits);
  EXPECT_FALSE(s.takeoffRequested());
  EXPECT_EQ(s.counters().emergencies, 1u);
}

TEST(CommandState, SecondToggleDuringAPulseGetsItsOwnEdge) {
  CommandOptions o;
  o.emergency_pulse = 0.1;
  CommandState s(o);
  s.emergency(1.0);
  s.emergency(1.05);  // still in the first pulse
  EXPECT_EQ(s.refBitsAt(1.05), kRefConstantBits | kRefEmergencyBit);
  EXPECT_EQ(s.refBitsAt(1.15), kRefConstantBits);  // the gap: a clear bit, so that the next pulse is an edge
  EXPECT_EQ(s.refBitsAt(1.21), kRefConstantBits | kRefEmergencyBit);
  EXPECT_EQ(s.refBitsAt(1.29), kRefConstantBits | kRefEmergencyBit);
  EXPECT_EQ(s.refBitsAt(1.31), kRefConstantBits);
}

TEST(CommandState, FlatTrimAndCalibrationAreSentOnce) {
  CommandState s;
  s.flatTrim();
  s.calibrateMagnetometer();
  auto cmds = parseTick(s, 0.0);
  ASSERT_EQ(cmds.size(), 4u);
  EXPECT_EQ(cmds[2].type, AtCommandType::Ftrim);
  EXPECT_EQ(cmds[3].type, AtCommandType::Calib);
  EXPECT_EQ(cmds[3].calib_device, 0);
  cmds = parseTick(s, 0.01);
  EXPECT_EQ(cmds.size(), 2u);
}

TEST(CommandState, PcmdOnTheWireCarriesTheMappedFloats) {
  CommandState s;
  s.setVelocity(twist(0.5, -0.25, 0, 1.0), 0.0);
  const auto cmds = parseTick(s, 0.0);
  ASSERT_EQ(cmds[1].type, AtCommandType::Pcmd);
  EXPECT_EQ(cmds[1].pcmd.flag, kPcmdProgressive);
  EXPECT_FLOAT_EQ(cmds[1].pcmd.roll, 0.25f);
  EXPECT_FLOAT_EQ(cmds[1].pcmd.pitch, -0.5f);
  EXPECT_FLOAT_EQ(cmds[1].pcmd.gaz, 0.0f);
  EXPECT_FLOAT_EQ(cmds[1].pcmd.yaw, -1.0f);
}
