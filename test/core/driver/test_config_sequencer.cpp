// The CONFIG handshake as a state machine, driven with synthetic times by a fake drone that parses the AT
// commands and answers with the ACK bit: order of the keys, CONFIG_IDS before every CONFIG, the CTRL=5 clear,
// timeouts and retries, typed results, stale ACK bits, round-trip samples and the periodic probe.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "ardrone_nav/core/driver/config_sequencer.h"
#include "ardrone_nav/core/driver/drone_settings.h"
#include "ardrone_nav/core/protocol/navdata.h"

using namespace ardrone_nav::core;

namespace {

// A drone reduced to the handshake: it reads AT datagrams after `delay`, sets bit 6 on CONFIG (unless told to
// ignore the key), clears it on CTRL=5, and its state reaches the ground after `delay` again.
class HandshakeDrone {
 public:
  double delay = 0.015;
  std::set<std::string> ignored;
  bool clears = true;
  std::vector<AtCommand> received;
  bool ack = false;

  void send(double t, const AtEncoder& enc) {
    for (const auto& d : enc.datagrams()) inflight_.push_back({t + delay, d});
  }
  // Advances the drone to time t; returns the state word it shows at t (arriving at t + delay).
  std::uint32_t step(double t) {
    while (!inflight_.empty() && inflight_.front().first <= t) {
      std::vector<AtCommand> cmds;
      std::vector<AtParseError> errors;
      parseAtDatagram(inflight_.front().second.data(), inflight_.front().second.size(), cmds, errors);
      for (const auto& c : cmds) {
        received.push_back(c);
        if (c.type == AtCommandType::Config && !ignored.count(c.key)) ack = true;
        if (c.type == AtCommandType::Ctrl && c.ctrl_mode == kCtrlAck && clears) ack = false;
      }
      inflight_.erase(inflight_.begin());
    }
    return withNavdataState(0, NavdataState::CommandAck, ack);
  }

 private:
  std::vector<std::pair<double, std::string>> inflight_;
};

// Runs sequencer and drone together: 10 ms sender ticks, 5 ms navdata packets, for `duration` seconds.
struct Loop {
  Loop(ConfigSequencer& s, HandshakeDrone& d) : seq(s), drone(d) {}
  ConfigSequencer& seq;
  HandshakeDrone& drone;
  double t = 0.0;
  std::vector<std::pair<double, std::uint32_t>> navdata;  // (arrival, state) in flight

  void run(double duration) {
    const double end = t + duration;
    double next_tick = t, next_navdata = t;
    while (t < end) {
      if (t >= next_navdata) {
        navdata.push_back({t + drone.delay, drone.step(t)});
        next_navdata += 0.005;
      }
      while (!navdata.empty() && navdata.front().first <= t) {
        seq.onNavdata(navdata.front().second, t, t);
        navdata.erase(navdata.begin());
      }
      if (t >= next_tick) {
        AtEncoder enc;
        seq.tick(t, t, enc);
        drone.send(t, enc);
        next_tick += 0.010;
      }
      t += 0.0005;
    }
  }
};

std::vector<std::string> configKeys(const std::vector<AtCommand>& cmds) {
  std::vector<std::string> keys;
  for (const auto& c : cmds) {
    if (c.type == AtCommandType::Config) keys.push_back(c.key);
  }
  return keys;
}

}  // namespace

