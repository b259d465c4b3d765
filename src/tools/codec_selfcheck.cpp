// codec_selfcheck: the drone side of the codec self-check (scripts/run).
//
// Plays the part of an AR.Drone 2.0 on loopback with the core's drone-side encoders: answers AT commands
// (UDP), streams navdata from its bound navdata socket to whoever sent the trigger (bootstrap until told
// general:navdata_demo, then demo at 15 Hz or full at 200 Hz, with the CONFIG ACK bit), and streams H.264
// video of natural images in PaVE frames (TCP) at 30 fps. It logs what it sent, one JSON object per line, so
// that what the user tools decode can be compared with it. The real simulator (physics, sensors, rendering)
// replaces this later; this program only exercises the codec over real sockets.
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "ardrone_nav/core/net/socket.h"
#include "ardrone_nav/core/protocol/at_commands.h"
#include "ardrone_nav/core/protocol/navdata.h"
#include "ardrone_nav/core/util/json_writer.h"
#include "ardrone_nav/core/video/h264_encoder.h"
#include "ardrone_nav/core/video/pave.h"

using namespace ardrone_nav::core;
using Clock = std::chrono::steady_clock;

namespace {

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

struct Options {
  std::string address = "127.0.0.1";
  int at_port = 0, navdata_port = 0, video_port = 0;  // 0: ephemeral, reported in --ports-file
  double seconds = 30.0;
  int frames = 90;
  std::string sent_log;
  std::string ports_file;
};

void usage() {
  std::cout << "usage: codec_selfcheck [--address A] [--at-port P] [--navdata-port P] [--video-port P]\n"
               "                       [--seconds S] [--frames N] [--sent FILE] [--ports-file FILE]\n"
               "Serves AT (UDP), navdata (UDP) and video (TCP) like an AR.Drone 2.0 for S seconds; port 0 picks\n"
               "a free port (written to --ports-file as JSON). Logs what it sent to --sent (JSON lines).\n";
}

// Where the photos come from: Debian packages that scripts/setup installs.
const char* kPhotos[] = {
    "/usr/share/doc/opencv-doc/examples/data/graf1.png",
    "/usr/share/doc/opencv-doc/examples/data/building.jpg",
    "/usr/share/doc/opencv-doc/examples/data/leuvenA.jpg",
};

// A wide natural panorama made of the photos side by side, 360 px high; the video pans across it.
cv::Mat loadPanorama() {
  std::vector<cv::Mat> parts;
  for (const char* path : kPhotos) {
    cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
    if (img.empty()) {
      std::cerr << "codec_selfcheck: cannot read " << path << " (package opencv-doc; run scripts/setup)\n";
      continue;
    }
    cv::Mat scaled;
    cv::resize(img, scaled, cv::Size(img.cols * 360 / img.rows, 360), 0, 0, cv::INTER_AREA);
    parts.push_back(scaled);
  }
  if (parts.empty()) return cv::Mat();
  cv::Mat panorama;
  cv::hconcat(parts, panorama);
  return panorama;
}

class SentLog {
 public:
  explicit SentLog(const std::string& path) {
    if (!path.empty()) out_.open(path);
  }
  void write(const std::string& line) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (out_) out_ << line << '\n';
  }

 private:
  std::mutex mutex_;
  std::ofstream out_;
};

// A deterministic flight: the same values for the same sequence number, so a reader can check them.
void fillNavdata(NavdataPacket& p, std::uint32_t seq, double t) {
  p.sequence = seq;
  p.demo.ctrl_state = makeNavdataCtrlState(NavdataCtrlState::Hovering);
  p.demo.vbat_flying_percentage = 87;
  p.demo.theta = static_cast<float>(2000.0 * std::sin(0.7 * t));
  p.demo.phi = static_cast<float>(-1500.0 * std::sin(0.5 * t));
  p.demo.psi = static_cast<float>(std::fmod(t * 20000.0 + 180000.0, 360000.0) - 180000.0);
  p.demo.altitude = static_cast<std::int32_t>(std::lround(1000.0 + 300.0 * std::sin(t)));
  p.demo.vx = static_cast<float>(500.0 * std::cos(0.7 * t));
  p.demo.vy = static_cast<float>(-250.0 * std::cos(0.5 * t));
  p.demo.vz = static_cast<float>(300.0 * std::cos(t));
  const auto us = static_cast<std::uint32_t>(std::fmod(t, 1.0) * 1e6);
  p.time.time = (static_cast<std::uint32_t>(t) << 21) | us;
  p.raw_measures.alt_temp_raw = p.demo.altitude;
  p.raw_measures.vbat_raw = 11800;
  p.phys_measures.phys_accs = {static_cast<float>(-35.0 * std::sin(0.7 * t)), 26.0f, -1000.0f};
  p.phys_measures.phys_gyros = {0.5f, -0.25f, 20.0f};
  p.euler_angles.theta_a = p.demo.theta;
  p.euler_angles.phi_a = p.demo.phi;
  p.altitude.altitude_vision = p.demo.altitude;
  p.altitude.altitude_raw = p.demo.altitude;
}

