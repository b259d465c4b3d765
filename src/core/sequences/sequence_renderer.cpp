#include "ardrone_nav/core/sequences/sequence_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "ardrone_nav/core/sim/camera_renderer.h"
#include "ardrone_nav/core/video/h264_decoder.h"
#include "ardrone_nav/core/video/h264_encoder.h"

namespace ardrone_nav {
namespace core {
namespace sequences {

using evaluation::interpolatePose;

namespace {

std::string stamp(double t) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6f", t);
  return b;
}

}  // namespace

SequenceRenderOptions SequenceRenderOptions::clean() {
  SequenceRenderOptions o;
  o.rolling_shutter = false;
  o.motion_blur = false;
  o.h264_kbit = 0;
  return o;
}

struct SequenceRenderer::Impl {
  Trajectory body;
  SequenceRenderOptions options;
  sim::CameraRendererConfig config;
  std::unique_ptr<sim::CameraRenderer> renderer;
  std::unique_ptr<H264Encoder> encoder;
  std::unique_ptr<H264Decoder> decoder;
  Eigen::Isometry3d body_from_camera = Eigen::Isometry3d::Identity();
  double t0 = 0.0, period = 1.0 / 30.0;
  std::size_t frames = 0;
  std::size_t next = 0;
  std::uint64_t bytes = 0;
  cv::Mat rendered;

