#include "ardrone_nav/core/video/h264_encoder.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <utility>

#include "libav_util.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavutil/dict.h>
#include <libavutil/error.h>
#include <libavutil/frame.h>
#include <libavutil/rational.h>
#include <libswscale/swscale.h>
}

namespace ardrone_nav {
namespace core {

namespace {

struct DictGuard {
  AVDictionary* dict = nullptr;
  ~DictGuard() { av_dict_free(&dict); }
};
/// Releases the packet's payload (not the packet) at the end of a scope.
struct PacketUnref {
  void operator()(AVPacket* p) const { av_packet_unref(p); }
};

int roundUpToMacroblock(int n) { return (n + 15) & ~15; }

/// Repeats the last column and line of a width x height image over a plane of coded_width x coded_height: edge
/// replication costs the encoder almost nothing, where black bars would add an edge to code.
void padPlane(std::uint8_t* plane, int stride, int width, int height, int coded_width, int coded_height) {
  if (coded_width > width) {
    for (int y = 0; y < height; ++y) {
      std::uint8_t* row = plane + static_cast<std::ptrdiff_t>(y) * stride;
      std::memset(row + width, row[width - 1], static_cast<std::size_t>(coded_width - width));
    }
  }
  const std::uint8_t* last = plane + static_cast<std::ptrdiff_t>(height - 1) * stride;
  for (int y = height; y < coded_height; ++y) {
    std::memcpy(plane + static_cast<std::ptrdiff_t>(y) * stride, last, static_cast<std::size_t>(coded_width));
  }
}

}  // namespace

struct H264Encoder::Impl {
  H264EncoderConfig config;
  int coded_width = 0;
  int coded_height = 0;
  bool ok = false;
  H264Error init_error{H264ErrorCode::kInitFailed, 0, "encoder not initialised"};
  libav::CodecContextPtr ctx;
  libav::FramePtr frame;
  libav::PacketPtr packet;
  libav::SwsContextPtr bgr_to_yuv;
  std::int64_t next_index = 0;
  bool force_idr = false;
  bool chroma_neutral = false;  ///< chroma planes hold 128 from a previous grey frame

  /// Records why open() failed; the encoder then answers every encode() with this error.
  void openFailed(std::string message, H264ErrorCode code = H264ErrorCode::kInitFailed) {
    ctx.reset();
    init_error = H264Error{code, 0, std::move(message)};
  }

