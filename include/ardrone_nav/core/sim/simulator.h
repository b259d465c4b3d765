/**
 * @file simulator.h
 * @brief The simulated AR.Drone 2.0 as a whole: firmware, flight control, physics, sensors, cameras and the
 * link, served over the real wire protocol on UDP/TCP sockets, stepped in simulated time.
 *
 * One tick is the navboard's 5 ms control period: datagrams that arrived (through the link model's delays) are
 * handed to the firmware, the firmware's demand drives the flight control and the physics, the sensors are
 * sampled, navdata is sent when due, and the front (or bottom) camera is captured at the configured frame rate.
 * Rendering and H.264 encoding run on a worker thread, sending on another, both owned and joined here, both
 * synchronised to simulated time through SimClock; nothing here blocks the caller of tick() on the network.
 */
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "ardrone_nav/core/net/socket.h"
#include "ardrone_nav/core/sim/camera_renderer.h"
#include "ardrone_nav/core/sim/firmware.h"
#include "ardrone_nav/core/sim/link_model.h"
#include "ardrone_nav/core/sim/physics.h"
#include "ardrone_nav/core/sim/sensors.h"
#include "ardrone_nav/core/sim/world.h"
#include "ardrone_nav/core/util/result.h"
#include "ardrone_nav/core/video/h264_encoder.h"

namespace ardrone_nav {
namespace core {
namespace sim {

/// Simulated time shared between the stepping thread and the video threads.
class SimClock {
 public:
  double now() const;
  void advanceTo(double t);
  /// Blocks until now() >= t; false when stopped first.
  bool waitUntil(double t);
  /// Blocks until now() >= t or `wall_timeout` passes; false when stopped or timed out.
  bool waitUntilFor(double t, std::chrono::milliseconds wall_timeout);
  void stop();
  bool stopped() const;

 private:
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  double now_ = 0.0;
  bool stopped_ = false;
};

struct SimulatorConfig {
  std::string address = "127.0.0.1";  ///< where the simulated drone listens
  std::uint16_t at_port = 5556;       ///< UDP, AT commands (0: any free port)
  std::uint16_t navdata_port = 5554;  ///< UDP, navdata (0: any free port)
  std::uint16_t video_port = 5555;    ///< TCP, video (0: any free port)
  double tick = 0.005;                ///< s, the navboard's control period

  Eigen::Vector3d start_position = Eigen::Vector3d::Zero();  ///< m, on the floor, world frame
  double start_yaw = 0.0;                                     ///< rad
  double start_battery = 1.0;                                 ///< fraction of a full charge

  PhysicsParams physics;
  FlightControlParams flight_control;
  WindParams wind;
  SensorParams sensors;
  CameraRendererConfig front_camera = CameraRendererConfig::ardroneFront();
  CameraRendererConfig bottom_camera = CameraRendererConfig::ardroneBottom();
  bool video = true;                  ///< render and stream video at all
  double video_encoder_bitrate_scale = 1.0;  ///< multiplies video:bitrate (tests may want a sharper stream)
  LinkParams link;
  FirmwareConfig firmware;
  std::uint64_t seed = 1;
};

/// One captured camera frame, for ground truth (the true camera pose per rendered frame) and tests.
struct SimFrameRecord {
  double capture_time = 0.0;             ///< s, simulated (the middle row's time with a rolling shutter)
  std::uint32_t frame_number = 0;        ///< as in the PaVE header
  int channel = 0;                       ///< 0 front, 1 bottom
  Eigen::Isometry3d world_from_camera;   ///< optical frame (z forward, x right, y down)
  bool sent = false;                     ///< false when the link dropped it (outage)
  cv::Mat image;                         ///< the rendered image (grey), only when keepImages(true)
};

struct SimulatorStats {
  std::uint64_t ticks = 0;
  std::uint64_t navdata_sent = 0;           ///< datagrams handed to the socket
  std::uint64_t navdata_link_dropped = 0;   ///< lost by the link model (loss, outage)
  std::uint64_t at_datagrams_received = 0;
  std::uint64_t at_link_dropped = 0;
  std::uint64_t frames_captured = 0;
  std::uint64_t frames_sent = 0;
  std::uint64_t frames_link_dropped = 0;
  std::uint64_t frames_render_behind = 0;   ///< captures skipped because the renderer was still busy
  std::uint64_t video_connections = 0;
  double render_encode_seconds = 0.0;       ///< wall time spent rendering and encoding (sum)
};

class Simulator {
 public:
  /// Binds the sockets and builds every part; a message names what failed.
  static Result<std::unique_ptr<Simulator>, std::string> create(const SimulatorConfig& config,
                                                               std::shared_ptr<const World> world);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  /// Advances simulated time by one tick (config.tick).
  void tick();
  double time() const { return clock_.now(); }
  const DroneTruth& truth() const { return physics_.truth(); }
  const Firmware& firmware() const { return firmware_; }
  const NavdataPacket& lastNavdata() const { return packet_; }
  /// The sensors, for their per-flight errors (the optical flow's scale error, the biases): fixed at creation.
  const SensorModel& sensors() const { return sensors_; }
  SimulatorStats stats() const;

