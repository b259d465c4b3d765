/**
 * @file driver.h
 * @brief The AR.Drone 2.0 driver core: three threads it owns and joins (AT sender, navdata, video) around a Link,
 * and everything between the wire and a stamped, decoded sample. ROS-free; the Driver nodelet wires it to topics.
 *
 * - Sender thread, every command_period (10 ms) of the steady clock: REF (take-off/land/emergency) and PCMD from
 *   the latest cmd_vel (hover when none, when all zero, when older than the timeout), the configuration handshake
 *   (config_sequencer.h), COMWDG when the drone flags the watchdog, link supervision (link_supervisor.h) with
 *   the navdata trigger, reconfiguration after a loss and video reconnection.
 * - Navdata thread: receive, source check, decode, sequence rule, clock mapping (navdata_receiver.h), then the
 *   navdata sink.
 * - Video thread: connect (and reconnect), read, PaVE + H.264 + capture stamps (video_receiver.h), then the video
 *   sink.
 *
 * The sinks run on the driver's threads (the nodelet publishes from them: roscpp publishers are thread-safe);
 * nothing here blocks a caller: commands and services only take a mutex for microseconds. stop() (and the
 * destructor) join every thread within about one connect timeout.
 */
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "ardrone_nav/core/driver/clock_sync.h"
#include "ardrone_nav/core/driver/commands.h"
#include "ardrone_nav/core/driver/config_sequencer.h"
#include "ardrone_nav/core/driver/drone_settings.h"
#include "ardrone_nav/core/driver/link.h"
#include "ardrone_nav/core/driver/link_supervisor.h"
#include "ardrone_nav/core/driver/navdata_receiver.h"
#include "ardrone_nav/core/driver/round_trip.h"
#include "ardrone_nav/core/driver/video_receiver.h"

namespace ardrone_nav {
namespace core {

/// Everything the driver core is configured with (the nodelet's readParameters() fills it).
struct DriverOptions {
  DroneSettings settings;
  bool configure = true;          ///< send the configuration at connect (false: leave the drone as it is)
  double command_period = 0.010;  ///< s (steady) between AT datagrams: the SDK's and the paper's rate
  CommandOptions commands;
  ConfigSequencerOptions sequencer;  ///< the CONFIG_IDS ids are taken from settings
  LinkSupervisorOptions supervisor;  ///< the expected navdata rate follows the drone's navdata mode
  NavdataReceiverOptions navdata;    ///< the expected source is the link's drone navdata endpoint
  VideoReceiverOptions video;
  bool enable_video = true;
  double video_connect_timeout = 0.5;  ///< s per connection attempt
  double video_retry_interval = 0.5;   ///< s between attempts
  std::size_t round_trip_window = 15;  ///< handshakes in the round-trip median
  bool land_on_shutdown = true;        ///< stop() sends land first when a take-off was asked or the drone flies
};

/// A consistent snapshot of the driver's state (status() copies it under the driver's mutex).
struct DriverStatus {
  LinkState link_state = LinkState::Connecting;
  bool configured = false;     ///< the last configuration finished (see config_results)
  bool configuring = false;    ///< a configuration or an extra key is in its handshake
  std::vector<ConfigKeyResult> config_results;
  RoundTripEstimate round_trip;
  double navdata_rate = 0.0;   ///< Hz
  double video_rate = 0.0;     ///< Hz, decoded frames
  double navdata_gap = -1.0;   ///< s since the latest navdata (-1: none yet)
  double video_latency = 0.0;  ///< s, median arrival - stamp of frames
  NavdataCounters navdata;
  VideoCounters video;
  CommandCounters commands;
  ClockMapping clock;
  std::uint64_t clock_resets = 0;
  bool have_navdata = false;
  std::uint32_t ardrone_state = 0;  ///< the latest navdata header state word
  std::uint32_t ctrl_state = 0;     ///< the latest demo ctrl_state (major << 16 | minor)
  std::uint32_t battery_percent = 0;
  int camera_channel = 0;           ///< acknowledged by the drone
  int requested_camera_channel = 0;
  std::uint64_t at_datagrams = 0;
  std::uint64_t at_send_errors = 0;
  std::uint64_t sender_overruns = 0;  ///< ticks that started more than one period late
  std::uint64_t triggers = 0;
  std::uint64_t link_losses = 0;
  std::uint64_t configurations = 0;   ///< configurations completed
  std::uint64_t reconfigurations = 0; ///< configurations started
  std::uint64_t config_sends = 0;
  std::uint64_t probes = 0, probe_failures = 0;
  std::uint64_t navdata_receive_errors = 0;
  std::uint64_t video_connections = 0, video_connect_failures = 0, video_reconnects = 0, video_stream_ends = 0;
  bool video_connected = false;
  Endpoint navdata_local;
  Endpoint video_local;
  bool replay = false;
  bool replay_finished = false;
};

class Driver {
 public:
  using StampClock = std::function<double()>;
  using NavdataSink = std::function<void(const NavdataSample&)>;

