// H.264 encoder and decoder: quality on natural images, the drone-like stream structure, and the decoder's
// refusal to show anything it cannot decode cleanly (before the first IDR, after a gap, after an error, garbage).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <random>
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

namespace ardrone_nav {
namespace core {
namespace {

// libavcodec reports every concealed macroblock of the garbage tests on stderr; the results say what matters.
const bool kQuietLibav = [] {
  av_log_set_level(AV_LOG_FATAL);
  return true;
}();

struct TestImage {
  const char* path;
  const char* package;  // the Debian package that ships it
};

const TestImage kPhotos[] = {
    {"/usr/share/doc/opencv-doc/examples/data/graf1.png", "opencv-doc"},
    {"/usr/share/doc/opencv-doc/examples/data/leuvenA.jpg", "opencv-doc"},
    {"/usr/share/doc/opencv-doc/examples/data/building.jpg", "opencv-doc"},
    {"/usr/share/doc/opencv-doc/examples/data/home.jpg", "opencv-doc"},
};
const TestImage kKlimt{"/usr/share/visp-images-data/ViSP-images/Klimt/Klimt.ppm", "visp-images-data"};

constexpr int kWidth = 640;
constexpr int kHeight = 360;
constexpr std::int64_t kBitrate = 1500000;

/// Loads a test photo; a missing file fails the test (never skips it) and names the package to install.
::testing::AssertionResult loadImage(const TestImage& image, cv::Mat& bgr) {
  bgr = cv::imread(image.path, cv::IMREAD_COLOR);
  if (bgr.empty()) {
    return ::testing::AssertionFailure() << "test image " << image.path << " is missing or unreadable: install the "
                                         << "Debian package " << image.package << " (scripts/setup does)";
  }
  return ::testing::AssertionSuccess();
}

/// A camera slowly panning (0.7 and 0.3 pixel per frame) and zooming in (0.1 % per frame) over the image, with
/// sub-pixel motion like a real camera: the P frames have real work to do. Same type as @p image.
std::vector<cv::Mat> panningSequence(const cv::Mat& image, int frames) {
  const double scale = std::max((kWidth + 0.7 * frames + 8) / image.cols, (kHeight + 0.3 * frames + 40.0) / image.rows);
  cv::Mat big;
  cv::resize(image, big, cv::Size(), scale, scale, scale < 1.0 ? cv::INTER_AREA : cv::INTER_CUBIC);
  std::vector<cv::Mat> out;
  for (int i = 0; i < frames; ++i) {
    const double zoom = 1.0 + 0.001 * i;
    const cv::Mat to_source =
        (cv::Mat_<double>(2, 3) << 1.0 / zoom, 0, 0.7 * i + 4, 0, 1.0 / zoom, 0.3 * i + (big.rows - kHeight) / 4.0);
    cv::Mat frame;
    cv::warpAffine(big, frame, to_source, cv::Size(kWidth, kHeight), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                   cv::BORDER_REFLECT);
    out.push_back(frame);
  }
  return out;
}

std::vector<cv::Mat> toGrey(const std::vector<cv::Mat>& bgr) {
  std::vector<cv::Mat> grey;
  for (const cv::Mat& m : bgr) {
    cv::Mat g;
    cv::cvtColor(m, g, cv::COLOR_BGR2GRAY);
    grey.push_back(g);
  }
  return grey;
}

/// Encodes @p frames, carries them over a PaVE stream cut into TCP-sized chunks and decodes them.
struct RoundTrip {
  std::vector<double> psnr;  // per frame, luma or BGR
  std::size_t bytes = 0;     // H.264 payload bytes
  std::vector<PaveFrame> pave_frames;
};

RoundTrip roundTrip(const std::vector<cv::Mat>& frames, const H264EncoderConfig& config, bool bgr_output) {
  RoundTrip result;
  H264Encoder encoder(config);
  EXPECT_TRUE(encoder.ok()) << encoder.initError().message;
  PaveWriter writer;
  std::vector<std::uint8_t> stream;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    auto header = encoder.encodeToPave(frames[i], static_cast<std::uint32_t>(i * 33), writer, stream);
    EXPECT_TRUE(header.ok()) << (header.ok() ? "" : header.error().message);
    if (header.ok()) result.bytes += header.value().payload_size;
  }
  PaveReader reader;
  for (std::size_t at = 0; at < stream.size(); at += 1460) {
    reader.feed(stream.data() + at, std::min<std::size_t>(1460, stream.size() - at));
  }
  reader.finish();
  H264Decoder decoder;
  EXPECT_TRUE(decoder.ok()) << decoder.initError().message;
  PaveFrame frame;
  std::size_t i = 0;
  while (reader.nextFrame(frame)) {
    auto status = decoder.decode(frame);
    EXPECT_TRUE(status.ok()) << "frame " << i << ": " << (status.ok() ? "" : status.error().message);
    EXPECT_TRUE(status.ok() && status.value() == H264DecodeStatus::kPicture) << "frame " << i;
    cv::Mat out;
    if (bgr_output) {
      EXPECT_TRUE(decoder.bgr(out));
      EXPECT_EQ(out.type(), CV_8UC3);
    } else {
      EXPECT_TRUE(decoder.grey(out));
      EXPECT_EQ(out.type(), CV_8UC1);
    }
    EXPECT_EQ(out.cols, kWidth);
    EXPECT_EQ(out.rows, kHeight);
    result.psnr.push_back(out.size() == frames[i].size() ? cv::PSNR(out, frames[i]) : 0.0);
    result.pave_frames.push_back(std::move(frame));
    frame = PaveFrame{};
    ++i;
  }
  EXPECT_EQ(i, frames.size());
  return result;
}

/// Checks PSNR per frame after the first @p settle frames (rate control starts blind) and reports the figures.
void expectPsnrAbove(const RoundTrip& r, double min_db, const std::string& name, int settle = 5) {
  double worst = 1e9, sum = 0;
  int n = 0;
  for (std::size_t i = settle; i < r.psnr.size(); ++i) {
    EXPECT_GT(r.psnr[i], min_db) << name << " frame " << i;
    worst = std::min(worst, r.psnr[i]);
    sum += r.psnr[i];
    ++n;
  }
  const double kbps = r.bytes * 8.0 / (r.psnr.size() / 30.0) / 1000.0;
  std::printf("[   PSNR   ] %-14s min %.2f dB, mean %.2f dB (frames %d-%zu), first frame %.2f dB, %.0f kbit/s\n",
              name.c_str(), worst, sum / n, settle, r.psnr.size() - 1, r.psnr.empty() ? 0.0 : r.psnr[0], kbps);
  ::testing::Test::RecordProperty(name + "_psnr_min_db", std::to_string(worst));
  ::testing::Test::RecordProperty(name + "_psnr_mean_db", std::to_string(sum / n));
}

std::string baseName(const char* path) {
  const std::string s(path);
  return s.substr(s.find_last_of('/') + 1);
}

H264EncoderConfig defaultConfig() {
  H264EncoderConfig config;
  config.bitrate = kBitrate;
  return config;
}

TEST(H264RoundTrip, NaturalPhotosAbove35dBAt1500kbps) {
  for (const TestImage& image : kPhotos) {
    cv::Mat bgr;
    ASSERT_TRUE(loadImage(image, bgr));
    const auto frames = toGrey(panningSequence(bgr, 60));
    const RoundTrip r = roundTrip(frames, defaultConfig(), false);
    expectPsnrAbove(r, 35.0, baseName(image.path));
    // The rate control holds the budget over two seconds (the first IDR is paid for without history).
    EXPECT_LT(r.bytes * 8.0 / 2.0, 1.35 * kBitrate) << image.path;
  }
}

TEST(H264RoundTrip, DenseTextureKlimt) {
  // Klimt's painting is gold ornament at the pixel scale, upscaled to cover the pan: the hardest content here.
  // At 1.5 Mbit/s it measures about 33.5 dB; the bar guards against regressions, the photos above hold 35 dB.
  cv::Mat bgr;
  ASSERT_TRUE(loadImage(kKlimt, bgr));
  const auto frames = toGrey(panningSequence(bgr, 60));
  const RoundTrip r = roundTrip(frames, defaultConfig(), false);
  expectPsnrAbove(r, 32.0, "Klimt.ppm");
  // Twice the bitrate brings it over 35 dB.
  H264EncoderConfig config = defaultConfig();
  config.bitrate = 3000000;
  expectPsnrAbove(roundTrip(frames, config, false), 35.0, "Klimt@3Mbps");
}

TEST(H264RoundTrip, BgrInBgrOut) {
  cv::Mat bgr;
  ASSERT_TRUE(loadImage(kPhotos[1], bgr));
  const auto frames = panningSequence(bgr, 40);
  const RoundTrip r = roundTrip(frames, defaultConfig(), true);
  // 4:2:0 chroma halves colour resolution: BGR PSNR sits below luma PSNR.
  expectPsnrAbove(r, 30.0, "leuvenA-BGR");
}

// ---------------------------------------------------------------------------------------------------------------
// Stream structure

std::vector<H264EncodedFrame> encodeSequence(const std::vector<cv::Mat>& frames, H264EncoderConfig config) {
  H264Encoder encoder(config);
  EXPECT_TRUE(encoder.ok()) << encoder.initError().message;
  std::vector<H264EncodedFrame> out;
  for (const cv::Mat& f : frames) {
    auto r = encoder.encode(f);
    EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
    if (r.ok()) out.push_back(std::move(r.value()));
  }
  return out;
}

const std::vector<cv::Mat>& greySequence() {
  static const std::vector<cv::Mat> frames = [] {
    cv::Mat bgr = cv::imread(kPhotos[2].path, cv::IMREAD_COLOR);
    if (bgr.empty()) return std::vector<cv::Mat>{};
    return toGrey(panningSequence(bgr, 90));
  }();
  return frames;
}

/// The NAL types of an Annex-B access unit, in order.
std::vector<int> nalTypes(const std::vector<std::uint8_t>& au) {
  std::vector<int> types;
  for (std::size_t i = 0; i + 3 < au.size(); ++i) {
    if (au[i] == 0 && au[i + 1] == 0 && au[i + 2] == 1) types.push_back(au[i + 3] & 0x1F);
  }
  return types;
}

#define REQUIRE_SEQUENCE()                                                              \
  do {                                                                                  \
    cv::Mat probe;                                                                      \
    ASSERT_TRUE(loadImage(kPhotos[2], probe));                                          \
    ASSERT_EQ(greySequence().size(), 90u);                                              \
  } while (0)

TEST(H264Stream, OneSlicePerFrameParameterSetsBeforeEachIdrAndAnIdrPerGop) {
  REQUIRE_SEQUENCE();
  const auto encoded = encodeSequence(greySequence(), defaultConfig());  // 30 fps: GOP 30
  ASSERT_EQ(encoded.size(), 90u);
  for (std::size_t i = 0; i < encoded.size(); ++i) {
    const H264EncodedFrame& f = encoded[i];
    const bool idr = i % 30 == 0;
    const H264AccessUnitInfo au = scanAccessUnit(f.data.data(), f.data.size());
    EXPECT_EQ(au.slice_count, 1) << "frame " << i;
    EXPECT_EQ(f.pave.frame_type, idr ? PaveFrameType::kIdr : PaveFrameType::kP) << "frame " << i;
    EXPECT_EQ(au.has_idr_slice, idr) << "frame " << i;
    EXPECT_EQ(f.index, static_cast<std::int64_t>(i));
    const std::vector<int> types = nalTypes(f.data);
    if (idr) {
      // Exactly SPS, PPS, IDR slice like the drone; header1/header2 locate the parameter sets.
      ASSERT_EQ(types, (std::vector<int>{7, 8, 5})) << "frame " << i;
      ASSERT_GT(f.pave.header1_size, 4);
      ASSERT_GT(f.pave.header2_size, 4);
      EXPECT_EQ(f.pave.header1_size, au.sps_size);
      EXPECT_EQ(f.pave.header2_size, au.pps_size);
      const std::uint8_t* sps = f.data.data();
      EXPECT_EQ(std::vector<std::uint8_t>(sps, sps + 4), (std::vector<std::uint8_t>{0, 0, 0, 1}));
      EXPECT_EQ(sps[4] & 0x1F, 7);
      EXPECT_EQ(sps[5], 66) << "profile_idc: Baseline";
      EXPECT_EQ(sps[7], 30) << "level_idc: 3.0";
      const std::uint8_t* pps = sps + f.pave.header1_size;
      EXPECT_EQ(pps[0] | pps[1], 0);
      const std::size_t pps_code = pps[2] == 1 ? 3 : 4;
      EXPECT_EQ(pps[pps_code] & 0x1F, 8);
      const std::uint8_t* slice = pps + f.pave.header2_size;
      const std::size_t slice_code = slice[2] == 1 ? 3 : 4;
      EXPECT_EQ(slice[slice_code] & 0x1F, 5);
    } else {
      EXPECT_EQ(types, (std::vector<int>{1})) << "frame " << i;
      EXPECT_EQ(f.pave.header1_size, 0);
      EXPECT_EQ(f.pave.header2_size, 0);
    }
    EXPECT_EQ(f.pave.encoded_width, 640);
    EXPECT_EQ(f.pave.encoded_height, 368);
    EXPECT_EQ(f.pave.display_width, 640);
    EXPECT_EQ(f.pave.display_height, 360);
  }
}

TEST(H264Stream, GopIsConfigurableAndRequestIdrForcesOne) {
  REQUIRE_SEQUENCE();
  H264EncoderConfig config = defaultConfig();
  config.gop = 10;
  H264Encoder encoder(config);
  ASSERT_TRUE(encoder.ok()) << encoder.initError().message;
  std::vector<int> idrs;
  for (int i = 0; i < 35; ++i) {
    if (i == 13) encoder.requestIdr();
    auto r = encoder.encode(greySequence()[i]);
    ASSERT_TRUE(r.ok()) << r.error().message;
    if (r.value().pave.frame_type == PaveFrameType::kIdr) idrs.push_back(i);
  }
  // The forced IDR restarts the GOP.
  EXPECT_EQ(idrs, (std::vector<int>{0, 10, 13, 23, 33}));
}

TEST(H264Stream, EncodeToPaveFillsTheHeader) {
  REQUIRE_SEQUENCE();
  H264Encoder encoder(defaultConfig());
  PaveWriter writer(PaveWriterConfig{68, 0, 1000, kPaveVersion, kPaveCodecH264});
  std::vector<std::uint8_t> stream;
  auto h0 = encoder.encodeToPave(greySequence()[0], 5000, writer, stream);
  ASSERT_TRUE(h0.ok()) << h0.error().message;
  auto h1 = encoder.encodeToPave(greySequence()[1], 5033, writer, stream);
  ASSERT_TRUE(h1.ok()) << h1.error().message;
  EXPECT_EQ(h0.value().frame_type, PaveFrameType::kIdr);
  EXPECT_EQ(h1.value().frame_type, PaveFrameType::kP);
  EXPECT_EQ(h0.value().frame_number, 1000u);
  EXPECT_EQ(h1.value().frame_number, 1001u);
  EXPECT_EQ(h0.value().timestamp_ms, 5000u);
  EXPECT_GT(h0.value().header1_size, 0);
  EXPECT_EQ(h0.value().encoded_height, 368);
  EXPECT_EQ(h0.value().display_height, 360);
  EXPECT_EQ(h0.value().video_codec, kPaveCodecH264);
  EXPECT_EQ(h1.value().streamPosition(), h0.value().payload_size);
  EXPECT_EQ(stream.size(), 68u * 2 + h0.value().payload_size + h1.value().payload_size);
}

TEST(H264Encoder, RejectsBadInputAndBadSettings) {
  H264Encoder encoder(defaultConfig());
  ASSERT_TRUE(encoder.ok()) << encoder.initError().message;
  for (const cv::Mat& bad : {cv::Mat(), cv::Mat(360, 641, CV_8UC1, cv::Scalar(0)),
                             cv::Mat(368, 640, CV_8UC3, cv::Scalar(0)), cv::Mat(360, 640, CV_16UC1, cv::Scalar(0)),
                             cv::Mat(360, 640, CV_8UC4, cv::Scalar(0))}) {
    auto r = encoder.encode(bad);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, H264ErrorCode::kBadInput);
    EXPECT_NE(r.error().message.find("640x360"), std::string::npos) << r.error().message;
  }
  // A sub-matrix (step larger than width) is fine.
  cv::Mat wide(400, 700, CV_8UC1, cv::Scalar(90));
  EXPECT_TRUE(encoder.encode(wide(cv::Rect(10, 10, 640, 360))).ok());

