#include "ardrone_nav/core/video/h264_decoder.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <utility>

#include "libav_util.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavutil/error.h>
#include <libavutil/frame.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>
}

namespace ardrone_nav {
namespace core {

namespace {

using libav::CodecContextPtr;
using libav::FramePtr;
using libav::PacketPtr;
using libav::SwsContextPtr;

}  // namespace

const char* toString(H264ErrorCode code) {
  switch (code) {
    case H264ErrorCode::kInitFailed:
      return "init_failed";
    case H264ErrorCode::kBadInput:
      return "bad_input";
    case H264ErrorCode::kDecodeFailed:
      return "decode_failed";
    case H264ErrorCode::kCorruptFrame:
      return "corrupt_frame";
    case H264ErrorCode::kUnsupportedFormat:
      return "unsupported_format";
    case H264ErrorCode::kEncodeFailed:
      return "encode_failed";
    case H264ErrorCode::kOutOfMemory:
      return "out_of_memory";
  }
  return "unknown";
}

const char* toString(H264DecodeStatus status) {
  switch (status) {
    case H264DecodeStatus::kPicture:
      return "picture";
    case H264DecodeStatus::kNoPicture:
      return "no_picture";
    case H264DecodeStatus::kDroppedWaitingForIdr:
      return "dropped_waiting_for_idr";
  }
  return "unknown";
}

H264AccessUnitInfo scanAccessUnit(const std::uint8_t* data, std::size_t size) {
  H264AccessUnitInfo info;
  if (data == nullptr || size < 4) return info;
  // Each NAL spans from its start code (a 4-byte code's leading zero included) to the next start code.
  std::size_t nal_begin = 0;       // first byte of the current NAL's start code
  std::size_t nal_header = 0;      // index of the current NAL's header byte
  bool in_nal = false;
  auto closeNal = [&](std::size_t end) {
    if (!in_nal || nal_header >= size) return;
    const int type = data[nal_header] & 0x1F;
    const std::size_t bytes = end - nal_begin;
    ++info.nal_count;
    if (type >= 1 && type <= 5) ++info.slice_count;
    if (type == 5) info.has_idr_slice = true;
    if (type == 1) info.has_non_idr_slice = true;
    if (type == 7 && !info.has_sps) {
      info.has_sps = true;
      info.sps_size = bytes;
    }
    if (type == 8 && !info.has_pps) {
      info.has_pps = true;
      info.pps_size = bytes;
    }
  };
  std::size_t i = 0;
  while (i + 3 <= size) {
    // Skip quickly to a candidate: a start code's third byte is 1 and is preceded by two zeros.
    if (data[i + 2] > 1) {
      i += 3;
      continue;
    }
    if (data[i] == 0 && data[i + 1] == 0 && data[i + 2] == 1) {
      const std::size_t begin = (i > 0 && data[i - 1] == 0) ? i - 1 : i;
      closeNal(begin);
      nal_begin = begin;
      nal_header = i + 3;
      in_nal = true;
      i += 3;
    } else {
      ++i;
    }
  }
  closeNal(size);
  return info;
}

namespace {

/// True for pixel formats whose first plane is 8-bit luma with one byte per pixel (what grey() copies as is).
bool hasPlanar8BitLuma(int format) {
  const AVPixFmtDescriptor* desc = av_pix_fmt_desc_get(static_cast<AVPixelFormat>(format));
  if (desc == nullptr) return false;
  if (desc->flags & (AV_PIX_FMT_FLAG_RGB | AV_PIX_FMT_FLAG_PAL | AV_PIX_FMT_FLAG_BITSTREAM | AV_PIX_FMT_FLAG_HWACCEL)) {
    return false;
  }
  return desc->nb_components >= 1 && desc->comp[0].plane == 0 && desc->comp[0].depth == 8 &&
         desc->comp[0].step == 1 && desc->comp[0].offset == 0 && desc->comp[0].shift == 0;
}

/// libswscale warns about the deprecated full-range "J" formats; map them to the plain ones plus a range flag.
AVPixelFormat unJ(AVPixelFormat format, bool& full_range) {
  switch (format) {
    case AV_PIX_FMT_YUVJ420P:
      full_range = true;
      return AV_PIX_FMT_YUV420P;
    case AV_PIX_FMT_YUVJ422P:
      full_range = true;
      return AV_PIX_FMT_YUV422P;
    case AV_PIX_FMT_YUVJ444P:
      full_range = true;
      return AV_PIX_FMT_YUV444P;
    case AV_PIX_FMT_YUVJ440P:
      full_range = true;
      return AV_PIX_FMT_YUV440P;
    default:
      return format;
  }
}

}  // namespace

struct H264Decoder::Impl {
  H264DecoderConfig config;
  bool ok = false;
  H264Error init_error{H264ErrorCode::kInitFailed, 0, "decoder not initialised"};
  CodecContextPtr ctx;
  PacketPtr packet;
  FramePtr picture;   ///< the current picture (unreferenced when there is none)
  FramePtr received;  ///< receive_frame target
  SwsContextPtr sws;  ///< cached BGR conversion
  struct SwsKey {
    int width = 0, height = 0, format = -1, colorspace = -1;
    bool full_range = false;
    bool operator==(const SwsKey& o) const {
      return width == o.width && height == o.height && format == o.format && colorspace == o.colorspace &&
             full_range == o.full_range;
    }
  } sws_key;
  SwsContextPtr grey_sws;  ///< for luma that is not 8-bit (fuzzed High 10 streams)
  SwsKey grey_sws_key;