TEST(ConfigSequencer, EveryKeyIsAcknowledgedInOrderWithConfigIds) {
  ConfigSequencerOptions o;
  o.probe_period = 0.0;
  ConfigSequencer seq(o);
  HandshakeDrone drone;
  DroneSettings settings;
  const auto keys = configurationKeys(settings);
  seq.configure(keys);
  Loop loop{seq, drone};
  loop.run(3.0);
  ASSERT_TRUE(seq.configured());
  ASSERT_EQ(seq.results().size(), keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) {
    EXPECT_EQ(seq.results()[i].key, keys[i].key);
    EXPECT_EQ(seq.results()[i].outcome, ConfigOutcome::Acknowledged) << keys[i].key;
    EXPECT_EQ(seq.results()[i].attempts, 1);
    // CONFIG at t, drone reads at t + 15 ms, next packet within 5 ms, back at + 15 ms: 30..35 ms.
    EXPECT_GE(seq.results()[i].round_trip, 0.029);
    EXPECT_LE(seq.results()[i].round_trip, 0.0365);
  }
  // The drone saw every key once, in order, each right after its CONFIG_IDS, and one CTRL=5 per key.
  std::vector<std::string> expected;
  for (const auto& k : keys) expected.push_back(k.key);
  EXPECT_EQ(configKeys(drone.received), expected);
  int ctrl = 0;
  for (std::size_t i = 0; i < drone.received.size(); ++i) {
    if (drone.received[i].type == AtCommandType::Config) {
      ASSERT_GT(i, 0u);
      EXPECT_EQ(drone.received[i - 1].type, AtCommandType::ConfigIds);
      EXPECT_EQ(drone.received[i - 1].session, "00000000");
    }
    if (drone.received[i].type == AtCommandType::Ctrl) {
      EXPECT_EQ(drone.received[i].ctrl_mode, kCtrlAck);
      ++ctrl;
    }
  }
  EXPECT_EQ(ctrl, static_cast<int>(keys.size()));
  EXPECT_EQ(seq.takeRoundTripSamples().size(), keys.size());
  EXPECT_EQ(seq.configurations(), 1u);
}

TEST(ConfigSequencer, WaitsForNavdataBeforeSending) {
  ConfigSequencer seq;
  seq.configure({{"general:navdata_demo", "FALSE"}});
  AtEncoder enc;
  for (int i = 0; i < 10; ++i) seq.tick(i * 0.01, i * 0.01, enc);
  EXPECT_EQ(enc.datagramCount(), 0u);  // nothing: without navdata an ACK could never be seen
  EXPECT_TRUE(seq.busy());
  EXPECT_FALSE(seq.configured());
}

TEST(ConfigSequencer, IgnoredKeyTimesOutAfterRetriesAndTheRestGoesOn) {
  ConfigSequencerOptions o;
  o.ack_timeout = 0.5;
  o.max_attempts = 3;
  o.probe_period = 0.0;
  ConfigSequencer seq(o);
  HandshakeDrone drone;
  drone.ignored = {"control:outdoor"};
  seq.configure({{"general:navdata_demo", "FALSE"}, {"control:outdoor", "FALSE"}, {"video:codec_fps", "30"}});
  Loop loop{seq, drone};
  loop.run(1.0);
  EXPECT_FALSE(seq.configured());
  loop.run(2.0);  // 3 attempts x 0.5 s
  ASSERT_TRUE(seq.configured());
  EXPECT_EQ(seq.results()[0].outcome, ConfigOutcome::Acknowledged);
  EXPECT_EQ(seq.results()[1].outcome, ConfigOutcome::NoAck);
  EXPECT_EQ(seq.results()[1].attempts, 3);
  EXPECT_LT(seq.results()[1].round_trip, 0.0);
  EXPECT_EQ(seq.results()[2].outcome, ConfigOutcome::Acknowledged);
  int outdoor_sends = 0;
  for (const auto& k : configKeys(drone.received)) outdoor_sends += k == "control:outdoor";
  EXPECT_EQ(outdoor_sends, 3);
}

TEST(ConfigSequencer, AckThatNeverClearsIsReported) {
  ConfigSequencerOptions o;
  o.probe_period = 0.0;
  ConfigSequencer seq(o);
  HandshakeDrone drone;
  drone.clears = false;
  seq.configure({{"general:navdata_demo", "FALSE"}, {"video:codec_fps", "30"}});
  Loop loop{seq, drone};
  loop.run(6.0);
  ASSERT_TRUE(seq.configured());
  EXPECT_EQ(seq.results()[0].outcome, ConfigOutcome::AckNotCleared);
  EXPECT_GT(seq.results()[0].round_trip, 0.0);  // the drone did read it
  // The second key found the bit still set and could not clear it either; it was sent anyway.
  EXPECT_NE(seq.results()[1].outcome, ConfigOutcome::Pending);
  EXPECT_EQ(toString(ConfigOutcome::AckNotCleared), std::string("ack_not_cleared"));
}

