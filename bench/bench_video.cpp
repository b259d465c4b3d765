// Video budgets: H.264 decode of a 640x360 frame to grey and to BGR (median <= 3 ms), encode of a 640x360 frame
// (median <= 5 ms), PaVE reassembly throughput. Natural images (opencv-doc), a slowly panning camera, the drone's
// stream settings; one thread, as on the ground station's video thread.
//
// Besides Google Benchmark's mean per iteration, each benchmark reports the per-frame distribution as counters
// (median_ms, p95_ms, max_ms) and its budget_ms, so that scripts/bench can check the budgets on the median.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <libavutil/log.h>
}

#include "ardrone_nav/core/video/h264_decoder.h"
#include "ardrone_nav/core/video/h264_encoder.h"
#include "ardrone_nav/core/video/pave.h"

namespace {

using namespace ardrone_nav::core;  // NOLINT: a benchmark program, not a header

constexpr const char* kImagePath = "/usr/share/doc/opencv-doc/examples/data/leuvenA.jpg";
constexpr const char* kImagePackage = "opencv-doc";
constexpr int kFrames = 60;  // two GOPs at 30 fps: IDR and P frames in their stream proportions

/// The test sequence: a camera panning 0.7/0.3 pixel per frame and zooming 0.1 % per frame over a photo.
struct Sequence {
  std::vector<cv::Mat> bgr;
  std::vector<cv::Mat> grey;
  std::vector<H264EncodedFrame> encoded;  // from the grey frames, drone settings
  std::vector<std::uint8_t> pave_stream;
  std::string error;
};

const Sequence& sequence() {
  static const Sequence seq = [] {
    av_log_set_level(AV_LOG_ERROR);
    Sequence s;
    const cv::Mat image = cv::imread(kImagePath, cv::IMREAD_COLOR);
    if (image.empty()) {
      s.error = std::string("missing test image ") + kImagePath + ": install the Debian package " + kImagePackage;
      return s;
    }
    const double scale = std::max((640 + 0.7 * kFrames + 8) / image.cols, (360 + 0.3 * kFrames + 40.0) / image.rows);
    cv::Mat big;
    cv::resize(image, big, cv::Size(), scale, scale, scale < 1.0 ? cv::INTER_AREA : cv::INTER_CUBIC);
    for (int i = 0; i < kFrames; ++i) {
      const double zoom = 1.0 + 0.001 * i;
      const cv::Mat to_source =
          (cv::Mat_<double>(2, 3) << 1.0 / zoom, 0, 0.7 * i + 4, 0, 1.0 / zoom, 0.3 * i + (big.rows - 360) / 4.0);
      cv::Mat frame, grey;
      cv::warpAffine(big, frame, to_source, cv::Size(640, 360), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                     cv::BORDER_REFLECT);
      cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
      s.bgr.push_back(frame);
      s.grey.push_back(grey);
    }
    H264EncoderConfig config;
    config.bitrate = 1500000;
    H264Encoder encoder(config);
    if (!encoder.ok()) {
      s.error = encoder.initError().message;
      return s;
    }
    PaveWriter writer;
    for (int i = 0; i < kFrames; ++i) {
      auto f = encoder.encode(s.grey[i]);
      if (!f.ok()) {
        s.error = f.error().message;
        return s;
      }
      f.value().pave.timestamp_ms = static_cast<std::uint32_t>(i * 33);
      writer.write(f.value().pave, f.value().data.data(), f.value().data.size(), s.pave_stream);
      s.encoded.push_back(std::move(f.value()));
    }
    return s;
  }();
  return seq;
}

/// Per-iteration times, reported as distribution counters.
class FrameTimes {
 public:
  void add(std::chrono::steady_clock::duration d) { ms_.push_back(std::chrono::duration<double, std::milli>(d).count()); }
  void report(benchmark::State& state, double budget_ms) {
    if (ms_.empty()) return;
    std::sort(ms_.begin(), ms_.end());
    state.counters["median_ms"] = ms_[ms_.size() / 2];
    state.counters["p95_ms"] = ms_[std::min(ms_.size() - 1, ms_.size() * 95 / 100)];
    state.counters["max_ms"] = ms_.back();
    state.counters["budget_ms"] = budget_ms;
  }