  H264EncoderConfig odd = defaultConfig();
  odd.width = 641;
  H264Encoder bad_size(odd);
  EXPECT_FALSE(bad_size.ok());
  auto r = bad_size.encode(wide);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, H264ErrorCode::kInitFailed);

  H264EncoderConfig bad_preset = defaultConfig();
  bad_preset.preset = "warpspeed";
  H264Encoder bad_encoder(bad_preset);
  EXPECT_FALSE(bad_encoder.ok());
  EXPECT_NE(bad_encoder.initError().message.find("warpspeed"), std::string::npos)
      << bad_encoder.initError().message;
}

// ---------------------------------------------------------------------------------------------------------------
// Decoder behaviour

H264FrameInfo infoFor(const H264EncodedFrame& f, std::uint32_t frame_number) {
  return H264FrameInfo{frame_number, f.pave.frame_type, f.pave.display_width, f.pave.display_height};
}

const std::vector<H264EncodedFrame>& encodedSequence() {
  static const std::vector<H264EncodedFrame> encoded = encodeSequence(greySequence(), defaultConfig());
  return encoded;
}

TEST(H264Decoder, WaitsForTheFirstIdr) {
  REQUIRE_SEQUENCE();
  const auto& encoded = encodedSequence();
  H264Decoder decoder;
  ASSERT_TRUE(decoder.ok()) << decoder.initError().message;
  EXPECT_TRUE(decoder.waitingForIdr());
  // Join mid-GOP at frame 10, like a client connecting to a streaming drone.
  for (std::uint32_t i = 10; i < 40; ++i) {
    auto r = decoder.decode(encoded[i].data.data(), encoded[i].data.size(), infoFor(encoded[i], i));
    ASSERT_TRUE(r.ok()) << "frame " << i << ": " << r.error().message;
    if (i < 30) {
      EXPECT_EQ(r.value(), H264DecodeStatus::kDroppedWaitingForIdr) << "frame " << i;
      EXPECT_FALSE(decoder.hasPicture());
      cv::Mat grey;
      EXPECT_FALSE(decoder.grey(grey));
      EXPECT_TRUE(decoder.greyView().empty());
    } else {
      EXPECT_EQ(r.value(), H264DecodeStatus::kPicture) << "frame " << i;
      EXPECT_EQ(decoder.pictureFrameNumber(), i);
      cv::Mat grey;
      ASSERT_TRUE(decoder.grey(grey));
      EXPECT_GT(cv::PSNR(grey, greySequence()[i]), 35.0) << "frame " << i;
    }
  }
  EXPECT_EQ(decoder.stats().frames_in, 30u);
  EXPECT_EQ(decoder.stats().frames_dropped_waiting_for_idr, 20u);
  EXPECT_EQ(decoder.stats().frames_decoded, 10u);
  EXPECT_EQ(decoder.stats().idr_frames, 1u);
  EXPECT_EQ(decoder.stats().gaps, 0u);
  EXPECT_FALSE(decoder.waitingForIdr());
}

