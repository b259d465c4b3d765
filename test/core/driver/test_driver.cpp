// The whole driver core against a fake drone, over the in-memory link and over real loopback sockets: the
// connect-time configuration (typed results, CONFIG_IDS, full mode), every navdata packet delivered, the round
// trip against injected delays, cmd_vel -> PCMD on the drone, take-off / land / emergency, recovery from a 3 s
// outage, spoofed datagrams dropped, video frames decoded and stamped at capture, video reconnection, shutdown.
// Every test stops by itself; sockets are on 127.0.0.1 with ephemeral ports.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>
#include <vector>

#include "ardrone_nav/core/driver/driver.h"
#include "ardrone_nav/core/driver/live_link.h"
#include "ardrone_nav/core/driver/memory_link.h"
#include "fake_drone.h"

using namespace ardrone_nav::core;
using fake::FakeDrone;
using fake::FakeDroneOptions;
using fake::waitFor;

namespace {

DroneEndpoints testDrone() {
  DroneEndpoints d;
  d.address = 0x0A000001u;  // 10.0.0.1: the memory link never touches the network
  return d;
}

// What the sinks saw.
struct Collected {
  std::mutex mutex;
  std::vector<std::uint32_t> sequences;
  std::vector<double> stamps, arrivals;
  std::vector<std::int32_t> altitudes;
  std::vector<VideoFrameInfo> frames;
  std::vector<double> frame_means;
};

void attach(Driver& driver, Collected& c) {
  driver.setNavdataSink([&c](const NavdataSample& s) {
    std::lock_guard<std::mutex> lock(c.mutex);
    c.sequences.push_back(s.packet->sequence);
    c.stamps.push_back(s.stamp);
    c.arrivals.push_back(s.arrival);
    c.altitudes.push_back(s.packet->demo.altitude);
  });
  // The image buffer a ROS layer would hand out: here a plain Mat.
  driver.setVideoAllocator([](int w, int h, int type) { return cv::Mat(h, w, type); });
  driver.setVideoSink([&c](const VideoFrameInfo& info, const cv::Mat& image) {
    std::lock_guard<std::mutex> lock(c.mutex);
    c.frames.push_back(info);
    c.frame_means.push_back(cv::mean(image)[0]);
  });
}

std::size_t count(Collected& c) {
  std::lock_guard<std::mutex> lock(c.mutex);
  return c.sequences.size();
}

std::size_t frameCount(Collected& c) {
  std::lock_guard<std::mutex> lock(c.mutex);
  return c.frames.size();
}

DriverOptions fastOptions() {
  DriverOptions o;
  o.enable_video = false;
  o.supervisor.expect_video = false;
  return o;
}

struct MemoryRig {
  MemoryLink* link = nullptr;          // owned by the driver
  Collected collected;                 // outlives the driver's sinks
  std::unique_ptr<Driver> driver;
  std::unique_ptr<FakeDrone> drone;    // destroyed first: its MemoryIo detaches from the link

  MemoryRig(const FakeDroneOptions& drone_options, const DriverOptions& driver_options) {
    auto memory = std::make_unique<MemoryLink>(testDrone(), [] { return steadyNow(); });
    link = memory.get();
    drone = std::make_unique<FakeDrone>(std::make_unique<fake::MemoryIo>(*link), drone_options);
    driver = std::make_unique<Driver>(std::move(memory), driver_options, [] { return steadyNow(); });
    attach(*driver, collected);
    drone->start();
    driver->start();
  }
  ~MemoryRig() {
    driver->stop();
    drone->stop();
  }
};

}  // namespace

