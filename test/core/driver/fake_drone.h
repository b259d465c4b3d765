// A small fake AR.Drone 2.0 for the driver's tests, built only from the core's protocol pieces (AT parser,
// navdata encoder, PaVE writer, H.264 encoder): bootstrap -> demo/full navdata, the CONFIG ACK bit, REF take-off
// and land, the 2 s communication loss, a drone clock with offset and drift, one-way delays both ways, scripted
// outages, and optionally a video stream. It runs on its own thread over either the in-memory link (MemoryIo)
// or real loopback sockets (SocketIo), so the same drone tests the driver with and without the kernel.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "ardrone_nav/core/driver/driver.h"
#include "ardrone_nav/core/driver/memory_link.h"
#include "ardrone_nav/core/net/socket.h"
#include "ardrone_nav/core/protocol/at_commands.h"
#include "ardrone_nav/core/protocol/navdata.h"
#include "ardrone_nav/core/protocol/units.h"
#include "ardrone_nav/core/video/h264_encoder.h"
#include "ardrone_nav/core/video/pave.h"

namespace fake {

using namespace ardrone_nav::core;

/// The drone's side of the transport.
class FakeDroneIo {
 public:
  virtual ~FakeDroneIo() = default;
  virtual void sendNavdata(const std::vector<std::uint8_t>& bytes) = 0;
  virtual void sendVideo(const std::vector<std::uint8_t>& bytes) = 0;
  /// Moves every AT datagram received so far into `out`.
  virtual void takeAt(std::vector<std::string>& out) = 0;
  /// Number of navdata triggers received since the last call.
  virtual int takeTriggers() = 0;
  virtual void poll() {}
};

/// Over a MemoryLink: the link's handlers feed the inboxes.
class MemoryIo : public FakeDroneIo {
 public:
  explicit MemoryIo(MemoryLink& link) : link_(link) {
    link_.setAtHandler([this](const std::string& d) {
      std::lock_guard<std::mutex> lock(mutex_);
      at_.push_back(d);
    });
    link_.setTriggerHandler([this] {
      std::lock_guard<std::mutex> lock(mutex_);
      ++triggers_;
    });
  }
  ~MemoryIo() override {
    link_.setAtHandler(nullptr);
    link_.setTriggerHandler(nullptr);
  }
  void sendNavdata(const std::vector<std::uint8_t>& bytes) override { link_.pushNavdata(bytes); }
  void sendVideo(const std::vector<std::uint8_t>& bytes) override { link_.pushVideo(bytes.data(), bytes.size()); }
  void takeAt(std::vector<std::string>& out) override {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& d : at_) out.push_back(std::move(d));
    at_.clear();
  }
  int takeTriggers() override {
    std::lock_guard<std::mutex> lock(mutex_);
    const int n = triggers_;
    triggers_ = 0;
    return n;
  }

 private:
  MemoryLink& link_;
  std::mutex mutex_;
  std::vector<std::string> at_;
  int triggers_ = 0;
};