TEST(H264Decoder, ShowsNothingAfterAGapUntilTheNextIdr) {
  REQUIRE_SEQUENCE();
  const auto& encoded = encodedSequence();
  H264Decoder decoder;
  for (std::uint32_t i = 0; i < 45; ++i) {
    if (i == 15) continue;  // lost on the way
    auto r = decoder.decode(encoded[i].data.data(), encoded[i].data.size(), infoFor(encoded[i], i));
    ASSERT_TRUE(r.ok()) << "frame " << i << ": " << r.error().message;
    const bool shown = i < 15 || i >= 30;
    EXPECT_EQ(r.value(), shown ? H264DecodeStatus::kPicture : H264DecodeStatus::kDroppedWaitingForIdr) << i;
    if (shown) {
      cv::Mat grey;
      ASSERT_TRUE(decoder.grey(grey));
      EXPECT_GT(cv::PSNR(grey, greySequence()[i]), 35.0) << "frame " << i;
    }
  }
  EXPECT_EQ(decoder.stats().gaps, 1u);
  EXPECT_EQ(decoder.stats().frames_dropped_waiting_for_idr, 14u);  // 16..29
  EXPECT_EQ(decoder.stats().frames_decoded, 30u);
}

TEST(H264Decoder, FrameNumberWrapIsNoGap) {
  REQUIRE_SEQUENCE();
  const auto& encoded = encodedSequence();
  H264Decoder decoder;
  for (std::uint32_t i = 0; i < 6; ++i) {
    const std::uint32_t number = 0xFFFFFFFDu + i;  // wraps to 0 at i == 3
    auto r = decoder.decode(encoded[i].data.data(), encoded[i].data.size(), infoFor(encoded[i], number));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.value(), H264DecodeStatus::kPicture);
  }
  EXPECT_EQ(decoder.stats().gaps, 0u);
}

