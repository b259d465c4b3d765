#include "ardrone_nav/core/sim/simulator.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <opencv2/core.hpp>

namespace ardrone_nav {
namespace core {
namespace sim {

// ---------------------------------------------------------------------------------------------------------------
// SimClock

double SimClock::now() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return now_;
}

void SimClock::advanceTo(double t) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    now_ = t;
  }
  changed_.notify_all();
}

bool SimClock::waitUntil(double t) {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [&] { return stopped_ || now_ >= t; });
  return !stopped_;
}

bool SimClock::waitUntilFor(double t, std::chrono::milliseconds wall_timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  const bool done = changed_.wait_for(lock, wall_timeout, [&] { return stopped_ || now_ >= t; });
  return done && !stopped_;
}

void SimClock::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopped_ = true;
  }
  changed_.notify_all();
}

bool SimClock::stopped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stopped_;
}

// ---------------------------------------------------------------------------------------------------------------
// Simulator

namespace {

FirmwareLimits limitsOf(const FirmwareConfig& c) {
  FirmwareLimits l;
  l.euler_angle_max = c.euler_angle_max;
  l.control_vz_max = c.control_vz_max;
  l.control_yaw = c.control_yaw;
  l.altitude_max = c.altitude_max;
  l.altitude_min = c.altitude_min;
  return l;
}

FlightCommand commandOf(const FlightDemand& d) {
  FlightCommand c;
  switch (d.mode) {
    case FlightDemand::Mode::MotorsOff: c.mode = FlightMode::MotorsOff; break;
    case FlightDemand::Mode::TakeOff: c.mode = FlightMode::TakeOff; break;
    case FlightDemand::Mode::Land: c.mode = FlightMode::Land; break;
    case FlightDemand::Mode::Hover: c.mode = FlightMode::Hover; break;
    case FlightDemand::Mode::Move: c.mode = FlightMode::Move; break;
  }
  c.roll = d.pcmd.roll;
  c.pitch = d.pcmd.pitch;
  c.gaz = d.pcmd.gaz;
  c.yaw = d.pcmd.yaw;
  return c;
}

}  // namespace

Result<std::unique_ptr<Simulator>, std::string> Simulator::create(const SimulatorConfig& config,
                                                                  std::shared_ptr<const World> world) {
  if (!world) return std::string("no world");
  if (!(config.tick > 0.0 && config.tick <= 0.02)) return std::string("tick must be in (0, 0.02] s");
  if (auto e = validateLinkParams(config.link)) return "link: " + e->message;
  for (const auto* cam : {&config.front_camera, &config.bottom_camera}) {
    const std::string why = CameraRenderer::validate(*cam);
    if (!why.empty()) return "camera: " + why;
  }
  auto address = Endpoint::parseAddress(config.address);
  if (!address) return "address: " + address.error().message;
  std::unique_ptr<Simulator> sim(new Simulator(config, std::move(world)));
  auto at = UdpSocket::bind(Endpoint(address.value(), config.at_port));
  if (!at) return "AT socket " + Endpoint(address.value(), config.at_port).toString() + ": " + at.error().message;
  auto nav = UdpSocket::bind(Endpoint(address.value(), config.navdata_port));
  if (!nav) {
    return "navdata socket " + Endpoint(address.value(), config.navdata_port).toString() + ": " + nav.error().message;
  }
  auto video = TcpListener::listen(Endpoint(address.value(), config.video_port));
  if (!video) {
    return "video socket " + Endpoint(address.value(), config.video_port).toString() + ": " + video.error().message;
  }
  sim->at_socket_ = std::move(at).value();
  sim->navdata_socket_ = std::move(nav).value();
  sim->video_listener_ = std::move(video).value();
  if (config.video) {
    sim->render_thread_ = std::thread([s = sim.get()] { s->renderLoop(); });
    sim->send_thread_ = std::thread([s = sim.get()] { s->sendLoop(); });
  }
  return sim;
}

Simulator::Simulator(const SimulatorConfig& config, std::shared_ptr<const World> world)
    : config_(config),
      world_(std::move(world)),
      firmware_(config.firmware),
      flight_control_(config.flight_control),
      physics_(config.physics),
      wind_(config.wind),
      sensors_(config.sensors),
      receive_buffer_(65536),
      link_(config.link, config.seed ^ 0x9e3779b97f4a7c15ull) {
  const World* w = world_.get();
  // What is below the drone: the floor, or the top of a box or table. Outside every surface, the floor plane.
  physics_.setSurfaceHeight([w](double x, double y, double z_from) { return w->floorHeightBelow(x, y, z_from).value_or(0.0); });
  sensors_.setSurfaceHeight([w](double x, double y, double z_from) { return w->floorHeightBelow(x, y, z_from).value_or(0.0); });
  sensors_.setTextureQuality([w](double x, double y, double z_from) { return w->textureQualityBelow(x, y, z_from); });
  DroneTruth start;
  start.position = config.start_position;
  start.position.z() = w->floorHeightBelow(start.position.x(), start.position.y()).value_or(0.0);
  start.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(config.start_yaw, Eigen::Vector3d::UnitZ()));
  start.battery_fraction = config.start_battery;
  physics_.reset(start);
  firmware_.setLowBatteryThreshold(config.physics.low_battery_fraction);
  sensors_.reset(config.seed);
}

