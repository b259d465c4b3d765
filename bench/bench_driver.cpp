// The driver's figures (issue 4), through the real code paths over loopback sockets:
//   BM_DriverNavdataToMessage   a full-mode navdata datagram sent to the driver's socket -> ardrone_nav/Navdata,
//                               sensor_msgs/Imu and nav_msgs/Odometry built and ready to publish, through the
//                               core Driver's navdata thread (budget: median <= 0.3 ms)
//   BM_DriverVideoFrameToImage  one PaVE frame of the 640x360 stream -> the decoded picture in the
//                               sensor_msgs/Image about to be published (budget: median <= 5 ms), mono8 and bgr8
//   BM_DriverCpuPerSecond       CPU time of the driver's threads per second of 200 Hz full-mode navdata plus
//                               30 fps video (budget: 15 % of one core = 150 ms per s)
// Run: bench_driver --benchmark_repetitions=9 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <pthread.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include <boost/make_shared.hpp>
#include <nav_msgs/Odometry.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>

#include "ardrone_nav/Navdata.h"
#include "ardrone_nav/core/driver/driver.h"
#include "ardrone_nav/core/driver/live_link.h"
#include "ardrone_nav/core/driver/video_receiver.h"
#include "ardrone_nav/core/net/socket.h"
#include "ardrone_nav/core/protocol/navdata.h"
#include "ardrone_nav/core/protocol/units.h"
#include "ardrone_nav/core/video/h264_encoder.h"
#include "ardrone_nav/ros/driver_conversions.h"

using namespace ardrone_nav;
using namespace ardrone_nav::core;

namespace {

double threadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}
double processCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

// A full-mode packet with values everywhere (no work skipped on zeros).
std::vector<std::uint8_t> fullPacket(std::uint32_t seq, double drone_time) {
  NavdataPacket p;
  p.sequence = seq;
  p.ardrone_state = 0x0F800001u;
  p.time.time = navdataTimeFromSeconds(drone_time);
  p.demo.ctrl_state = makeNavdataCtrlState(NavdataCtrlState::Hovering);
  p.demo.vbat_flying_percentage = 80;
  p.demo.phi = 1500.f;
  p.demo.theta = -2500.f;
  p.demo.psi = 45000.f;
  p.demo.altitude = 1200;
  p.demo.vx = 300.f;
  p.demo.vy = -120.f;
  p.phys_measures.phys_accs = {20.f, -30.f, -1000.f};
  p.phys_measures.phys_gyros = {1.f, -2.f, 3.f};
  p.magneto.mx = 100;
  p.magneto.my = -50;
  p.magneto.mz = 300;
  p.vision_detect.nb_detected = 1;
  std::vector<std::uint8_t> out;
  encodeNavdata(p, kNavdataFullMask, out);
  return out;
}

// A drone on loopback: navdata and AT sockets, a video listener; it answers the trigger like the firmware.
struct LoopbackDrone {
  UdpSocket at = UdpSocket::bind(Endpoint::loopback(0)).value();
  UdpSocket navdata = UdpSocket::bind(Endpoint::loopback(0)).value();
  TcpListener video = TcpListener::listen(Endpoint::loopback(0)).value();
  DroneEndpoints endpoints() {
    DroneEndpoints e;
    e.address = 0x7f000001u;
    e.at_port = at.localEndpoint().value().port;
    e.navdata_port = navdata.localEndpoint().value().port;
    e.video_port = video.localEndpoint().value().port;
    return e;
  }
  // Waits for the driver's trigger and returns where navdata goes.
  Endpoint waitForClient() {
    std::uint8_t buf[64];
    for (;;) {
      auto got = navdata.receiveFrom(buf, sizeof buf, std::chrono::seconds(5));
      if (got.ok()) return got.value().source;
    }
  }
  // Drains the AT socket (the driver sends every 10 ms).
  void drainAt() {
    std::uint8_t buf[2048];
    while (at.receiveFrom(buf, sizeof buf, kNoWait).ok()) {
    }
  }
};