TEST(H264Decoder, EmptyAdvertisementFramesAreNoGap) {
  REQUIRE_SEQUENCE();
  const auto& encoded = encodedSequence();
  // An advertisement may announce the next frame's number, repeat the last one, or take a number of its own.
  struct Step {
    int encoded_index;  // -1: an empty advertisement
    std::uint32_t frame_number;
  };
  const Step steps[] = {{0, 0}, {1, 1}, {-1, 2}, {2, 2}, {-1, 2}, {3, 3}, {-1, 4}, {4, 5}};
  H264Decoder decoder;
  for (const Step& step : steps) {
    if (step.encoded_index < 0) {
      auto a = decoder.decode(nullptr, 0, {step.frame_number, PaveFrameType::kUnknown, 640, 360});
      ASSERT_TRUE(a.ok());
      EXPECT_EQ(a.value(), H264DecodeStatus::kNoPicture);
      continue;
    }
    const H264EncodedFrame& f = encoded[step.encoded_index];
    auto r = decoder.decode(f.data.data(), f.data.size(), infoFor(f, step.frame_number));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.value(), H264DecodeStatus::kPicture) << "frame number " << step.frame_number;
  }
  EXPECT_EQ(decoder.stats().gaps, 0u);
}

TEST(H264Decoder, ThePayloadDecidesWhatIsAnIdr) {
  REQUIRE_SEQUENCE();
  const auto& encoded = encodedSequence();
  H264Decoder decoder;
  // A P frame labelled IDR cannot start the decode.
  auto lie = decoder.decode(encoded[5].data.data(), encoded[5].data.size(), {5, PaveFrameType::kIdr, 640, 360});
  ASSERT_TRUE(lie.ok());
  EXPECT_EQ(lie.value(), H264DecodeStatus::kDroppedWaitingForIdr);
  // An IDR labelled P can (frame_number 30 after 5 is a gap, which an IDR ends anyway).
  auto idr = decoder.decode(encoded[30].data.data(), encoded[30].data.size(), {30, PaveFrameType::kP, 640, 360});
  ASSERT_TRUE(idr.ok());
  EXPECT_EQ(idr.value(), H264DecodeStatus::kPicture);
  EXPECT_EQ(decoder.stats().frame_type_mismatches, 2u);
}