Simulator::~Simulator() { shutdown(); }

void Simulator::shutdown() {
  if (shut_down_) return;
  shut_down_ = true;
  clock_.stop();
  video_cv_.notify_all();
  if (render_thread_.joinable()) render_thread_.join();
  if (send_thread_.joinable()) send_thread_.join();
}

Endpoint Simulator::atEndpoint() const { return at_socket_.localEndpoint().value(); }
Endpoint Simulator::navdataEndpoint() const { return navdata_socket_.localEndpoint().value(); }
Endpoint Simulator::videoEndpoint() const { return video_listener_.localEndpoint().value(); }

void Simulator::setLinkParams(const LinkParams& params) {
  std::lock_guard<std::mutex> lock(link_mutex_);
  link_.setParams(params);
}

LinkParams Simulator::linkParams() const {
  std::lock_guard<std::mutex> lock(link_mutex_);
  return link_.params();
}

void Simulator::setFrameObserver(std::function<void(const SimFrameRecord&)> observer) {
  std::lock_guard<std::mutex> lock(observer_mutex_);
  observer_ = std::move(observer);
}

SimulatorStats Simulator::stats() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return stats_;
}

void Simulator::receiveDatagrams(double now) {
  // Everything that arrived since the last tick enters the link's command delay now.
  for (bool navdata_port : {false, true}) {
    UdpSocket& socket = navdata_port ? navdata_socket_ : at_socket_;
    for (;;) {
      auto r = socket.receiveFrom(receive_buffer_.data(), receive_buffer_.size(), kNoWait);
      if (!r) break;
      std::optional<double> at;
      {
        std::lock_guard<std::mutex> lock(link_mutex_);
        at = link_.deliver(LinkChannel::Commands, now);
      }
      std::lock_guard<std::mutex> lock(stats_mutex_);
      if (!navdata_port) ++stats_.at_datagrams_received;
      if (!at) {
        ++stats_.at_link_dropped;
        continue;
      }
      inbound_.push_back({*at, navdata_port, r.value().source,
                          std::vector<std::uint8_t>(receive_buffer_.begin(),
                                                    receive_buffer_.begin() + static_cast<long>(r.value().size))});
    }
  }
}

void Simulator::deliverDueDatagrams(double now) {
  while (!inbound_.empty() && inbound_.front().delivery_time <= now) {
    const InboundDatagram& d = inbound_.front();
    if (d.navdata_port) {
      firmware_.onNavdataTrigger(d.delivery_time, d.from);
    } else {
      firmware_.onAtDatagram(d.delivery_time, d.from, reinterpret_cast<const char*>(d.bytes.data()), d.bytes.size());
    }
    inbound_.pop_front();
  }
}

void Simulator::sendDueNavdata(double now) {
  while (!outbound_navdata_.empty() && outbound_navdata_.front().delivery_time <= now) {
    const OutboundDatagram& d = outbound_navdata_.front();
    // From the bound navdata socket, as the drone does: clients may check the source port.
    if (navdata_socket_.sendTo(d.to, d.bytes.data(), d.bytes.size())) {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      ++stats_.navdata_sent;
    }
    outbound_navdata_.pop_front();
  }
}

void Simulator::push(const Eigen::Vector3d& displacement, double duration, double start) {
  std::lock_guard<std::mutex> lock(push_mutex_);
  push_.displacement = displacement;
  push_.duration = duration;
  push_.start = start;
}

Eigen::Vector3d Simulator::pushForceAt(double t) const {
  std::lock_guard<std::mutex> lock(push_mutex_);
  return handPushForce(physics_.params().mass, push_.displacement, push_.duration, t - push_.start);
}