// The messages DriverOutputs builds for one navdata sample (publishing aside).
struct Messages {
  DeadReckoningState dr;
  void build(const NavdataSample& s) {
    auto navdata = boost::make_shared<Navdata>();
    toNavdataMsg(s, "base_link", *navdata);
    auto imu = boost::make_shared<sensor_msgs::Imu>();
    toImuMsg(s, "base_link", {}, {}, {}, *imu);
    auto odo = boost::make_shared<nav_msgs::Odometry>();
    toOdometryMsg(deadReckonNavdata(dr, deadReckoningInput(*s.packet, s.stamp)), s, "odom", "base_link", *odo);
    benchmark::DoNotOptimize(navdata.get());
    benchmark::DoNotOptimize(imu.get());
    benchmark::DoNotOptimize(odo.get());
  }
};

DriverOptions benchOptions(bool video) {
  DriverOptions o;
  o.configure = false;  // the loopback drone does no handshake; configuration is not on the data path
  o.enable_video = video;
  o.supervisor.expect_video = video;
  o.land_on_shutdown = false;
  return o;
}

// A textured 640x360 scene moving a little each frame, encoded like the drone's stream.
std::vector<std::vector<std::uint8_t>> encodedStream(int frames) {
  H264EncoderConfig c;
  c.gop = 30;
  H264Encoder encoder(c);
  PaveWriter writer;
  cv::Mat texture(720, 1280, CV_8UC1);
  cv::randu(texture, 0, 255);
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 3.0);
  std::vector<std::vector<std::uint8_t>> out;
  for (int i = 0; i < frames; ++i) {
    cv::Mat image = texture(cv::Rect(100 + 3 * i, 100 + i, 640, 360)).clone();
    std::vector<std::uint8_t> bytes;
    encoder.encodeToPave(image, static_cast<std::uint32_t>(1000 + 33 * i), writer, bytes);
    out.push_back(std::move(bytes));
  }
  return out;
}

}  // namespace

// ---- navdata: socket -> driver's navdata thread -> the ROS messages ------------------------------------------

static void BM_DriverNavdataToMessage(benchmark::State& state) {
  LoopbackDrone drone;
  auto link = LiveLink::open(drone.endpoints(), [] { return steadyNow(); });
  if (!link.ok()) {
    state.SkipWithError(link.error().message.c_str());
    return;
  }
  Driver driver(std::move(link).value(), benchOptions(false), [] { return steadyNow(); });
  std::mutex m;
  std::condition_variable cv;
  std::uint32_t done_seq = 0;
  double done_time = 0.0;
  Messages messages;
  driver.setNavdataSink([&](const NavdataSample& s) {
    messages.build(s);
    const double t = steadyNow();
    std::lock_guard<std::mutex> lock(m);
    done_seq = s.packet->sequence;
    done_time = t;
    cv.notify_one();
  });
  driver.start();
  const Endpoint client = drone.waitForClient();
  std::uint32_t seq = 0;
  for (auto _ : state) {
    ++seq;
    const auto bytes = fullPacket(seq, 100.0 + seq * 0.005);
    const double sent = steadyNow();
    drone.navdata.sendTo(client, bytes);
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return done_seq == seq; });
    state.SetIterationTime(done_time - sent);
    lock.unlock();
    if (seq % 64 == 0) drone.drainAt();
  }
  driver.stop();
}
BENCHMARK(BM_DriverNavdataToMessage)->UseManualTime()->Unit(benchmark::kMicrosecond)->Iterations(2000);

// ---- video: PaVE bytes -> decoded picture in the Image about to be published ---------------------------------

static void videoFrameToImage(benchmark::State& state, VideoPixelFormat format) {
  static const auto stream = encodedStream(60);
  VideoReceiverOptions o;
  o.format = format;
  ClockMapping mapping;
  mapping.valid = true;
  VideoReceiver receiver(o, Endpoint::loopback(5555), [&] { return mapping; });
  sensor_msgs::ImagePtr pending;
  std::uint64_t delivered = 0;
  receiver.setAllocator([&](int w, int h, int type) {
    pending = boost::make_shared<sensor_msgs::Image>();
    const int channels = type == CV_8UC3 ? 3 : 1;
    pending->width = w;
    pending->height = h;
    pending->step = w * channels;
    pending->encoding = channels == 3 ? "bgr8" : "mono8";
    pending->data.resize(static_cast<std::size_t>(pending->step) * h);
    return cv::Mat(h, w, type, pending->data.data(), pending->step);
  });
  receiver.setSink([&](const VideoFrameInfo&, const cv::Mat&) { ++delivered; });
  // Warm up into the stream (the first IDR).
  for (const auto& f : stream) receiver.feed(f.data(), f.size(), Endpoint::loopback(5555), 1.0);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& f = stream[i++ % stream.size()];
    receiver.feed(f.data(), f.size(), Endpoint::loopback(5555), 1.0);
    benchmark::DoNotOptimize(pending.get());
  }
  state.counters["delivered_fraction"] =
      static_cast<double>(delivered) / static_cast<double>(state.iterations() + stream.size());
}