TEST(H264Decoder, ParameterSetsSentAloneAreKept) {
  REQUIRE_SEQUENCE();
  const auto& encoded = encodedSequence();
  const H264EncodedFrame& idr = encoded[0];
  const std::size_t headers = idr.pave.header1_size + idr.pave.header2_size;
  ASSERT_GT(headers, 0u);
  H264Decoder decoder;
  // frame_type 4: SPS + PPS alone, then the IDR slice alone, then P frames.
  auto h = decoder.decode(idr.data.data(), headers, {0, PaveFrameType::kHeaders, 640, 360});
  ASSERT_TRUE(h.ok()) << h.error().message;
  EXPECT_EQ(h.value(), H264DecodeStatus::kNoPicture);
  auto s = decoder.decode(idr.data.data() + headers, idr.data.size() - headers, {1, PaveFrameType::kIdr, 640, 360});
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s.value(), H264DecodeStatus::kPicture);
  auto p = decoder.decode(encoded[1].data.data(), encoded[1].data.size(), {2, PaveFrameType::kP, 640, 360});
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p.value(), H264DecodeStatus::kPicture);
  // An empty payload (an advertisement) is accepted without output.
  auto empty = decoder.decode(nullptr, 0, {3, PaveFrameType::kP, 640, 360});
  ASSERT_TRUE(empty.ok());
  EXPECT_EQ(empty.value(), H264DecodeStatus::kNoPicture);
}

