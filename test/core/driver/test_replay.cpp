// Recorded sessions, no simulator: a session with a fake drone is recorded to pcap through RecordingLink, then
// replayed through ReplayLink into a new driver, which must publish the same navdata (same sequences, same
// stamps), drop the same spoofed datagrams and decode the same video frames. A capture shaped like tcpdump's
// (Ethernet, full-mode navdata in IPv4 fragments, the video TCP stream in MSS-sized segments) replays too.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>
#include <vector>

#include "ardrone_nav/core/driver/driver.h"
#include "ardrone_nav/core/driver/memory_link.h"
#include "ardrone_nav/core/driver/session_link.h"
#include "ardrone_nav/core/net/packet_builder.h"
#include "ardrone_nav/core/net/pcap_writer.h"
#include "fake_drone.h"

using namespace ardrone_nav::core;
using fake::waitFor;

namespace {

DroneEndpoints testDrone() {
  DroneEndpoints d;
  d.address = 0x0A000001u;
  return d;
}

struct Output {
  std::mutex mutex;
  std::vector<std::uint32_t> sequences;
  std::vector<double> stamps;
  std::vector<std::uint32_t> frame_numbers;
  std::vector<double> frame_stamps;
};

void attach(Driver& d, Output& out) {
  d.setNavdataSink([&out](const NavdataSample& s) {
    std::lock_guard<std::mutex> lock(out.mutex);
    out.sequences.push_back(s.packet->sequence);
    out.stamps.push_back(s.stamp);
  });
  d.setVideoAllocator([](int w, int h, int type) { return cv::Mat(h, w, type); });
  d.setVideoSink([&out](const VideoFrameInfo& info, const cv::Mat&) {
    std::lock_guard<std::mutex> lock(out.mutex);
    out.frame_numbers.push_back(info.frame_number);
    out.frame_stamps.push_back(info.stamp);
  });
}

}  // namespace