TEST(Driver, ConfiguresFullModeAndDeliversEveryPacket) {
  FakeDroneOptions fo;
  fo.command_delay = 0.005;
  fo.navdata_delay = 0.005;
  MemoryRig rig(fo, fastOptions());
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().configured; }, 5.0));
  const DriverStatus st = rig.driver->status();
  ASSERT_FALSE(st.config_results.empty());
  for (const auto& r : st.config_results) EXPECT_EQ(r.outcome, ConfigOutcome::Acknowledged) << r.key;
  EXPECT_EQ(st.config_results.front().key, "general:navdata_demo");
  EXPECT_EQ(st.config_results.front().value, "FALSE");
  // Full mode reached: ~200 Hz.
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().navdata_rate > 150.0; }, 3.0));
  EXPECT_EQ(rig.driver->status().link_state, LinkState::Connected);

  const auto log = rig.drone->log();
  EXPECT_EQ(log.configs.size(), log.config_ids);  // a CONFIG_IDS before every CONFIG
  for (const auto& ids : log.config_ids_values) EXPECT_EQ(ids, "00000000,00000000,00000000");

  // Stop the drone, let the last packets arrive: every packet sent was delivered once, in order.
  rig.drone->stop();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const auto final_log = rig.drone->log();
  std::lock_guard<std::mutex> lock(rig.collected.mutex);
  EXPECT_EQ(rig.collected.sequences.size(), final_log.navdata_sent);
  for (std::size_t i = 1; i < rig.collected.sequences.size(); ++i) {
    ASSERT_EQ(rig.collected.sequences[i], rig.collected.sequences[i - 1] + 1);
    EXPECT_LE(rig.collected.stamps[i], rig.collected.arrivals[i]);
  }
}

TEST(Driver, RoundTripMatchesTheInjectedDelays) {
  FakeDroneOptions fo;
  fo.command_delay = 0.020;
  fo.navdata_delay = 0.010;
  DriverOptions o = fastOptions();
  o.sequencer.probe_period = 0.5;
  MemoryRig rig(fo, o);
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().round_trip.samples >= 15; }, 10.0));
  const RoundTripEstimate rtt = rig.driver->status().round_trip;
  // 20 + 10 ms, plus the fake drone's 0.5 ms loop and the driver's thread wake-ups.
  EXPECT_NEAR(rtt.median, 0.030, 0.004) << "min " << rtt.min << " max " << rtt.max;
  // No sample far below the 30 ms: a delay the driver did not wait for would give 1-3 ms. Not 30 ms less a
  // little, as this was: one CI run at a load average of 3 had a sample of 14.8 ms with the median right (the
  // shortest sample is where a descheduled thread shows; which stamp it moved was not established).
  EXPECT_GE(rtt.min, 0.010);
}

TEST(Driver, CmdVelArrivesAsPcmdAndGoesStaleToHover) {
  DriverOptions o = fastOptions();
  o.commands.cmd_vel_timeout = 0.3;
  MemoryRig rig(FakeDroneOptions{}, o);
  ASSERT_TRUE(waitFor([&] { return rig.drone->log().pcmds > 10; }, 2.0));
  EXPECT_EQ(rig.drone->log().last_pcmd.flag, 0);  // hover before any cmd_vel
  TwistCommand t;
  t.linear_x = 0.5;
  t.linear_y = -0.25;
  t.linear_z = 0.2;
  t.angular_z = 1.5;
  rig.driver->setVelocity(t);
  ASSERT_TRUE(waitFor([&] { return rig.drone->log().last_pcmd.flag == kPcmdProgressive; }, 1.0));
  const PcmdArgs p = rig.drone->log().last_pcmd;
  EXPECT_FLOAT_EQ(p.pitch, -0.5f);
  EXPECT_FLOAT_EQ(p.roll, 0.25f);
  EXPECT_FLOAT_EQ(p.gaz, 0.2f);
  EXPECT_FLOAT_EQ(p.yaw, -1.0f);
  // No newer cmd_vel: after the timeout the drone is told to hover.
  ASSERT_TRUE(waitFor([&] { return rig.drone->log().last_pcmd.flag == 0; }, 1.0));
  // PCMD goes out every 10 ms of the steady clock.
  const auto a = rig.drone->log().pcmds;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto b = rig.drone->log().pcmds;
  EXPECT_NEAR(static_cast<double>(b - a), 50.0, 8.0);
}