TEST(H264Decoder, ACorruptFrameIsNotShownAndTheDecoderWaitsForTheNextIdr) {
  REQUIRE_SEQUENCE();
  const auto& encoded = encodedSequence();
  for (int mode = 0; mode < 3; ++mode) {
    H264Decoder decoder;
    std::mt19937 rng(mode);
    for (std::uint32_t i = 0; i < 35; ++i) {
      std::vector<std::uint8_t> data = encoded[i].data;
      if (i == 10) {
        if (mode == 0) {
          for (std::size_t k = data.size() / 3; k < data.size() / 3 + 16; ++k) data[k] ^= 0xFF;  // flipped bits
        } else if (mode == 1) {
          data.resize(data.size() / 2);  // lost the end of the frame
        } else {
          for (std::size_t k = 6; k < data.size(); ++k) data[k] = static_cast<std::uint8_t>(rng());  // noise
        }
      }
      auto r = decoder.decode(data.data(), data.size(), infoFor(encoded[i], i));
      if (i < 10 || i >= 30) {
        ASSERT_TRUE(r.ok()) << "mode " << mode << " frame " << i << ": " << r.error().message;
        EXPECT_EQ(r.value(), H264DecodeStatus::kPicture) << "mode " << mode << " frame " << i;
      } else if (i == 10) {
        ASSERT_FALSE(r.ok()) << "mode " << mode << ": the damaged frame was " << toString(r.value());
        EXPECT_TRUE(r.error().code == H264ErrorCode::kCorruptFrame || r.error().code == H264ErrorCode::kDecodeFailed)
            << r.error().message;
        EXPECT_FALSE(decoder.hasPicture());
      } else {
        ASSERT_TRUE(r.ok());
        EXPECT_EQ(r.value(), H264DecodeStatus::kDroppedWaitingForIdr) << "mode " << mode << " frame " << i;
      }
    }
    EXPECT_EQ(decoder.stats().frames_decoded, 15u) << "mode " << mode;
    EXPECT_EQ(decoder.stats().corrupt_frames + decoder.stats().decode_errors, 1u) << "mode " << mode;
  }
}