  bool waiting = true;
  bool have_last = false;
  bool last_was_empty = false;
  std::uint32_t last_frame_number = 0;
  bool has_picture = false;
  int pic_width = 0, pic_height = 0;
  std::uint32_t pic_frame_number = 0;
  H264DecoderStats stats;

  void open() {
    const AVCodec* codec = avcodec_find_decoder(AV_CODEC_ID_H264);
    if (codec == nullptr) {
      init_error = {H264ErrorCode::kInitFailed, 0, "libavcodec has no H.264 decoder"};
      return;
    }
    ctx.reset(avcodec_alloc_context3(codec));
    packet.reset(av_packet_alloc());
    picture.reset(av_frame_alloc());
    received.reset(av_frame_alloc());
    if (!ctx || !packet || !picture || !received) {
      init_error = {H264ErrorCode::kOutOfMemory, 0, "cannot allocate the libavcodec decoder"};
      return;
    }
    // Frame threading delays output by thread_count - 1 frames; slice threading does not.
    ctx->thread_type = FF_THREAD_SLICE;
    ctx->thread_count = std::max(1, config.thread_count);
    ctx->flags |= AV_CODEC_FLAG_LOW_DELAY;
    const int err = avcodec_open2(ctx.get(), codec, nullptr);
    if (err < 0) {
      init_error = {H264ErrorCode::kInitFailed, 0, "avcodec_open2(h264) failed: " + libav::errorText(err)};
      ctx.reset();
      return;
    }
    ok = true;
  }

  void enterWaiting() { waiting = true; }

  Result<H264DecodeStatus, H264Error> fail(H264ErrorCode code, std::string message) {
    enterWaiting();
    return H264Error{code, 0, std::move(message)};
  }

  /// Every decode() starts by dropping the previous picture: grey()/bgr() refer to this call's result only.
  void beginFrame() {
    ++stats.frames_in;
    has_picture = false;
    if (picture) av_frame_unref(picture.get());
  }

