#include "ardrone_nav/core/driver/video_receiver.h"

#include <algorithm>
#include <vector>

#include <opencv2/core.hpp>

namespace ardrone_nav {
namespace core {

const char* toString(VideoStampSource source) {
  switch (source) {
    case VideoStampSource::DroneClock: return "drone_clock";
    case VideoStampSource::VideoClock: return "video_clock";
    case VideoStampSource::Arrival: return "arrival";
  }
  return "?";
}

VideoReceiver::VideoReceiver(const VideoReceiverOptions& options, Endpoint expected_source, ClockSource clock)
    : options_(options),
      expected_source_(expected_source),
      clock_(std::move(clock)),
      reader_(options.pave),
      decoder_(options.decoder),
      latency_(options.video_latency),
      video_clock_(options.video_clock) {}

void VideoReceiver::resetStream() {
  const PaveReaderStats& s = reader_.stats();
  reader_base_.garbage_bytes += s.garbage_bytes;
  reader_base_.bad_headers += s.bad_headers;
  reader_.reset();
  decoder_.reset();
  ++counters_.streams;
  addStats();
}

void VideoReceiver::addStats() {
  const PaveReaderStats& s = reader_.stats();
  counters_.garbage_bytes = reader_base_.garbage_bytes + s.garbage_bytes;
  counters_.bad_headers = reader_base_.bad_headers + s.bad_headers;
  const H264DecoderStats& d = decoder_.stats();
  counters_.waiting_for_idr = d.frames_dropped_waiting_for_idr;
  counters_.decode_errors = d.decode_errors + d.corrupt_frames;
  counters_.gaps = d.gaps;
}

void VideoReceiver::feed(const std::uint8_t* data, std::size_t size, const Endpoint& source, double arrival) {
  if (source != expected_source_) {
    ++counters_.spoofed_chunks;
    return;
  }
  counters_.bytes += size;
  reader_.feed(data, size);
  while (reader_.nextFrame(frame_)) handleFrame(frame_, arrival);
  PaveReaderEvent event;
  while (reader_.nextEvent(event)) {
  }  // counted in the reader's stats; the events' detail is for tools
  addStats();
}

void VideoReceiver::handleFrame(const PaveFrame& frame, double arrival) {
  ++counters_.frames;
  auto decoded = decoder_.decode(frame);
  if (!decoded.ok() || decoded.value() != H264DecodeStatus::kPicture) return;
  ++counters_.decoded;

  VideoFrameInfo info;
  info.arrival = arrival;
  info.frame_number = frame.header.frame_number;
  info.pave_timestamp_ms = frame.header.timestamp_ms;
  info.frame_type = frame.header.frame_type;
  info.width = decoder_.width();
  info.height = decoder_.height();

  // Every timestamped frame feeds the PaVE clock's own mapping, so that it is ready whenever it is needed.
  const bool has_timestamp = frame.header.timestamp_ms != 0 && arrival > 0.0;  // arrival 0: no stamp clock yet
  const double pave_time = frame.header.timestamp_ms * 1e-3;
  const double video_clock_stamp = has_timestamp ? video_clock_.update(pave_time, arrival) : arrival;
  info.stamp_source = VideoStampSource::Arrival;
  info.stamp = arrival - options_.video_latency;
  const ClockMapping mapping = clock_ ? clock_() : ClockMapping{};
  bool drone_clock = false;
  if (mapping.valid && has_timestamp) {
    const double stamp = mapping.map(mapping.unwrapNear(pave_time)) - options_.timestamp_offset;
    const double latency = arrival - stamp;
    // Slightly "after arrival" is the mapping's own error, clamped below; far after, or seconds before, means
    // another clock. Falling back to the PaVE clock for one frame would move its stamp by the difference between
    // the assumed and the real video latency (25 ms in the simulator), so the tolerance is tens of ms, not a few.
    if (latency >= -options_.max_stamp_after_arrival && latency <= options_.max_latency) {
      info.stamp = std::min(stamp, arrival);
      info.stamp_source = VideoStampSource::DroneClock;
      drone_clock = true;
    }
  }
  if (!drone_clock && has_timestamp) {
    info.stamp = video_clock_stamp - options_.video_latency - options_.timestamp_offset;
    info.stamp_source = VideoStampSource::VideoClock;
  }
  switch (info.stamp_source) {
    case VideoStampSource::DroneClock: ++counters_.stamps_drone_clock; break;
    case VideoStampSource::VideoClock: ++counters_.stamps_video_clock; break;
    case VideoStampSource::Arrival: ++counters_.stamps_arrival; break;
  }
  latencies_.push_back(arrival - info.stamp);
  while (latencies_.size() > options_.latency_window) latencies_.pop_front();
  std::vector<double> sorted(latencies_.begin(), latencies_.end());
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  latency_ = sorted[sorted.size() / 2];

  const int type = options_.format == VideoPixelFormat::Bgr8 ? CV_8UC3 : CV_8UC1;
  cv::Mat image = allocator_ ? allocator_(info.width, info.height, type) : cv::Mat();
  if (image.empty()) {
    ++counters_.unwanted;
    return;
  }
  const bool converted = options_.format == VideoPixelFormat::Bgr8 ? decoder_.bgr(image) : decoder_.grey(image);
  if (!converted) {
    ++counters_.conversion_errors;
    return;
  }
  ++counters_.delivered;
  if (sink_) sink_(info, image);
}

}  // namespace core
}  // namespace ardrone_nav