TEST(ConfigSequencer, StaleAckBitIsClearedFirst) {
  ConfigSequencerOptions o;
  o.probe_period = 0.0;
  ConfigSequencer seq(o);
  HandshakeDrone drone;
  drone.ack = true;  // left over from another client
  seq.configure({{"general:navdata_demo", "FALSE"}});
  Loop loop{seq, drone};
  loop.run(1.0);
  ASSERT_TRUE(seq.configured());
  EXPECT_EQ(seq.results()[0].outcome, ConfigOutcome::Acknowledged);
  ASSERT_GE(drone.received.size(), 3u);
  EXPECT_EQ(drone.received[0].type, AtCommandType::Ctrl);  // clear first, then CONFIG_IDS + CONFIG
  EXPECT_EQ(drone.received[1].type, AtCommandType::ConfigIds);
  EXPECT_EQ(drone.received[2].type, AtCommandType::Config);
  // The round trip is still measured from the CONFIG, not from the stale bit.
  EXPECT_GE(seq.results()[0].round_trip, 0.029);
}

TEST(ConfigSequencer, ProbesRepeatTheHandshakeAtTheProbePeriod) {
  ConfigSequencerOptions o;
  o.probe_period = 2.0;
  ConfigSequencer seq(o);
  seq.setProbeKey({"control:altitude_max", "3000"});
  HandshakeDrone drone;
  drone.delay = 0.040;
  seq.configure({{"general:navdata_demo", "FALSE"}});
  Loop loop{seq, drone};
  loop.run(0.5);
  ASSERT_TRUE(seq.configured());
  seq.takeRoundTripSamples();
  loop.run(7.0);
  const auto samples = seq.takeRoundTripSamples();
  // A probe at once after the configuration, then every 2 s: 4 in 7 s.
  ASSERT_GE(samples.size(), 3u);
  ASSERT_LE(samples.size(), 4u);
  for (const auto& s : samples) {
    EXPECT_TRUE(s.probe);
    EXPECT_GE(s.round_trip, 0.079);
    EXPECT_LE(s.round_trip, 0.0865);
  }
  EXPECT_EQ(seq.results().size(), 1u);  // probes are not configuration results
  EXPECT_EQ(seq.probeFailures(), 0u);
  EXPECT_TRUE(seq.configured());
}

TEST(ConfigSequencer, EnqueuedKeyRunsAfterTheConfiguration) {
  ConfigSequencerOptions o;
  o.probe_period = 0.0;
  ConfigSequencer seq(o);
  HandshakeDrone drone;
  seq.configure({{"general:navdata_demo", "FALSE"}});
  seq.enqueue({"video:video_channel", "1"});
  Loop loop{seq, drone};
  loop.run(1.0);
  ASSERT_EQ(seq.results().size(), 2u);
  EXPECT_EQ(seq.results()[1].key, "video:video_channel");
  EXPECT_EQ(seq.results()[1].outcome, ConfigOutcome::Acknowledged);
  EXPECT_FALSE(seq.busy());
}

TEST(ConfigSequencer, ReconfigureRestartsFromTheFirstKey) {
  ConfigSequencerOptions o;
  o.probe_period = 0.0;
  ConfigSequencer seq(o);
  HandshakeDrone drone;
  seq.configure({{"general:navdata_demo", "FALSE"}, {"video:codec_fps", "30"}});
  Loop loop{seq, drone};
  loop.run(1.0);
  ASSERT_TRUE(seq.configured());
  drone.received.clear();
  seq.configure({{"general:navdata_demo", "FALSE"}, {"video:codec_fps", "30"}});
  EXPECT_FALSE(seq.configured());
  loop.run(1.0);
  EXPECT_TRUE(seq.configured());
  EXPECT_EQ(configKeys(drone.received), (std::vector<std::string>{"general:navdata_demo", "video:codec_fps"}));
  EXPECT_EQ(seq.configurations(), 2u);
}