 private:
  std::vector<double> ms_;
};

enum class Output { kNone, kGrey, kBgr };

void decodeBenchmark(benchmark::State& state, Output output) {
  const Sequence& seq = sequence();
  if (!seq.error.empty()) {
    state.SkipWithError(seq.error.c_str());
    return;
  }
  H264Decoder decoder;
  if (!decoder.ok()) {
    state.SkipWithError(decoder.initError().message.c_str());
    return;
  }
  cv::Mat out;
  FrameTimes times;
  std::uint32_t frame_number = 0;
  std::size_t bytes = 0;
  for (auto _ : state) {
    // Loops over the two GOPs; frame 0 is an IDR, so the wrap is a clean restart, not a gap.
    const H264EncodedFrame& f = seq.encoded[frame_number % seq.encoded.size()];
    const auto start = std::chrono::steady_clock::now();
    auto r = decoder.decode(f.data.data(), f.data.size(),
                            {frame_number, f.pave.frame_type, f.pave.display_width, f.pave.display_height});
    bool converted = true;
    if (output == Output::kGrey) converted = decoder.grey(out);
    if (output == Output::kBgr) converted = decoder.bgr(out);
    times.add(std::chrono::steady_clock::now() - start);
    if (!r.ok() || r.value() != H264DecodeStatus::kPicture || !converted) {
      state.SkipWithError("decode failed");
      return;
    }
    benchmark::DoNotOptimize(out.data);
    bytes += f.data.size();
    ++frame_number;
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
  state.SetItemsProcessed(state.iterations());
  times.report(state, 3.0);
}

void BM_H264DecodeGrey(benchmark::State& state) { decodeBenchmark(state, Output::kGrey); }
void BM_H264DecodeBgr(benchmark::State& state) { decodeBenchmark(state, Output::kBgr); }
void BM_H264DecodeNoOutput(benchmark::State& state) { decodeBenchmark(state, Output::kNone); }

void encodeBenchmark(benchmark::State& state, bool bgr) {
  const Sequence& seq = sequence();
  if (!seq.error.empty()) {
    state.SkipWithError(seq.error.c_str());
    return;
  }
  H264EncoderConfig config;
  config.bitrate = 1500000;
  H264Encoder encoder(config);
  if (!encoder.ok()) {
    state.SkipWithError(encoder.initError().message.c_str());
    return;
  }
  FrameTimes times;
  std::size_t i = 0;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const cv::Mat& image = bgr ? seq.bgr[i % seq.bgr.size()] : seq.grey[i % seq.grey.size()];
    const auto start = std::chrono::steady_clock::now();
    auto f = encoder.encode(image);
    times.add(std::chrono::steady_clock::now() - start);
    if (!f.ok()) {
      state.SkipWithError(f.error().message.c_str());
      return;
    }
    bytes += f.value().data.size();
    ++i;
  }
  state.counters["kbit_per_s_at_30fps"] =
      state.iterations() > 0 ? static_cast<double>(bytes) * 8.0 * 30.0 / static_cast<double>(state.iterations()) / 1000.0
                             : 0.0;
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(config.preset);
  times.report(state, 5.0);
}

void BM_H264EncodeGrey(benchmark::State& state) { encodeBenchmark(state, false); }
void BM_H264EncodeBgr(benchmark::State& state) { encodeBenchmark(state, true); }

/// PaVE reassembly of the encoded stream fed in chunks of state.range(0) bytes (1460: one TCP segment).
void BM_PaveReader(benchmark::State& state) {
  const Sequence& seq = sequence();
  if (!seq.error.empty()) {
    state.SkipWithError(seq.error.c_str());
    return;
  }
  const std::size_t chunk = static_cast<std::size_t>(state.range(0));
  const std::vector<std::uint8_t>& stream = seq.pave_stream;
  PaveReader reader;
  PaveFrame frame;
  std::size_t frames = 0;
  for (auto _ : state) {
    for (std::size_t at = 0; at < stream.size(); at += chunk) {
      reader.feed(stream.data() + at, std::min(chunk, stream.size() - at));
      while (reader.nextFrame(frame)) {
        benchmark::DoNotOptimize(frame.payload.data());
        ++frames;
      }
    }
  }
  if (frames != static_cast<std::size_t>(state.iterations()) * seq.encoded.size()) {
    state.SkipWithError("PaVE reader lost frames");
    return;
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * stream.size()));
  state.SetItemsProcessed(static_cast<std::int64_t>(frames));
}

BENCHMARK(BM_H264DecodeGrey)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_H264DecodeBgr)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_H264DecodeNoOutput)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_H264EncodeGrey)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_H264EncodeBgr)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_PaveReader)->Arg(1460)->Arg(65536)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