TEST(H264Decoder, GarbagePayloadsNeverCrashAndTheDecoderRecovers) {
  REQUIRE_SEQUENCE();
  const auto& encoded = encodedSequence();
  H264Decoder decoder;
  std::mt19937 rng(2024);
  std::uint32_t number = 0;
  auto feed = [&](const std::vector<std::uint8_t>& data, PaveFrameType type) {
    auto r = decoder.decode(data.data(), data.size(), {number++, type, 640, 360});
    if (r.ok() && r.value() == H264DecodeStatus::kPicture) {
      // Whatever libavcodec made of it must convert (or refuse) cleanly.
      cv::Mat grey, bgr;
      decoder.grey(grey);
      decoder.bgr(bgr);
      const cv::Mat view = decoder.greyView();
      if (!view.empty()) {
        EXPECT_EQ(view.size(), grey.size());
      }
    }
  };
  const std::uint8_t nal_headers[] = {0x65, 0x67, 0x68, 0x41, 0x06, 0x09, 0x0C};
  for (int trial = 0; trial < 600; ++trial) {
    std::vector<std::uint8_t> data(rng() % 3000);
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    switch (trial % 4) {
      case 0:  // pure noise
        break;
      case 1:  // noise behind start codes with plausible NAL headers
        for (std::size_t at = 0; at + 5 < data.size(); at += 1 + rng() % 200) {
          data[at] = 0;
          data[at + 1] = 0;
          data[at + 2] = 1;
          data[at + 3] = nal_headers[rng() % sizeof(nal_headers)];
        }
        break;
      case 2: {  // a real frame, truncated or with noise spliced in
        const auto& real = encoded[rng() % encoded.size()].data;
        data.assign(real.begin(), real.begin() + rng() % (real.size() + 1));
        for (int k = 0; k < 5 && !data.empty(); ++k) data[rng() % data.size()] = static_cast<std::uint8_t>(rng());
        break;
      }
      default: {  // real parameter sets followed by noise
        const auto& idr = encoded[0];
        const std::size_t headers = idr.pave.header1_size + idr.pave.header2_size;
        data.insert(data.begin(), idr.data.begin(), idr.data.begin() + headers);
        data.insert(data.begin() + headers, {0, 0, 0, 1, 0x65});
        break;
      }
    }
    feed(data, static_cast<PaveFrameType>(rng() % 6));
  }
  EXPECT_EQ(decoder.stats().frames_in, 600u);
  // A clean GOP afterwards decodes cleanly.
  for (std::uint32_t i = 0; i < 30; ++i) {
    auto r = decoder.decode(encoded[i].data.data(), encoded[i].data.size(), infoFor(encoded[i], number++));
    ASSERT_TRUE(r.ok()) << "frame " << i << ": " << r.error().message;
    ASSERT_EQ(r.value(), H264DecodeStatus::kPicture) << "frame " << i;
    cv::Mat grey;
    ASSERT_TRUE(decoder.grey(grey));
    ASSERT_EQ(grey.size(), cv::Size(640, 360));
    EXPECT_GT(cv::PSNR(grey, greySequence()[i]), 35.0) << "frame " << i;
  }
}

TEST(H264Decoder, GreyAndBgrOutputsAreDisplaySize) {
  REQUIRE_SEQUENCE();
  const auto& encoded = encodedSequence();
  H264Decoder decoder;
  auto r = decoder.decode(encoded[0].data.data(), encoded[0].data.size(), infoFor(encoded[0], 0));
  ASSERT_TRUE(r.ok() && r.value() == H264DecodeStatus::kPicture);
  EXPECT_EQ(decoder.width(), 640);
  EXPECT_EQ(decoder.height(), 360);
  cv::Mat grey, bgr;
  ASSERT_TRUE(decoder.grey(grey));
  ASSERT_TRUE(decoder.bgr(bgr));
  EXPECT_EQ(grey.size(), cv::Size(640, 360));
  EXPECT_EQ(grey.type(), CV_8UC1);
  EXPECT_EQ(bgr.size(), cv::Size(640, 360));
  EXPECT_EQ(bgr.type(), CV_8UC3);
  // The zero-copy view shows the same pixels, with libavcodec's padded line size as step.
  const cv::Mat view = decoder.greyView();
  ASSERT_EQ(view.size(), cv::Size(640, 360));
  EXPECT_GE(view.step[0], 640u);
  EXPECT_EQ(cv::norm(view, grey, cv::NORM_INF), 0.0);
  // A grey input decodes to a grey BGR picture: full range, neutral chroma.
  std::vector<cv::Mat> channels;
  cv::split(bgr, channels);
  EXPECT_LE(cv::norm(channels[0], grey, cv::NORM_INF), 2.0);
  EXPECT_LE(cv::norm(channels[2], grey, cv::NORM_INF), 2.0);
  // The output Mat is reused when its size and type fit.
  const std::uint8_t* before = grey.data;
  ASSERT_TRUE(decoder.grey(grey));
  EXPECT_EQ(grey.data, before);
  // Into a sub-matrix: bounded by its step, the rest untouched.
  cv::Mat canvas(400, 700, CV_8UC3, cv::Scalar(1, 2, 3));
  cv::Mat roi = canvas(cv::Rect(20, 20, 640, 360));
  ASSERT_TRUE(decoder.bgr(roi));
  EXPECT_EQ(roi.data, canvas.ptr(20) + 20 * 3);
  EXPECT_EQ(canvas.at<cv::Vec3b>(10, 10), cv::Vec3b(1, 2, 3));
  EXPECT_EQ(canvas.at<cv::Vec3b>(390, 690), cv::Vec3b(1, 2, 3));

  // Without a display size the coded 368 lines come out; the drone's PaVE header says 360.
  H264Decoder raw;
  H264FrameInfo no_crop = infoFor(encoded[0], 0);
  no_crop.display_width = 0;
  no_crop.display_height = 0;
  ASSERT_TRUE(raw.decode(encoded[0].data.data(), encoded[0].data.size(), no_crop).ok());
  EXPECT_EQ(raw.height(), 368);
  EXPECT_EQ(raw.width(), 640);
}