TEST(ConfigurationKeys, OrderAndValues) {
  DroneSettings s;
  s.outdoor = true;
  s.owner_mac = "01:23:45:67:89:ab";
  s.bitrate = 4000;
  const auto keys = configurationKeys(s);
  std::vector<std::string> names;
  for (const auto& k : keys) names.push_back(k.key);
  const std::vector<std::string> expected = {
      "general:navdata_demo", "control:outdoor",      "control:flight_without_shell", "control:euler_angle_max",
      "control:control_vz_max", "control:control_yaw", "control:altitude_max",       "control:altitude_min",
      "video:video_codec",     "video:codec_fps",      "video:bitrate",              "video:video_channel",
      "network:owner_mac"};
  EXPECT_EQ(names, expected);
  EXPECT_EQ(keys[0].value, "FALSE");
  EXPECT_EQ(keys[1].value, "TRUE");
  EXPECT_EQ(keys[3].value, "0.2094");
  EXPECT_EQ(keys[4].value, "700");
  EXPECT_EQ(keys[6].value, "3000");
  EXPECT_EQ(keys[8].value, "129");
  EXPECT_EQ(keys.back().value, "01:23:45:67:89:ab");
}

TEST(ConfigurationKeys, DemoModeAndOwnSession) {
  DroneSettings s;
  s.navdata_demo = true;
  s.session_id = "0a1b2c3d";
  const auto keys = configurationKeys(s);
  ASSERT_GE(keys.size(), 5u);
  EXPECT_EQ(keys[0].value, "TRUE");
  EXPECT_EQ(keys[1].key, "general:navdata_options");
  EXPECT_EQ(keys[1].value, std::to_string(kDefaultDemoNavdataOptions));
  EXPECT_EQ(keys[2].key, "custom:session_id");
  EXPECT_EQ(keys[2].value, "0a1b2c3d");
  EXPECT_EQ(keys[3].key, "custom:profile_id");
  EXPECT_EQ(keys[4].key, "custom:application_id");
}

TEST(DroneSettings, ValidationNamesTheSettingAndItsRange) {
  DroneSettings s;
  EXPECT_FALSE(validate(s).has_value());
  s.euler_angle_max = 0.9;
  auto e = validate(s);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->name, "euler_angle_max");
  EXPECT_NE(e->message.find("[0.05, 0.52] rad"), std::string::npos) << e->message;
  s = DroneSettings{};
  s.control_vz_max = 50;
  EXPECT_EQ(validate(s)->name, "control_vz_max");
  s = DroneSettings{};
  s.altitude_min = 4000;
  EXPECT_EQ(validate(s)->name, "altitude_min");
  s = DroneSettings{};
  s.video_codec = 0x82;
  EXPECT_EQ(validate(s)->name, "video_codec");
  s = DroneSettings{};
  s.codec_fps = 60;
  EXPECT_EQ(validate(s)->name, "codec_fps");
  s = DroneSettings{};
  s.bitrate = 100;
  EXPECT_EQ(validate(s)->name, "bitrate");
  s = DroneSettings{};
  s.video_channel = 2;
  EXPECT_EQ(validate(s)->name, "video_channel");
  s = DroneSettings{};
  s.owner_mac = "01:23:45:67:89";
  EXPECT_EQ(validate(s)->name, "owner_mac");
  s = DroneSettings{};
  s.profile_id = "xyz";
  EXPECT_EQ(validate(s)->name, "profile_id");
  s = DroneSettings{};
  s.navdata_options = 1u << 30;
  EXPECT_EQ(validate(s)->name, "navdata_options");
}
