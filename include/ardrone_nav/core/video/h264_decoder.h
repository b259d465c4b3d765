/**
 * @file h264_decoder.h
 * @brief Low-latency H.264 decoding of the AR.Drone 2.0 video stream on libavcodec, one PaVE frame at a time.
 *
 * The decoder shows only frames it can decode cleanly: it waits for the first IDR before decoding anything, and
 * after a gap in frame_number or a decode error it drops frames until the next IDR. libavcodec would otherwise
 * output concealed frames (grey blocks, smeared motion) that a visual tracker takes for real image content.
 *
 * Latency: slice threading only (frame threading holds frames back), one thread by default, AV_CODEC_FLAG_LOW_DELAY,
 * so every access unit in gives its picture out at once.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include <opencv2/core/mat.hpp>

#include "ardrone_nav/core/util/result.h"
#include "ardrone_nav/core/video/pave.h"

namespace ardrone_nav {
namespace core {

/// What went wrong in H.264 decoding or encoding.
enum class H264ErrorCode {
  kInitFailed,         ///< libavcodec/libx264 could not be set up (codec missing, bad parameters)
  kBadInput,           ///< the input cannot be used (empty or oversized payload, wrong image size or type)
  kDecodeFailed,       ///< libavcodec rejected the access unit
  kCorruptFrame,       ///< libavcodec decoded a picture but flagged it corrupt or concealed
  kUnsupportedFormat,  ///< the decoded picture's pixel format or size cannot be converted
  kEncodeFailed,       ///< the encoder failed or produced no access unit for a frame
  kOutOfMemory,
};

/// A printable name for an error code ("init_failed", "decode_failed", ...).
const char* toString(H264ErrorCode code);

using H264Error = DecodeError<H264ErrorCode>;

/// What decode() did with an access unit that was not an error.
enum class H264DecodeStatus {
  kPicture,               ///< a clean picture is ready: call grey(), bgr() or greyView()
  kNoPicture,             ///< accepted without output (parameter sets only, advertisement, empty payload)
  kDroppedWaitingForIdr,  ///< dropped: no IDR yet, or waiting for one after a gap or an error
};

/// A printable name for a status ("picture", "no_picture", "dropped_waiting_for_idr").
const char* toString(H264DecodeStatus status);

/// The PaVE fields the decoder needs besides the payload.
struct H264FrameInfo {
  std::uint32_t frame_number = 0;
  PaveFrameType frame_type = PaveFrameType::kUnknown;
  std::uint16_t display_width = 0;   ///< crop the decoded picture to this width (0: keep the decoded width)
  std::uint16_t display_height = 0;  ///< crop to this height (0: keep); the drone codes 368 lines, shows 360
};

/// Settings of an H264Decoder.
struct H264DecoderConfig {
  /// Slice threads. 1 (default) keeps the decode on the caller's thread; the drone sends one slice per frame, so
  /// more threads only help multi-slice streams. Frame threading is never used (it adds frames of latency).
  int thread_count = 1;
  /// Largest payload accepted, as a guard against a broken upstream (PaVE reader caps apply before this).
  std::size_t max_payload_size = kPaveDefaultMaxPayloadSize;
};

/// Counters since construction or reset().
struct H264DecoderStats {
  std::uint64_t frames_in = 0;                       ///< decode() calls
  std::uint64_t frames_decoded = 0;                  ///< clean pictures output
  std::uint64_t frames_dropped_waiting_for_idr = 0;  ///< dropped before the first IDR or after a gap/error
  std::uint64_t gaps = 0;                            ///< frame_number != previous + 1
  std::uint64_t decode_errors = 0;                   ///< access units libavcodec rejected
  std::uint64_t corrupt_frames = 0;                  ///< pictures flagged corrupt or concealed, not shown
  std::uint64_t idr_frames = 0;                      ///< access units holding an IDR slice
  std::uint64_t frame_type_mismatches = 0;           ///< PaVE frame_type disagreeing with the NAL units
};

/// NAL unit facts of one Annex-B access unit (a cheap scan of its start codes, no decoding).
struct H264AccessUnitInfo {
  bool has_idr_slice = false;      ///< a NAL of type 5
  bool has_non_idr_slice = false;  ///< a NAL of type 1
  bool has_sps = false;            ///< type 7
  bool has_pps = false;            ///< type 8
  int slice_count = 0;             ///< NALs of type 1 to 5
  int nal_count = 0;
  std::size_t sps_size = 0;        ///< bytes of the first SPS, start code included (0 when absent)
  std::size_t pps_size = 0;        ///< bytes of the first PPS, start code included (0 when absent)
};

/// Scans the Annex-B start codes (00 00 01, 00 00 00 01) of an access unit; any byte sequence is accepted.
H264AccessUnitInfo scanAccessUnit(const std::uint8_t* data, std::size_t size);

/**
 * @brief Decodes PaVE payloads to 8-bit grey and/or BGR pictures at display size.
 *
 * Feed every frame the PaVE reader produced, in order, without skipping any: a missing frame_number is taken for a
 * lost frame. An empty payload (a PaVE advertisement) yields kNoPicture and is no gap, whether it repeats, announces
 * or takes a frame_number. A frame is an IDR when
 * its payload holds an IDR slice (NAL type 5): the NAL units are what libavcodec decodes, so they decide, and a
 * PaVE frame_type that disagrees is counted in stats().frame_type_mismatches. While waiting for an IDR, access
 * units without slices (parameter sets, SEI) are still passed to libavcodec, so headers sent on their own are known.
 *
 * The picture of a decode() that returned kPicture stays available until the next decode() or reset():
 * grey() copies the Y plane once into the caller's Mat, bgr() converts once with libswscale into the caller's Mat,
 * greyView() wraps the Y plane without copying.
 *
 * Any byte sequence is a valid input: the result is a status or a typed error, never a crash (it is fuzzed).
 * Not thread-safe: one owner decodes.
 */