void Simulator::tick() {
  const double t = clock_.now();
  receiveDatagrams(t);
  deliverDueDatagrams(t);

  const DroneTruth& truth = physics_.truth();
  const double surface = physics_.surfaceBelow();
  firmware_.update(t, truth.position.z() - surface, truth.battery_fraction, flight_control_.takeOffComplete(),
                   truth.on_ground);
  if (firmware_.takeFlatTrimRequest()) sensors_.flatTrim();

  const FirmwareLimits limits = limitsOf(firmware_.config());
  physics_.setLimits(limits);
  flight_control_.setLimits(limits);
  const FlightCommand command = commandOf(firmware_.demand());
  const ControlReference reference = flight_control_.update(config_.tick, command, sensors_.feedback());
  const WindSample wind = wind_.step(config_.tick);
  // The force over the tick, taken at its middle (a push of ~1 s spans 200 ticks).
  physics_.step(config_.tick, reference, wind, pushForceAt(t + 0.5 * config_.tick));

  const double t_next = t + config_.tick;
  sensors_.sample(physics_.truth(), t_next, makeSampleContext(physics_, reference, wind), packet_);

  if (firmware_.navdataMode() == NavdataMode::Off) {
    next_navdata_time_ = t_next;
  } else if (t_next + 1e-9 >= next_navdata_time_) {
    next_navdata_time_ = std::max(next_navdata_time_ + firmware_.navdataPeriod(), t_next);
    // vision_defined: the bottom camera's velocity is from vision (not the drag model) while flying.
    packet_.vision_defined = sensors_.readings().vision_valid && !physics_.truth().on_ground ? 1 : 0;
    if (firmware_.buildNavdata(t_next, physics_.truth().battery_fraction, packet_, wire_)) {
      std::optional<double> at;
      {
        std::lock_guard<std::mutex> lock(link_mutex_);
        at = link_.deliver(LinkChannel::Navdata, t_next);
      }
      if (at) {
        outbound_navdata_.push_back({*at, firmware_.navdataClient(), wire_});
      } else {
        std::lock_guard<std::mutex> lock(stats_mutex_);
        ++stats_.navdata_link_dropped;
      }
    }
  }
  scheduleCapture(t_next);
  clock_.advanceTo(t_next);
  sendDueNavdata(t_next);
  std::lock_guard<std::mutex> lock(stats_mutex_);
  ++stats_.ticks;
}

void Simulator::scheduleCapture(double now) {
  if (!config_.video) return;
  const double period = 1.0 / std::max(1, firmware_.config().codec_fps);
  if (now + 1e-9 < next_capture_time_) return;
  next_capture_time_ = std::max(next_capture_time_ + period, now);
  if (!client_connected_) return;  // nobody watches: the drone's encoder idles, and so does ours
  std::lock_guard<std::mutex> lock(video_mutex_);
  if (render_queue_.size() >= 2) {
    std::lock_guard<std::mutex> s(stats_mutex_);
    ++stats_.frames_render_behind;
    return;
  }
  const FirmwareConfig& fw = firmware_.config();
  const auto drone_ms = static_cast<std::uint32_t>(std::llround(sensors_.droneClock(now) * 1000.0) & 0xffffffffLL);
  render_queue_.push_back({now, physics_.truth(), fw.video_channel, fw.codec_fps, fw.bitrate_kbps, drone_ms});
  video_cv_.notify_all();
}