  /// The ports actually bound (useful with port 0).
  Endpoint atEndpoint() const;
  Endpoint navdataEndpoint() const;
  Endpoint videoEndpoint() const;

  /// Changes the link model while running (validated by the caller with validateLinkParams).
  void setLinkParams(const LinkParams& params);
  LinkParams linkParams() const;

  /// Called on the video thread for every captured frame.
  void setFrameObserver(std::function<void(const SimFrameRecord&)> observer);
  /// Keep the rendered image in SimFrameRecord (tests compare decoded frames with it).
  void keepImages(bool keep) { keep_images_ = keep; }
  /// A hand over the lenses: frames captured before simulated time `until` are dark (grey 6, the sensor's noise),
  /// as a covered camera gives them; a time in the past uncovers. Tracking loss on demand, for tests.
  void coverCamerasUntil(double until) { covered_until_.store(until); }
  double camerasCoveredUntil() const { return covered_until_.load(); }

  /**
   * @brief A hand's push (the seed's "displaced by hand" test): from simulated time `start` for `duration` s the
   * external force handPushForce() gives for `displacement` (m, world frame) and the drone's mass, which would
   * carry a free body exactly that far and leave it at rest. Drag and the firmware's attitude hold resist it,
   * and the autopilot fights it, so the drone moves less than that. Replaces a push in progress; a zero
   * displacement cancels. The caller validates (finite, duration > 0).
   */
  void push(const Eigen::Vector3d& displacement, double duration, double start);
  /// The push's force at simulated time t (N, world frame; zero outside a push).
  Eigen::Vector3d pushForceAt(double t) const;

  /// Stops the video threads (also done by the destructor).
  void shutdown();

 private:
  struct RenderRequest {
    double capture_time;
    DroneTruth truth;
    int channel;      // the firmware's video settings, copied here: the render thread never reads the firmware
    int fps;
    int bitrate_kbps;
    std::uint32_t timestamp_ms;  // the PaVE timestamp: the drone's clock (the navdata time option's) at capture
  };
  struct EncodedFrame {
    double delivery_time;
    std::vector<std::uint8_t> bytes;
  };

  Simulator(const SimulatorConfig& config, std::shared_ptr<const World> world);
  void receiveDatagrams(double now);
  void deliverDueDatagrams(double now);
  void sendDueNavdata(double now);
  void scheduleCapture(double now);
  void renderLoop();
  void sendLoop();

  SimulatorConfig config_;
  std::shared_ptr<const World> world_;
  SimClock clock_;

  UdpSocket at_socket_, navdata_socket_;
  TcpListener video_listener_;

  Firmware firmware_;
  FirmwareFlightControl flight_control_;
  DronePhysics physics_;
  WindModel wind_;
  SensorModel sensors_;
  NavdataPacket packet_;
  std::vector<std::uint8_t> wire_;
  std::vector<std::uint8_t> receive_buffer_;

  // Datagrams on their way to the drone (the link's command delay), and navdata on its way out.
  struct InboundDatagram {
    double delivery_time;
    bool navdata_port;
    Endpoint from;
    std::vector<std::uint8_t> bytes;
  };
  std::deque<InboundDatagram> inbound_;
  struct OutboundDatagram {
    double delivery_time;
    Endpoint to;
    std::vector<std::uint8_t> bytes;
  };
  std::deque<OutboundDatagram> outbound_navdata_;
  double next_navdata_time_ = 0.0;
  double next_capture_time_ = 0.0;

  mutable std::mutex link_mutex_;
  LinkModel link_;

  // Video pipeline.
  std::mutex video_mutex_;
  std::condition_variable video_cv_;
  std::deque<RenderRequest> render_queue_;
  std::deque<EncodedFrame> send_queue_;
  std::atomic<bool> client_connected_{false};
  std::atomic<bool> idr_requested_{false};
  std::atomic<bool> keep_images_{false};
  std::atomic<double> covered_until_{-1.0};
  struct Push {
    Eigen::Vector3d displacement = Eigen::Vector3d::Zero();
    double start = 0.0, duration = 0.0;
  };
  mutable std::mutex push_mutex_;  // push() comes from a service thread, tick() reads it
  Push push_;
  std::mutex observer_mutex_;
  std::function<void(const SimFrameRecord&)> observer_;
  mutable std::mutex stats_mutex_;
  SimulatorStats stats_;
  std::thread render_thread_, send_thread_;
  bool shut_down_ = false;
};

/// Paces a loop of simulated time against the wall clock at a real-time factor, and says when it cannot.
class RealTimePacer {
 public:
  explicit RealTimePacer(double real_time_factor) : factor_(real_time_factor) {}
  /// Sleeps until simulated time `sim_time` is due on the wall clock. Returns the lag (s of wall time behind).
  double waitFor(double sim_time);
  /// Achieved factor over the last few seconds of wall time.
  double achievedFactor() const { return achieved_; }
  double factor() const { return factor_; }

 private:
  double factor_;
  bool started_ = false;
  std::chrono::steady_clock::time_point wall_start_;
  double sim_start_ = 0.0;
  std::chrono::steady_clock::time_point window_wall_;
  double window_sim_ = 0.0;
  double achieved_ = 0.0;
};

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