static void BM_DriverVideoFrameToImage(benchmark::State& state) { videoFrameToImage(state, VideoPixelFormat::Mono8); }
BENCHMARK(BM_DriverVideoFrameToImage)->Unit(benchmark::kMillisecond)->MinTime(2.0);
static void BM_DriverVideoFrameToImageBgr(benchmark::State& state) { videoFrameToImage(state, VideoPixelFormat::Bgr8); }
BENCHMARK(BM_DriverVideoFrameToImageBgr)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// ---- CPU: 200 Hz navdata + 30 fps video through the whole driver for one second -------------------------------

static void BM_DriverCpuPerSecond(benchmark::State& state) {
  static const auto stream = encodedStream(90);
  for (auto _ : state) {
    LoopbackDrone drone;
    auto link = LiveLink::open(drone.endpoints(), [] { return steadyNow(); });
    if (!link.ok()) {
      state.SkipWithError(link.error().message.c_str());
      return;
    }
    Driver driver(std::move(link).value(), benchOptions(true), [] { return steadyNow(); });
    Messages messages;
    std::atomic<std::uint64_t> navdata{0}, frames{0};
    sensor_msgs::ImagePtr pending;
    driver.setNavdataSink([&](const NavdataSample& s) {
      messages.build(s);
      ++navdata;
    });
    driver.setVideoAllocator([&](int w, int h, int type) {
      pending = boost::make_shared<sensor_msgs::Image>();
      pending->data.resize(static_cast<std::size_t>(w) * h * (type == CV_8UC3 ? 3 : 1));
      return cv::Mat(h, w, type, pending->data.data());
    });
    driver.setVideoSink([&](const VideoFrameInfo&, const cv::Mat&) { ++frames; });
    driver.start();
    const Endpoint client = drone.waitForClient();
    auto video = drone.video.accept(std::chrono::seconds(5));
    if (!video.ok()) {
      state.SkipWithError("the driver did not connect its video");
      return;
    }
    // The drone's side runs on this thread; its CPU is subtracted from the process's.
    const double wall0 = steadyNow();
    const double cpu0 = processCpuSeconds(), mine0 = threadCpuSeconds();
    std::uint32_t seq = 0;
    std::size_t frame = 0;
    double next_navdata = wall0, next_frame = wall0;
    const double duration = 1.0;
    while (steadyNow() < wall0 + duration) {
      const double now = steadyNow();
      if (now >= next_navdata) {
        ++seq;
        drone.navdata.sendTo(client, fullPacket(seq, 100.0 + seq * 0.005));
        next_navdata += 0.005;
      }
      if (now >= next_frame) {
        const auto& f = stream[frame++ % stream.size()];
        video.value().writeAll(f.data(), f.size(), std::chrono::seconds(1));
        next_frame += 1.0 / 30.0;
      }
      drone.drainAt();
      std::this_thread::sleep_until(std::chrono::steady_clock::time_point(std::chrono::duration_cast<
          std::chrono::steady_clock::duration>(std::chrono::duration<double>(std::min(next_navdata, next_frame)))));
    }
    const double wall = steadyNow() - wall0;
    const double driver_cpu = (processCpuSeconds() - cpu0) - (threadCpuSeconds() - mine0);
    state.SetIterationTime(driver_cpu / wall);  // CPU seconds per second of stream
    state.counters["cpu_percent_of_one_core"] = 100.0 * driver_cpu / wall;
    state.counters["navdata_hz"] = static_cast<double>(navdata.load()) / wall;
    state.counters["video_fps"] = static_cast<double>(frames.load()) / wall;
    driver.stop();
  }
}
BENCHMARK(BM_DriverCpuPerSecond)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);

BENCHMARK_MAIN();