  Result<H264DecodeStatus, H264Error> decode(const std::uint8_t* data, std::size_t size, const H264FrameInfo& info) {
    beginFrame();
    if (!ok) return init_error;

    if (size == 0) {
      // An empty frame (a PaVE advertisement) holds no picture, so it cannot break the reference chain. Whether
      // it takes its own frame_number or announces the next one, the next frame must not look like a gap.
      if (!have_last || info.frame_number == last_frame_number + 1u) {
        have_last = true;
        last_frame_number = info.frame_number;
        last_was_empty = true;
      }
      return H264DecodeStatus::kNoPicture;  // (an empty packet would mean "drain" to libavcodec)
    }
    if (have_last) {
      // Unsigned arithmetic: the counter wraps without a gap.
      const bool consecutive = info.frame_number == last_frame_number + 1u ||
                               (last_was_empty && info.frame_number == last_frame_number);
      if (!consecutive) {
        ++stats.gaps;
        enterWaiting();
      }
    }
    have_last = true;
    last_frame_number = info.frame_number;
    last_was_empty = false;

    if (data == nullptr) return fail(H264ErrorCode::kBadInput, "null payload with a size of " + std::to_string(size));
    if (size > config.max_payload_size || size > static_cast<std::size_t>(std::numeric_limits<int>::max() - AV_INPUT_BUFFER_PADDING_SIZE)) {
      // The frame is lost, so its successors have no reference: same as a gap.
      return fail(H264ErrorCode::kBadInput, "payload of " + std::to_string(size) + " bytes above the cap of " +
                                                std::to_string(config.max_payload_size));
    }

    const H264AccessUnitInfo au = scanAccessUnit(data, size);
    if (au.has_idr_slice) ++stats.idr_frames;
    const bool typed_idr = info.frame_type == PaveFrameType::kIdr;
    const bool typed_known = info.frame_type != PaveFrameType::kUnknown;
    if ((typed_idr && !au.has_idr_slice) || (au.has_idr_slice && typed_known && !typed_idr)) {
      ++stats.frame_type_mismatches;
    }

    bool resuming = false;
    if (waiting) {
      if (au.has_idr_slice) {
        waiting = false;
        resuming = true;
      } else if (au.slice_count > 0) {
        ++stats.frames_dropped_waiting_for_idr;
        return H264DecodeStatus::kDroppedWaitingForIdr;
      }
      // No slice at all (parameter sets, SEI): let libavcodec learn them, nothing is shown.
    }

    // One copy of the compressed bytes into a refcounted, zero-padded packet that libavcodec can keep a reference
    // to without copying again.
    av_packet_unref(packet.get());
    if (av_new_packet(packet.get(), static_cast<int>(size)) < 0) {
      return fail(H264ErrorCode::kOutOfMemory, "cannot allocate a packet of " + std::to_string(size) + " bytes");
    }
    std::memcpy(packet->data, data, size);
    packet->pts = info.frame_number;
    if (au.has_idr_slice) packet->flags |= AV_PKT_FLAG_KEY;

    int err = avcodec_send_packet(ctx.get(), packet.get());
    av_packet_unref(packet.get());
    if (err == AVERROR_INVALIDDATA && au.slice_count == 0) {
      // libavcodec's H.264 decoder stores the parameter sets, then reports "no frame" for a packet without a
      // slice: nothing was lost, the references are intact.
      return H264DecodeStatus::kNoPicture;
    }
    if (err < 0) {
      ++stats.decode_errors;
      return fail(H264ErrorCode::kDecodeFailed, "libavcodec rejected frame " + std::to_string(info.frame_number) +
                                                    ": " + libav::errorText(err));
    }
    bool got = false;
    bool corrupt = false;
    while ((err = avcodec_receive_frame(ctx.get(), received.get())) == 0) {
      // Low delay gives at most one picture per access unit. If a hostile stream makes more, keep the newest,
      // which may reference the others: any of them corrupt makes it untrustworthy.
      corrupt = corrupt || (received->flags & AV_FRAME_FLAG_CORRUPT) != 0 || received->decode_error_flags != 0;
      av_frame_unref(picture.get());
      av_frame_move_ref(picture.get(), received.get());
      got = true;
    }
    if (err != AVERROR(EAGAIN) && err != AVERROR_EOF) {
      ++stats.decode_errors;
      av_frame_unref(picture.get());
      return fail(H264ErrorCode::kDecodeFailed,
                  "libavcodec failed on frame " + std::to_string(info.frame_number) + ": " + libav::errorText(err));
    }
    if (!got) {
      // A slice that produced nothing cannot serve as a reference: an IDR that did so does not end the wait.
      if (resuming) waiting = true;
      return H264DecodeStatus::kNoPicture;
    }
    if (corrupt) {
      ++stats.corrupt_frames;
      av_frame_unref(picture.get());
      return fail(H264ErrorCode::kCorruptFrame, "libavcodec flagged frame " + std::to_string(info.frame_number) +
                                                    " corrupt or concealed: waiting for the next IDR");
    }
    if (picture->width <= 0 || picture->height <= 0 || picture->data[0] == nullptr) {
      av_frame_unref(picture.get());
      return fail(H264ErrorCode::kUnsupportedFormat, "libavcodec returned an empty picture");
    }
    pic_width = info.display_width > 0 ? std::min<int>(info.display_width, picture->width) : picture->width;
    pic_height = info.display_height > 0 ? std::min<int>(info.display_height, picture->height) : picture->height;
    pic_frame_number = picture->pts != AV_NOPTS_VALUE ? static_cast<std::uint32_t>(picture->pts) : info.frame_number;
    has_picture = true;
    ++stats.frames_decoded;
    return H264DecodeStatus::kPicture;
  }

