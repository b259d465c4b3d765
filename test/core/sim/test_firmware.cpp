#include <gtest/gtest.h>

#include <string>

#include "ardrone_nav/core/sim/firmware.h"

using namespace ardrone_nav::core;
using namespace ardrone_nav::core::sim;

namespace {

const Endpoint kClient = Endpoint::loopback(40000);
const Endpoint kOther = Endpoint::loopback(40001);

// A client that numbers its commands like a real one.
struct Client {
  AtEncoder enc;
  void send(Firmware& fw, double t, const Endpoint& from = kClient) {
    for (std::size_t i = 0; i < enc.datagramCount(); ++i) {
      const auto dg = enc.datagram(i);
      fw.onAtDatagram(t, from, dg.data(), dg.size());
    }
    enc.clear();
  }
};

bool has(std::uint32_t state, NavdataState bit) { return hasNavdataState(state, bit); }

}  // namespace

TEST(Firmware, NavdataStartsInBootstrapAndSwitchesModesWithTheAckHandshake) {
  Firmware fw;
  std::vector<std::uint8_t> out;
  NavdataPacket p;
  EXPECT_EQ(fw.navdataMode(), NavdataMode::Off);
  EXPECT_FALSE(fw.buildNavdata(0.0, 1.0, p, out));
  fw.onNavdataTrigger(0.0, kClient);
  EXPECT_EQ(fw.navdataMode(), NavdataMode::Bootstrap);
  ASSERT_TRUE(fw.buildNavdata(0.0, 1.0, p, out));
  EXPECT_EQ(out.size(), 24u);  // header + checksum
  EXPECT_TRUE(has(p.ardrone_state, NavdataState::NavdataBootstrap));
  EXPECT_EQ(p.sequence, 1u);

  Client c;
  c.enc.config("general:navdata_demo", "FALSE");
  c.send(fw, 0.01);
  EXPECT_EQ(fw.navdataMode(), NavdataMode::Full);
  EXPECT_DOUBLE_EQ(fw.navdataPeriod(), 0.005);
  ASSERT_TRUE(fw.buildNavdata(0.01, 1.0, p, out));
  EXPECT_EQ(out.size(), 2120u);
  EXPECT_TRUE(has(p.ardrone_state, NavdataState::CommandAck));
  EXPECT_FALSE(has(p.ardrone_state, NavdataState::NavdataBootstrap));
  EXPECT_FALSE(has(p.ardrone_state, NavdataState::NavdataDemo));
  c.enc.ctrl(kCtrlAck);
  c.send(fw, 0.02);
  EXPECT_FALSE(has(fw.stateBits(0.02), NavdataState::CommandAck));

  // Demo mode honours general:navdata_options.
  c.enc.config("general:navdata_options", std::to_string((1u << 0) | (1u << 1) | (1u << 27)));
  c.enc.config("general:navdata_demo", "TRUE");
  c.send(fw, 0.03);
  EXPECT_EQ(fw.navdataMode(), NavdataMode::Demo);
  ASSERT_TRUE(fw.buildNavdata(0.03, 1.0, p, out));
  EXPECT_EQ(out.size(), 16u + 148u + 8u + 216u + 8u);
  EXPECT_TRUE(has(p.ardrone_state, NavdataState::NavdataDemo));
}

TEST(Firmware, ConfigKeysAreAppliedInSiUnitsAndBadOnesCounted) {
  Firmware fw;
  Client c;
  c.enc.config("control:euler_angle_max", "0.35");
  c.enc.config("control:control_vz_max", "1000");
  c.enc.config("control:control_yaw", "3.0");
  c.enc.config("control:altitude_max", "2500");
  c.enc.config("control:outdoor", "TRUE");
  c.enc.config("video:video_codec", "129");
  c.enc.config("video:codec_fps", "20");
  c.enc.config("video:video_channel", "1");
  c.enc.config("control:euler_angle_max", "2.0");  // clamped to the SDK's 0.52
  c.enc.config("control:control_vz_max", "fast");   // bad value: unchanged
  c.enc.config("general:ardrone_name", "x");        // unknown key
  c.send(fw, 0.0);
  const auto& cfg = fw.config();
  EXPECT_DOUBLE_EQ(cfg.euler_angle_max, 0.52);
  EXPECT_DOUBLE_EQ(cfg.control_vz_max, 1.0);
  EXPECT_DOUBLE_EQ(cfg.control_yaw, 3.0);
  EXPECT_DOUBLE_EQ(cfg.altitude_max, 2.5);
  EXPECT_TRUE(cfg.outdoor);
  EXPECT_EQ(cfg.codec_fps, 20);
  EXPECT_EQ(cfg.video_channel, 1);
  EXPECT_EQ(fw.counters().config_bad_values, 1u);
  EXPECT_EQ(fw.counters().config_unknown_keys, 1u);
}