  void open() {
    if (config.width <= 0 || config.height <= 0 || (config.width % 2) != 0 || (config.height % 2) != 0 ||
        config.width > 4096 || config.height > 4096) {
      openFailed("image size " + std::to_string(config.width) + "x" + std::to_string(config.height) +
                 " must be even and within 4096x4096 (4:2:0 chroma)");
      return;
    }
    if (!(config.fps > 0.0 && config.fps <= 240.0)) {
      openFailed("fps " + std::to_string(config.fps) + " outside (0, 240]");
      return;
    }
    if (config.bitrate <= 0) {
      openFailed("bitrate " + std::to_string(config.bitrate) + " must be positive");
      return;
    }
    const int gop = config.gop > 0 ? config.gop : std::max(1, static_cast<int>(std::lround(config.fps)));
    coded_width = config.pad_to_macroblocks ? roundUpToMacroblock(config.width) : config.width;
    coded_height = config.pad_to_macroblocks ? roundUpToMacroblock(config.height) : config.height;

    const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
    if (codec == nullptr) {
      openFailed("libavcodec has no libx264 encoder (libavcodec built without libx264?)");
      return;
    }
    ctx.reset(avcodec_alloc_context3(codec));
    frame.reset(av_frame_alloc());
    packet.reset(av_packet_alloc());
    if (!ctx || !frame || !packet) {
      openFailed("cannot allocate the libavcodec encoder", H264ErrorCode::kOutOfMemory);
      return;
    }
    const AVRational rate = av_d2q(config.fps, 100000);
    ctx->width = coded_width;
    ctx->height = coded_height;
    ctx->pix_fmt = AV_PIX_FMT_YUV420P;
    ctx->framerate = rate;
    ctx->time_base = av_inv_q(rate);
    ctx->gop_size = gop;
    ctx->max_b_frames = 0;
    ctx->bit_rate = config.bitrate;
    // A one-second VBV bounds frame sizes (an IDR cannot take the link for long) without starving the IDRs.
    ctx->rc_max_rate = config.bitrate;
    ctx->rc_buffer_size = static_cast<int>(std::min<std::int64_t>(config.bitrate, std::numeric_limits<int>::max()));
    ctx->level = 30;
    ctx->thread_count = 1;
    // Full range so that a grey image is the luma plane unchanged; BT.601 like SD video.
    ctx->color_range = AVCOL_RANGE_JPEG;
    ctx->colorspace = AVCOL_SPC_SMPTE170M;
    ctx->color_primaries = AVCOL_PRI_SMPTE170M;
    ctx->color_trc = AVCOL_TRC_SMPTE170M;
    // No AV_CODEC_FLAG_GLOBAL_HEADER: x264 then repeats SPS/PPS in-band before every IDR, as a TCP client that
    // joins mid-stream needs.

    DictGuard options;
    av_dict_set(&options.dict, "preset", config.preset.c_str(), 0);
    av_dict_set(&options.dict, "tune", "zerolatency", 0);
    av_dict_set(&options.dict, "profile", "baseline", 0);
    av_dict_set(&options.dict, "forced-idr", "1", 0);
    // zerolatency turns on sliced threads (one slice per thread): one thread, one slice per frame like the drone.
    // No scene-cut IDRs, so IDRs come exactly once per GOP.
    av_dict_set(&options.dict, "x264-params",
                "threads=1:sliced-threads=0:slices=1:repeat-headers=1:annexb=1:aud=0:scenecut=0", 0);
    const int err = avcodec_open2(ctx.get(), codec, &options.dict);
    if (err < 0) {
      openFailed("avcodec_open2(libx264, preset " + config.preset + ") failed: " + libav::errorText(err));
      return;
    }
    // avcodec_open2 leaves the options it did not use in the dictionary: a typo must not pass silently.
    if (const AVDictionaryEntry* left = av_dict_get(options.dict, "", nullptr, AV_DICT_IGNORE_SUFFIX)) {
      openFailed(std::string("libx264 did not accept the option ") + left->key);
      return;
    }

    frame->format = AV_PIX_FMT_YUV420P;
    frame->width = coded_width;
    frame->height = coded_height;
    frame->color_range = AVCOL_RANGE_JPEG;
    if (av_frame_get_buffer(frame.get(), 0) < 0) {
      openFailed("cannot allocate the encoder's input picture", H264ErrorCode::kOutOfMemory);
      return;
    }
    // SWS_ACCURATE_RND: libswscale 6.7's unscaled BGR24 -> YUV420P shortcut ignores the full-range setting (its
    // luma came out in 16..235, 28 dB off OpenCV's grey); the accurate path honours it. FULL_CHR_H_INP filters
    // the chroma before subsampling. 0.5 ms per 640x360 frame.
    bgr_to_yuv.reset(sws_getContext(config.width, config.height, AV_PIX_FMT_BGR24, config.width, config.height,
                                    AV_PIX_FMT_YUV420P, SWS_BILINEAR | SWS_ACCURATE_RND | SWS_FULL_CHR_H_INP,
                                    nullptr, nullptr, nullptr));
    if (!bgr_to_yuv) {
      openFailed("cannot set up the BGR to YUV conversion");
      return;
    }
    const int* bt601 = sws_getCoefficients(SWS_CS_ITU601);
    sws_setColorspaceDetails(bgr_to_yuv.get(), bt601, 1, bt601, 1, 0, 1 << 16, 1 << 16);
    ok = true;
  }