void streamVideo(TcpListener& listener, const Options& opt, const cv::Mat& panorama, SentLog& log) {
  H264EncoderConfig cfg;
  cfg.bitrate = 1500000;
  while (!g_stop) {
    auto accepted = listener.accept(std::chrono::milliseconds(100));
    if (!accepted) continue;
    TcpStream stream = std::move(accepted).value();
    H264Encoder encoder(cfg);
    if (!encoder.ok()) {
      std::cerr << "codec_selfcheck: H.264 encoder: " << encoder.initError().message << "\n";
      return;
    }
    PaveWriter writer;
    std::vector<std::uint8_t> out;
    const auto start = Clock::now();
    for (int i = 0; i < opt.frames && !g_stop; ++i) {
      // Pan 4 px a frame across the panorama and back.
      const int span = panorama.cols - 640;
      const int period = 2 * std::max(span, 1);
      const int step = (i * 4) % period;
      const int x = step <= span ? step : period - step;
      const cv::Mat frame = panorama(cv::Rect(std::max(0, std::min(x, span)), 0, 640, 360));
      const auto ts = static_cast<std::uint32_t>(i * 1000 / 30);
      out.clear();  // encodeToPave appends
      auto header = encoder.encodeToPave(frame.clone(), ts, writer, out);
      if (!header) {
        std::cerr << "codec_selfcheck: encode failed: " << header.error().message << "\n";
        return;
      }
      if (!stream.writeAll(out.data(), out.size(), std::chrono::seconds(2))) break;  // the reader went away
      JsonWriter j;
      j.beginObject().member("kind", "video").member("frame_number", header.value().frame_number);
      j.member("frame_type", toString(header.value().frame_type)).member("payload_size", header.value().payload_size);
      j.endObject();
      log.write(j.str());
      std::this_thread::sleep_until(start + std::chrono::microseconds((i + 1) * 1000000 / 30));
    }
    stream.shutdownWrite();
  }
}

