/**
 * @file video_receiver.h
 * @brief From video stream bytes to stamped pictures: PaVE reassembly, H.264 decoding once, the capture stamp.
 *
 * Stamps: the PaVE timestamp is the drone's clock in ms, so a frame is stamped like navdata, through the navdata
 * clock mapping (clock_sync.h), minus `timestamp_offset` (the time from exposure to the drone's timestamp, 0 by
 * default): StampSource::DroneClock. That needs the PaVE clock to be the navdata clock; when the mapped time is
 * implausible (more than max_stamp_after_arrival after the frame's arrival, or more than max_latency before it: a
 * firmware, or a simulator, whose PaVE clock is another clock), the frame is stamped through a mapping of the PaVE clock of its own (the same
 * lower-envelope filter over (PaVE timestamp, arrival)), which removes the arrival jitter but folds the smallest
 * capture-to-arrival delay into its offset, so `video_latency` (an estimate of that delay) is subtracted:
 * StampSource::VideoClock. A frame without a timestamp is stamped at arrival - video_latency: StampSource::Arrival.
 * Each source is counted.
 *
 * Images: the decoder's picture is copied once, straight into the buffer the allocator hands out (the ROS layer
 * hands out the data of the sensor_msgs/Image it will publish); an allocator that returns an empty Mat means
 * nobody wants the picture, and the copy is skipped (the frame is still decoded: P frames need their
 * predecessors).
 */
#pragma once

#include <cstdint>
#include <deque>
#include <functional>

#include <opencv2/core/mat.hpp>

#include "ardrone_nav/core/driver/clock_sync.h"
#include "ardrone_nav/core/net/endpoint.h"
#include "ardrone_nav/core/video/h264_decoder.h"
#include "ardrone_nav/core/video/pave.h"

namespace ardrone_nav {
namespace core {

/// Pixel formats the driver publishes.
enum class VideoPixelFormat : std::uint8_t {
  Mono8 = 0,  ///< the luma plane (what a tracker wants; no conversion)
  Bgr8 = 1,   ///< one libswscale conversion
};

/// How a frame's stamp was found.
enum class VideoStampSource : std::uint8_t {
  DroneClock = 0,  ///< the PaVE timestamp through the navdata clock mapping
  VideoClock = 1,  ///< the PaVE timestamp through its own mapping, minus video_latency
  Arrival = 2,     ///< the arrival minus video_latency (no usable timestamp)
};

/// A printable name ("drone_clock", "video_clock", "arrival").
const char* toString(VideoStampSource source);

/// Settings of the receiver.
struct VideoReceiverOptions {
  VideoPixelFormat format = VideoPixelFormat::Mono8;
  double timestamp_offset = 0.0;  ///< s subtracted from the mapped PaVE timestamp (exposure -> timestamp)
  /// s, the smallest capture-to-arrival delay, subtracted when the PaVE clock is not the navdata clock. The
  /// default is the low end of the 60-120 ms capture-to-arrival figure of docs/drone-figures.md §4 (an
  /// assumption there too); a drone calibrated against a known clock gives the real figure.
  double video_latency = 0.06;
  double max_latency = 2.0;       ///< s; a drone-clock stamp further before the arrival is not trusted
  /// s; a drone-clock stamp up to this much after the arrival is the navdata mapping's own error (its lower
  /// envelope still settling, or arrivals read on a coarse /clock) and is clamped to the arrival; further after, the
  /// PaVE clock is another clock. Another clock is seconds off; a settling mapping, tens of milliseconds.
  double max_stamp_after_arrival = 0.025;
  std::size_t latency_window = 31;  ///< frames in the measured-latency median
  ClockSyncOptions video_clock;     ///< the PaVE clock's own mapping
  PaveReaderConfig pave;
  H264DecoderConfig decoder;
};

/// The facts of one decoded frame.
struct VideoFrameInfo {
  double stamp = 0.0;     ///< s, stamp clock: estimated capture time
  double arrival = 0.0;   ///< s, stamp clock: arrival of the frame's last byte
  VideoStampSource stamp_source = VideoStampSource::Arrival;
  std::uint32_t frame_number = 0;
  std::uint32_t pave_timestamp_ms = 0;
  PaveFrameType frame_type = PaveFrameType::kUnknown;
  int width = 0;
  int height = 0;
  int camera_channel = 0;  ///< 0 front, 1 bottom: the channel the drone last acknowledged (set by the Driver)
};

/// Counters of the receiver (stream and decoder counters add up over reconnections).
struct VideoCounters {
  std::uint64_t bytes = 0;
  std::uint64_t frames = 0;            ///< PaVE frames reassembled
  std::uint64_t decoded = 0;           ///< clean pictures
  std::uint64_t delivered = 0;         ///< pictures handed to the sink
  std::uint64_t unwanted = 0;          ///< pictures nobody wanted (allocator returned an empty Mat)
  std::uint64_t waiting_for_idr = 0;   ///< frames dropped until an IDR
  std::uint64_t decode_errors = 0;     ///< access units rejected or corrupt
  std::uint64_t conversion_errors = 0; ///< pictures that could not be converted to the requested format
  std::uint64_t garbage_bytes = 0;     ///< bytes outside any PaVE frame
  std::uint64_t bad_headers = 0;
  std::uint64_t gaps = 0;              ///< frame_number gaps
  std::uint64_t stamps_drone_clock = 0;  ///< frames stamped through the navdata clock
  std::uint64_t stamps_video_clock = 0;  ///< frames stamped through the PaVE clock's own mapping
  std::uint64_t stamps_arrival = 0;      ///< frames stamped at arrival - video_latency
  std::uint64_t spoofed_chunks = 0;    ///< bytes from another peer than the drone's video endpoint (dropped)
  std::uint64_t streams = 0;           ///< connections (resetStream calls)
};

class VideoReceiver {
 public:
  /// Returns a Mat of the given size and type to decode into, or an empty Mat when nobody wants the picture.
  using Allocator = std::function<cv::Mat(int width, int height, int cv_type)>;
  /// Receives the decoded picture (the Mat the allocator returned, now filled).
  using Sink = std::function<void(const VideoFrameInfo& info, const cv::Mat& image)>;
  /// The navdata clock mapping now (called once per decoded frame).
  using ClockSource = std::function<ClockMapping()>;

  VideoReceiver(const VideoReceiverOptions& options, Endpoint expected_source, ClockSource clock);

  void setAllocator(Allocator allocator) { allocator_ = std::move(allocator); }
  void setSink(Sink sink) { sink_ = std::move(sink); }

  /// Feeds bytes of the current connection that arrived at `arrival` from `source`.
  void feed(const std::uint8_t* data, std::size_t size, const Endpoint& source, double arrival);

  /// A new connection starts: the stream and the decoder start over (the next picture needs an IDR).
  void resetStream();

  const VideoCounters& counters() const { return counters_; }
  /// Median of arrival - stamp over recent frames (video_latency before any).
  double latency() const { return latency_; }

 private:
  void handleFrame(const PaveFrame& frame, double arrival);
  void addStats();

  VideoReceiverOptions options_;
  Endpoint expected_source_;
  ClockSource clock_;
  Allocator allocator_;
  Sink sink_;
  PaveReader reader_;
  H264Decoder decoder_;
  PaveFrame frame_;
  VideoCounters counters_;
  PaveReaderStats reader_base_;     // counters of earlier connections
  H264DecoderStats decoder_base_;
  std::deque<double> latencies_;
  double latency_;
  ClockSync video_clock_;
};

}  // namespace core
}  // namespace ardrone_nav
