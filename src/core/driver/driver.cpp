#include "ardrone_nav/core/driver/driver.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>

namespace ardrone_nav {
namespace core {

namespace {

constexpr std::size_t kNavdataBuffer = 8192;   // a full-mode packet is 2120 bytes; newer firmware adds options
constexpr std::size_t kVideoBuffer = 65536;
constexpr Timeout kReceiveTimeout = std::chrono::milliseconds(50);  // how soon a thread notices stop()

std::chrono::steady_clock::time_point toTimePoint(double seconds) {
  return std::chrono::steady_clock::time_point(
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds)));
}

bool isAirborne(std::uint32_t ctrl_state) {
  switch (static_cast<NavdataCtrlState>(navdataCtrlMajor(ctrl_state))) {
    case NavdataCtrlState::Flying:
    case NavdataCtrlState::Hovering:
    case NavdataCtrlState::GoToFixPoint:
      return true;
    default:
      return false;
  }
}

}  // namespace

double steadyNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Driver::Driver(std::unique_ptr<Link> link, const DriverOptions& options, StampClock stamp_clock)
    : link_(std::move(link)),
      options_(options),
      stamp_clock_(std::move(stamp_clock)),
      navdata_receiver_([&] {
        NavdataReceiverOptions o = options.navdata;
        o.expected_source = link_->drone().navdata();
        return o;
      }()),
      commands_(options.commands),
      sequencer_([&] {
        ConfigSequencerOptions o = options.sequencer;
        o.session_id = options.settings.session_id;
        o.profile_id = options.settings.profile_id;
        o.application_id = options.settings.application_id;
        return o;
      }()),
      supervisor_([&] {
        LinkSupervisorOptions o = options.supervisor;
        o.expect_video = o.expect_video && options.enable_video;
        return o;
      }()),
      round_trip_(options.round_trip_window),
      settings_(options.settings),
      camera_channel_(options.settings.video_channel) {
  sequencer_.setProbeKey(roundTripProbeKey(settings_));
  video_receiver_ = std::make_unique<VideoReceiver>(options_.video, link_->drone().video(),
                                                    [this] { return clockMapping(); });
  video_latency_ = options_.video.video_latency;
}

Driver::~Driver() { stop(); }

void Driver::start() {
  std::lock_guard<std::mutex> lock(lifecycle_mutex_);
  if (started_) return;
  started_ = true;
  video_receiver_->setAllocator(video_allocator_);
  video_receiver_->setSink([this](const VideoFrameInfo& info, const cv::Mat& image) {
    VideoFrameInfo tagged = info;
    {
      std::lock_guard<std::mutex> l(mutex_);
      tagged.camera_channel = camera_channel_;
    }
    if (video_sink_) video_sink_(tagged, image);
  });
  sender_ = std::thread(&Driver::senderLoop, this);
  navdata_ = std::thread(&Driver::navdataLoop, this);
  if (options_.enable_video) video_ = std::thread(&Driver::videoLoop, this);
}

void Driver::stop() {
  std::lock_guard<std::mutex> lock(lifecycle_mutex_);
  if (!started_) return;
  {
    std::lock_guard<std::mutex> l(wake_mutex_);
    stop_.store(true, std::memory_order_release);
  }
  wake_.notify_all();
  if (video_.joinable()) video_.join();
  if (navdata_.joinable()) navdata_.join();
  if (sender_.joinable()) sender_.join();  // it sends the landing on its way out
  link_->closeVideo();
  started_ = false;
}

ClockMapping Driver::clockMapping() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return clock_mapping_;
}

std::vector<ConfigItem> Driver::configurationKeys() const { return core::configurationKeys(settings_); }

// ---- commands ---------------------------------------------------------------------------------------------------

void Driver::setVelocity(const TwistCommand& twist) {
  const double now = steadyNow();
  std::lock_guard<std::mutex> lock(mutex_);
  commands_.setVelocity(twist, now);
}

void Driver::takeoff() {
  std::lock_guard<std::mutex> lock(mutex_);
  commands_.takeoff();
}