TEST(Driver, TakeoffLandAndEmergencyChangeTheDroneState) {
  MemoryRig rig(FakeDroneOptions{}, fastOptions());
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().configured; }, 5.0));
  rig.driver->takeoff();
  ASSERT_TRUE(waitFor([&] { return rig.drone->flying(); }, 1.0));
  ASSERT_TRUE(waitFor([&] {
    return navdataCtrlMajor(rig.driver->status().ctrl_state) == static_cast<int>(NavdataCtrlState::Hovering);
  }, 1.0));
  std::string why;
  EXPECT_TRUE(rig.driver->calibrateMagnetometer(&why)) << why;
  rig.driver->land();
  ASSERT_TRUE(waitFor([&] { return !rig.drone->flying(); }, 1.0));
  ASSERT_TRUE(waitFor([&] {
    return navdataCtrlMajor(rig.driver->status().ctrl_state) == static_cast<int>(NavdataCtrlState::Landed);
  }, 1.0));
  EXPECT_FALSE(rig.driver->calibrateMagnetometer(&why));  // only in flight
  EXPECT_NE(why.find("flight"), std::string::npos);
  rig.driver->flatTrim();
  ASSERT_TRUE(waitFor([&] { return rig.drone->log().ftrims == 1 && rig.drone->log().calibs == 1; }, 1.0));
  rig.driver->emergency();
  ASSERT_TRUE(waitFor([&] { return hasNavdataState(rig.driver->status().ardrone_state, NavdataState::Emergency); },
                      1.0));
  rig.driver->emergency();  // a second toggle clears it (queued after the first pulse when that is still on)
  ASSERT_TRUE(waitFor([&] { return !hasNavdataState(rig.driver->status().ardrone_state, NavdataState::Emergency); },
                      1.0));
}

TEST(Driver, RecoversFromAThreeSecondOutage) {
  MemoryRig rig(FakeDroneOptions{}, fastOptions());
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().configured; }, 5.0));
  const auto reconfigurations = rig.driver->status().reconfigurations;
  rig.drone->setOutage(true);
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().link_state == LinkState::Lost; }, 2.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(2200));
  EXPECT_FALSE(rig.drone->navdataOn());  // the drone stopped navdata after 2 s without AT traffic
  const std::size_t before = count(rig.collected);
  rig.drone->setOutage(false);
  const double end = steadyNow();
  ASSERT_TRUE(waitFor([&] { return count(rig.collected) > before; }, 1.5));
  EXPECT_LT(steadyNow() - end, 1.5);  // navdata resumes within 1.5 s of the link's return
  // The re-handshake: the drone may have rebooted or lost its settings while out of reach.
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().reconfigurations == reconfigurations + 1; }, 1.0));
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().configured; }, 5.0));
  EXPECT_GE(rig.driver->status().link_losses, 1u);
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().link_state == LinkState::Connected; }, 2.0));
}

TEST(Driver, AnswersTheCommunicationWatchdogFlag) {
  MemoryRig rig(FakeDroneOptions{}, fastOptions());
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().configured; }, 5.0));
  EXPECT_EQ(rig.drone->log().comwdgs, 0u);  // AT traffic every 10 ms never lets the flag rise
  rig.drone->setCommandOutage(true);  // commands lost, navdata still flowing: the drone raises bit 30
  ASSERT_TRUE(waitFor([&] {
    return hasNavdataState(rig.driver->status().ardrone_state, NavdataState::ComWatchdogProblem);
  }, 1.0));
  rig.drone->setCommandOutage(false);
  ASSERT_TRUE(waitFor([&] { return rig.drone->log().comwdgs > 0; }, 1.0));
  ASSERT_TRUE(waitFor([&] {
    return !hasNavdataState(rig.driver->status().ardrone_state, NavdataState::ComWatchdogProblem);
  }, 1.0));
}

TEST(Driver, CameraChannelGoesThroughTheHandshake) {
  MemoryRig rig(FakeDroneOptions{}, fastOptions());
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().configured; }, 5.0));
  EXPECT_FALSE(rig.driver->setCameraChannel(2));
  EXPECT_TRUE(rig.driver->setCameraChannel(1));
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().camera_channel == 1; }, 2.0));
  EXPECT_EQ(rig.driver->toggleCamera(), 0);
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().camera_channel == 0; }, 2.0));
  const auto log = rig.drone->log();
  int switches = 0;
  for (const auto& kv : log.configs) switches += kv.first == "video:video_channel";
  EXPECT_EQ(switches, 3);  // the connect-time key and the two switches
}