class H264Decoder {
 public:
  /// Opens libavcodec's H.264 decoder; check ok() (or the error of the first decode()) before use.
  explicit H264Decoder(H264DecoderConfig config = H264DecoderConfig{});
  ~H264Decoder();
  /// Movable; a moved-from decoder may only be destroyed or assigned to.
  H264Decoder(H264Decoder&&) noexcept;
  H264Decoder& operator=(H264Decoder&&) noexcept;
  H264Decoder(const H264Decoder&) = delete;
  H264Decoder& operator=(const H264Decoder&) = delete;

  /// True when libavcodec opened; otherwise initError() says why and decode() returns that error.
  bool ok() const;
  const H264Error& initError() const;

  /// Decodes one access unit (one PaVE payload).
  Result<H264DecodeStatus, H264Error> decode(const std::uint8_t* data, std::size_t size, const H264FrameInfo& info);

  /// Decodes one reassembled PaVE frame (payload, frame_number, frame_type and display size from its header).
  /// A video_codec other than H.264 is kBadInput, and the decoder then waits for an IDR.
  Result<H264DecodeStatus, H264Error> decode(const PaveFrame& frame);

  /// True when the last decode() returned kPicture.
  bool hasPicture() const;
  /// Size of the current picture after cropping to the display size (0x0 without a picture).
  int width() const;
  int height() const;
  /// frame_number of the current picture.
  std::uint32_t pictureFrameNumber() const;

  /// Copies the Y plane of the current picture into @p out (CV_8UC1, reallocated only if its size or type
  /// differs). False without a picture or when its format cannot be converted.
  bool grey(cv::Mat& out);
  /// Converts the current picture to BGR into @p out (CV_8UC3), one libswscale pass. False as grey().
  bool bgr(cv::Mat& out);
  /// A CV_8UC1 view of the Y plane without copy (step = libavcodec's line size), valid until the next decode()
  /// or reset(); empty without a picture or when the luma is not 8-bit.
  cv::Mat greyView() const;

  /// Drops the decoder state: the next picture needs an IDR again. Keeps the counters.
  void reset();

  const H264DecoderStats& stats() const;
  /// True while frames are dropped until the next IDR.
  bool waitingForIdr() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace core
}  // namespace ardrone_nav
