// The navdata receiver: only the drone's endpoint is heard (spoofed datagrams from another port or address are
// dropped and counted), malformed and truncated datagrams are dropped and counted, the sequence rule, restarts,
// stamps from the drone clock or from the arrival.
#include <gtest/gtest.h>

#include <vector>

#include "ardrone_nav/core/driver/navdata_receiver.h"
#include "ardrone_nav/core/protocol/units.h"

using namespace ardrone_nav::core;

namespace {

const Endpoint kDrone(0xC0A80101u, 5554);

std::vector<std::uint8_t> packet(std::uint32_t seq, double drone_time, std::uint32_t mask = kNavdataFullMask) {
  NavdataPacket p;
  p.sequence = seq;
  p.time.time = navdataTimeFromSeconds(drone_time);
  p.demo.altitude = 1234;
  std::vector<std::uint8_t> out;
  encodeNavdata(p, mask, out);
  return out;
}

NavdataReceiver makeReceiver() {
  NavdataReceiverOptions o;
  o.expected_source = kDrone;
  return NavdataReceiver(o);
}

const NavdataSample* feed(NavdataReceiver& r, const std::vector<std::uint8_t>& d, const Endpoint& from,
                          double arrival) {
  return r.process(d.data(), d.size(), d.size(), from, arrival);
}

}  // namespace

TEST(NavdataReceiver, AcceptsTheDroneAndDropsSpoofedSources) {
  NavdataReceiver r = makeReceiver();
  ASSERT_NE(feed(r, packet(1, 100.0), kDrone, 1000.0), nullptr);
  // Same address, another port (another process on the drone's network); another address, same port.
  EXPECT_EQ(feed(r, packet(2, 100.005), Endpoint(0xC0A80101u, 5555), 1000.005), nullptr);
  EXPECT_EQ(feed(r, packet(3, 100.010), Endpoint(0xC0A80102u, 5554), 1000.010), nullptr);
  EXPECT_EQ(r.counters().spoofed, 2u);
  // A spoofed packet with a high sequence did not poison the sequence rule.
  ASSERT_NE(feed(r, packet(2, 100.005), kDrone, 1000.006), nullptr);
  EXPECT_EQ(r.counters().accepted, 2u);
  EXPECT_EQ(r.counters().datagrams, 4u);
}

TEST(NavdataReceiver, DropsMalformedAndTruncatedAndCountsThem) {
  NavdataReceiver r = makeReceiver();
  auto good = packet(1, 100.0);
  auto bad = good;
  bad[40] ^= 0xFF;  // checksum mismatch
  EXPECT_EQ(feed(r, bad, kDrone, 1.0), nullptr);
  EXPECT_EQ(r.counters().malformed, 1u);
  EXPECT_EQ(r.counters().checksum_errors, 1u);
  EXPECT_FALSE(r.counters().last_error.empty());
  const std::vector<std::uint8_t> junk = {1, 2, 3};
  EXPECT_EQ(feed(r, junk, kDrone, 1.0), nullptr);
  EXPECT_EQ(r.counters().malformed, 2u);
  EXPECT_EQ(r.process(good.data(), 1000, good.size(), kDrone, 1.0), nullptr);  // did not fit the buffer
  EXPECT_EQ(r.counters().truncated, 1u);
  EXPECT_NE(feed(r, good, kDrone, 1.0), nullptr);
}

TEST(NavdataReceiver, SequenceMustIncreaseUntilARestart) {
  NavdataReceiver r = makeReceiver();
  ASSERT_NE(feed(r, packet(10, 100.0), kDrone, 50.0), nullptr);
  EXPECT_EQ(feed(r, packet(10, 100.0), kDrone, 50.001), nullptr);  // duplicate
  EXPECT_EQ(feed(r, packet(9, 99.995), kDrone, 50.002), nullptr);  // reordered
  EXPECT_EQ(r.counters().out_of_order, 2u);
  ASSERT_NE(feed(r, packet(13, 100.015), kDrone, 50.015), nullptr);
  EXPECT_EQ(r.counters().lost, 2u);
  // After 3 s of silence the drone comes back from a reboot: sequence 1, its clock near zero.
  const NavdataSample* s = feed(r, packet(1, 2.0), kDrone, 53.0);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(r.counters().sequence_restarts, 1u);
  EXPECT_DOUBLE_EQ(s->stamp, 53.0);  // a new mapping starts at the arrival
  EXPECT_EQ(r.lastSequence(), 1u);
}

TEST(NavdataReceiver, StampsFromTheDroneClockOrTheArrival) {
  NavdataReceiver r = makeReceiver();
  const NavdataSample* s = feed(r, packet(1, 100.0), kDrone, 1000.020);
  ASSERT_NE(s, nullptr);
  EXPECT_TRUE(s->stamped_from_drone_clock);
  EXPECT_NEAR(s->drone_time, 100.0, 1e-6);
  s = feed(r, packet(2, 100.005), kDrone, 1000.040);  // 15 ms later than the first: stamped 5 ms after it
  EXPECT_NEAR(s->stamp, 1000.025, 1e-6);
  EXPECT_EQ(s->packet->demo.altitude, 1234);
  // Demo mode without the time option: the arrival is all there is.
  s = feed(r, packet(3, 100.01, kNavdataDemoOnlyMask), kDrone, 1000.05);
  ASSERT_NE(s, nullptr);
  EXPECT_FALSE(s->stamped_from_drone_clock);
  EXPECT_DOUBLE_EQ(s->stamp, 1000.05);
  EXPECT_EQ(r.counters().without_time, 1u);
}

TEST(NavdataReceiver, NoStampClockYetKeepsTheMappingOut) {
  // Under sim time ROS time reads 0 until the first /clock: such arrivals must not become the clock's envelope.
  NavdataReceiver r = makeReceiver();
  const NavdataSample* s = feed(r, packet(1, 100.0), kDrone, 0.0);
  ASSERT_NE(s, nullptr);
  EXPECT_FALSE(s->stamped_from_drone_clock);
  EXPECT_FALSE(r.clockMapping().valid);
  s = feed(r, packet(2, 100.005), kDrone, 3.015);
  EXPECT_TRUE(s->stamped_from_drone_clock);
  EXPECT_DOUBLE_EQ(s->stamp, 3.015);
}

TEST(NavdataReceiver, BootstrapPacketsAreAcceptedAndCounted) {
  NavdataReceiver r = makeReceiver();
  NavdataPacket p;
  p.sequence = 1;
  p.ardrone_state = withNavdataState(0, NavdataState::NavdataBootstrap, true);
  std::vector<std::uint8_t> d;
  encodeNavdata(p, kNavdataBootstrapMask, d);
  ASSERT_NE(feed(r, d, kDrone, 1.0), nullptr);
  EXPECT_EQ(r.counters().bootstrap, 1u);
  EXPECT_EQ(r.counters().without_time, 1u);
}