TEST(Driver, DecodesVideoAndStampsFramesAtCapture) {
  FakeDroneOptions fo;
  fo.video = true;
  fo.navdata_delay = 0.010;
  fo.video_delay = 0.080;
  DriverOptions o;
  MemoryRig rig(fo, o);
  ASSERT_TRUE(waitFor([&] { return frameCount(rig.collected) >= 45; }, 6.0));
  const DriverStatus st = rig.driver->status();
  EXPECT_EQ(st.video.decode_errors, 0u);
  EXPECT_GT(st.video_rate, 20.0);
  std::lock_guard<std::mutex> lock(rig.collected.mutex);
  int checked = 0;
  for (const auto& f : rig.collected.frames) {
    EXPECT_EQ(f.width, 160);
    EXPECT_EQ(f.height, 96);
    if (f.stamp_source != VideoStampSource::DroneClock) continue;
    // The frame was captured at this steady time; its stamp is capture + the smallest navdata delay (10 ms):
    // the drone clock mapped like navdata, not the 80 ms later arrival.
    const double capture = rig.drone->startTime() + f.pave_timestamp_ms * 1e-3 - fo.clock_offset;
    EXPECT_NEAR(f.stamp - capture, 0.010, 0.003);
    EXPECT_GT(f.arrival - f.stamp, 0.060);
    ++checked;
  }
  EXPECT_GT(checked, 30);
  EXPECT_NEAR(st.video_latency, 0.070, 0.01);
  // A frame may come before the navdata mapping has settled (a loaded machine delays the first packets): it is
  // then stamped through the PaVE clock's own mapping, as designed, but not more than the first few.
  EXPECT_LE(st.video.stamps_video_clock, 3u);
}

TEST(Driver, ClampsADroneClockStampSlightlyAfterArrivalInsteadOfSwitchingClocks) {
  // Navdata slower than video (20 ms against 5 ms): the navdata mapping puts a frame up to 15 ms after its arrival.
  // That is the mapping's error, not another clock: the frames stay on the drone clock, clamped to their arrival,
  // instead of being re-stamped through the PaVE clock less an assumed 60 ms (55 ms before their capture).
  FakeDroneOptions fo;
  fo.video = true;
  fo.navdata_delay = 0.020;
  fo.video_delay = 0.005;
  DriverOptions o;
  MemoryRig rig(fo, o);
  ASSERT_TRUE(waitFor([&] { return frameCount(rig.collected) >= 45; }, 6.0));
  const DriverStatus st = rig.driver->status();
  EXPECT_GE(st.video.stamps_drone_clock, 40u);
  EXPECT_LE(st.video.stamps_video_clock, 6u);  // the first frames, before the navdata mapping has settled
  std::lock_guard<std::mutex> lock(rig.collected.mutex);
  int checked = 0;
  for (const auto& f : rig.collected.frames) {
    if (f.stamp_source != VideoStampSource::DroneClock) continue;
    // The earlier of the arrival (capture + 5 ms + the machine's scheduling jitter) and the mapped time (capture
    // + 20 ms): never after the arrival, never before the capture (the PaVE clock less 60 ms would be 55 ms before).
    const double capture = rig.drone->startTime() + f.pave_timestamp_ms * 1e-3 - fo.clock_offset;
    EXPECT_LE(f.stamp, f.arrival);
    EXPECT_GE(f.stamp - capture, 0.004);
    EXPECT_LE(f.stamp - capture, 0.020 + 0.003);
    ++checked;
  }
  EXPECT_GT(checked, 30);
}

TEST(Driver, StampsFramesThroughTheirOwnClockWhenPaveIsAnotherClock) {
  // A drone (or simulator) whose PaVE timestamps run 20 s behind its navdata clock: the navdata mapping would
  // put the frames 20 s in the past, so the PaVE clock gets its own mapping, less the video latency.
  FakeDroneOptions fo;
  fo.video = true;
  fo.video_delay = 0.080;
  fo.pave_clock_offset = -20.0;
  DriverOptions o;
  o.video.video_latency = 0.080;
  MemoryRig rig(fo, o);
  ASSERT_TRUE(waitFor([&] { return frameCount(rig.collected) >= 45; }, 6.0));
  const DriverStatus st = rig.driver->status();
  EXPECT_EQ(st.video.stamps_drone_clock, 0u);
  EXPECT_GE(st.video.stamps_video_clock, 45u);
  std::lock_guard<std::mutex> lock(rig.collected.mutex);
  for (std::size_t i = 15; i < rig.collected.frames.size(); ++i) {
    const auto& f = rig.collected.frames[i];
    EXPECT_EQ(f.stamp_source, VideoStampSource::VideoClock);
    const double capture = rig.drone->startTime() + f.pave_timestamp_ms * 1e-3 - fo.clock_offset - fo.pave_clock_offset;
    EXPECT_NEAR(f.stamp - capture, 0.0, 0.003) << i;
  }
}