  Result<H264EncodedFrame, H264Error> fail(H264ErrorCode code, std::string message) {
    return H264Error{code, 0, std::move(message)};
  }

  Result<H264EncodedFrame, H264Error> encode(const cv::Mat& image) {
    if (!ok) return init_error;
    if (image.empty() || image.dims != 2 || (image.type() != CV_8UC1 && image.type() != CV_8UC3) ||
        image.cols != config.width || image.rows != config.height) {
      return fail(H264ErrorCode::kBadInput,
                  "encoder needs a " + std::to_string(config.width) + "x" + std::to_string(config.height) +
                      " CV_8UC1 or CV_8UC3 image, got " + std::to_string(image.cols) + "x" +
                      std::to_string(image.rows) + " type " + std::to_string(image.type()));
    }
    // x264 copies the picture in, but stay correct if libavcodec ever keeps a reference.
    if (av_frame_make_writable(frame.get()) < 0) {
      return fail(H264ErrorCode::kOutOfMemory, "cannot make the encoder's input picture writable");
    }
    const int chroma_width = coded_width / 2;
    const int chroma_height = coded_height / 2;
    if (image.type() == CV_8UC1) {
      for (int y = 0; y < config.height; ++y) {
        std::memcpy(frame->data[0] + static_cast<std::ptrdiff_t>(y) * frame->linesize[0], image.ptr<std::uint8_t>(y),
                    static_cast<std::size_t>(config.width));
      }
      if (!chroma_neutral) {
        for (int plane = 1; plane <= 2; ++plane) {
          for (int y = 0; y < chroma_height; ++y) {
            std::memset(frame->data[plane] + static_cast<std::ptrdiff_t>(y) * frame->linesize[plane], 128,
                        static_cast<std::size_t>(chroma_width));
          }
        }
        chroma_neutral = true;
      }
    } else {
      const std::uint8_t* src[4] = {image.data, nullptr, nullptr, nullptr};
      const int src_stride[4] = {static_cast<int>(image.step[0]), 0, 0, 0};
      sws_scale(bgr_to_yuv.get(), src, src_stride, 0, config.height, frame->data, frame->linesize);
      padPlane(frame->data[1], frame->linesize[1], config.width / 2, config.height / 2, chroma_width, chroma_height);
      padPlane(frame->data[2], frame->linesize[2], config.width / 2, config.height / 2, chroma_width, chroma_height);
      chroma_neutral = false;
    }
    padPlane(frame->data[0], frame->linesize[0], config.width, config.height, coded_width, coded_height);

    frame->pts = next_index;
    frame->pict_type = force_idr ? AV_PICTURE_TYPE_I : AV_PICTURE_TYPE_NONE;
    int err = avcodec_send_frame(ctx.get(), frame.get());
    if (err < 0) return fail(H264ErrorCode::kEncodeFailed, "avcodec_send_frame failed: " + libav::errorText(err));
    force_idr = false;
    const std::int64_t index = next_index++;

    err = avcodec_receive_packet(ctx.get(), packet.get());
    if (err == AVERROR(EAGAIN)) {
      return fail(H264ErrorCode::kEncodeFailed,
                  "libx264 held frame " + std::to_string(index) + " back: zerolatency should output every frame");
    }
    if (err < 0) return fail(H264ErrorCode::kEncodeFailed, "avcodec_receive_packet failed: " + libav::errorText(err));
    const std::unique_ptr<AVPacket, PacketUnref> unref_at_exit(packet.get());

    H264EncodedFrame out;
    out.index = index;
    out.data.reserve(static_cast<std::size_t>(packet->size));
    appendWithoutSei(packet->data, static_cast<std::size_t>(packet->size), out.data);
    const H264AccessUnitInfo au = scanAccessUnit(out.data.data(), out.data.size());
    const bool idr = au.has_idr_slice || (packet->flags & AV_PKT_FLAG_KEY) != 0;
    out.pave.frame_type = idr ? PaveFrameType::kIdr : PaveFrameType::kP;
    if (au.sps_size > 255 || au.pps_size > 255) {
      return fail(H264ErrorCode::kEncodeFailed, "SPS (" + std::to_string(au.sps_size) + " bytes) or PPS (" +
                                                    std::to_string(au.pps_size) +
                                                    " bytes) too long for PaVE's 8-bit header sizes");
    }
    out.pave.header1_size = static_cast<std::uint8_t>(au.sps_size);
    out.pave.header2_size = static_cast<std::uint8_t>(au.pps_size);
    out.pave.encoded_width = static_cast<std::uint16_t>(coded_width);
    out.pave.encoded_height = static_cast<std::uint16_t>(coded_height);
    out.pave.display_width = static_cast<std::uint16_t>(config.width);
    out.pave.display_height = static_cast<std::uint16_t>(config.height);
    return out;
  }