  Eigen::Isometry3d camera(double t) const {
    // Clamped to the trajectory's span, which only the blur's 1 ms derivative step at the very ends can leave.
    const double clamped = std::min(std::max(t, body.front().time), body.back().time);
    return interpolatePose(body, clamped).value() * body_from_camera;
  }
};

SequenceRenderer::SequenceRenderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SequenceRenderer::~SequenceRenderer() = default;

Result<std::unique_ptr<SequenceRenderer>, EvaluationError> SequenceRenderer::create(
    const sim::World& world, const Trajectory& body, const SequenceRenderOptions& o) {
  if (body.size() < 2) return EvaluationError{"the trajectory needs at least 2 poses, has " + std::to_string(body.size())};
  if (!(o.fps > 0.0 && o.fps <= 1000.0)) return EvaluationError{"fps " + stamp(o.fps) + " outside (0, 1000]"};
  auto impl = std::make_unique<Impl>();
  impl->body = body;
  impl->options = o;
  impl->config = sim::CameraRendererConfig::ardroneFront();
  impl->config.rolling_shutter = o.rolling_shutter;
  impl->config.motion_blur = o.motion_blur;
  impl->config.seed = o.seed;
  if (o.noise >= 0.0) impl->config.noise_sigma = o.noise;

  // Every row of a frame is rendered at its own time, and motion blur differentiates the trajectory 1 ms either
  // side of a row's time: a frame needs the trajectory over [t - margin, t + margin].
  const double margin = (o.rolling_shutter ? 0.5 * impl->config.readout_time : 0.0) + (o.motion_blur ? 0.0011 : 0.0);
  const double first_possible = body.front().time + margin, last_possible = body.back().time - margin;
  impl->period = 1.0 / o.fps;
  impl->t0 = o.start.value_or(std::ceil(first_possible * o.fps - 1e-9) * impl->period);
  if (impl->t0 < first_possible - 1e-9) {
    return EvaluationError{"start " + stamp(impl->t0) + ": the first frame's rows need the trajectory from " +
                           stamp(impl->t0 - margin) + " s, but it starts at " + stamp(body.front().time) +
                           " s (earliest start " + stamp(first_possible) + ")"};
  }
  if (o.duration) {
    impl->frames = static_cast<std::size_t>(std::ceil(*o.duration * o.fps - 1e-9));
    const double last = impl->t0 + static_cast<double>(impl->frames) * impl->period - impl->period;
    if (impl->frames > 0 && last > last_possible + 1e-9) {
      return EvaluationError{"duration " + stamp(*o.duration) + ": the last frame at " + stamp(last) +
                             " s needs the trajectory up to " + stamp(last + margin) + " s, but it ends at " +
                             stamp(body.back().time) + " s"};
    }
  } else if (impl->t0 <= last_possible + 1e-9) {
    impl->frames = static_cast<std::size_t>(std::floor((last_possible - impl->t0) / impl->period + 1e-9)) + 1;
  }
  if (impl->frames == 0) {
    return EvaluationError{"from " + stamp(impl->t0) + " s to the trajectory's end at " + stamp(body.back().time) +
                           " s there is no room for one frame (" + stamp(2 * margin) + " s with these effects)"};
  }
  try {
    impl->renderer = std::make_unique<sim::CameraRenderer>(world, impl->config);
  } catch (const std::exception& e) {
    return EvaluationError{std::string("renderer: ") + e.what()};
  }
  impl->body_from_camera = impl->renderer->bodyFromCamera();
  if (o.h264_kbit > 0) {
    H264EncoderConfig ec;  // the simulator's: Baseline, superfast, an IDR per second, 640x368
    ec.width = impl->config.intrinsics.width;
    ec.height = impl->config.intrinsics.height;
    ec.fps = o.fps;
    ec.bitrate = static_cast<std::int64_t>(o.h264_kbit) * 1000;
    impl->encoder = std::make_unique<H264Encoder>(ec);
    if (!impl->encoder->ok()) return EvaluationError{"H.264 encoder: " + impl->encoder->initError().message};
    impl->decoder = std::make_unique<H264Decoder>();
    if (!impl->decoder->ok()) return EvaluationError{"H.264 decoder: " + impl->decoder->initError().message};
  }
  return std::unique_ptr<SequenceRenderer>(new SequenceRenderer(std::move(impl)));
}

std::size_t SequenceRenderer::frames() const { return impl_->frames; }
double SequenceRenderer::time(std::size_t k) const { return impl_->t0 + static_cast<double>(k) * impl_->period; }
Eigen::Isometry3d SequenceRenderer::cameraPose(std::size_t k) const { return impl_->camera(time(k)); }
Eigen::Isometry3d SequenceRenderer::cameraPoseAt(double t) const { return impl_->camera(t); }
double SequenceRenderer::readoutTime() const {
  return impl_->options.rolling_shutter ? impl_->config.readout_time : 0.0;
}
std::uint64_t SequenceRenderer::encodedBytes() const { return impl_->bytes; }
const SequenceRenderOptions& SequenceRenderer::options() const { return impl_->options; }

CameraCalibration SequenceRenderer::calibration() const {
  const sim::CameraIntrinsics& k = impl_->config.intrinsics;
  CameraCalibration c;
  c.camera_name = "ardrone_front";
  c.width = k.width;
  c.height = k.height;
  c.fx = k.fx;
  c.fy = k.fy;
  c.cx = k.cx;
  c.cy = k.cy;
  c.distortion_model = "plumb_bob";
  c.distortion = {k.k1, k.k2, k.p1, k.p2, k.k3};
  return c;
}

Result<bool, EvaluationError> SequenceRenderer::render(std::size_t k, cv::Mat& grey) {
  Impl& m = *impl_;
  if (k >= m.frames) return EvaluationError{"frame " + std::to_string(k) + " of " + std::to_string(m.frames)};
  if (m.encoder && k != m.next) {
    return EvaluationError{"frame " + std::to_string(k) + " out of order (the codec needs frame " +
                           std::to_string(m.next) + " next)"};
  }
  m.next = k + 1;
  const double t = time(k);
  const sim::CameraTrajectory camera = [&m](double tt) { return m.camera(tt); };
  if (!m.encoder) {
    m.renderer->renderGrey(camera, t, grey);
    return true;
  }
  m.renderer->renderGrey(camera, t, m.rendered);
  auto frame = m.encoder->encode(m.rendered);
  if (!frame) return EvaluationError{"H.264 encoder, frame " + std::to_string(k) + ": " + frame.error().message};
  m.bytes += frame.value().data.size();
  H264FrameInfo info;
  info.frame_number = static_cast<std::uint32_t>(frame.value().index);
  info.frame_type = frame.value().pave.frame_type;
  info.display_width = static_cast<std::uint16_t>(m.config.intrinsics.width);
  info.display_height = static_cast<std::uint16_t>(m.config.intrinsics.height);
  auto status = m.decoder->decode(frame.value().data.data(), frame.value().data.size(), info);
  if (!status) return EvaluationError{"H.264 decoder, frame " + std::to_string(k) + ": " + status.error().message};
  if (status.value() != H264DecodeStatus::kPicture || !m.decoder->grey(grey)) {
    return EvaluationError{"H.264 decoder, frame " + std::to_string(k) + ": no picture (" +
                           toString(status.value()) + ")"};
  }
  return true;
}

}  // namespace sequences
}  // namespace core
}  // namespace ardrone_nav