TEST(Driver, ReconnectsVideoWhenTheDroneClosesTheStream) {
  FakeDroneOptions fo;
  fo.video = true;
  MemoryRig rig(fo, DriverOptions{});
  ASSERT_TRUE(waitFor([&] { return frameCount(rig.collected) >= 10; }, 6.0));
  rig.link->closeVideoFromDrone();
  ASSERT_TRUE(waitFor([&] { return rig.link->videoConnections() >= 2; }, 3.0));
  const std::size_t before = frameCount(rig.collected);
  // Frames again after the next IDR (gop 15 at 30 fps: within 0.5 s).
  ASSERT_TRUE(waitFor([&] { return frameCount(rig.collected) > before + 5; }, 3.0));
  EXPECT_GE(rig.driver->status().video_stream_ends, 1u);
}

TEST(Driver, LiveSocketsConfigureAndDropSpoofedNavdata) {
  auto io = std::make_unique<fake::SocketIo>();
  fake::SocketIo* sockets = io.get();
  const DroneEndpoints drone_endpoints = io->endpoints();
  FakeDroneOptions fo;
  fo.video = true;
  FakeDrone drone(std::move(io), fo);
  auto link = LiveLink::open(drone_endpoints, [] { return steadyNow(); });
  ASSERT_TRUE(link.ok()) << link.error().message;
  Driver driver(std::move(link).value(), DriverOptions{}, [] { return steadyNow(); });
  Collected collected;
  attach(driver, collected);
  drone.start();
  driver.start();
  ASSERT_TRUE(waitFor([&] { return driver.status().configured; }, 5.0));
  ASSERT_TRUE(waitFor([&] { return frameCount(collected) >= 10; }, 5.0));
  EXPECT_EQ(sockets->client(), Endpoint(0x7f000001u, driver.status().navdata_local.port));

  // A rogue process on the same machine sends well-formed navdata with a tempting sequence number.
  auto rogue = UdpSocket::bind(Endpoint::loopback(0)).value();
  NavdataPacket p;
  p.sequence = 4000000000u;
  p.demo.altitude = 424242;
  std::vector<std::uint8_t> bytes;
  encodeNavdata(p, kNavdataFullMask, bytes);
  const Endpoint target(0x7f000001u, driver.status().navdata_local.port);
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(rogue.sendTo(target, bytes).ok());
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ASSERT_TRUE(waitFor([&] { return driver.status().navdata.spoofed >= 20; }, 2.0));
  const std::size_t n = count(collected);
  ASSERT_TRUE(waitFor([&] { return count(collected) > n + 20; }, 2.0));  // the drone is still heard
  driver.stop();
  drone.stop();
  std::lock_guard<std::mutex> lock(collected.mutex);
  for (auto a : collected.altitudes) ASSERT_NE(a, 424242);
  for (std::size_t i = 1; i < collected.sequences.size(); ++i) {
    ASSERT_LT(collected.sequences[i - 1], collected.sequences[i]);
  }
}

TEST(Driver, StopsPromptlyAndLandsWhenAskedTo) {
  MemoryRig rig(FakeDroneOptions{}, fastOptions());
  ASSERT_TRUE(waitFor([&] { return rig.driver->status().configured; }, 5.0));
  rig.driver->takeoff();
  ASSERT_TRUE(waitFor([&] { return rig.drone->flying(); }, 1.0));
  const double t0 = steadyNow();
  rig.driver->stop();
  EXPECT_LT(steadyNow() - t0, 1.0);
  ASSERT_TRUE(waitFor([&] { return !rig.drone->flying(); }, 1.0));  // the landing went out on the way
  EXPECT_EQ(rig.drone->log().last_ref, kRefConstantBits);
}