void Driver::land() {
  std::lock_guard<std::mutex> lock(mutex_);
  commands_.land();
}

void Driver::emergency() {
  const double now = steadyNow();
  std::lock_guard<std::mutex> lock(mutex_);
  commands_.emergency(now);
}

void Driver::flatTrim() {
  std::lock_guard<std::mutex> lock(mutex_);
  commands_.flatTrim();
}

bool Driver::calibrateMagnetometer(std::string* why) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!have_navdata_ || !isAirborne(ctrl_state_)) {
    if (why) *why = "the magnetometer calibrates only in flight (the drone is not flying)";
    return false;
  }
  commands_.calibrateMagnetometer();
  if (why) *why = "calibration started: the drone turns on itself";
  return true;
}

bool Driver::setCameraChannel(int channel) {
  if (!kVideoChannelRange.contains(channel)) return false;
  std::lock_guard<std::mutex> lock(mutex_);
  settings_.video_channel = channel;
  if (!link_->isReplay()) sequencer_.enqueue({"video:video_channel", std::to_string(channel)});
  return true;
}

int Driver::toggleCamera() {
  int next;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    next = 1 - settings_.video_channel;
  }
  setCameraChannel(next);
  return next;
}

// ---- sender thread ----------------------------------------------------------------------------------------------

void Driver::senderLoop() {
  double next = steadyNow();
  while (!stopping()) {
    const double now = steadyNow();
    if (now > next + options_.command_period) {
      // Late by more than a period (the machine was busy): do not burst the missed ticks, restart the schedule.
      sender_overruns_.fetch_add(1, std::memory_order_relaxed);
      next = now;
    }
    tick(now);
    next += options_.command_period;
    std::unique_lock<std::mutex> lock(wake_mutex_);
    wake_.wait_until(lock, toTimePoint(next), [this] { return stopping(); });
  }
  if (options_.land_on_shutdown && !link_->isReplay()) sendLanding();
}