  /**
   * @param link how to reach the drone (owned)
   * @param stamp_clock the clock of arrival stamps and round trips (ROS time in the nodelet)
   */
  Driver(std::unique_ptr<Link> link, const DriverOptions& options, StampClock stamp_clock);
  /// Stops and joins (see stop()).
  ~Driver();
  Driver(const Driver&) = delete;
  Driver& operator=(const Driver&) = delete;

  /// Sinks, called on the driver's threads; set before start().
  void setNavdataSink(NavdataSink sink) { navdata_sink_ = std::move(sink); }
  void setVideoAllocator(VideoReceiver::Allocator allocator) { video_allocator_ = std::move(allocator); }
  void setVideoSink(VideoReceiver::Sink sink) { video_sink_ = std::move(sink); }

  /// Starts the three threads (once).
  void start();
  /// Lands if asked to (land_on_shutdown), then stops and joins every thread. Idempotent.
  void stop();

  // ---- commands: thread-safe, never block for longer than a mutex --------------------------------------------
  void setVelocity(const TwistCommand& twist);
  void takeoff();
  void land();
  /// ardrone/reset: the emergency toggle (cuts the motors in flight, clears an emergency on the ground).
  void emergency();
  void flatTrim();
  /// AT*CALIB (magnetometer). The drone calibrates only in flight: false (and nothing sent) on the ground.
  bool calibrateMagnetometer(std::string* why = nullptr);
  /// Queues video:video_channel (0 front, 1 bottom) through the handshake; false for another channel.
  bool setCameraChannel(int channel);
  /// Switches to the other camera; returns the channel asked for.
  int toggleCamera();

  DriverStatus status() const;
  const DriverOptions& options() const { return options_; }
  const DroneEndpoints& drone() const { return link_->drone(); }

 private:
  void senderLoop();
  void navdataLoop();
  void videoLoop();
  void tick(double steady_now);
  void sendLanding();
  bool stopping() const { return stop_.load(std::memory_order_acquire); }
  ClockMapping clockMapping() const;
  std::vector<ConfigItem> configurationKeys() const;  // under mutex_

  std::unique_ptr<Link> link_;
  DriverOptions options_;
  StampClock stamp_clock_;
  NavdataSink navdata_sink_;
  VideoReceiver::Allocator video_allocator_;
  VideoReceiver::Sink video_sink_;

  // Owned by one thread each.
  NavdataReceiver navdata_receiver_;  // navdata thread (its counters are copied under mutex_)
  std::unique_ptr<VideoReceiver> video_receiver_;  // video thread
  AtEncoder encoder_;                 // sender thread

  // Shared, under mutex_.
  mutable std::mutex mutex_;
  CommandState commands_;
  ConfigSequencer sequencer_;
  LinkSupervisor supervisor_;
  RoundTripEstimator round_trip_;
  DroneSettings settings_;            // the current settings (camera channel follows setCameraChannel)
  NavdataCounters navdata_counters_;
  VideoCounters video_counters_;
  ClockMapping clock_mapping_;
  std::uint64_t clock_resets_ = 0;
  bool have_navdata_ = false;
  std::uint64_t navdata_packets_ = 0;
  double last_navdata_steady_ = -1.0;
  std::uint32_t ardrone_state_ = 0;
  std::uint32_t ctrl_state_ = 0;
  std::uint32_t battery_ = 0;
  double last_configure_steady_ = -1e300;
  std::uint64_t reconfigurations_ = 0;
  int camera_channel_ = 0;
  bool video_connected_ = false;
  double video_connected_since_ = -1.0;
  double last_video_bytes_ = -1.0;
  double last_video_frame_ = -1.0;
  std::uint64_t video_frames_ = 0;
  double video_latency_ = 0.0;
  std::uint64_t navdata_receive_errors_ = 0;
  std::uint64_t video_connections_ = 0, video_connect_failures_ = 0, video_stream_ends_ = 0;

  std::atomic<std::uint64_t> at_datagrams_{0};
  std::atomic<std::uint64_t> at_send_errors_{0};
  std::atomic<std::uint64_t> sender_overruns_{0};
  std::atomic<bool> video_reconnect_{false};

  std::atomic<bool> stop_{false};
  std::mutex wake_mutex_;
  std::condition_variable wake_;      // wakes the sender's and the video thread's waits on stop()
  std::thread sender_, navdata_, video_;
  bool started_ = false;
  std::mutex lifecycle_mutex_;
};

/// Seconds of std::chrono::steady_clock (the driver's link-timing clock).
double steadyNow();

}  // namespace core
}  // namespace ardrone_nav