bool parseArgs(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    if (a == "-h" || a == "--help") {
      usage();
      std::exit(0);
    } else if ((a == "--address") && (v = next())) {
      o.address = v;
    } else if (a == "--at-port" && (v = next())) {
      o.at_port = std::atoi(v);
    } else if (a == "--navdata-port" && (v = next())) {
      o.navdata_port = std::atoi(v);
    } else if (a == "--video-port" && (v = next())) {
      o.video_port = std::atoi(v);
    } else if (a == "--seconds" && (v = next())) {
      o.seconds = std::atof(v);
    } else if (a == "--frames" && (v = next())) {
      o.frames = std::atoi(v);
    } else if (a == "--sent" && (v = next())) {
      o.sent_log = v;
    } else if (a == "--ports-file" && (v = next())) {
      o.ports_file = v;
    } else {
      std::cerr << "codec_selfcheck: bad argument " << a << " (see --help)\n";
      return false;
    }
  }
  for (int port : {o.at_port, o.navdata_port, o.video_port}) {
    if (port < 0 || port > 65535) {
      std::cerr << "codec_selfcheck: port " << port << " out of range 0..65535\n";
      return false;
    }
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (!parseArgs(argc, argv, opt)) return 2;
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);

  auto address = Endpoint::parseAddress(opt.address);
  if (!address) {
    std::cerr << "codec_selfcheck: --address: " << address.error().message << "\n";
    return 2;
  }
  auto at = UdpSocket::bind(Endpoint(address.value(), static_cast<std::uint16_t>(opt.at_port)));
  auto nav = UdpSocket::bind(Endpoint(address.value(), static_cast<std::uint16_t>(opt.navdata_port)));
  auto video = TcpListener::listen(Endpoint(address.value(), static_cast<std::uint16_t>(opt.video_port)));
  if (!at || !nav || !video) {
    std::cerr << "codec_selfcheck: cannot bind: "
              << (!at ? at.error().message : !nav ? nav.error().message : video.error().message) << "\n";
    return 1;
  }
  const cv::Mat panorama = loadPanorama();
  if (panorama.empty() || panorama.cols < 640) {
    std::cerr << "codec_selfcheck: no test photos\n";
    return 1;
  }
  if (!opt.ports_file.empty()) {
    std::ofstream f(opt.ports_file);
    f << "{\"at_port\":" << at.value().localEndpoint().value().port
      << ",\"navdata_port\":" << nav.value().localEndpoint().value().port
      << ",\"video_port\":" << video.value().localEndpoint().value().port << "}\n";
  }
  SentLog log(opt.sent_log);
  std::thread video_thread([&] { streamVideo(video.value(), opt, panorama, log); });

  // Firmware state, as far as the codec self-check needs it.
  enum class Mode { Bootstrap, Demo, Full } mode = Mode::Bootstrap;
  bool ack = false;
  bool have_client = false;
  Endpoint client;
  AtSequenceFilter seq_filter;
  std::uint64_t at_commands = 0, at_errors = 0, navdata_sent = 0;
  NavdataPacket packet;
  std::vector<std::uint8_t> wire;
  std::uint32_t seq = 0;
  std::vector<std::uint8_t> buf(4096);
  std::vector<AtCommand> cmds;
  std::vector<AtParseError> errors;
  const auto start = Clock::now();
  auto next_send = start;

  while (!g_stop && Clock::now() - start < std::chrono::duration<double>(opt.seconds)) {
    auto ready = waitReadable({at.value().fd(), nav.value().fd()},
                              std::max(Clock::duration::zero(), next_send - Clock::now()));
    if (ready && ready.value()[1]) {
      auto r = nav.value().receiveFrom(buf.data(), buf.size(), kNoWait);
      if (r) {  // any datagram on the navdata port is a trigger; answer to its source
        client = r.value().source;
        have_client = true;
      }
    }
    if (ready && ready.value()[0]) {
      auto r = at.value().receiveFrom(buf.data(), buf.size(), kNoWait);
      if (r) {
        cmds.clear();
        errors.clear();
        parseAtDatagram(reinterpret_cast<const char*>(buf.data()), r.value().size, cmds, errors);
        at_errors += errors.size();
        for (const auto& e : errors) std::cerr << "codec_selfcheck: AT: " << e.message << "\n";
        for (const auto& c : cmds) {
          ++at_commands;
          if (!seq_filter.accept(c.seq)) continue;
          if (c.type == AtCommandType::Config) {
            if (c.key == "general:navdata_demo") mode = c.value == "TRUE" ? Mode::Demo : Mode::Full;
            ack = true;
          } else if (c.type == AtCommandType::Ctrl && c.ctrl_mode == kCtrlAck) {
            ack = false;
          }
          JsonWriter j;
          j.beginObject().member("kind", "at").member("command", atCommandName(c.type)).member("seq", c.seq);
          if (c.type == AtCommandType::Config) j.member("key", c.key).member("value", c.value);
          log.write(j.endObject().str());
        }
      }
    }
    const auto now = Clock::now();
    if (now < next_send) continue;
    const auto period = std::chrono::microseconds(mode == Mode::Full ? 5000 : 66667);
    next_send = std::max(next_send + period, now - period);
    if (!have_client) continue;
    const double t = std::chrono::duration<double>(now - start).count();
    fillNavdata(packet, ++seq, t);
    std::uint32_t state = static_cast<std::uint32_t>(NavdataState::Flying) |
                          static_cast<std::uint32_t>(NavdataState::NavdataThreadOn) |
                          static_cast<std::uint32_t>(NavdataState::VideoThreadOn);
    std::uint32_t mask = kNavdataFullMask;
    if (mode == Mode::Bootstrap) {
      state = withNavdataState(state, NavdataState::NavdataBootstrap, true);
      mask = kNavdataBootstrapMask;
    } else if (mode == Mode::Demo) {
      state = withNavdataState(state, NavdataState::NavdataDemo, true);
      mask = kNavdataDemoDefaultMask;
    }
    packet.ardrone_state = withNavdataState(state, NavdataState::CommandAck, ack);
    encodeNavdata(packet, mask, wire);
    if (nav.value().sendTo(client, wire)) {
      ++navdata_sent;
      JsonWriter j;
      j.beginObject().member("kind", "navdata").member("sequence", seq).member("size", wire.size());
      j.member("ardrone_state", packet.ardrone_state).member("altitude_mm", packet.demo.altitude);
      j.member("psi_mdeg", packet.demo.psi).member("vx_mm_s", packet.demo.vx).member("time", packet.time.time);
      log.write(j.endObject().str());
    }
  }
  g_stop = true;
  video_thread.join();
  std::cerr << "codec_selfcheck: sent " << navdata_sent << " navdata packets, parsed " << at_commands
            << " AT commands (" << at_errors << " malformed)\n";
  return 0;
}