void Driver::sendLanding() {
  bool land;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    land = commands_.takeoffRequested() || hasNavdataState(ardrone_state_, NavdataState::Flying);
  }
  if (!land) return;
  // A few datagrams, 10 ms apart, so that one lost datagram does not leave the drone flying without a client.
  for (int i = 0; i < 5; ++i) {
    encoder_.clear();
    encoder_.land();
    encoder_.hover();
    for (std::size_t d = 0; d < encoder_.datagramCount(); ++d) {
      const std::string_view dg = encoder_.datagram(d);
      link_->sendAt(dg.data(), dg.size());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

void Driver::tick(double now) {
  const double stamp = stamp_clock_();
  const bool replay = link_->isReplay();
  encoder_.clear();
  LinkActions actions;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    commands_.writeTick(now, encoder_);
    if (options_.configure && !replay) sequencer_.tick(now, stamp, encoder_);
    // The drone flags 50 ms without AT traffic; after an outage the flag is up until it hears COMWDG.
    if (have_navdata_ && hasNavdataState(ardrone_state_, NavdataState::ComWatchdogProblem)) encoder_.comwdg();

    LinkObservation o;
    o.now = now;
    o.navdata_packets = navdata_packets_;
    o.last_navdata = last_navdata_steady_;
    o.video_frames = video_frames_;
    o.last_video_frame = last_video_frame_;
    o.last_video_bytes = last_video_bytes_;
    o.video_connected = video_connected_;
    o.video_connected_since = video_connected_since_;
    actions = supervisor_.update(o);
    if (actions.reconfigure && options_.configure && !replay) {
      sequencer_.configure(configurationKeys());
      last_configure_steady_ = now;
      ++reconfigurations_;
    }
    const double rate = supervisor_.navdataRate();
    for (const RoundTripSample& s : sequencer_.takeRoundTripSamples()) {
      round_trip_.add(s.round_trip, s.stamp, rate > 1.0 ? 1.0 / rate : 0.0);
    }
    // The camera the drone shows is the one it last acknowledged.
    const auto& results = sequencer_.results();
    for (auto it = results.rbegin(); it != results.rend(); ++it) {
      if (it->key == "video:video_channel" && it->outcome == ConfigOutcome::Acknowledged) {
        camera_channel_ = std::atoi(it->value.c_str());
        break;
      }
    }
  }
  if (actions.reconnect_video) video_reconnect_.store(true, std::memory_order_release);

  for (std::size_t i = 0; i < encoder_.datagramCount(); ++i) {
    const std::string_view dg = encoder_.datagram(i);
    if (link_->sendAt(dg.data(), dg.size()).ok()) {
      at_datagrams_.fetch_add(1, std::memory_order_relaxed);
    } else {
      at_send_errors_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  if (actions.send_trigger) link_->sendNavdataTrigger();
}

// ---- navdata thread ---------------------------------------------------------------------------------------------

void Driver::navdataLoop() {
  std::vector<std::uint8_t> buffer(kNavdataBuffer);
  while (!stopping()) {
    auto got = link_->receiveNavdata(buffer.data(), buffer.size(), kReceiveTimeout);
    if (!got.ok()) {
      if (got.error().code != NetErrorCode::kTimeout) {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          ++navdata_receive_errors_;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));  // a broken socket must not spin
      }
      continue;
    }
    const double steady = steadyNow();
    const LinkDatagram& d = got.value();
    const NavdataSample* sample =
        navdata_receiver_.process(buffer.data(), d.size, d.original_size, d.source, d.arrival);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      navdata_counters_ = navdata_receiver_.counters();
      if (sample != nullptr) {
        const NavdataPacket& p = *sample->packet;
        have_navdata_ = true;
        ++navdata_packets_;
        last_navdata_steady_ = steady;
        ardrone_state_ = p.ardrone_state;
        if (p.has(NavdataTag::Demo)) {
          ctrl_state_ = p.demo.ctrl_state;
          battery_ = p.demo.vbat_flying_percentage;
        }
        clock_mapping_ = navdata_receiver_.clockMapping();
        clock_resets_ = navdata_receiver_.clock().resets() + navdata_counters_.sequence_restarts;
        sequencer_.onNavdata(p.ardrone_state, steady, sample->arrival);
        const bool full = !p.state(NavdataState::NavdataDemo) && !p.state(NavdataState::NavdataBootstrap);
        supervisor_.setExpectedNavdataRate(full ? 200.0 : 15.0);
        // A drone back in bootstrap, or in the other navdata mode, has lost its configuration (a quick reboot
        // the supervisor did not see as a loss): configure again, at most every few seconds.
        const bool mode_wrong = p.state(NavdataState::NavdataBootstrap) ||
                                p.state(NavdataState::NavdataDemo) != settings_.navdata_demo;
        if (mode_wrong && options_.configure && !link_->isReplay() && sequencer_.configured() &&
            steady - last_configure_steady_ > 3.0) {
          sequencer_.configure(configurationKeys());
          last_configure_steady_ = steady;
          ++reconfigurations_;
        }
      }
    }
    if (sample != nullptr && navdata_sink_) navdata_sink_(*sample);
  }
}

// ---- video thread -----------------------------------------------------------------------------------------------