/// Over loopback sockets: UDP AT and navdata ports, a TCP video listener, all ephemeral on 127.0.0.1.
class SocketIo : public FakeDroneIo {
 public:
  SocketIo() {
    at_ = UdpSocket::bind(Endpoint::loopback(0)).value();
    navdata_ = UdpSocket::bind(Endpoint::loopback(0)).value();
    video_listener_ = TcpListener::listen(Endpoint::loopback(0)).value();
  }
  DroneEndpoints endpoints() const {
    DroneEndpoints e;
    e.address = 0x7f000001u;
    e.at_port = at_.localEndpoint().value().port;
    e.navdata_port = navdata_.localEndpoint().value().port;
    e.video_port = video_listener_.localEndpoint().value().port;
    return e;
  }
  void poll() override {
    std::uint8_t buf[2048];
    for (;;) {
      auto got = at_.receiveFrom(buf, sizeof buf, kNoWait);
      if (!got.ok()) break;
      pending_at_.emplace_back(reinterpret_cast<const char*>(buf), got.value().size);
    }
    for (;;) {
      auto got = navdata_.receiveFrom(buf, sizeof buf, kNoWait);
      if (!got.ok()) break;
      client_ = got.value().source;  // navdata goes where the trigger came from
      have_client_ = true;
      ++triggers_;
    }
    auto accepted = video_listener_.accept(kNoWait);
    if (accepted.ok()) {
      video_ = std::move(accepted).value();
      video_->setNoDelay(true);
    }
  }
  void sendNavdata(const std::vector<std::uint8_t>& bytes) override {
    if (have_client_) navdata_.sendTo(client_, bytes);
  }
  void sendVideo(const std::vector<std::uint8_t>& bytes) override {
    if (video_ && video_->valid()) {
      if (!video_->writeAll(bytes.data(), bytes.size(), std::chrono::milliseconds(100)).ok()) video_.reset();
    }
  }
  void takeAt(std::vector<std::string>& out) override {
    for (auto& d : pending_at_) out.push_back(std::move(d));
    pending_at_.clear();
  }
  int takeTriggers() override {
    const int n = triggers_;
    triggers_ = 0;
    return n;
  }
  Endpoint client() const { return client_; }

 private:
  UdpSocket at_, navdata_;
  TcpListener video_listener_;
  std::optional<TcpStream> video_;
  std::vector<std::string> pending_at_;
  Endpoint client_;
  bool have_client_ = false;
  int triggers_ = 0;
};

struct FakeDroneOptions {
  double navdata_period = 0.005;   // full mode; demo mode uses 1/15 s
  double command_delay = 0.0;      // s, one way
  double navdata_delay = 0.0;      // s, one way
  double clock_offset = 1500.0;    // drone clock at start, s
  double clock_drift = 0.0;        // drone seconds per real second - 1
  std::set<std::string> ignored_keys;  // CONFIG keys the drone reads without setting the ACK bit
  bool video = false;
  int video_width = 160, video_height = 96;
  double video_fps = 30.0;
  int video_gop = 15;
  double video_delay = 0.0;        // s from capture (PaVE timestamp) to sending
  double pave_clock_offset = 0.0;  // s added to the drone clock in PaVE timestamps (0: the navdata clock)
};

/// What the fake drone saw.
struct FakeDroneLog {
  std::uint64_t navdata_sent = 0;
  std::uint64_t video_frames_sent = 0;
  std::uint64_t at_datagrams = 0;
  std::uint64_t triggers = 0;
  std::uint64_t pcmds = 0;
  std::uint64_t comwdgs = 0;
  std::uint64_t config_ids = 0;
  std::uint64_t ctrl_acks = 0;
  std::uint64_t ftrims = 0, calibs = 0;
  PcmdArgs last_pcmd;
  std::uint32_t last_ref = 0;
  std::vector<std::pair<std::string, std::string>> configs;  // in order
  std::vector<std::string> config_ids_values;                // "session,profile,application" per CONFIG_IDS
};

class FakeDrone {
 public:
  FakeDrone(std::unique_ptr<FakeDroneIo> io, const FakeDroneOptions& options) : io_(std::move(io)), options_(options) {
    if (options_.video) {
      H264EncoderConfig c;
      c.width = options_.video_width;
      c.height = options_.video_height;
      c.fps = options_.video_fps;
      c.gop = options_.video_gop;
      c.preset = "ultrafast";
      encoder_ = std::make_unique<H264Encoder>(c);
    }
  }
  ~FakeDrone() { stop(); }

