// Link supervision with synthetic times: connecting -> connected, thin or late navdata -> degraded, silence ->
// lost, return -> reconfigure; triggers while silent; video silence degrades and reconnects.
#include <gtest/gtest.h>

#include "ardrone_nav/core/driver/link_supervisor.h"

using namespace ardrone_nav::core;

namespace {

// Feeds the supervisor 10 ms ticks; navdata at `rate` Hz while `navdata_on`, video frames at 30 Hz while
// `video_on`.
struct Scenario {
  LinkSupervisor sup;
  double t = 0.0;
  std::uint64_t packets = 0, frames = 0;
  double last_navdata = -1.0, last_frame = -1.0, last_bytes = -1.0;
  double next_packet = 0.0, next_frame = 0.0;
  bool video_connected = false;
  double connected_since = -1.0;
  int reconfigures = 0, triggers = 0, reconnects = 0;

  explicit Scenario(const LinkSupervisorOptions& o) : sup(o) {}

  void run(double duration, double rate, bool navdata_on, bool video_on) {
    const double end = t + duration;
    while (t < end - 1e-9) {
      t += 0.010;
      if (navdata_on && rate > 0.0) {
        while (next_packet <= t) {
          ++packets;
          last_navdata = next_packet;
          next_packet += 1.0 / rate;
        }
      } else {
        next_packet = t;
      }
      if (video_on) {
        while (next_frame <= t) {
          ++frames;
          last_frame = last_bytes = next_frame;
          next_frame += 1.0 / 30.0;
        }
      } else {
        next_frame = t;
      }
      LinkObservation o;
      o.now = t;
      o.navdata_packets = packets;
      o.last_navdata = last_navdata;
      o.video_frames = frames;
      o.last_video_frame = last_frame;
      o.last_video_bytes = last_bytes;
      o.video_connected = video_connected;
      o.video_connected_since = connected_since;
      const LinkActions a = sup.update(o);
      reconfigures += a.reconfigure;
      triggers += a.send_trigger;
      reconnects += a.reconnect_video;
    }
  }
};

LinkSupervisorOptions noVideo() {
  LinkSupervisorOptions o;
  o.expect_video = false;
  return o;
}

}  // namespace

TEST(LinkSupervisor, ConnectsOnFirstNavdataAndAsksForConfiguration) {
  Scenario s(noVideo());
  s.run(0.5, 0.0, false, false);
  EXPECT_EQ(s.sup.state(), LinkState::Connecting);
  EXPECT_EQ(s.triggers, 2);  // at once, then every 0.25 s
  s.run(2.0, 200.0, true, false);
  EXPECT_EQ(s.sup.state(), LinkState::Connected);
  EXPECT_EQ(s.reconfigures, 1);
  EXPECT_NEAR(s.sup.navdataRate(), 200.0, 5.0);
  EXPECT_EQ(s.triggers, 2);  // no trigger while navdata flows
}

TEST(LinkSupervisor, ThinNavdataIsDegraded) {
  Scenario s(noVideo());
  s.run(2.0, 200.0, true, false);
  ASSERT_EQ(s.sup.state(), LinkState::Connected);
  s.run(2.0, 60.0, true, false);  // 30 % of the expected rate
  EXPECT_EQ(s.sup.state(), LinkState::Degraded);
  s.run(2.0, 200.0, true, false);
  EXPECT_EQ(s.sup.state(), LinkState::Connected);
  // In demo mode 15 Hz is the expected rate.
  s.sup.setExpectedNavdataRate(15.0);
  s.run(2.0, 15.0, true, false);
  EXPECT_EQ(s.sup.state(), LinkState::Connected);
}

TEST(LinkSupervisor, OutageGoesDegradedThenLostAndReturnReconfigures) {
  Scenario s(noVideo());
  s.run(2.0, 200.0, true, false);
  ASSERT_EQ(s.reconfigures, 1);
  const int triggers_before = s.triggers;
  s.run(0.3, 200.0, false, false);
  EXPECT_EQ(s.sup.state(), LinkState::Degraded);
  s.run(0.8, 200.0, false, false);
  EXPECT_EQ(s.sup.state(), LinkState::Lost);
  s.run(1.9, 200.0, false, false);  // 3 s of outage in all
  EXPECT_EQ(s.sup.losses(), 1u);
  // Triggers every 0.25 s from the first 0.25 s of silence: about 11 in 2.75 s.
  EXPECT_GE(s.triggers - triggers_before, 10);
  EXPECT_LE(s.triggers - triggers_before, 12);
  s.run(0.05, 200.0, true, false);
  EXPECT_EQ(s.sup.state(), LinkState::Connected);
  EXPECT_EQ(s.reconfigures, 2);  // the drone may have rebooted: configure again
}

TEST(LinkSupervisor, VideoSilenceDegradesAndReconnectsWhileNavdataFlows) {
  LinkSupervisorOptions o;
  o.video_degraded_gap = 1.0;
  o.video_reconnect_gap = 2.0;
  Scenario s(o);
  s.video_connected = true;
  s.connected_since = 0.0;
  s.run(2.0, 200.0, true, true);
  EXPECT_EQ(s.sup.state(), LinkState::Connected);
  EXPECT_NEAR(s.sup.videoRate(), 30.0, 2.0);
  s.run(1.2, 200.0, true, false);
  EXPECT_EQ(s.sup.state(), LinkState::Degraded);
  EXPECT_EQ(s.reconnects, 0);
  s.run(1.0, 200.0, true, false);  // 2.2 s of silence
  EXPECT_EQ(s.reconnects, 1);
  s.run(1.0, 200.0, true, false);
  EXPECT_EQ(s.reconnects, 1);  // at most one per reconnect gap
  s.run(1.5, 200.0, true, false);
  EXPECT_EQ(s.reconnects, 2);
}

TEST(LinkSupervisor, NoVideoReconnectWhileTheDroneIsUnreachable) {
  LinkSupervisorOptions o;
  Scenario s(o);
  s.video_connected = true;
  s.connected_since = 0.0;
  s.run(2.0, 200.0, true, true);
  s.run(4.0, 200.0, false, false);  // everything silent: reconnecting would not help
  EXPECT_EQ(s.reconnects, 0);
  EXPECT_EQ(s.sup.state(), LinkState::Lost);
}

TEST(LinkSupervisor, StateNames) {
  EXPECT_STREQ(toString(LinkState::Connecting), "connecting");
  EXPECT_STREQ(toString(LinkState::Connected), "connected");
  EXPECT_STREQ(toString(LinkState::Degraded), "degraded");
  EXPECT_STREQ(toString(LinkState::Lost), "lost");
}