  /// Copies the NAL units of an Annex-B buffer except SEI (type 6): x264's version SEI on the first frame would
  /// otherwise sit between PPS and slice, where the drone has none.
  static void appendWithoutSei(const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>& out) {
    std::size_t nal_begin = 0;  // start code of the current NAL
    bool in_nal = false;
    auto flush = [&](std::size_t end) {
      if (!in_nal) {
        out.insert(out.end(), data, data + end);  // bytes before the first start code (none from x264)
        return;
      }
      std::size_t header = nal_begin;
      while (header < end && data[header] == 0) ++header;
      ++header;  // past the 01 of the start code
      const bool sei = header < end && (data[header] & 0x1F) == 6;
      if (!sei) out.insert(out.end(), data + nal_begin, data + end);
    };
    std::size_t i = 0;
    while (i + 3 <= size) {
      if (data[i] == 0 && data[i + 1] == 0 && data[i + 2] == 1) {
        const std::size_t begin = (i > 0 && data[i - 1] == 0) ? i - 1 : i;
        flush(begin);
        nal_begin = begin;
        in_nal = true;
        i += 3;
      } else {
        ++i;
      }
    }
    flush(size);
  }
};

H264Encoder::H264Encoder(H264EncoderConfig config) : impl_(std::make_unique<Impl>()) {
  impl_->config = std::move(config);
  impl_->open();
}

H264Encoder::~H264Encoder() = default;
H264Encoder::H264Encoder(H264Encoder&&) noexcept = default;
H264Encoder& H264Encoder::operator=(H264Encoder&&) noexcept = default;

bool H264Encoder::ok() const { return impl_->ok; }
const H264Error& H264Encoder::initError() const { return impl_->init_error; }

Result<H264EncodedFrame, H264Error> H264Encoder::encode(const cv::Mat& image) { return impl_->encode(image); }

Result<PaveHeader, H264Error> H264Encoder::encodeToPave(const cv::Mat& image, std::uint32_t timestamp_ms,
                                                        PaveWriter& writer, std::vector<std::uint8_t>& out) {
  auto encoded = impl_->encode(image);
  if (!encoded) return encoded.error();
  H264EncodedFrame& frame = encoded.value();
  frame.pave.timestamp_ms = timestamp_ms;
  auto written = writer.write(frame.pave, frame.data.data(), frame.data.size(), out);
  if (!written) {
    return H264Error{H264ErrorCode::kEncodeFailed, 0, "PaVE framing failed: " + written.error().message};
  }
  return written.value();
}

void H264Encoder::requestIdr() { impl_->force_idr = true; }
int H264Encoder::codedWidth() const { return impl_->coded_width; }
int H264Encoder::codedHeight() const { return impl_->coded_height; }
const H264EncoderConfig& H264Encoder::config() const { return impl_->config; }

}  // namespace core
}  // namespace ardrone_nav