  void start() {
    start_ = steadyNow();
    thread_ = std::thread([this] { run(); });
  }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }

  /// Everything in both directions is lost while true (a Wi-Fi outage).
  void setOutage(bool on) { outage_ = on; }
  /// Only the commands (AT and triggers) are lost while true.
  void setCommandOutage(bool on) { command_outage_ = on; }
  /// The drone clock now (s).
  double droneTime(double steady) const { return options_.clock_offset + (steady - start_) * (1.0 + options_.clock_drift); }
  double startTime() const { return start_; }

  FakeDroneLog log() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return log_;
  }
  bool flying() const { return flying_; }
  bool navdataOn() const { return navdata_on_; }

 private:
  struct Delayed {
    double due;
    std::vector<std::uint8_t> bytes;
  };

  void handleAt(double now, const std::string& datagram) {
    commands_.clear();
    errors_.clear();
    parseAtDatagram(datagram.data(), datagram.size(), commands_, errors_);
    last_at_ = now;
    have_at_ = true;
    std::lock_guard<std::mutex> lock(mutex_);
    ++log_.at_datagrams;
    for (const AtCommand& c : commands_) {
      switch (c.type) {
        case AtCommandType::Ref:
          log_.last_ref = c.ref_bits;
          if (c.emergency() && !emergency_bit_) emergency_ = !emergency_;
          emergency_bit_ = c.emergency();
          flying_ = c.takeoff() && !emergency_;
          break;
        case AtCommandType::Pcmd:
          ++log_.pcmds;
          log_.last_pcmd = c.pcmd;
          break;
        case AtCommandType::Comwdg: ++log_.comwdgs; break;
        case AtCommandType::ConfigIds:
          ++log_.config_ids;
          log_.config_ids_values.push_back(c.session + "," + c.profile + "," + c.application);
          break;
        case AtCommandType::Config:
          log_.configs.emplace_back(c.key, c.value);
          if (c.key == "general:navdata_demo") {
            bootstrap_ = false;
            demo_ = c.value == "TRUE";
          }
          if (!options_.ignored_keys.count(c.key)) ack_ = true;
          break;
        case AtCommandType::Ctrl:
          if (c.ctrl_mode == kCtrlAck) {
            ack_ = false;
            ++log_.ctrl_acks;
          }
          break;
        case AtCommandType::Ftrim: ++log_.ftrims; break;
        case AtCommandType::Calib: ++log_.calibs; break;
        default: break;
      }
    }
  }

  std::vector<std::uint8_t> buildNavdata(double now) {
    NavdataPacket p;
    std::uint32_t s = withNavdataState(0, NavdataState::CommandAck, ack_);
    s = withNavdataState(s, NavdataState::NavdataBootstrap, bootstrap_);
    s = withNavdataState(s, NavdataState::NavdataDemo, demo_ || bootstrap_);
    s = withNavdataState(s, NavdataState::Flying, flying_);
    s = withNavdataState(s, NavdataState::Emergency, emergency_);
    s = withNavdataState(s, NavdataState::ComWatchdogProblem, !have_at_ || now - last_at_ > 0.05);
    p.ardrone_state = s;
    p.sequence = ++sequence_;
    p.demo.ctrl_state = makeNavdataCtrlState(emergency_ ? NavdataCtrlState::Default
                                             : flying_ ? NavdataCtrlState::Hovering : NavdataCtrlState::Landed);
    p.demo.vbat_flying_percentage = 80;
    p.demo.altitude = flying_ ? 1000 : 0;
    p.demo.vx = 100.0f;   // mm/s forward
    p.demo.vy = -50.0f;   // drone frame: ROS vy = +50 mm/s
    p.demo.psi = 90000.f; // drone yaw 90 deg clockwise: ROS yaw -90 deg
    p.time.time = navdataTimeFromSeconds(droneTime(now));
    p.phys_measures.phys_accs = {0.f, 0.f, -1000.f};
    std::vector<std::uint8_t> out;
    const std::uint32_t mask = bootstrap_ ? kNavdataBootstrapMask : demo_ ? navdataDemoModeMask(1u << 1) : kNavdataFullMask;
    encodeNavdata(p, mask, out);
    return out;
  }

  std::vector<std::uint8_t> buildVideoFrame(double capture) {
    cv::Mat image(options_.video_height, options_.video_width, CV_8UC1);
    image.setTo(cv::Scalar(40 + (frame_index_ * 7) % 160));
    cv::circle(image, cv::Point(10 + frame_index_ % (options_.video_width - 20), options_.video_height / 2), 8,
               cv::Scalar(255), -1);
    ++frame_index_;
    std::vector<std::uint8_t> out;
    const double pave_time = droneTime(capture) + options_.pave_clock_offset;
    auto header = encoder_->encodeToPave(image, static_cast<std::uint32_t>(std::llround(pave_time * 1000.0)),
                                         pave_writer_, out);
    if (!header.ok()) out.clear();
    return out;
  }

  void run() {
    double next_navdata = start_;
    double next_frame = start_;
    std::vector<std::string> at;
    while (!stop_) {
      io_->poll();
      at.clear();
      io_->takeAt(at);
      const int triggers = io_->takeTriggers();
      const double now = steadyNow();  // after the poll: nothing taken above arrived later than this
      if (!outage_ && !command_outage_) {
        for (auto& d : at) inbox_.push_back(Delayed{now + options_.command_delay, std::vector<std::uint8_t>(d.begin(), d.end())});
        if (triggers > 0) {
          std::lock_guard<std::mutex> lock(mutex_);
          log_.triggers += static_cast<std::uint64_t>(triggers);
          navdata_on_ = true;
          last_trigger_ = now;
        }
      }
      while (!inbox_.empty() && inbox_.front().due <= now) {
        handleAt(now, std::string(inbox_.front().bytes.begin(), inbox_.front().bytes.end()));
        inbox_.pop_front();
      }
      // 2 s without AT traffic or trigger: communication lost, navdata stops until the next trigger.
      const double last_contact = std::max(have_at_ ? last_at_ : start_, last_trigger_);
      if (navdata_on_ && now - last_contact > 2.0) navdata_on_ = false;
      const double period = (demo_ || bootstrap_) ? 1.0 / 15.0 : options_.navdata_period;
      if (now >= next_navdata) {
        next_navdata = std::max(next_navdata + period, now - period);
        if (navdata_on_) {
          auto bytes = buildNavdata(now);
          if (!outage_) outbox_.push_back(Delayed{now + options_.navdata_delay, std::move(bytes)});
        }
      }
      while (!outbox_.empty() && outbox_.front().due <= now) {
        io_->sendNavdata(outbox_.front().bytes);
        outbox_.pop_front();
        std::lock_guard<std::mutex> lock(mutex_);
        ++log_.navdata_sent;
      }
      if (encoder_ && now >= next_frame) {
        next_frame = std::max(next_frame + 1.0 / options_.video_fps, now - 1.0 / options_.video_fps);
        auto bytes = buildVideoFrame(now);
        if (!outage_ && !bytes.empty()) video_out_.push_back(Delayed{now + options_.video_delay, std::move(bytes)});
      }
      while (!video_out_.empty() && video_out_.front().due <= now) {
        io_->sendVideo(video_out_.front().bytes);
        video_out_.pop_front();
        std::lock_guard<std::mutex> lock(mutex_);
        ++log_.video_frames_sent;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  }

  std::unique_ptr<FakeDroneIo> io_;
  FakeDroneOptions options_;
  std::unique_ptr<H264Encoder> encoder_;
  PaveWriter pave_writer_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> outage_{false};
  std::atomic<bool> command_outage_{false};
  double start_ = 0.0;
  mutable std::mutex mutex_;
  FakeDroneLog log_;
  std::vector<AtCommand> commands_;
  std::vector<AtParseError> errors_;
  std::deque<Delayed> inbox_, outbox_, video_out_;
  std::atomic<bool> ack_{false}, bootstrap_{true}, demo_{true}, flying_{false}, emergency_{false};
  bool emergency_bit_ = false;
  std::atomic<bool> navdata_on_{false};
  bool have_at_ = false;
  double last_at_ = 0.0;
  double last_trigger_ = -1e9;
  std::uint32_t sequence_ = 0;
  int frame_index_ = 0;
};

/// Waits (polling) until pred() or the timeout; returns pred().
template <typename Pred>
bool waitFor(Pred pred, double seconds) {
  const double end = steadyNow() + seconds;
  while (steadyNow() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

}  // namespace fake