TEST(Firmware, TakeoffHoverMoveLand) {
  Firmware fw;
  Client c;
  fw.update(0.0, 0.0, 1.0, false, true);
  EXPECT_EQ(fw.majorState(), NavdataCtrlState::Landed);
  EXPECT_EQ(fw.demand().mode, FlightDemand::Mode::MotorsOff);
  c.enc.takeoff();
  c.send(fw, 0.1);
  fw.update(0.1, 0.0, 1.0, false, true);
  EXPECT_EQ(fw.majorState(), NavdataCtrlState::TakingOff);
  EXPECT_EQ(fw.demand().mode, FlightDemand::Mode::TakeOff);
  EXPECT_TRUE(has(fw.stateBits(0.1), NavdataState::Flying));
  c.enc.takeoff();
  c.send(fw, 0.11);
  fw.update(0.11, 1.0, 1.0, true, false);
  EXPECT_EQ(fw.majorState(), NavdataCtrlState::Hovering);
  c.enc.pcmd(kPcmdProgressive, 2.0f, -0.5f, 0.25f, 0.0f);
  c.send(fw, 0.12);
  fw.update(0.12, 1.0, 1.0, true, false);
  EXPECT_EQ(fw.majorState(), NavdataCtrlState::Flying);
  const FlightDemand d = fw.demand();
  EXPECT_EQ(d.mode, FlightDemand::Mode::Move);
  EXPECT_FLOAT_EQ(d.pcmd.roll, 1.0f);  // clamped
  EXPECT_FLOAT_EQ(d.pcmd.pitch, -0.5f);
  EXPECT_EQ(fw.counters().pcmd_hover, 0u);  // a progressive PCMD is no hover
  c.enc.hover();
  c.send(fw, 0.13);
  fw.update(0.13, 1.0, 1.0, true, false);
  EXPECT_EQ(fw.demand().mode, FlightDemand::Mode::Hover);
  EXPECT_EQ(fw.counters().pcmd_hover, 1u);
  c.enc.land();
  c.send(fw, 0.14);
  fw.update(0.14, 1.0, 1.0, true, false);
  EXPECT_EQ(fw.majorState(), NavdataCtrlState::Landing);
  EXPECT_EQ(fw.demand().mode, FlightDemand::Mode::Land);
  c.enc.land();
  c.send(fw, 2.0);
  fw.update(2.0, 0.0, 1.0, true, true);
  EXPECT_EQ(fw.majorState(), NavdataCtrlState::Landed);
  EXPECT_EQ(navdataCtrlMajor(fw.ctrlState()), static_cast<std::uint16_t>(NavdataCtrlState::Landed));
}

TEST(Firmware, EmergencyTogglesOnTheRisingEdgeOfBit8Only) {
  Firmware fw;
  Client c;
  c.enc.takeoff();
  c.send(fw, 0.0);
  fw.update(0.0, 0.0, 1.0, false, true);
  fw.update(0.01, 1.0, 1.0, true, false);
  ASSERT_EQ(fw.majorState(), NavdataCtrlState::Hovering);
  c.enc.emergency();
  c.enc.emergency();  // level, not edge: no second toggle
  c.send(fw, 0.02);
  fw.update(0.02, 1.0, 1.0, true, false);
  EXPECT_TRUE(has(fw.stateBits(0.02), NavdataState::Emergency));
  EXPECT_EQ(fw.demand().mode, FlightDemand::Mode::MotorsOff);
  EXPECT_FALSE(has(fw.stateBits(0.02), NavdataState::Flying));
  c.enc.takeoff();  // ignored in emergency
  c.send(fw, 0.03);
  fw.update(0.03, 0.0, 1.0, false, true);
  EXPECT_EQ(fw.demand().mode, FlightDemand::Mode::MotorsOff);
  c.enc.land();
  c.enc.emergency();  // a new 0 -> 1 edge clears it
  c.enc.land();
  c.send(fw, 0.04);
  fw.update(0.04, 0.0, 1.0, false, true);
  EXPECT_FALSE(has(fw.stateBits(0.04), NavdataState::Emergency));
  EXPECT_EQ(fw.majorState(), NavdataCtrlState::Landed);
}

TEST(Firmware, LowBatteryBlocksTakeoff) {
  Firmware fw;
  Client c;
  c.enc.takeoff();
  c.send(fw, 0.0);
  fw.update(0.0, 0.0, 0.1, false, true);
  EXPECT_EQ(fw.majorState(), NavdataCtrlState::Landed);
  EXPECT_TRUE(has(fw.stateBits(0.0), NavdataState::BatteryLow));
  EXPECT_EQ(fw.counters().takeoffs_refused_low_battery, 1u);
  fw.update(0.1, 0.0, 0.9, false, true);  // charged again, but the request was refused: needs a new REF edge
  EXPECT_EQ(fw.majorState(), NavdataCtrlState::Landed);
  c.enc.land();
  c.enc.takeoff();
  c.send(fw, 0.2);
  fw.update(0.2, 0.0, 0.9, false, true);
  EXPECT_EQ(fw.majorState(), NavdataCtrlState::TakingOff);
}