TEST(H264Decoder, SpsCroppedStreamsComeOutAtTheirSize) {
  REQUIRE_SEQUENCE();
  H264EncoderConfig config = defaultConfig();
  config.pad_to_macroblocks = false;  // x264 pads and signals the crop in the SPS
  H264Encoder encoder(config);
  EXPECT_EQ(encoder.codedHeight(), 360);
  auto f = encoder.encode(greySequence()[0]);
  ASSERT_TRUE(f.ok()) << f.error().message;
  EXPECT_EQ(f.value().pave.encoded_height, 360);
  H264Decoder decoder;
  ASSERT_TRUE(decoder.decode(f.value().data.data(), f.value().data.size(), {0, PaveFrameType::kIdr, 0, 0}).ok());
  EXPECT_EQ(decoder.height(), 360);
  cv::Mat grey;
  ASSERT_TRUE(decoder.grey(grey));
  EXPECT_GT(cv::PSNR(grey, greySequence()[0]), 33.0);
}

TEST(H264Decoder, ResetWaitsForAnIdrAgainAndSliceThreadsWork) {
  REQUIRE_SEQUENCE();
  const auto& encoded = encodedSequence();
  H264DecoderConfig config;
  config.thread_count = 2;
  H264Decoder decoder(config);
  ASSERT_TRUE(decoder.ok()) << decoder.initError().message;
  for (std::uint32_t i = 0; i < 5; ++i) {
    auto r = decoder.decode(encoded[i].data.data(), encoded[i].data.size(), infoFor(encoded[i], i));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.value(), H264DecodeStatus::kPicture) << "frame " << i << ": slice threads add no delay";
  }
  decoder.reset();
  EXPECT_TRUE(decoder.waitingForIdr());
  auto r = decoder.decode(encoded[5].data.data(), encoded[5].data.size(), infoFor(encoded[5], 5));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.value(), H264DecodeStatus::kDroppedWaitingForIdr);

  // Moving a decoder keeps its state.
  H264Decoder moved = std::move(decoder);
  EXPECT_EQ(moved.stats().frames_in, 6u);
}

TEST(H264Decoder, RejectsOtherCodecsAndOversizedPayloads) {
  REQUIRE_SEQUENCE();
  const auto& encoded = encodedSequence();
  H264Decoder mpeg4;
  PaveFrame frame;
  frame.header.video_codec = 1;
  frame.header.frame_type = PaveFrameType::kIdr;
  frame.payload = encoded[0].data;
  auto wrong = mpeg4.decode(frame);
  ASSERT_FALSE(wrong.ok());
  EXPECT_EQ(wrong.error().code, H264ErrorCode::kBadInput);
  EXPECT_NE(wrong.error().message.find("video_codec 1"), std::string::npos) << wrong.error().message;
  frame.header.video_codec = kPaveCodecH264;
  auto right = mpeg4.decode(frame);
  ASSERT_TRUE(right.ok());
  EXPECT_EQ(right.value(), H264DecodeStatus::kPicture);

  H264DecoderConfig config;
  config.max_payload_size = 100;
  H264Decoder decoder(config);
  std::vector<std::uint8_t> big(101, 0);
  auto r = decoder.decode(big.data(), big.size(), {0, PaveFrameType::kIdr, 640, 360});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, H264ErrorCode::kBadInput);
  auto null_data = decoder.decode(nullptr, 10, {1, PaveFrameType::kP, 640, 360});
  ASSERT_FALSE(null_data.ok());
  EXPECT_EQ(null_data.error().code, H264ErrorCode::kBadInput);
}

TEST(H264AccessUnit, ScansStartCodesOfAnyLength) {
  const std::vector<std::uint8_t> au = {0, 0, 0, 1, 0x67, 1, 2, 3,  // SPS, 8 bytes with its 4-byte start code
                                        0, 0, 1, 0x68, 4,           // PPS, 5 bytes with a 3-byte start code
                                        0, 0, 0, 1, 0x65, 9, 9};    // IDR slice
  const H264AccessUnitInfo info = scanAccessUnit(au.data(), au.size());
  EXPECT_TRUE(info.has_sps);
  EXPECT_TRUE(info.has_pps);
  EXPECT_TRUE(info.has_idr_slice);
  EXPECT_FALSE(info.has_non_idr_slice);
  EXPECT_EQ(info.sps_size, 8u);
  EXPECT_EQ(info.pps_size, 5u);
  EXPECT_EQ(info.slice_count, 1);
  EXPECT_EQ(info.nal_count, 3);
  EXPECT_EQ(scanAccessUnit(nullptr, 10).nal_count, 0);
  const std::uint8_t tail[] = {0, 0, 1};
  EXPECT_EQ(scanAccessUnit(tail, sizeof(tail)).nal_count, 0);
}

}  // namespace
}  // namespace core
}  // namespace ardrone_nav
