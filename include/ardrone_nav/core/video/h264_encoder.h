/**
 * @file h264_encoder.h
 * @brief An H.264 encoder that produces a stream like the AR.Drone 2.0's, for the simulator (libx264 through
 * libavcodec).
 *
 * Baseline profile, level 3.0, tune zerolatency, no B-frames, one thread and one slice per frame, SPS + PPS
 * repeated before every IDR, an IDR every gop frames. Like the drone it codes 640x368 (the 640x360 image padded by
 * repeating its last line) and the PaVE header says encoded 640x368, display 640x360.
 */
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "ardrone_nav/core/util/result.h"
#include "ardrone_nav/core/video/h264_decoder.h"  // H264Error, H264ErrorCode
#include "ardrone_nav/core/video/pave.h"

namespace ardrone_nav {
namespace core {

/// Settings of an H264Encoder. Defaults give the drone's stream at 30 fps.
struct H264EncoderConfig {
  int width = 640;   ///< input image width (= PaVE display width)
  int height = 360;  ///< input image height (= PaVE display height)
  /// Code the height rounded up to whole macroblocks (368) like the drone, repeating the last image line, with no
  /// SPS cropping; false lets x264 pad internally and signal the crop in the SPS (decoders then output 360 lines).
  bool pad_to_macroblocks = true;
  double fps = 30.0;
  int gop = 0;                     ///< frames from one IDR to the next; 0 = round(fps), an IDR about every second
  std::int64_t bitrate = 1000000;  ///< bit/s; the drone's default is 1 Mbit/s (video:bitrate)
  /// x264 preset. superfast: its sub-pixel motion search gains about 5 dB over ultrafast on a slowly moving camera
  /// and encodes a 640x368 frame in 2-3 ms on one core, within the simulator's 5 ms budget (veryfast: 3.5-4.5 ms).
  std::string preset = "superfast";
};

/// One encoded access unit and the PaVE fields that describe it.
struct H264EncodedFrame {
  std::vector<std::uint8_t> data;  ///< Annex-B: [SPS][PPS] slice on IDR frames, slice alone on P frames
  PaveFrameInfo pave;              ///< frame_type kIdr/kP, header1/2_size, encoded and display sizes
  std::int64_t index = 0;          ///< 0-based frame index in the encoder's stream
};

/**
 * @brief Encodes 640x360 grey or BGR images into a drone-like H.264 stream, one access unit per image, no delay.
 *
 * Grey images become the luma plane unchanged (chroma neutral); BGR images are converted with libswscale (BT.601).
 * The stream is full range (signalled in the VUI), so grey pixels round-trip through H264Decoder::grey() without
 * range scaling. x264's version SEI is left out, so an IDR access unit is exactly SPS, PPS, slice like the drone's,
 * and header1_size/header2_size locate the parameter sets at the start of the payload.
 *
 * Not thread-safe: one owner encodes.
 */
class H264Encoder {
 public:
  /// Opens libx264; check ok() (or the error of the first encode()) before use.
  explicit H264Encoder(H264EncoderConfig config = H264EncoderConfig{});
  ~H264Encoder();
  /// Movable; a moved-from encoder may only be destroyed or assigned to.
  H264Encoder(H264Encoder&&) noexcept;
  H264Encoder& operator=(H264Encoder&&) noexcept;
  H264Encoder(const H264Encoder&) = delete;
  H264Encoder& operator=(const H264Encoder&) = delete;

  bool ok() const;
  const H264Error& initError() const;

  /// Encodes @p image (CV_8UC1 or CV_8UC3 BGR, config width x height, any step) into one access unit.
  Result<H264EncodedFrame, H264Error> encode(const cv::Mat& image);

  /**
   * @brief Encodes @p image and appends it to @p out as one PaVE frame written by @p writer.
   * @return the PaVE header written.
   */
  Result<PaveHeader, H264Error> encodeToPave(const cv::Mat& image, std::uint32_t timestamp_ms, PaveWriter& writer,
                                             std::vector<std::uint8_t>& out);

  /// Makes the next encoded frame an IDR (with SPS and PPS), e.g. when a client connects mid-stream.
  void requestIdr();

  /// The coded size (640x368 with pad_to_macroblocks) and the display size (the input size).
  int codedWidth() const;
  int codedHeight() const;
  const H264EncoderConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace core
}  // namespace ardrone_nav
