#include "ardrone_nav/core/video/pave.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <utility>

#include "ardrone_nav/core/util/byte_io.h"

namespace ardrone_nav {
namespace core {

namespace {

constexpr char kSignature[4] = {'P', 'a', 'V', 'E'};
constexpr std::size_t kSignatureSize = sizeof(kSignature);
/// Bytes of the header that carry fields; the rest up to header_size is reserved.
constexpr std::size_t kPaveFieldsSize = 52;

bool isSignaturePrefix(const std::uint8_t* p, std::size_t n) {
  return n <= kSignatureSize && std::memcmp(p, kSignature, n) == 0;
}

}  // namespace

std::string toString(PaveFrameType type) {
  switch (type) {
    case PaveFrameType::kIdr:
      return "IDR";
    case PaveFrameType::kI:
      return "I";
    case PaveFrameType::kP:
      return "P";
    case PaveFrameType::kHeaders:
      return "headers";
    case PaveFrameType::kUnknown:
      break;
  }
  return "unknown(" + std::to_string(static_cast<unsigned>(type)) + ")";
}

const char* toString(PaveErrorCode code) {
  switch (code) {
    case PaveErrorCode::kTruncated:
      return "truncated";
    case PaveErrorCode::kBadSignature:
      return "bad_signature";
    case PaveErrorCode::kBadHeaderSize:
      return "bad_header_size";
    case PaveErrorCode::kPayloadTooLarge:
      return "payload_too_large";
    case PaveErrorCode::kGarbageSkipped:
      return "garbage_skipped";
  }
  return "unknown";
}

Result<PaveHeader, PaveError> parsePaveHeader(const std::uint8_t* data, std::size_t size, const PaveLimits& limits) {
  if (data == nullptr || size < kPaveMinHeaderSize) {
    return PaveError{PaveErrorCode::kTruncated, size,
                     "PaVE header needs " + std::to_string(kPaveMinHeaderSize) + " bytes, got " + std::to_string(size)};
  }
  if (std::memcmp(data, kSignature, kSignatureSize) != 0) {
    return PaveError{PaveErrorCode::kBadSignature, 0, "PaVE signature missing (expected \"PaVE\")"};
  }
  PaveHeader h;
  ByteReader r(data, size);
  // Every read below is within the 64 bytes checked above, so the results need no check.
  for (char& c : h.signature) r.read(c);
  r.read(h.version);
  r.read(h.video_codec);
  r.read(h.header_size);
  r.read(h.payload_size);
  r.read(h.encoded_width);
  r.read(h.encoded_height);
  r.read(h.display_width);
  r.read(h.display_height);
  r.read(h.frame_number);
  r.read(h.timestamp_ms);
  r.read(h.total_chunks);
  r.read(h.chunk_index);
  std::uint8_t frame_type = 0;
  r.read(frame_type);
  h.frame_type = static_cast<PaveFrameType>(frame_type);
  r.read(h.control);
  r.read(h.stream_position_low);
  r.read(h.stream_position_high);
  r.read(h.stream_id);
  r.read(h.total_slices);
  r.read(h.slice_index);
  r.read(h.header1_size);
  r.read(h.header2_size);
  r.skip(2);  // reserved
  r.read(h.advertised_size);

  if (h.header_size < kPaveMinHeaderSize || h.header_size > limits.max_header_size) {
    return PaveError{PaveErrorCode::kBadHeaderSize, 6,
                     "PaVE header_size " + std::to_string(h.header_size) + " outside [" +
                         std::to_string(kPaveMinHeaderSize) + ", " + std::to_string(limits.max_header_size) + "]"};
  }
  if (h.payload_size > limits.max_payload_size) {
    return PaveError{PaveErrorCode::kPayloadTooLarge, 8,
                     "PaVE payload_size " + std::to_string(h.payload_size) + " above the cap of " +
                         std::to_string(limits.max_payload_size) + " bytes"};
  }
  return h;
}

Result<std::size_t, PaveError> serializePaveHeader(const PaveHeader& h, std::vector<std::uint8_t>& out) {
  if (h.header_size < kPaveMinHeaderSize) {
    return PaveError{PaveErrorCode::kBadHeaderSize, 6,
                     "PaVE header_size " + std::to_string(h.header_size) + " below " +
                         std::to_string(kPaveMinHeaderSize)};
  }
  const std::size_t start = out.size();
  ByteWriter w(out);
  w.writeBytes(h.signature.data(), h.signature.size());
  w.write(h.version);
  w.write(h.video_codec);
  w.write(h.header_size);
  w.write(h.payload_size);
  w.write(h.encoded_width);
  w.write(h.encoded_height);
  w.write(h.display_width);
  w.write(h.display_height);
  w.write(h.frame_number);
  w.write(h.timestamp_ms);
  w.write(h.total_chunks);
  w.write(h.chunk_index);
  w.write(static_cast<std::uint8_t>(h.frame_type));
  w.write(h.control);
  w.write(h.stream_position_low);
  w.write(h.stream_position_high);
  w.write(h.stream_id);
  w.write(h.total_slices);
  w.write(h.slice_index);
  w.write(h.header1_size);
  w.write(h.header2_size);
  w.writeZeros(2);  // reserved
  w.write(h.advertised_size);
  static_assert(kPaveFieldsSize <= kPaveMinHeaderSize, "fields must fit the minimal header");
  w.writeZeros(h.header_size - (out.size() - start));
  return out.size() - start;
}

// ---------------------------------------------------------------------------------------------------------------
// PaveWriter

PaveWriter::PaveWriter(PaveWriterConfig config)
    : config_(config), next_frame_number_(config.first_frame_number) {}

Result<PaveHeader, PaveError> PaveWriter::write(const PaveFrameInfo& info, const std::uint8_t* payload,
                                                std::size_t size, std::vector<std::uint8_t>& out) {
  if (size > std::numeric_limits<std::uint32_t>::max()) {
    return PaveError{PaveErrorCode::kPayloadTooLarge, 8,
                     "payload of " + std::to_string(size) + " bytes does not fit PaVE's 32-bit payload_size"};
  }
  if (size > 0 && payload == nullptr) {
    return PaveError{PaveErrorCode::kTruncated, 0, "null payload pointer with a non-zero size"};
  }
  PaveHeader h;
  h.version = config_.version;
  h.video_codec = config_.video_codec;
  h.header_size = config_.header_size;
  h.payload_size = static_cast<std::uint32_t>(size);
  h.encoded_width = info.encoded_width;
  h.encoded_height = info.encoded_height;
  h.display_width = info.display_width;
  h.display_height = info.display_height;
  h.frame_number = next_frame_number_;
  h.timestamp_ms = info.timestamp_ms;
  h.total_chunks = 1;
  h.chunk_index = 0;
  h.frame_type = info.frame_type;
  h.control = info.control;
  h.setStreamPosition(stream_position_);
  h.stream_id = config_.stream_id;
  h.total_slices = 1;
  h.slice_index = 0;
  h.header1_size = info.header1_size;
  h.header2_size = info.header2_size;
  h.advertised_size = static_cast<std::uint32_t>(size);

  const std::size_t start = out.size();
  out.reserve(start + config_.header_size + size);
  auto written = serializePaveHeader(h, out);
  if (!written) {
    out.resize(start);
    return written.error();
  }
  if (size > 0) out.insert(out.end(), payload, payload + size);
  ++next_frame_number_;
  stream_position_ += size;
  return h;
}

// ---------------------------------------------------------------------------------------------------------------
// PaveReader

PaveReader::PaveReader(PaveReaderConfig config) : config_(config) {
  // A limit below the minimum would reject every header; clamp so that the reader still works.
  config_.limits.max_header_size = std::max(config_.limits.max_header_size, kPaveMinHeaderSize);
  staged_.reserve(kPaveMinHeaderSize);
}

void PaveReader::reset() {
  state_ = State::kSync;
  stream_offset_ = 0;
  staged_.clear();
  staged_offset_ = 0;
  header_extra_left_ = 0;
  current_ = PaveFrame{};
  garbage_start_ = 0;
  garbage_run_ = 0;
  frames_.clear();
  events_.clear();
  stats_ = PaveReaderStats{};
}

void PaveReader::feed(const std::uint8_t* data, std::size_t size) {
  if (data == nullptr || size == 0) return;
  stats_.bytes_fed += size;
  consume(data, size);
}

void PaveReader::consume(const std::uint8_t* data, std::size_t size) {
  while (size > 0) {
    std::size_t used = 0;
    switch (state_) {
      case State::kSync:
        used = consumeSync(data, size);
        break;
      case State::kHeader: {
        used = std::min(size, kPaveMinHeaderSize - staged_.size());
        staged_.insert(staged_.end(), data, data + used);
        stream_offset_ += used;
        if (staged_.size() == kPaveMinHeaderSize) {
          // headerComplete() may re-consume staged bytes after a rejection; it leaves stream_offset_ where it was.
          headerComplete();
        }
        break;
      }
      case State::kHeaderExtra:
        used = std::min<std::size_t>(size, header_extra_left_);
        header_extra_left_ -= used;
        stream_offset_ += used;
        if (header_extra_left_ == 0) {
          state_ = State::kPayload;
          if (current_.header.payload_size == 0) frameComplete();
        }
        break;
      case State::kPayload: {
        std::vector<std::uint8_t>& payload = current_.payload;
        used = std::min<std::size_t>(size, current_.header.payload_size - payload.size());
        payload.insert(payload.end(), data, data + used);  // the one copy of the payload
        stream_offset_ += used;
        if (payload.size() == current_.header.payload_size) frameComplete();
        break;
      }
    }
    data += used;
    size -= used;
  }
}

std::size_t PaveReader::consumeSync(const std::uint8_t* data, std::size_t size) {
  std::size_t i = 0;
  // A signature prefix left by the previous chunk: extend it byte by byte, dropping leading bytes that stop it
  // from being a prefix (at most 3 are staged, so this is a tiny naive search).
  while (!staged_.empty() && i < size) {
    staged_.push_back(data[i++]);
    ++stream_offset_;
    while (!staged_.empty() && !isSignaturePrefix(staged_.data(), staged_.size())) {
      addGarbage(staged_offset_, 1);
      staged_.erase(staged_.begin());
      ++staged_offset_;
    }
    if (staged_.size() == kSignatureSize) {
      signatureFound();
      return i;
    }
  }
  if (!staged_.empty()) return i;  // chunk exhausted while still holding a prefix

  // Nothing staged: search the chunk itself, memchr for the 'P' keeps long garbage runs cheap.
  const std::uint8_t* const begin = data + i;
  const std::uint8_t* const end = data + size;
  const std::uint8_t* p = begin;
  while (p < end) {
    const auto* hit = static_cast<const std::uint8_t*>(std::memchr(p, kSignature[0], end - p));
    if (hit == nullptr) break;
    const std::size_t left = end - hit;
    if (left >= kSignatureSize ? std::memcmp(hit, kSignature, kSignatureSize) == 0 : isSignaturePrefix(hit, left)) {
      const std::size_t skipped = hit - begin;
      addGarbage(stream_offset_, skipped);
      staged_offset_ = stream_offset_ + skipped;
      const std::size_t take = std::min(left, kSignatureSize);
      staged_.assign(hit, hit + take);
      stream_offset_ += skipped + take;
      if (take == kSignatureSize) signatureFound();
      return (hit - data) + take;
    }
    p = hit + 1;
  }
  addGarbage(stream_offset_, end - begin);
  stream_offset_ += end - begin;
  return size;
}

void PaveReader::signatureFound() {
  closeGarbageRun();
  current_.stream_offset = staged_offset_;
  state_ = State::kHeader;
}

void PaveReader::headerComplete() {
  auto parsed = parsePaveHeader(staged_.data(), staged_.size(), config_.limits);
  if (!parsed) {
    rejectHeader(parsed.error());
    return;
  }
  current_.header = parsed.value();
  current_.payload.clear();
  current_.payload.reserve(current_.header.payload_size);  // bounded by limits.max_payload_size
  staged_.clear();
  header_extra_left_ = current_.header.header_size - kPaveMinHeaderSize;
  if (header_extra_left_ > 0) {
    state_ = State::kHeaderExtra;
  } else {
    state_ = State::kPayload;
    if (current_.header.payload_size == 0) frameComplete();
  }
}

void PaveReader::rejectHeader(const PaveError& error) {
  ++stats_.bad_headers;
  PaveReaderEvent event;
  event.code = error.code;
  event.offset = staged_offset_;
  event.message = error.message + " at stream offset " + std::to_string(staged_offset_) + ": resynchronising";
  pushEvent(std::move(event));

  // The 'P' is garbage; a real signature may hide in the other staged bytes, so search them again. They are the
  // bytes just before the current input position, so consuming them brings stream_offset_ back to where it is
  // now. They cannot complete another 64-byte header on their own (there are 63), so this recursion is at most
  // one level deep.
  addGarbage(staged_offset_, 1);
  std::vector<std::uint8_t> replay(staged_.begin() + 1, staged_.end());
  stream_offset_ = staged_offset_ + 1;
  staged_.clear();
  state_ = State::kSync;
  consume(replay.data(), replay.size());
}

void PaveReader::frameComplete() {
  ++stats_.frames;
  frames_.push_back(std::move(current_));
  current_ = PaveFrame{};
  staged_.clear();
  state_ = State::kSync;
}

void PaveReader::addGarbage(std::uint64_t offset, std::size_t n) {
  if (n == 0) return;
  if (garbage_run_ == 0) garbage_start_ = offset;
  garbage_run_ += n;
  stats_.garbage_bytes += n;
}

void PaveReader::closeGarbageRun() {
  if (garbage_run_ == 0) return;
  PaveReaderEvent event;
  event.code = PaveErrorCode::kGarbageSkipped;
  event.offset = garbage_start_;
  event.bytes = garbage_run_;
  event.message = "skipped " + std::to_string(garbage_run_) + " bytes of garbage at stream offset " +
                  std::to_string(garbage_start_) + " before a PaVE signature";
  pushEvent(std::move(event));
  garbage_run_ = 0;
}

void PaveReader::finish() {
  if (state_ == State::kSync) {
    // A dangling signature prefix ("PaV") at the end is garbage too.
    addGarbage(staged_offset_, staged_.size());
    closeGarbageRun();
  } else {
    ++stats_.truncated_frames;
    PaveReaderEvent event;
    event.code = PaveErrorCode::kTruncated;
    event.offset = current_.stream_offset;
    event.bytes = stream_offset_ - current_.stream_offset;
    event.message = "stream ended inside the frame at stream offset " + std::to_string(current_.stream_offset) +
                    " after " + std::to_string(event.bytes) + " bytes: dropped";
    pushEvent(std::move(event));
  }
  state_ = State::kSync;
  staged_.clear();
  header_extra_left_ = 0;
  current_ = PaveFrame{};
}

bool PaveReader::nextFrame(PaveFrame& frame) {
  if (frames_.empty()) return false;
  frame = std::move(frames_.front());
  frames_.pop_front();
  return true;
}

bool PaveReader::nextEvent(PaveReaderEvent& event) {
  if (events_.empty()) return false;
  event = std::move(events_.front());
  events_.pop_front();
  return true;
}

void PaveReader::pushEvent(PaveReaderEvent event) {
  if (events_.size() >= config_.max_queued_events) {
    ++stats_.events_dropped;
    return;
  }
  events_.push_back(std::move(event));
}

}  // namespace core
}  // namespace ardrone_nav