void Simulator::renderLoop() {
  CameraRenderer front(*world_, config_.front_camera);
  CameraRenderer bottom(*world_, config_.bottom_camera);
  std::unique_ptr<H264Encoder> encoder;
  int encoder_fps = 0, encoder_kbps = 0;
  PaveWriter writer;
  cv::Mat image;
  std::vector<std::uint8_t> bytes;
  for (;;) {
    RenderRequest req;
    {
      std::unique_lock<std::mutex> lock(video_mutex_);
      video_cv_.wait(lock, [&] { return clock_.stopped() || !render_queue_.empty(); });
      if (clock_.stopped()) return;
      req = render_queue_.front();
      render_queue_.pop_front();
    }
    const auto wall_start = std::chrono::steady_clock::now();
    if (!encoder || encoder_fps != req.fps || encoder_kbps != req.bitrate_kbps) {  // AT*CONFIG changed them
      H264EncoderConfig ec;
      ec.fps = req.fps;
      ec.bitrate = static_cast<std::int64_t>(req.bitrate_kbps * 1000.0 * config_.video_encoder_bitrate_scale);
      encoder = std::make_unique<H264Encoder>(ec);
      encoder_fps = req.fps;
      encoder_kbps = req.bitrate_kbps;
      if (!encoder->ok()) return;
    }
    if (idr_requested_.exchange(false)) encoder->requestIdr();
    CameraRenderer& cam = req.channel == 1 ? bottom : front;
    const Eigen::Isometry3d world_from_body = Eigen::Translation3d(req.truth.position) * req.truth.orientation;
    const auto trajectory = CameraRenderer::trajectoryFromTruth(req.truth, cam.bodyFromCamera());
    cam.renderGrey(trajectory, req.capture_time, image);
    if (req.capture_time < covered_until_.load()) {
      // Covered: no scene, only a little light through the fingers and the sensor's own noise.
      image.setTo(cv::Scalar(6));
      cv::Mat noise(image.size(), CV_16SC1);
      cv::RNG rng(config_.seed * 1000003u + static_cast<std::uint64_t>(req.capture_time * 1e6));  // reproducible
      rng.fill(noise, cv::RNG::NORMAL, 0.0, 2.0);
      image.convertTo(image, CV_16SC1);
      image += noise;
      image.convertTo(image, CV_8UC1);  // saturates at 0
    }
    bytes.clear();  // encodeToPave appends
    auto header = encoder->encodeToPave(image, req.timestamp_ms, writer, bytes);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    if (!header) continue;
    std::optional<double> at;
    {
      std::lock_guard<std::mutex> lock(link_mutex_);
      at = link_.deliver(LinkChannel::Video, req.capture_time);
    }
    SimFrameRecord rec;
    rec.capture_time = req.capture_time;
    rec.frame_number = header.value().frame_number;
    rec.channel = req.channel;
    rec.world_from_camera = cam.cameraPose(world_from_body);
    rec.sent = at.has_value();
    if (keep_images_) rec.image = image.clone();
    {
      std::lock_guard<std::mutex> lock(stats_mutex_);
      ++stats_.frames_captured;
      stats_.render_encode_seconds += wall;
      if (!at) ++stats_.frames_link_dropped;
    }
    {
      std::lock_guard<std::mutex> lock(observer_mutex_);
      if (observer_) observer_(rec);
    }
    if (at) {
      std::lock_guard<std::mutex> lock(video_mutex_);
      send_queue_.push_back({*at, bytes});
      video_cv_.notify_all();
    }
  }
}

void Simulator::sendLoop() {
  TcpStream client;
  while (!clock_.stopped()) {
    if (!client.valid()) {
      auto accepted = video_listener_.accept(std::chrono::milliseconds(50));
      if (!accepted) continue;
      client = std::move(accepted).value();
      client.setNoDelay(true);
      {
        std::lock_guard<std::mutex> lock(video_mutex_);
        send_queue_.clear();  // a new client starts with a fresh stream
      }
      idr_requested_ = true;
      client_connected_ = true;
      std::lock_guard<std::mutex> lock(stats_mutex_);
      ++stats_.video_connections;
    }
    EncodedFrame frame;
    {
      std::unique_lock<std::mutex> lock(video_mutex_);
      video_cv_.wait_for(lock, std::chrono::milliseconds(50), [&] { return clock_.stopped() || !send_queue_.empty(); });
      if (send_queue_.empty()) continue;
      frame = std::move(send_queue_.front());
      send_queue_.pop_front();
    }
    // Hold the frame until its simulated delivery time.
    while (!clock_.waitUntilFor(frame.delivery_time, std::chrono::milliseconds(100))) {
      if (clock_.stopped()) return;
    }
    if (!client.writeAll(frame.bytes.data(), frame.bytes.size(), std::chrono::seconds(1))) {
      client.close();  // the client went away or stopped reading: wait for the next one
      client_connected_ = false;
      continue;
    }
    std::lock_guard<std::mutex> lock(stats_mutex_);
    ++stats_.frames_sent;
  }
}

// ---------------------------------------------------------------------------------------------------------------
// RealTimePacer

double RealTimePacer::waitFor(double sim_time) {
  using Clock = std::chrono::steady_clock;
  const auto now = Clock::now();
  if (!started_) {
    started_ = true;
    wall_start_ = window_wall_ = now;
    sim_start_ = window_sim_ = sim_time;
    achieved_ = factor_;
    return 0.0;
  }
  const auto due = wall_start_ + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>((sim_time - sim_start_) / factor_));
  double lag = 0.0;
  if (due > now) {
    std::this_thread::sleep_until(due);
  } else {
    lag = std::chrono::duration<double>(now - due).count();
    if (lag > 0.5) {
      // Far behind (a stall, a debugger): restart the schedule instead of running flat out to catch up.
      wall_start_ = now;
      sim_start_ = sim_time;
    }
  }
  const auto after = Clock::now();
  const double window = std::chrono::duration<double>(after - window_wall_).count();
  if (window >= 2.0) {
    achieved_ = (sim_time - window_sim_) / window;
    window_wall_ = after;
    window_sim_ = sim_time;
  }
  return lag;
}

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
