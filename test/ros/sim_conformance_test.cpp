// Conformance rostest of ardrone_sim: a client built only on the core's codec (not the driver) talks to the
// simulated drone over its sockets and checks what a real AR.Drone 2.0 would do.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <thread>

#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <opencv2/core.hpp>

#include "ardrone_nav/SimFrame.h"
#include "ardrone_nav/SimStatus.h"
#include "ardrone_nav/core/net/socket.h"
#include "ardrone_nav/core/protocol/at_commands.h"
#include "ardrone_nav/core/protocol/navdata.h"
#include "ardrone_nav/core/sim/camera_renderer.h"
#include "ardrone_nav/core/sim/world.h"
#include "ardrone_nav/core/video/h264_decoder.h"
#include "ardrone_nav/core/video/pave.h"

using namespace ardrone_nav::core;
using Clock = std::chrono::steady_clock;

namespace {

int g_at_port = 5556, g_navdata_port = 5554, g_video_port = 5555;
std::string g_world;

// A minimal AR.Drone client: a navdata receiver thread and a 30 ms AT sender thread, like a real client.
class Client {
 public:
  Client() {
    nav_ = std::move(UdpSocket::bind(Endpoint::loopback(0)).value());
    at_ = std::move(UdpSocket::bind(Endpoint::loopback(0)).value());
    receiver_ = std::thread([this] { receive(); });
    sender_ = std::thread([this] { send(); });
  }
  ~Client() {
    stop_ = true;
    receiver_.join();
    sender_.join();
  }

