// Writes valid inputs for each fuzz target, made by the core's own encoders and writers, into DIR/<target>/.
// Usage: make_fuzz_seeds DIR
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "ardrone_nav/core/evaluation/camera_yaml.h"
#include "ardrone_nav/core/evaluation/tum.h"
#include "ardrone_nav/core/net/packet_builder.h"
#include "ardrone_nav/core/net/pcap_writer.h"
#include "ardrone_nav/core/protocol/at_commands.h"
#include "ardrone_nav/core/protocol/navdata.h"
#include "ardrone_nav/core/tracking/map_io.h"
#include "ardrone_nav/core/tracking/se3.h"
#include "ardrone_nav/core/video/pave.h"

using namespace ardrone_nav::core;

namespace {

void write(const std::string& dir, const std::string& name, const std::vector<std::uint8_t>& bytes) {
  ::mkdir(dir.c_str(), 0755);
  std::ofstream(dir + "/" + name, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                          static_cast<std::streamsize>(bytes.size()));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_seeds DIR\n");
    return 2;
  }
  const std::string root = argv[1];
  ::mkdir(root.c_str(), 0755);

  // navdata: bootstrap, demo and full packets with non-trivial values.
  NavdataPacket p;
  p.sequence = 7;
  p.ardrone_state = 0x4f800c10u;
  p.demo.altitude = 1234;
  p.demo.psi = -91000.f;
  p.demo.vx = 321.f;
  p.time.time = (12u << 21) | 345678u;
  std::vector<std::uint8_t> bytes;
  encodeNavdata(p, kNavdataBootstrapMask, bytes);
  write(root + "/fuzz_navdata", "bootstrap", bytes);
  encodeNavdata(p, kNavdataDemoDefaultMask, bytes);
  write(root + "/fuzz_navdata", "demo", bytes);
  encodeNavdata(p, kNavdataFullMask, bytes);
  write(root + "/fuzz_navdata", "full", bytes);

  // PaVE: a stream of three frames, 64- and 68-byte headers, preceded by the chunking seed byte.
  std::vector<std::uint8_t> stream{0x5a};
  for (std::uint16_t header_size : {std::uint16_t{64}, std::uint16_t{68}}) {
    PaveWriterConfig cfg;
    cfg.header_size = header_size;
    PaveWriter writer(cfg);
    for (int i = 0; i < 2; ++i) {
      PaveFrameInfo info;
      info.frame_type = i == 0 ? PaveFrameType::kIdr : PaveFrameType::kP;
      std::vector<std::uint8_t> payload(100 + 37 * i, static_cast<std::uint8_t>(i));
      std::vector<std::uint8_t> frame;
      if (writer.write(info, payload.data(), payload.size(), frame)) stream.insert(stream.end(), frame.begin(), frame.end());
    }
  }
  write(root + "/fuzz_pave", "stream", stream);

  // AT: what a driver sends.
  AtEncoder enc;
  enc.configIds("ad1efdac", "992f7f4f", "510acf97");
  enc.config("general:navdata_demo", "FALSE");
  enc.ctrl(kCtrlAck);
  enc.takeoff();
  enc.pcmd(kPcmdProgressive, -0.8f, 0.5f, -0.5f, 0.25f);
  enc.pcmdMag(kPcmdProgressive, 0.1f, 0.2f, 0.3f, 0.4f, 0.5f, 0.6f);
  enc.comwdg();
  enc.calib(0);
  const auto dg = enc.datagram(0);
  write(root + "/fuzz_at", "driver", std::vector<std::uint8_t>(dg.begin(), dg.end()));

  // pcap: a full-mode navdata datagram in two IPv4 fragments (out of order) and the start of a video stream.
  const Endpoint drone_nav(0xc0a80101u, 5554), laptop(0xc0a80102u, 40000), drone_video(0xc0a80101u, 5555);
  std::vector<std::uint8_t> full;
  encodeNavdata(p, kNavdataFullMask, full);
  Ipv4HeaderFields ip;
  ip.source = drone_nav.address;
  ip.destination = laptop.address;
  ip.identification = 77;
  auto fragments = fragmentIpv4(ip, buildUdp(drone_nav, laptop, full.data(), full.size()));
  PcapWriter capture = PcapWriter::inMemory(LinkType::kEthernet);
  for (auto it = fragments.rbegin(); it != fragments.rend(); ++it) capture.writeIpv4(1.0, *it);
  Ipv4HeaderFields tcp_ip = ip;
  tcp_ip.protocol = kIpProtocolTcp;
  const std::vector<std::uint8_t> video(stream.begin() + 1, stream.end());
  capture.writeIpv4(1.1, buildIpv4(tcp_ip, buildTcp(drone_video, laptop, 1000, 1, kTcpSyn, nullptr, 0)));
  capture.writeIpv4(1.2, buildIpv4(tcp_ip, buildTcp(drone_video, laptop, 1001, 1, kTcpAck, video.data(),
                                                    std::min<std::size_t>(video.size(), 1400))));
  write(root + "/fuzz_pcap", "navdata_video", capture.bytes());