void Driver::videoLoop() {
  std::vector<std::uint8_t> buffer(kVideoBuffer);
  bool connected = false;
  double next_attempt = 0.0;
  const auto connect_timeout = std::chrono::duration_cast<Timeout>(
      std::chrono::duration<double>(options_.video_connect_timeout));
  auto disconnect = [&](double now, bool stream_ended) {
    link_->closeVideo();
    connected = false;
    next_attempt = now + (stream_ended ? 0.0 : options_.video_retry_interval);
    std::lock_guard<std::mutex> lock(mutex_);
    video_connected_ = false;
    if (stream_ended) ++video_stream_ends_;
  };
  while (!stopping()) {
    double now = steadyNow();
    if (!connected) {
      if (now < next_attempt) {
        std::unique_lock<std::mutex> lock(wake_mutex_);
        wake_.wait_until(lock, toTimePoint(next_attempt), [this] { return stopping(); });
        continue;
      }
      if (!link_->openVideo(connect_timeout).ok()) {
        next_attempt = steadyNow() + options_.video_retry_interval;
        std::lock_guard<std::mutex> lock(mutex_);
        ++video_connect_failures_;
        continue;
      }
      connected = true;
      video_reconnect_.store(false, std::memory_order_release);
      video_receiver_->resetStream();
      std::lock_guard<std::mutex> lock(mutex_);
      video_connected_ = true;
      video_connected_since_ = steadyNow();
      last_video_bytes_ = -1.0;
      ++video_connections_;
      continue;
    }
    if (video_reconnect_.exchange(false, std::memory_order_acq_rel)) {
      disconnect(now, false);
      next_attempt = now;  // the supervisor decided: reconnect at once
      continue;
    }
    auto got = link_->readVideo(buffer.data(), buffer.size(), kReceiveTimeout);
    if (!got.ok()) {
      if (got.error().code == NetErrorCode::kTimeout) continue;
      // Closed in order (the drone restarted its stream) or failed: either way a new connection is needed.
      disconnect(steadyNow(), got.error().code == NetErrorCode::kClosed);
      continue;
    }
    now = steadyNow();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      last_video_bytes_ = now;
    }
    const std::uint64_t decoded_before = video_receiver_->counters().decoded;
    video_receiver_->feed(buffer.data(), got.value().size, got.value().source, got.value().arrival);
    std::lock_guard<std::mutex> lock(mutex_);
    video_counters_ = video_receiver_->counters();
    video_latency_ = video_receiver_->latency();
    if (video_counters_.decoded != decoded_before) {
      video_frames_ = video_counters_.decoded;
      last_video_frame_ = steadyNow();
    }
  }
}

// ---- status -----------------------------------------------------------------------------------------------------

DriverStatus Driver::status() const {
  DriverStatus s;
  std::lock_guard<std::mutex> lock(mutex_);
  s.link_state = supervisor_.state();
  s.configured = sequencer_.configured();
  s.configuring = sequencer_.busy();
  s.config_results = sequencer_.results();
  s.round_trip = round_trip_.estimate();
  s.navdata_rate = supervisor_.navdataRate();
  s.video_rate = supervisor_.videoRate();
  s.navdata_gap = supervisor_.navdataGap();
  s.video_latency = video_latency_;
  s.navdata = navdata_counters_;
  s.video = video_counters_;
  s.commands = commands_.counters();
  s.clock = clock_mapping_;
  s.clock_resets = clock_resets_;
  s.have_navdata = have_navdata_;
  s.ardrone_state = ardrone_state_;
  s.ctrl_state = ctrl_state_;
  s.battery_percent = battery_;
  s.camera_channel = camera_channel_;
  s.requested_camera_channel = settings_.video_channel;
  s.at_datagrams = at_datagrams_.load(std::memory_order_relaxed);
  s.at_send_errors = at_send_errors_.load(std::memory_order_relaxed);
  s.sender_overruns = sender_overruns_.load(std::memory_order_relaxed);
  s.triggers = supervisor_.triggers();
  s.link_losses = supervisor_.losses();
  s.configurations = sequencer_.configurations();
  s.reconfigurations = reconfigurations_;
  s.config_sends = sequencer_.configSends();
  s.probes = sequencer_.probes();
  s.probe_failures = sequencer_.probeFailures();
  s.navdata_receive_errors = navdata_receive_errors_;
  s.video_connections = video_connections_;
  s.video_connect_failures = video_connect_failures_;
  s.video_reconnects = supervisor_.videoReconnects();
  s.video_stream_ends = video_stream_ends_;
  s.video_connected = video_connected_;
  s.navdata_local = link_->navdataLocalEndpoint();
  s.video_local = link_->videoLocalEndpoint();
  s.replay = link_->isReplay();
  s.replay_finished = link_->finished();
  return s;
}

}  // namespace core
}  // namespace ardrone_nav