  void trigger() {
    const std::uint8_t one[4] = {1, 0, 0, 0};
    nav_.sendTo(Endpoint::loopback(static_cast<std::uint16_t>(g_navdata_port)), one, sizeof one);
  }
  void sendNow(const std::function<void(AtEncoder&)>& write) {
    std::lock_guard<std::mutex> lock(mutex_);
    write(enc_);
    flushLocked();
  }
  void setRepeating(bool takeoff, PcmdArgs pcmd) {
    std::lock_guard<std::mutex> lock(mutex_);
    takeoff_ = takeoff;
    pcmd_ = pcmd;
  }
  NavdataPacket last() {
    std::lock_guard<std::mutex> lock(mutex_);
    return last_;
  }
  std::uint64_t received() const { return received_; }
  std::uint64_t fullModePackets() const { return full_; }
  bool sequenceIncreased() const { return !seq_error_; }
  // Waits (wall time) until `pred(last packet)` holds.
  bool waitFor(const std::function<bool(const NavdataPacket&)>& pred, double seconds) {
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    while (Clock::now() < end) {
      if (received_ > 0 && pred(last())) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

 private:
  void flushLocked() {
    for (std::size_t i = 0; i < enc_.datagramCount(); ++i) {
      const auto dg = enc_.datagram(i);
      at_.sendTo(Endpoint::loopback(static_cast<std::uint16_t>(g_at_port)), dg.data(), dg.size());
    }
    enc_.clear();
  }
  void receive() {
    std::vector<std::uint8_t> buf(4096);
    NavdataPacket p;
    std::uint32_t last_seq = 0;
    while (!stop_) {
      auto r = nav_.receiveFrom(buf.data(), buf.size(), std::chrono::milliseconds(50));
      if (!r) continue;
      if (!decodeNavdataInto(buf.data(), r.value().size, p)) {
        ++bad_;
        continue;
      }
      if (last_seq != 0 && p.sequence <= last_seq) seq_error_ = true;
      last_seq = p.sequence;
      if (r.value().size == 2120) ++full_;
      std::lock_guard<std::mutex> lock(mutex_);
      last_ = p;
      ++received_;
    }
  }
  void send() {
    while (!stop_) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (takeoff_) {
          enc_.takeoff();
        } else {
          enc_.land();
        }
        enc_.pcmd(pcmd_.flag, pcmd_.roll, pcmd_.pitch, pcmd_.gaz, pcmd_.yaw);
        flushLocked();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
    }
  }

  UdpSocket nav_, at_;
  std::mutex mutex_;
  AtEncoder enc_;
  bool takeoff_ = false;
  PcmdArgs pcmd_;
  NavdataPacket last_;
  std::atomic<std::uint64_t> received_{0}, full_{0}, bad_{0};
  std::atomic<bool> seq_error_{false};
  std::atomic<bool> stop_{false};
  std::thread receiver_, sender_;
};

std::uint16_t major(const NavdataPacket& p) { return navdataCtrlMajor(p.demo.ctrl_state); }

struct Truth {
  std::mutex mutex;
  nav_msgs::Odometry last;
  ardrone_nav::SimStatus status;
  std::map<std::uint32_t, ardrone_nav::SimFrame> frames;
};

double psnr(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat da, db;
  a.convertTo(da, CV_64F);
  b.convertTo(db, CV_64F);
  const cv::Mat diff = da - db;
  const double mse = cv::mean(diff.mul(diff))[0];
  return mse <= 1e-12 ? 99.0 : 10.0 * std::log10(255.0 * 255.0 / mse);
}

}  // namespace

TEST(SimConformance, HandshakeFullModeFlightAndVideo) {
  ros::NodeHandle nh;
  Truth truth;
  auto odom_sub = nh.subscribe<nav_msgs::Odometry>("sim/ground_truth", 10, [&](const nav_msgs::Odometry::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(truth.mutex);
    truth.last = *m;
  });
  auto status_sub = nh.subscribe<ardrone_nav::SimStatus>("sim/status", 10, [&](const ardrone_nav::SimStatus::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(truth.mutex);
    truth.status = *m;
  });
  auto frame_sub = nh.subscribe<ardrone_nav::SimFrame>("sim/camera_frames", 100, [&](const ardrone_nav::SimFrame::ConstPtr& m) {
    std::lock_guard<std::mutex> lock(truth.mutex);
    truth.frames[m->frame_number] = *m;
  });
  ros::AsyncSpinner spinner(2);
  spinner.start();
  ASSERT_TRUE(ros::Time::waitForValid(ros::WallDuration(20.0))) << "no /clock from the simulator";

  Client client;
  // 1. The trigger starts bootstrap navdata (a 1-byte trigger, as some clients send, also works: see firmware tests).
  client.trigger();
  ASSERT_TRUE(client.waitFor([](const NavdataPacket& p) { return p.state(NavdataState::NavdataBootstrap); }, 5.0))
      << "no bootstrap navdata after the trigger";

  // 2. Full mode with the ACK handshake.
  client.sendNow([](AtEncoder& e) { e.config("general:navdata_demo", "FALSE"); });
  ASSERT_TRUE(client.waitFor([](const NavdataPacket& p) { return p.state(NavdataState::CommandAck); }, 2.0));
  client.sendNow([](AtEncoder& e) { e.ctrl(kCtrlAck); });
  ASSERT_TRUE(client.waitFor(
      [](const NavdataPacket& p) { return !p.state(NavdataState::CommandAck) && p.has(NavdataTag::Gps); }, 2.0));
  EXPECT_FALSE(client.last().state(NavdataState::NavdataDemo));
  EXPECT_EQ(major(client.last()), static_cast<std::uint16_t>(NavdataCtrlState::Landed));

  // 3. The full-mode rate, counted over 4 s of simulated time: 200 Hz.
  const std::uint64_t n0 = client.fullModePackets();
  const ros::Time t0 = ros::Time::now();
  while ((ros::Time::now() - t0).toSec() < 4.0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const double sim_dt = (ros::Time::now() - t0).toSec();
  const double rate = (client.fullModePackets() - n0) / sim_dt;
  EXPECT_NEAR(rate, 200.0, 6.0) << "full-mode navdata rate in simulated time";
  EXPECT_TRUE(client.sequenceIncreased());

  // 4. Take off: taking off, then hovering near 1 m.
  PcmdArgs hover;
  client.setRepeating(true, hover);
  ASSERT_TRUE(client.waitFor([](const NavdataPacket& p) {
    return major(p) == static_cast<std::uint16_t>(NavdataCtrlState::TakingOff) && p.state(NavdataState::Flying);
  }, 5.0));
  ASSERT_TRUE(client.waitFor([](const NavdataPacket& p) {
    return major(p) == static_cast<std::uint16_t>(NavdataCtrlState::Hovering);
  }, 15.0)) << "no hover after the take-off";
  {
    std::lock_guard<std::mutex> lock(truth.mutex);
    EXPECT_NEAR(truth.last.pose.pose.position.z, 1.0, 0.25);
  }
  EXPECT_NEAR(client.last().demo.altitude, 1000, 250);

  // 5. PCMD pitch forward: flying state, the drone moves towards +x and navdata vx is positive.
  double x_before;
  {
    std::lock_guard<std::mutex> lock(truth.mutex);
    x_before = truth.last.pose.pose.position.x;
  }
  PcmdArgs forward;
  forward.flag = kPcmdProgressive;
  forward.pitch = -0.4f;
  client.setRepeating(true, forward);
  ASSERT_TRUE(client.waitFor([](const NavdataPacket& p) {
    return major(p) == static_cast<std::uint16_t>(NavdataCtrlState::Flying) && p.demo.vx > 300.f;
  }, 5.0)) << "PCMD pitch -0.4 did not fly forward";
  // Nose down (REP 103 pitch > 0) is theta < 0 on the wire, like the PCMD pitch that asked for it.
  EXPECT_LT(client.last().demo.theta, 0.f);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  client.setRepeating(true, hover);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  {
    std::lock_guard<std::mutex> lock(truth.mutex);
    EXPECT_GT(truth.last.pose.pose.position.x, x_before + 0.3);
  }

  // 6. Video: the decoded frames are the renderer's frames.
  auto world = ardrone_nav::core::sim::World::load(g_world);
  ASSERT_TRUE(world.ok()) << world.error().message;
  ardrone_nav::core::sim::CameraRenderer renderer(world.value());
  auto stream = TcpStream::connect(Endpoint::loopback(static_cast<std::uint16_t>(g_video_port)), std::chrono::seconds(2));
  ASSERT_TRUE(stream.ok()) << stream.error().message;
  PaveReader reader;
  H264Decoder decoder;
  std::vector<std::uint8_t> buf(65536);
  int compared = 0, decoded = 0;
  double worst = 99.0;
  const auto video_end = Clock::now() + std::chrono::seconds(20);
  while (compared < 40 && Clock::now() < video_end) {
    auto r = stream.value().read(buf.data(), buf.size(), std::chrono::milliseconds(200));
    if (!r) continue;
    reader.feed(buf.data(), r.value());
    PaveFrame frame;
    while (reader.nextFrame(frame)) {
      EXPECT_EQ(frame.header.display_width, 640);
      EXPECT_EQ(frame.header.display_height, 360);
      auto status = decoder.decode(frame);
      if (!status || status.value() != H264DecodeStatus::kPicture) continue;
      ++decoded;
      cv::Mat grey;
      decoder.grey(grey);
      ASSERT_EQ(grey.cols, 640);
      ASSERT_EQ(grey.rows, 360);
      ardrone_nav::SimFrame truth_frame;
      bool found = false;
      for (int tries = 0; tries < 100 && !found; ++tries) {
        {
          std::lock_guard<std::mutex> lock(truth.mutex);
          auto it = truth.frames.find(frame.header.frame_number);
          if (it != truth.frames.end()) {
            truth_frame = it->second;
            found = true;
          }
        }
        if (!found) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      ASSERT_TRUE(found) << "no sim/camera_frames message for frame " << frame.header.frame_number;
      const auto& q = truth_frame.camera_pose.orientation;
      const auto& t = truth_frame.camera_pose.position;
      Eigen::Isometry3d pose = Eigen::Translation3d(t.x, t.y, t.z) * Eigen::Quaterniond(q.w, q.x, q.y, q.z);
      cv::Mat expected;
      renderer.renderGrey(pose, truth_frame.header.stamp.toSec(), expected);
      const double p = psnr(grey, expected);
      worst = std::min(worst, p);
      ++compared;
    }
  }
  EXPECT_GE(compared, 40) << "decoded " << decoded << " frames";
  EXPECT_GT(worst, 30.0) << "worst PSNR of a decoded frame against the renderer's frame";

  // 7. Land.
  client.setRepeating(false, hover);
  ASSERT_TRUE(client.waitFor([](const NavdataPacket& p) {
    return major(p) == static_cast<std::uint16_t>(NavdataCtrlState::Landed) && !p.state(NavdataState::Flying);
  }, 15.0)) << "no landing";
  {
    std::lock_guard<std::mutex> lock(truth.mutex);
    EXPECT_LT(truth.last.pose.pose.position.z, 0.1);
    EXPECT_EQ(truth.status.at_malformed, 0u);
  }
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "sim_conformance_test");
  ros::NodeHandle pnh("~");
  pnh.param("at_port", g_at_port, g_at_port);
  pnh.param("navdata_port", g_navdata_port, g_navdata_port);
  pnh.param("video_port", g_video_port, g_video_port);
  pnh.param<std::string>("world", g_world, "");
  return RUN_ALL_TESTS();
}