  // net frames: link type Ethernet (index 2), then {time step, uint16 LE length, frame} records.
  std::vector<std::uint8_t> frames{2};
  for (const auto& f : fragments) {
    const auto framed = wrapLinkLayer(LinkType::kEthernet, f);
    frames.push_back(1);
    frames.push_back(static_cast<std::uint8_t>(framed.size() & 0xff));
    frames.push_back(static_cast<std::uint8_t>(framed.size() >> 8));
    frames.insert(frames.end(), framed.begin(), framed.end());
  }
  write(root + "/fuzz_net_frames", "fragments", frames);

  // evaluation text: a TUM trajectory, an image list, the front camera's calibration.
  evaluation::Trajectory trajectory(3);
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    trajectory[i].time = 10.0 + 0.01 * static_cast<double>(i);
    trajectory[i].pose.translation() = Eigen::Vector3d(0.1 * i, -0.2, 1.0);
    trajectory[i].pose.linear() = Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d(0.2, 0.1, 1).normalized()).toRotationMatrix();
  }
  const auto text = [](const std::string& s) { return std::vector<std::uint8_t>(s.begin(), s.end()); };
  write(root + "/fuzz_evaluation_text", "trajectory", text(evaluation::formatTum(trajectory, "timestamp tx ty tz qx qy qz qw")));
  write(root + "/fuzz_evaluation_text", "rgb_txt", text("# timestamp filename\n10.000000 rgb/10.000000.png\n"
                                                        "10.033333\trgb/10.033333.png\n"));
  evaluation::CameraCalibration camera;
  camera.camera_name = "ardrone_front";
  camera.width = 640;
  camera.height = 360;
  camera.fx = camera.fy = 570.0;
  camera.cx = 320.0;
  camera.cy = 180.0;
  camera.distortion = {-0.52, 0.27, 0.0, 0.0, 0.0};
  write(root + "/fuzz_evaluation_text", "camera_yaml", text(evaluation::formatCameraYaml(camera)));

  // map file: two keyframes of a 24x16 camera (small images keep the inputs short), four points measured in both,
  // one on two levels; and an empty map.
  {
    using namespace tracking;
    CameraParameters c;
    c.width = 24;
    c.height = 16;
    c.fx = c.fy = 22.0;
    c.cx = 11.5;
    c.cy = 7.5;
    c.k1 = -0.1;
    c.p1 = 1e-3;
    const Camera cam(c);
    Map map;
    for (int k = 0; k < 2; ++k) {
      auto kf = std::make_unique<KeyFrame>();
      kf->id = k;
      kf->fixed = k == 0;
      kf->camera_from_world = expSE3((Vector6d() << -0.2 * k, 0.01, 0.0, 0.0, 0.05 * k, 0.0).finished());
      kf->velocity << 0.1 * k, 0.0, 0.0, 0.0, 0.2, 0.0;
      cv::Mat image(c.height, c.width, CV_8UC1);
      for (int y = 0; y < c.height; ++y)
        for (int x = 0; x < c.width; ++x)
          image.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>((x * 37 + y * 91 + k * 11) & 0xff);
      kf->frame = Frame::create(image, 3.0 + 0.5 * k);
      map.keyframes.push_back(std::move(kf));
    }
    map.next_keyframe_id = 2;
    for (int i = 0; i < 4; ++i) {
      MapPoint p;
      p.id = i;
      p.position = Eigen::Vector3d(0.2 * i - 0.3, 0.1, 2.0 + 0.1 * i);
      p.normal = Eigen::Vector3d(0.0, 0.0, -1.0);
      p.source_keyframe = i % 2;
      p.source_level = i == 3 ? 1 : 0;
      p.source_pixel = Eigen::Vector2d(4.0 + 4 * i, 8.0);
      p.searched = 10 + i;
      p.found = 7 + i;
      map.points.emplace(i, p);
      for (auto& kf : map.keyframes) {
        Measurement m;
        m.point = i;
        m.pixel = Eigen::Vector2d(4.25 + 4 * i + kf->id, 8.5 - 0.25 * i);
        m.normalised = cam.pixelToNormalised(m.pixel);
        m.level = i == 3 ? 1 : 0;
        map.addMeasurement(*kf, m);
      }
    }
    map.next_point_id = 4;
    write(root + "/fuzz_map_file", "two_keyframes", encodeMap(map, c));
    write(root + "/fuzz_map_file", "empty", encodeMap(Map{}, c));
  }
  return 0;
}