TEST(Firmware, WatchdogTimings) {
  Firmware fw;
  Client c;
  fw.onNavdataTrigger(0.0, kClient);
  c.enc.takeoff();
  c.send(fw, 0.0);
  fw.update(0.0, 0.0, 1.0, false, true);
  fw.update(0.001, 1.0, 1.0, true, false);
  c.enc.pcmd(kPcmdProgressive, 0.f, -0.2f, 0.f, 0.f);
  c.send(fw, 1.0);
  fw.update(1.0, 1.0, 1.0, true, false);
  EXPECT_EQ(fw.majorState(), NavdataCtrlState::Flying);
  // 50 ms: bit 30, still flying the command.
  EXPECT_FALSE(has(fw.stateBits(1.049), NavdataState::ComWatchdogProblem));
  EXPECT_TRUE(has(fw.stateBits(1.051), NavdataState::ComWatchdogProblem));
  fw.update(1.249, 1.0, 1.0, true, false);
  EXPECT_EQ(fw.demand().mode, FlightDemand::Mode::Move);
  // 250 ms: hovers, minor state "lost com".
  fw.update(1.251, 1.0, 1.0, true, false);
  EXPECT_EQ(fw.demand().mode, FlightDemand::Mode::Hover);
  EXPECT_EQ(navdataCtrlMinor(fw.ctrlState()), 8u);
  // COMWDG clears the flag and traffic resumes the flight.
  c.enc.comwdg();
  c.send(fw, 1.3);
  EXPECT_FALSE(has(fw.stateBits(1.3), NavdataState::ComWatchdogProblem));
  // 2 s: navdata stops, bit 13, and the drone lands.
  fw.update(3.299, 1.0, 1.0, true, false);
  EXPECT_NE(fw.navdataMode(), NavdataMode::Off);
  fw.update(3.301, 1.0, 1.0, true, false);
  EXPECT_EQ(fw.navdataMode(), NavdataMode::Off);
  EXPECT_TRUE(has(fw.stateBits(3.301), NavdataState::CommunicationLost));
  EXPECT_EQ(fw.demand().mode, FlightDemand::Mode::Land);
  // The trigger restarts navdata (in the mode configured, not bootstrap again).
  fw.onNavdataTrigger(4.0, kClient);
  EXPECT_EQ(fw.navdataMode(), NavdataMode::Bootstrap);  // never configured here
}

TEST(Firmware, SequenceRuleAndPairing) {
  Firmware fw;
  AtEncoder a(10);
  a.config("control:altitude_max", "2000");
  auto dg = a.datagram(0);
  fw.onAtDatagram(0.0, kClient, dg.data(), dg.size());
  AtEncoder stale(5);
  stale.config("control:altitude_max", "1000");
  dg = stale.datagram(0);
  fw.onAtDatagram(0.1, kClient, dg.data(), dg.size());
  EXPECT_DOUBLE_EQ(fw.config().altitude_max, 2.0);
  EXPECT_EQ(fw.counters().at_stale_sequence, 1u);
  AtEncoder pair(1);  // seq 1 resets the counter
  pair.config("network:owner_mac", "02:11:22:33:44:55");
  dg = pair.datagram(0);
  fw.onAtDatagram(0.2, kClient, dg.data(), dg.size());
  AtEncoder intruder(2);
  intruder.takeoff();
  dg = intruder.datagram(0);
  fw.onAtDatagram(0.3, kOther, dg.data(), dg.size());
  fw.update(0.3, 0.0, 1.0, false, true);
  EXPECT_EQ(fw.majorState(), NavdataCtrlState::Landed);
  EXPECT_EQ(fw.counters().at_not_owner, 1u);
  fw.onAtDatagram(0.4, kClient, dg.data(), dg.size());
  fw.update(0.4, 0.0, 1.0, false, true);
  EXPECT_EQ(fw.majorState(), NavdataCtrlState::TakingOff);
}

TEST(Firmware, MalformedAndUnknownCommandsAreCountedNotFatal) {
  Firmware fw;
  const std::string dg = "AT*LED=1,0,0,0\rAT*PCMD=2,1\rgarbage\rAT*FTRIM=3\r";
  fw.onAtDatagram(0.0, kClient, dg.data(), dg.size());
  EXPECT_EQ(fw.counters().at_unknown_commands, 1u);
  EXPECT_EQ(fw.counters().at_malformed, 2u);
  EXPECT_TRUE(fw.takeFlatTrimRequest());  // FTRIM on the ground is honoured
  EXPECT_FALSE(fw.takeFlatTrimRequest());
}
