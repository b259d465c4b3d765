/**
 * @file pave.h
 * @brief PaVE ("Parrot Video Encapsulation"): the framing of the AR.Drone 2.0 video stream on TCP 5555.
 *
 * The drone sends a byte stream of `[PaVE header][payload]` records; the payload is one H.264 Annex-B access
 * unit. TCP delivers that stream in arbitrary chunks, so the client side (PaveReader) reassembles headers and
 * payloads across reads, skips `header_size` bytes whatever the firmware sends (64 or 68), and resynchronises on the
 * next "PaVE" signature after garbage. The drone side (PaveWriter, used by the simulator) frames payloads
 * byte-exactly like the firmware. Nothing here throws on untrusted input: errors are values.
 *
 * Header layout (all little-endian, packed):
 *
 * | off | type      | field                                     |
 * |-----|-----------|-------------------------------------------|
 * | 0   | char[4]   | "PaVE"                                    |
 * | 4   | uint8     | version (2)                               |
 * | 5   | uint8     | video_codec (4 = H.264)                   |
 * | 6   | uint16    | header_size                               |
 * | 8   | uint32    | payload_size                              |
 * | 12  | uint16 x2 | encoded width, height (640 x 368)         |
 * | 16  | uint16 x2 | display width, height (640 x 360)         |
 * | 20  | uint32    | frame_number                              |
 * | 24  | uint32    | timestamp (ms)                            |
 * | 28  | uint8 x2  | total_chunks, chunk_index                 |
 * | 30  | uint8     | frame_type: 1 IDR, 2 I, 3 P, 4 headers    |
 * | 31  | uint8     | control: bit 0 advertisement, bit 1 last  |
 * | 32  | uint32 x2 | stream byte position (low, high)          |
 * | 40  | uint16    | stream_id                                 |
 * | 42  | uint8 x2  | total_slices, slice_index                 |
 * | 44  | uint8 x2  | header1_size, header2_size (SPS, PPS)     |
 * | 46  | uint8 x2  | reserved                                  |
 * | 48  | uint32    | advertised_size                           |
 * | 52  | ...       | reserved up to header_size                |
 */
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {

/// Size of the header every firmware sends at least; the fields end at byte 52, the rest is reserved.
constexpr std::size_t kPaveMinHeaderSize = 64;
/// The larger header some firmware versions send (4 more reserved bytes).
constexpr std::size_t kPaveLongHeaderSize = 68;
/// Default upper bound on header_size accepted by the reader: far above any firmware, small enough to be bounded.
constexpr std::size_t kPaveDefaultMaxHeaderSize = 256;
/// Default upper bound on payload_size accepted by the reader (a 640x368 H.264 frame is tens of KiB).
constexpr std::size_t kPaveDefaultMaxPayloadSize = 4u << 20;

constexpr std::uint8_t kPaveVersion = 2;       ///< the version the SDK 2.0 firmware sends
constexpr std::uint8_t kPaveCodecH264 = 4;     ///< video_codec value for H.264

/// Bits of PaveHeader::control.
constexpr std::uint8_t kPaveControlAdvertisement = 0x01;  ///< advertisement: the frame carries no data
constexpr std::uint8_t kPaveControlLastFrame = 0x02;      ///< last frame of the stream

/// PaveHeader::frame_type. The underlying type is the wire byte, so unknown values survive a parse/serialize.
enum class PaveFrameType : std::uint8_t {
  kUnknown = 0,
  kIdr = 1,      ///< IDR frame (SPS + PPS + IDR slice on the drone)
  kI = 2,        ///< non-IDR intra frame
  kP = 3,        ///< predicted frame
  kHeaders = 4,  ///< parameter sets only
};

/// A printable name for a frame type ("IDR", "I", "P", "headers", "unknown(N)").
std::string toString(PaveFrameType type);

/// Every field of the PaVE header, in wire order. Defaults are what the drone sends for its 640x360 stream.
struct PaveHeader {
  std::array<char, 4> signature{{'P', 'a', 'V', 'E'}};
  std::uint8_t version = kPaveVersion;
  std::uint8_t video_codec = kPaveCodecH264;
  std::uint16_t header_size = kPaveMinHeaderSize;  ///< bytes from the signature to the payload (>= 64)
  std::uint32_t payload_size = 0;
  std::uint16_t encoded_width = 640;
  std::uint16_t encoded_height = 368;
  std::uint16_t display_width = 640;
  std::uint16_t display_height = 360;
  std::uint32_t frame_number = 0;
  std::uint32_t timestamp_ms = 0;
  std::uint8_t total_chunks = 1;
  std::uint8_t chunk_index = 0;
  PaveFrameType frame_type = PaveFrameType::kUnknown;
  std::uint8_t control = 0;                        ///< kPaveControl* bits
  std::uint32_t stream_position_low = 0;           ///< low 32 bits of the frame's byte position in the stream
  std::uint32_t stream_position_high = 0;          ///< high 32 bits
  std::uint16_t stream_id = 0;
  std::uint8_t total_slices = 1;
  std::uint8_t slice_index = 0;
  std::uint8_t header1_size = 0;                   ///< SPS size in the payload, start code included (0: none)
  std::uint8_t header2_size = 0;                   ///< PPS size in the payload, start code included (0: none)
  std::uint32_t advertised_size = 0;

  /// The 64-bit stream byte position from its two halves.
  std::uint64_t streamPosition() const {
    return (static_cast<std::uint64_t>(stream_position_high) << 32) | stream_position_low;
  }
  /// Sets both halves of the stream byte position.
  void setStreamPosition(std::uint64_t position) {
    stream_position_low = static_cast<std::uint32_t>(position);
    stream_position_high = static_cast<std::uint32_t>(position >> 32);
  }
  bool isAdvertisement() const { return (control & kPaveControlAdvertisement) != 0; }
  bool isLastFrame() const { return (control & kPaveControlLastFrame) != 0; }
};

/// What went wrong in PaVE parsing, writing or stream reassembly.
enum class PaveErrorCode {
  kTruncated,        ///< fewer bytes than a header, or the stream ended inside a frame
  kBadSignature,     ///< the bytes do not start with "PaVE"
  kBadHeaderSize,    ///< header_size below 64 or above the configured cap
  kPayloadTooLarge,  ///< payload_size above the configured cap
  kGarbageSkipped,   ///< reader event: bytes that belong to no frame were skipped to resynchronise
};

/// A printable name for an error code ("truncated", "bad_signature", ...).
const char* toString(PaveErrorCode code);

using PaveError = DecodeError<PaveErrorCode>;

/// Limits applied to untrusted headers. Anything outside is an error, so memory stays bounded.
struct PaveLimits {
  std::size_t max_header_size = kPaveDefaultMaxHeaderSize;
  std::size_t max_payload_size = kPaveDefaultMaxPayloadSize;
};

/**
 * @brief Parses and validates a PaVE header from the first bytes of @p data.
 *
 * Reads only the first kPaveMinHeaderSize bytes (the fields end at 52; bytes up to header_size are reserved), so
 * @p size must be at least 64 even when header_size is larger. Checks the signature, 64 <= header_size <=
 * limits.max_header_size and payload_size <= limits.max_payload_size. Version, codec and the other fields are
 * returned as sent: judging them is the caller's business (tools report them, the decoder copes).
 */
Result<PaveHeader, PaveError> parsePaveHeader(const std::uint8_t* data, std::size_t size,
                                              const PaveLimits& limits = PaveLimits{});

/**
 * @brief Appends the wire form of @p header to @p out: exactly header.header_size bytes, reserved bytes zero.
 *
 * Fails with kBadHeaderSize when header_size is below 64 (the fields would not fit) and leaves @p out unchanged.
 * The header is written as given (payload_size included): PaveWriter is the helper that fills the fields in.
 * @return the number of bytes appended.
 */
Result<std::size_t, PaveError> serializePaveHeader(const PaveHeader& header, std::vector<std::uint8_t>& out);

/// The per-frame fields a PaveWriter cannot know by itself.
struct PaveFrameInfo {
  PaveFrameType frame_type = PaveFrameType::kP;
  std::uint32_t timestamp_ms = 0;
  std::uint8_t header1_size = 0;  ///< SPS size in the payload with its start code (0 when the frame has none)
  std::uint8_t header2_size = 0;  ///< PPS size in the payload with its start code (0 when the frame has none)
  std::uint8_t control = 0;       ///< kPaveControl* bits
  std::uint16_t encoded_width = 640;
  std::uint16_t encoded_height = 368;
  std::uint16_t display_width = 640;
  std::uint16_t display_height = 360;
};

/// Stream-wide settings of a PaveWriter.
struct PaveWriterConfig {
  std::uint16_t header_size = kPaveMinHeaderSize;  ///< 64 like most firmware, or 68 (any value >= 64)
  std::uint16_t stream_id = 0;
  std::uint32_t first_frame_number = 0;
  std::uint8_t version = kPaveVersion;
  std::uint8_t video_codec = kPaveCodecH264;
};

/**
 * @brief The drone side: frames payloads into a PaVE byte stream, byte-exact like the firmware.
 *
 * Numbers frames consecutively from config.first_frame_number, sets the stream byte position to the number of
 * payload bytes written before the frame, one chunk and one slice per frame, advertised_size = payload_size.
 */
class PaveWriter {
 public:
  explicit PaveWriter(PaveWriterConfig config = PaveWriterConfig{});

  /**
   * @brief Appends one header and @p size payload bytes to @p out.
   * @return the header written; an error (kBadHeaderSize, kPayloadTooLarge for more than 4 GiB) leaves @p out and
   *         the frame counter unchanged.
   */
  Result<PaveHeader, PaveError> write(const PaveFrameInfo& info, const std::uint8_t* payload, std::size_t size,
                                      std::vector<std::uint8_t>& out);

  /// The frame_number the next write() uses. Setting it lets a simulator skip frames to produce a gap.
  std::uint32_t nextFrameNumber() const { return next_frame_number_; }
  void setNextFrameNumber(std::uint32_t frame_number) { next_frame_number_ = frame_number; }

  /// Payload bytes written so far (the next frame's stream byte position).
  std::uint64_t streamPosition() const { return stream_position_; }

  const PaveWriterConfig& config() const { return config_; }

 private:
  PaveWriterConfig config_;
  std::uint32_t next_frame_number_;
  std::uint64_t stream_position_ = 0;
};

/// One reassembled frame: the parsed header and its payload, which the consumer may move out.
struct PaveFrame {
  PaveHeader header;
  std::vector<std::uint8_t> payload;  ///< exactly header.payload_size bytes
  std::uint64_t stream_offset = 0;    ///< absolute offset of the 'P' of "PaVE" in the bytes fed to the reader
};

/// Something the reader skipped or rejected; it never stops reading.
struct PaveReaderEvent {
  PaveErrorCode code = PaveErrorCode::kGarbageSkipped;
  std::uint64_t offset = 0;  ///< absolute stream offset where the skipped bytes or the bad header start
  std::uint64_t bytes = 0;   ///< bytes skipped (kGarbageSkipped) or held by the dropped partial frame (kTruncated)
  std::string message;       ///< names the field and value that were wrong, for logs and tools
};

/// Counters of a PaveReader since construction or reset().
struct PaveReaderStats {
  std::uint64_t bytes_fed = 0;
  std::uint64_t frames = 0;            ///< complete frames produced
  std::uint64_t garbage_bytes = 0;     ///< bytes that belonged to no frame (including rejected headers)
  std::uint64_t bad_headers = 0;       ///< "PaVE" signatures whose header was rejected
  std::uint64_t truncated_frames = 0;  ///< partial frames dropped by finish()
  std::uint64_t events_dropped = 0;    ///< events not queued because the event queue was full
};

/// Settings of a PaveReader.
struct PaveReaderConfig {
  PaveLimits limits;
  std::size_t max_queued_events = 256;  ///< bounds memory when nobody drains events (hostile input)
};

/**
 * @brief The client side: reassembles PaVE frames from arbitrary chunks of the TCP byte stream.
 *
 * Feed it whatever recv() returned, then pull frames with nextFrame() and events with nextEvent(). Frames come out
 * in stream order, identical however the stream was split. Payload bytes are copied exactly once, from the chunk
 * into the frame's vector (preallocated from payload_size), and nextFrame() moves that vector out. Header bytes are
 * staged in a small buffer so that a header split across reads and resynchronisation after a rejected header work.
 *
 * Bytes that belong to no frame are skipped up to the next "PaVE" signature and reported as one kGarbageSkipped
 * event per contiguous run (emitted when the run ends). A signature whose header_size is below 64 or above the cap,
 * or whose payload_size is above the cap, is reported (kBadHeaderSize / kPayloadTooLarge) and the search for a
 * signature resumes at the byte after its 'P', so a real frame hidden in the rejected bytes is still found.
 * Memory is bounded by the caps, by the unread frames and by max_queued_events.
 *
 * Not thread-safe: one owner (the video thread) feeds and pulls.
 */
class PaveReader {
 public:
  explicit PaveReader(PaveReaderConfig config = PaveReaderConfig{});

  /// Consumes @p size bytes of the stream; completed frames and events become available to nextFrame()/nextEvent().
  void feed(const std::uint8_t* data, std::size_t size);

  /**
   * @brief Declares the end of the stream: reports a pending partial frame (kTruncated, never delivered) and a
   * pending garbage run, then resets the reassembly state so that a new stream can be fed. Offsets keep counting.
   */
  void finish();

  /// Moves the oldest complete frame into @p frame; false when none is ready (@p frame is then untouched).
  bool nextFrame(PaveFrame& frame);

  /// Moves the oldest event into @p event; false when none is queued.
  bool nextEvent(PaveReaderEvent& event);

  /// Frames ready to be pulled.
  std::size_t framesReady() const { return frames_.size(); }

  /// Absolute offset of the next byte feed() will see (= bytes fed so far).
  std::uint64_t streamOffset() const { return stream_offset_; }

  const PaveReaderStats& stats() const { return stats_; }

  /// Forgets all state, queued frames, events and counters; offsets restart at 0.
  void reset();

 private:
  enum class State { kSync, kHeader, kHeaderExtra, kPayload };

  void consume(const std::uint8_t* data, std::size_t size);
  std::size_t consumeSync(const std::uint8_t* data, std::size_t size);
  void signatureFound();
  void headerComplete();
  void rejectHeader(const PaveError& error);
  void frameComplete();
  void addGarbage(std::uint64_t offset, std::size_t n);
  void closeGarbageRun();
  void pushEvent(PaveReaderEvent event);

  PaveReaderConfig config_;
  State state_ = State::kSync;
  std::uint64_t stream_offset_ = 0;    ///< absolute offset of the next byte consume() sees
  std::vector<std::uint8_t> staged_;   ///< header bytes (or a signature prefix) starting at staged_offset_
  std::uint64_t staged_offset_ = 0;
  std::size_t header_extra_left_ = 0;  ///< reserved header bytes still to skip beyond 64
  PaveFrame current_;                  ///< the frame being filled
  std::uint64_t garbage_start_ = 0;
  std::uint64_t garbage_run_ = 0;      ///< bytes in the current garbage run (not yet reported)
  std::deque<PaveFrame> frames_;
  std::deque<PaveReaderEvent> events_;
  PaveReaderStats stats_;
};

}  // namespace core
}  // namespace ardrone_nav