  /// Converts the current picture with a cached libswscale context to @p dst_format into @p out.
  bool convert(SwsContextPtr& context, SwsKey& key, AVPixelFormat dst_format, cv::Mat& out) {
    bool full_range = picture->color_range == AVCOL_RANGE_JPEG;
    const AVPixelFormat src_format = unJ(static_cast<AVPixelFormat>(picture->format), full_range);
    const int colorspace = picture->colorspace == AVCOL_SPC_BT709 ? SWS_CS_ITU709 : SWS_CS_ITU601;
    const SwsKey wanted{pic_width, pic_height, src_format, colorspace, full_range};
    if (!context || !(key == wanted)) {
      // Same size in and out: libswscale picks its unscaled (SIMD) converters, the flag only names a fallback.
      context.reset(sws_getContext(pic_width, pic_height, src_format, pic_width, pic_height, dst_format, SWS_BILINEAR,
                                   nullptr, nullptr, nullptr));
      if (!context) {
        key = SwsKey{};
        return false;
      }
      const int* coefficients = sws_getCoefficients(colorspace);
      sws_setColorspaceDetails(context.get(), coefficients, full_range ? 1 : 0, coefficients, 1, 0, 1 << 16, 1 << 16);
      key = wanted;
    }
    uint8_t* dst[4] = {out.data, nullptr, nullptr, nullptr};
    int dst_stride[4] = {static_cast<int>(out.step[0]), 0, 0, 0};
    const int lines = sws_scale(context.get(), picture->data, picture->linesize, 0, pic_height, dst, dst_stride);
    return lines == pic_height;
  }

  bool grey(cv::Mat& out) {
    if (!has_picture) return false;
    out.create(pic_height, pic_width, CV_8UC1);
    if (hasPlanar8BitLuma(picture->format) && picture->linesize[0] > 0) {
      const std::uint8_t* src = picture->data[0];
      const std::size_t src_step = static_cast<std::size_t>(picture->linesize[0]);
      for (int y = 0; y < pic_height; ++y) {
        std::memcpy(out.ptr<std::uint8_t>(y), src + y * src_step, static_cast<std::size_t>(pic_width));
      }
      return true;
    }
    return convert(grey_sws, grey_sws_key, AV_PIX_FMT_GRAY8, out);
  }

  bool bgr(cv::Mat& out) {
    if (!has_picture) return false;
    out.create(pic_height, pic_width, CV_8UC3);
    return convert(sws, sws_key, AV_PIX_FMT_BGR24, out);
  }

  cv::Mat greyView() const {
    if (!has_picture || !hasPlanar8BitLuma(picture->format) || picture->linesize[0] <= 0) return cv::Mat();
    return cv::Mat(pic_height, pic_width, CV_8UC1, picture->data[0], static_cast<std::size_t>(picture->linesize[0]));
  }

  void reset() {
    has_picture = false;
    if (picture) av_frame_unref(picture.get());
    if (ctx) avcodec_flush_buffers(ctx.get());
    waiting = true;
    have_last = false;
    last_was_empty = false;
  }
};

H264Decoder::H264Decoder(H264DecoderConfig config) : impl_(std::make_unique<Impl>()) {
  impl_->config = config;
  impl_->open();
}

H264Decoder::~H264Decoder() = default;
H264Decoder::H264Decoder(H264Decoder&&) noexcept = default;
H264Decoder& H264Decoder::operator=(H264Decoder&&) noexcept = default;

bool H264Decoder::ok() const { return impl_->ok; }
const H264Error& H264Decoder::initError() const { return impl_->init_error; }

Result<H264DecodeStatus, H264Error> H264Decoder::decode(const std::uint8_t* data, std::size_t size,
                                                        const H264FrameInfo& info) {
  return impl_->decode(data, size, info);
}

Result<H264DecodeStatus, H264Error> H264Decoder::decode(const PaveFrame& frame) {
  if (frame.header.video_codec != kPaveCodecH264) {
    impl_->beginFrame();
    return impl_->fail(H264ErrorCode::kBadInput, "PaVE frame " + std::to_string(frame.header.frame_number) +
                                                     " has video_codec " +
                                                     std::to_string(frame.header.video_codec) + ", not H.264 (4)");
  }
  H264FrameInfo info;
  info.frame_number = frame.header.frame_number;
  info.frame_type = frame.header.frame_type;
  info.display_width = frame.header.display_width;
  info.display_height = frame.header.display_height;
  return impl_->decode(frame.payload.data(), frame.payload.size(), info);
}

bool H264Decoder::hasPicture() const { return impl_->has_picture; }
int H264Decoder::width() const { return impl_->has_picture ? impl_->pic_width : 0; }
int H264Decoder::height() const { return impl_->has_picture ? impl_->pic_height : 0; }
std::uint32_t H264Decoder::pictureFrameNumber() const { return impl_->pic_frame_number; }
bool H264Decoder::grey(cv::Mat& out) { return impl_->grey(out); }
bool H264Decoder::bgr(cv::Mat& out) { return impl_->bgr(out); }
cv::Mat H264Decoder::greyView() const { return impl_->greyView(); }
void H264Decoder::reset() { impl_->reset(); }
const H264DecoderStats& H264Decoder::stats() const { return impl_->stats; }
bool H264Decoder::waitingForIdr() const { return impl_->waiting; }

}  // namespace core
}  // namespace ardrone_nav