TEST(Replay, RecordedSessionReplaysToTheSameOutputs) {
  // ---- record ----
  Output live;
  std::vector<std::uint8_t> capture;
  std::uint64_t live_spoofed = 0;
  {
    auto memory = std::make_unique<MemoryLink>(testDrone(), [] { return steadyNow(); });
    MemoryLink* link = memory.get();
    auto recording = RecordingLink::inMemory(std::move(memory), [] { return steadyNow(); });
    RecordingLink* recorder = recording.get();
    fake::FakeDroneOptions fo;
    fo.video = true;
    fo.navdata_delay = 0.005;
    fo.video_delay = 0.05;
    // The driver first, so that the drone is destroyed first: its MemoryIo detaches from the link the driver owns
    // (the other order freed the link under it; AddressSanitizer found it, scripts/test --sanitize).
    Driver driver(std::move(recording), DriverOptions{}, [] { return steadyNow(); });
    auto drone = std::make_unique<fake::FakeDrone>(std::make_unique<fake::MemoryIo>(*link), fo);
    attach(driver, live);
    drone->start();
    driver.start();
    ASSERT_TRUE(waitFor([&] { return driver.status().configured; }, 5.0));
    // Someone else on the network talks to the driver's navdata socket.
    NavdataPacket p;
    p.sequence = 999999;
    std::vector<std::uint8_t> spoof;
    encodeNavdata(p, kNavdataFullMask, spoof);
    for (int i = 0; i < 5; ++i) link->pushNavdata(spoof, Endpoint(0x0A000063u, 5554));
    ASSERT_TRUE(waitFor([&] { return driver.status().video.delivered >= 40; }, 6.0));
    drone->stop();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    driver.stop();
    live_spoofed = driver.status().navdata.spoofed;
    EXPECT_EQ(live_spoofed, 5u);
    EXPECT_EQ(recorder->writeErrors(), 0u);
    capture = recorder->bytes();
  }
  ASSERT_GT(capture.size(), 100000u);

  // ---- replay ----
  auto replay = ReplayLink::openMemory(capture, testDrone(), ReplayOptions{});
  ASSERT_TRUE(replay.ok()) << replay.error().message;
  const ReplayContents contents = replay.value()->contents();
  EXPECT_EQ(contents.navdata_datagrams, live.sequences.size() + 5);
  EXPECT_EQ(contents.video_connections, 1u);
  EXPECT_GT(contents.at_datagrams, 100u);
  Output replayed;
  Driver driver(std::move(replay).value(), DriverOptions{}, [] { return steadyNow(); });
  attach(driver, replayed);
  driver.start();
  ASSERT_TRUE(waitFor([&] { return driver.status().replay_finished; }, 15.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const DriverStatus st = driver.status();
  driver.stop();
  EXPECT_TRUE(st.replay);
  EXPECT_EQ(st.navdata.spoofed, live_spoofed);
  EXPECT_EQ(st.config_sends, 0u);  // nothing to configure in a replay
  std::lock_guard<std::mutex> l1(live.mutex);
  std::lock_guard<std::mutex> l2(replayed.mutex);
  // Navdata: the same packets with the same stamps (the stamps depend only on drone times and arrivals).
  ASSERT_EQ(replayed.sequences, live.sequences);
  for (std::size_t i = 0; i < live.stamps.size(); ++i) ASSERT_NEAR(replayed.stamps[i], live.stamps[i], 1e-6) << i;
  // Video: the same frames. Their stamps use the navdata mapping of the moment, which the two threads reach in
  // slightly different orders, so they agree to the mapping's own precision.
  ASSERT_EQ(replayed.frame_numbers, live.frame_numbers);
  for (std::size_t i = 0; i < live.frame_stamps.size(); ++i) {
    EXPECT_NEAR(replayed.frame_stamps[i], live.frame_stamps[i], 0.002) << i;
  }
}

TEST(Replay, ReplaysATcpdumpStyleCapture) {
  const DroneEndpoints drone = testDrone();
  const Endpoint client_navdata(0x0A000002u, 40001), client_video(0x0A000002u, 40002);
  PcapWriter pcap = PcapWriter::inMemory(LinkType::kEthernet);
  std::uint16_t id = 1;
  auto udp = [&](double t, const Endpoint& from, const Endpoint& to, const std::vector<std::uint8_t>& payload) {
    Ipv4HeaderFields ip;
    ip.source = from.address;
    ip.destination = to.address;
    ip.protocol = kIpProtocolUdp;
    ip.identification = id++;
    for (const auto& frag : fragmentIpv4(ip, buildUdp(from, to, payload.data(), payload.size()), 1500)) {
      ASSERT_TRUE(pcap.writeIpv4(t, frag).ok());
    }
  };
  std::uint32_t seq = 5000;
  auto tcp = [&](double t, std::uint8_t flags, const std::uint8_t* data, std::size_t n) {
    Ipv4HeaderFields ip;
    ip.source = drone.address;
    ip.destination = client_video.address;
    ip.protocol = kIpProtocolTcp;
    ip.identification = id++;
    ASSERT_TRUE(pcap.writeIpv4(t, buildIpv4(ip, buildTcp(drone.video(), client_video, seq, 1, flags, data, n))).ok());
    seq += static_cast<std::uint32_t>(n) + ((flags & kTcpSyn) ? 1u : 0u);
  };

  udp(0.0, client_navdata, drone.navdata(), {1, 0, 0, 0});  // the trigger tells who the client is
  tcp(0.0, kTcpSyn | kTcpAck, nullptr, 0);
  H264EncoderConfig ec;
  ec.width = 160;
  ec.height = 96;
  ec.gop = 10;
  ec.preset = "ultrafast";
  H264Encoder encoder(ec);
  ASSERT_TRUE(encoder.ok());
  PaveWriter writer;
  int navdata_packets = 0;
  for (int i = 0; i < 200; ++i) {  // 1 s of full-mode navdata, 30 fps video
    const double t = 0.01 + i * 0.005;
    NavdataPacket p;
    p.sequence = static_cast<std::uint32_t>(i + 1);
    p.time.time = navdataTimeFromSeconds(300.0 + t);
    std::vector<std::uint8_t> bytes;
    encodeNavdata(p, kNavdataFullMask, bytes);
    udp(t + 0.01, drone.navdata(), client_navdata, bytes);
    ++navdata_packets;
    if (i % 7 == 0) {
      cv::Mat image(96, 160, CV_8UC1, cv::Scalar(i));
      std::vector<std::uint8_t> frame;
      ASSERT_TRUE(encoder.encodeToPave(image, static_cast<std::uint32_t>((300.0 + t) * 1000), writer, frame).ok());
      for (std::size_t off = 0; off < frame.size(); off += 1448) {  // MSS-sized segments
        tcp(t + 0.05, kTcpAck | kTcpPsh, frame.data() + off, std::min<std::size_t>(1448, frame.size() - off));
      }
    }
  }
  auto replay = ReplayLink::openMemory(pcap.bytes(), drone, ReplayOptions{4.0, 0.0});
  ASSERT_TRUE(replay.ok()) << replay.error().message;
  EXPECT_EQ(replay.value()->contents().navdata_datagrams, static_cast<std::size_t>(navdata_packets));
  EXPECT_EQ(replay.value()->contents().client_navdata, client_navdata);
  Output out;
  Driver driver(std::move(replay).value(), DriverOptions{}, [] { return steadyNow(); });
  attach(driver, out);
  driver.start();
  ASSERT_TRUE(waitFor([&] { return driver.status().replay_finished; }, 5.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const DriverStatus st = driver.status();
  driver.stop();
  EXPECT_EQ(st.navdata.accepted, static_cast<std::uint64_t>(navdata_packets));
  EXPECT_EQ(st.video.frames, 29u);
  EXPECT_EQ(st.video.delivered, 29u);
  EXPECT_EQ(st.video.decode_errors, 0u);
  EXPECT_EQ(st.video.garbage_bytes, 0u);
}

TEST(Replay, RejectsACaptureWithoutTheDrone) {
  PcapWriter pcap = PcapWriter::inMemory(LinkType::kEthernet);
  auto replay = ReplayLink::openMemory(pcap.bytes(), testDrone(), ReplayOptions{});
  ASSERT_FALSE(replay.ok());
  EXPECT_NE(replay.error().message.find("no navdata or video"), std::string::npos) << replay.error().message;
  auto missing = ReplayLink::open("/nonexistent/session.pcap", testDrone(), ReplayOptions{});
  EXPECT_FALSE(missing.ok());
}
