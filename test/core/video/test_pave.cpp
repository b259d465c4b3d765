// PaVE framing: byte-exact headers, the writer, and the reader's reassembly, resynchronisation and bounds.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "ardrone_nav/core/util/byte_io.h"
#include "ardrone_nav/core/video/pave.h"

// ---------------------------------------------------------------------------------------------------------------
// The largest single heap allocation while tracking is on: the reader must never allocate what a hostile header
// asks for beyond its cap.
namespace {
std::atomic<bool> g_track_allocations{false};
std::atomic<std::size_t> g_largest_allocation{0};
}  // namespace

// The replacements pair malloc with free, which GCC cannot see through once they are inlined into new-expressions.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  if (g_track_allocations.load(std::memory_order_relaxed)) {
    std::size_t seen = g_largest_allocation.load(std::memory_order_relaxed);
    while (size > seen && !g_largest_allocation.compare_exchange_weak(seen, size)) {
    }
  }
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace ardrone_nav {
namespace core {
namespace {

std::vector<std::uint8_t> headerBytes(const PaveHeader& h) {
  std::vector<std::uint8_t> out;
  auto r = serializePaveHeader(h, out);
  EXPECT_TRUE(r.ok());
  return out;
}

/// A header with a distinct value in every field, so that a field at the wrong offset shows.
PaveHeader distinctHeader() {
  PaveHeader h;
  h.version = 2;
  h.video_codec = 4;
  h.header_size = 64;
  h.payload_size = 0x00012345;
  h.encoded_width = 640;
  h.encoded_height = 368;
  h.display_width = 640;
  h.display_height = 360;
  h.frame_number = 0x01020304;
  h.timestamp_ms = 0xA1B2C3D4;
  h.total_chunks = 1;
  h.chunk_index = 0;
  h.frame_type = PaveFrameType::kIdr;
  h.control = kPaveControlLastFrame;
  h.stream_position_low = 0x11223344;
  h.stream_position_high = 0x55667788;
  h.stream_id = 0xBEEF;
  h.total_slices = 1;
  h.slice_index = 0;
  h.header1_size = 14;
  h.header2_size = 8;
  h.advertised_size = 0x00012345;
  return h;
}

TEST(PaveHeader, SerializesByteExactAtTheDocumentedOffsets) {
  // clang-format off
  const std::vector<std::uint8_t> expected = {
    'P', 'a', 'V', 'E',               // 0  signature
    0x02,                             // 4  version
    0x04,                             // 5  video_codec
    0x40, 0x00,                       // 6  header_size 64
    0x45, 0x23, 0x01, 0x00,           // 8  payload_size
    0x80, 0x02, 0x70, 0x01,           // 12 encoded 640 x 368
    0x80, 0x02, 0x68, 0x01,           // 16 display 640 x 360
    0x04, 0x03, 0x02, 0x01,           // 20 frame_number
    0xD4, 0xC3, 0xB2, 0xA1,           // 24 timestamp
    0x01, 0x00,                       // 28 total_chunks, chunk_index
    0x01,                             // 30 frame_type IDR
    0x02,                             // 31 control: last frame
    0x44, 0x33, 0x22, 0x11,           // 32 stream position low
    0x88, 0x77, 0x66, 0x55,           // 36 stream position high
    0xEF, 0xBE,                       // 40 stream_id
    0x01, 0x00,                       // 42 total_slices, slice_index
    0x0E, 0x08,                       // 44 header1_size, header2_size
    0x00, 0x00,                       // 46 reserved
    0x45, 0x23, 0x01, 0x00,           // 48 advertised_size
    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,  // 52 reserved
  };
  // clang-format on
  ASSERT_EQ(expected.size(), 64u);
  const PaveHeader h = distinctHeader();
  EXPECT_EQ(headerBytes(h), expected);

  auto parsed = parsePaveHeader(expected.data(), expected.size());
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  const PaveHeader& p = parsed.value();
  EXPECT_EQ(p.version, 2);
  EXPECT_EQ(p.video_codec, 4);
  EXPECT_EQ(p.header_size, 64);
  EXPECT_EQ(p.payload_size, 0x00012345u);
  EXPECT_EQ(p.encoded_width, 640);
  EXPECT_EQ(p.encoded_height, 368);
  EXPECT_EQ(p.display_width, 640);
  EXPECT_EQ(p.display_height, 360);
  EXPECT_EQ(p.frame_number, 0x01020304u);
  EXPECT_EQ(p.timestamp_ms, 0xA1B2C3D4u);
  EXPECT_EQ(p.total_chunks, 1);
  EXPECT_EQ(p.chunk_index, 0);
  EXPECT_EQ(p.frame_type, PaveFrameType::kIdr);
  EXPECT_TRUE(p.isLastFrame());
  EXPECT_FALSE(p.isAdvertisement());
  EXPECT_EQ(p.streamPosition(), 0x5566778811223344ull);
  EXPECT_EQ(p.stream_id, 0xBEEF);
  EXPECT_EQ(p.total_slices, 1);
  EXPECT_EQ(p.slice_index, 0);
  EXPECT_EQ(p.header1_size, 14);
  EXPECT_EQ(p.header2_size, 8);
  EXPECT_EQ(p.advertised_size, 0x00012345u);
  EXPECT_EQ(headerBytes(p), expected);
}

TEST(PaveHeader, FieldsSitAtTheirOffsetsWhateverTheirNeighbours) {
  // Each field alone, read back with loadLE at the documented offset.
  PaveHeader h;
  h.header_size = 68;
  h.payload_size = 0xCAFEBABE;
  h.frame_number = 77;
  h.timestamp_ms = 123456;
  h.frame_type = PaveFrameType::kP;
  h.control = kPaveControlAdvertisement;
  h.setStreamPosition(0x123456789ull);
  h.stream_id = 3;
  h.header1_size = 200;
  h.header2_size = 201;
  h.advertised_size = 99;
  const std::vector<std::uint8_t> b = headerBytes(h);
  ASSERT_EQ(b.size(), 68u);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "PaVE");
  EXPECT_EQ(loadLE<std::uint16_t>(&b[6]), 68);
  EXPECT_EQ(loadLE<std::uint32_t>(&b[8]), 0xCAFEBABEu);
  EXPECT_EQ(loadLE<std::uint16_t>(&b[12]), 640);
  EXPECT_EQ(loadLE<std::uint16_t>(&b[14]), 368);
  EXPECT_EQ(loadLE<std::uint16_t>(&b[16]), 640);
  EXPECT_EQ(loadLE<std::uint16_t>(&b[18]), 360);
  EXPECT_EQ(loadLE<std::uint32_t>(&b[20]), 77u);
  EXPECT_EQ(loadLE<std::uint32_t>(&b[24]), 123456u);
  EXPECT_EQ(b[30], 3);
  EXPECT_EQ(b[31], kPaveControlAdvertisement);
  EXPECT_EQ(loadLE<std::uint32_t>(&b[32]), 0x23456789u);
  EXPECT_EQ(loadLE<std::uint32_t>(&b[36]), 0x1u);
  EXPECT_EQ(loadLE<std::uint16_t>(&b[40]), 3);
  EXPECT_EQ(b[44], 200);
  EXPECT_EQ(b[45], 201);
  EXPECT_EQ(loadLE<std::uint32_t>(&b[48]), 99u);
  for (std::size_t i = 52; i < 68; ++i) EXPECT_EQ(b[i], 0) << "reserved byte " << i;
  // A 68-byte header parses from its first 64 bytes.
  auto parsed = parsePaveHeader(b.data(), 64, PaveLimits{256, 0xFFFFFFFFu});
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  EXPECT_EQ(headerBytes(parsed.value()), b);
}

TEST(PaveHeader, UnknownFrameTypeSurvivesARoundTrip) {
  PaveHeader h;
  h.frame_type = static_cast<PaveFrameType>(9);
  const auto b = headerBytes(h);
  auto parsed = parsePaveHeader(b.data(), b.size());
  ASSERT_TRUE(parsed.ok());
  EXPECT_EQ(static_cast<int>(parsed.value().frame_type), 9);
  EXPECT_EQ(toString(parsed.value().frame_type), "unknown(9)");
  EXPECT_EQ(toString(PaveFrameType::kIdr), "IDR");
}

TEST(PaveHeader, RejectsBadInputWithTypedErrors) {
  PaveHeader h;
  auto good = headerBytes(h);
  auto truncated = parsePaveHeader(good.data(), 63);
  ASSERT_FALSE(truncated.ok());
  EXPECT_EQ(truncated.error().code, PaveErrorCode::kTruncated);
  EXPECT_FALSE(parsePaveHeader(nullptr, 64).ok());

  auto bad = good;
  bad[3] = 'e';
  EXPECT_EQ(parsePaveHeader(bad.data(), bad.size()).error().code, PaveErrorCode::kBadSignature);

  bad = good;
  storeLE<std::uint16_t>(&bad[6], 63);
  auto small = parsePaveHeader(bad.data(), bad.size());
  ASSERT_FALSE(small.ok());
  EXPECT_EQ(small.error().code, PaveErrorCode::kBadHeaderSize);
  EXPECT_EQ(small.error().offset, 6u);
  EXPECT_NE(small.error().message.find("63"), std::string::npos) << small.error().message;
  storeLE<std::uint16_t>(&bad[6], 257);
  EXPECT_EQ(parsePaveHeader(bad.data(), bad.size()).error().code, PaveErrorCode::kBadHeaderSize);

  bad = good;
  storeLE<std::uint32_t>(&bad[8], 0xFFFFFFFFu);
  auto huge = parsePaveHeader(bad.data(), bad.size());
  ASSERT_FALSE(huge.ok());
  EXPECT_EQ(huge.error().code, PaveErrorCode::kPayloadTooLarge);

  h.header_size = 60;
  std::vector<std::uint8_t> out{1, 2, 3};
  auto r = serializePaveHeader(h, out);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, PaveErrorCode::kBadHeaderSize);
  EXPECT_EQ(out.size(), 3u) << "a failed serialisation leaves the output untouched";
}

TEST(PaveWriter, FramesPayloadsLikeTheDrone) {
  PaveWriterConfig config;
  config.header_size = 68;
  config.stream_id = 5;
  config.first_frame_number = 100;
  PaveWriter writer(config);
  std::vector<std::uint8_t> stream;
  const std::vector<std::uint8_t> a(37, 0xAA), b(5, 0xBB);
  PaveFrameInfo info;
  info.frame_type = PaveFrameType::kIdr;
  info.timestamp_ms = 1000;
  info.header1_size = 14;
  info.header2_size = 8;
  auto h1 = writer.write(info, a.data(), a.size(), stream);
  ASSERT_TRUE(h1.ok());
  info = PaveFrameInfo{};
  info.timestamp_ms = 1033;
  auto h2 = writer.write(info, b.data(), b.size(), stream);
  ASSERT_TRUE(h2.ok());
  ASSERT_EQ(stream.size(), 68u + 37u + 68u + 5u);

  EXPECT_EQ(h1.value().frame_number, 100u);
  EXPECT_EQ(h2.value().frame_number, 101u);
  EXPECT_EQ(h1.value().streamPosition(), 0u);
  EXPECT_EQ(h2.value().streamPosition(), 37u);
  EXPECT_EQ(writer.streamPosition(), 42u);
  EXPECT_EQ(writer.nextFrameNumber(), 102u);
  EXPECT_EQ(h1.value().payload_size, 37u);
  EXPECT_EQ(h1.value().advertised_size, 37u);
  EXPECT_EQ(h1.value().stream_id, 5);
  EXPECT_EQ(h1.value().header1_size, 14);
  EXPECT_EQ(h2.value().frame_type, PaveFrameType::kP);

  // The bytes are the serialised header followed by the payload.
  std::vector<std::uint8_t> expected = headerBytes(h1.value());
  expected.insert(expected.end(), a.begin(), a.end());
  const auto second = headerBytes(h2.value());
  expected.insert(expected.end(), second.begin(), second.end());
  expected.insert(expected.end(), b.begin(), b.end());
  EXPECT_EQ(stream, expected);

  writer.setNextFrameNumber(200);
  auto h3 = writer.write(info, nullptr, 0, stream);
  ASSERT_TRUE(h3.ok());
  EXPECT_EQ(h3.value().frame_number, 200u);

  PaveWriter bad_writer(PaveWriterConfig{32, 0, 0, kPaveVersion, kPaveCodecH264});
  const std::size_t before = stream.size();
  auto bad = bad_writer.write(info, a.data(), a.size(), stream);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, PaveErrorCode::kBadHeaderSize);
  EXPECT_EQ(stream.size(), before);
  EXPECT_EQ(bad_writer.nextFrameNumber(), 0u);
}

// ---------------------------------------------------------------------------------------------------------------
// Reader

struct ExpectedFrame {
  std::vector<std::uint8_t> header;  // serialised header (all fields)
  std::vector<std::uint8_t> payload;
  std::uint64_t offset = 0;
};

/// Appends a frame with the given header size and payload to @p stream and records it.
void appendFrame(std::vector<std::uint8_t>& stream, std::vector<ExpectedFrame>& frames, std::uint16_t header_size,
                 std::vector<std::uint8_t> payload, std::uint32_t frame_number) {
  PaveHeader h;
  h.header_size = header_size;
  h.payload_size = static_cast<std::uint32_t>(payload.size());
  h.frame_number = frame_number;
  h.timestamp_ms = frame_number * 33;
  h.frame_type = frame_number % 3 == 0 ? PaveFrameType::kIdr : PaveFrameType::kP;
  h.advertised_size = h.payload_size;
  ExpectedFrame f;
  f.offset = stream.size();
  f.header = headerBytes(h);
  f.payload = std::move(payload);
  stream.insert(stream.end(), f.header.begin(), f.header.end());
  stream.insert(stream.end(), f.payload.begin(), f.payload.end());
  frames.push_back(std::move(f));
}

std::vector<std::uint8_t> randomBytes(std::mt19937& rng, std::size_t n) {
  std::vector<std::uint8_t> v(n);
  for (auto& b : v) b = static_cast<std::uint8_t>(rng());
  return v;
}

/// Several frames, 64- and 68-byte headers mixed, payloads that contain "PaVE" (which must not resynchronise).
std::vector<std::uint8_t> mixedStream(std::vector<ExpectedFrame>& frames) {
  std::mt19937 rng(1234);
  std::vector<std::uint8_t> stream;
  const std::size_t sizes[] = {0, 1, 17, 100, 257, 700};
  std::uint32_t n = 0;
  for (std::size_t size : sizes) {
    auto payload = randomBytes(rng, size);
    if (size >= 100) std::memcpy(&payload[size / 2], "PaVE", 4);
    appendFrame(stream, frames, n % 2 == 0 ? 64 : 68, std::move(payload), n);
    ++n;
  }
  appendFrame(stream, frames, 100, randomBytes(rng, 50), n++);  // a future firmware's bigger header
  return stream;
}

struct ReadResult {
  std::vector<PaveFrame> frames;
  std::vector<PaveReaderEvent> events;
};

void drain(PaveReader& reader, ReadResult& out) {
  PaveFrame f;
  while (reader.nextFrame(f)) out.frames.push_back(std::move(f));
  PaveReaderEvent e;
  while (reader.nextEvent(e)) out.events.push_back(std::move(e));
}

/// Feeds @p stream cut at @p cuts (sorted offsets), draining after every chunk like a receive loop.
ReadResult readSplit(const std::vector<std::uint8_t>& stream, const std::vector<std::size_t>& cuts,
                     PaveReaderConfig config = PaveReaderConfig{}) {
  PaveReader reader(config);
  ReadResult out;
  std::size_t at = 0;
  for (std::size_t cut : cuts) {
    reader.feed(stream.data() + at, cut - at);
    drain(reader, out);
    at = cut;
  }
  reader.feed(stream.data() + at, stream.size() - at);
  reader.finish();
  drain(reader, out);
  return out;
}

::testing::AssertionResult sameFrames(const std::vector<ExpectedFrame>& expected, const ReadResult& got) {
  if (got.frames.size() != expected.size()) {
    return ::testing::AssertionFailure() << got.frames.size() << " frames instead of " << expected.size();
  }
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const PaveFrame& f = got.frames[i];
    if (headerBytes(f.header) != expected[i].header) return ::testing::AssertionFailure() << "header " << i;
    if (f.payload != expected[i].payload) return ::testing::AssertionFailure() << "payload " << i;
    if (f.stream_offset != expected[i].offset) {
      return ::testing::AssertionFailure() << "frame " << i << " at offset " << f.stream_offset << " instead of "
                                           << expected[i].offset;
    }
  }
  return ::testing::AssertionSuccess();
}

bool sameEvents(const std::vector<PaveReaderEvent>& a, const std::vector<PaveReaderEvent>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].code != b[i].code || a[i].offset != b[i].offset || a[i].bytes != b[i].bytes) return false;
  }
  return true;
}

TEST(PaveReader, ReadsAWholeStream) {
  std::vector<ExpectedFrame> expected;
  const auto stream = mixedStream(expected);
  const ReadResult r = readSplit(stream, {});
  EXPECT_TRUE(sameFrames(expected, r));
  EXPECT_TRUE(r.events.empty());
}

TEST(PaveReader, EveryTwoPieceSplitGivesIdenticalFrames) {
  std::vector<ExpectedFrame> expected;
  const auto stream = mixedStream(expected);
  for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
    const ReadResult r = readSplit(stream, {cut});
    ASSERT_TRUE(sameFrames(expected, r)) << "split at byte " << cut;
    ASSERT_TRUE(r.events.empty()) << "split at byte " << cut;
  }
}

TEST(PaveReader, RandomMultiChunkSplitsGiveIdenticalFrames) {
  std::vector<ExpectedFrame> expected;
  const auto stream = mixedStream(expected);
  std::mt19937 rng(42);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<std::size_t> cuts;
    const std::size_t max_chunk = 1 + rng() % (trial < 20 ? 3 : 400);  // some trials nearly byte by byte
    for (std::size_t at = 1 + rng() % max_chunk; at < stream.size(); at += 1 + rng() % max_chunk) cuts.push_back(at);
    const ReadResult r = readSplit(stream, cuts);
    ASSERT_TRUE(sameFrames(expected, r)) << "trial " << trial << " with " << cuts.size() + 1 << " chunks";
    ASSERT_TRUE(r.events.empty());
  }
  // One byte at a time.
  std::vector<std::size_t> every;
  for (std::size_t i = 1; i < stream.size(); ++i) every.push_back(i);
  EXPECT_TRUE(sameFrames(expected, readSplit(stream, every)));
}

TEST(PaveReader, ResynchronisesAfterGarbageAndCountsTheSkippedBytes) {
  std::vector<ExpectedFrame> expected;
  std::vector<std::uint8_t> stream;
  std::mt19937 rng(7);
  // Garbage without a 'P' except where placed, so the expected counts are exact: partial signatures included.
  auto garbage = [&](std::size_t n, const char* salt) {
    std::vector<std::uint8_t> g;
    for (std::size_t i = 0; i < n; ++i) g.push_back(static_cast<std::uint8_t>('a' + rng() % 10));
    g.insert(g.end(), salt, salt + std::strlen(salt));
    return g;
  };
  const auto g1 = garbage(50, "PaV");
  stream.insert(stream.end(), g1.begin(), g1.end());
  appendFrame(stream, expected, 64, randomBytes(rng, 30), 0);
  const auto g2 = garbage(7, "PPaPaV");
  stream.insert(stream.end(), g2.begin(), g2.end());
  appendFrame(stream, expected, 68, randomBytes(rng, 40), 1);
  appendFrame(stream, expected, 64, randomBytes(rng, 0), 2);
  const auto g3 = garbage(1, "");
  stream.insert(stream.end(), g3.begin(), g3.end());
  appendFrame(stream, expected, 64, randomBytes(rng, 3), 3);
  const auto g4 = garbage(20, "Pa");  // trailing garbage, reported by finish()
  stream.insert(stream.end(), g4.begin(), g4.end());

  const ReadResult whole = readSplit(stream, {});
  ASSERT_TRUE(sameFrames(expected, whole));
  ASSERT_EQ(whole.events.size(), 4u);
  const std::uint64_t starts[] = {0, expected[0].offset + 64 + 30, expected[2].offset + 64, expected[3].offset + 64 + 3};
  const std::uint64_t counts[] = {g1.size(), g2.size(), g3.size(), g4.size()};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(whole.events[i].code, PaveErrorCode::kGarbageSkipped);
    EXPECT_EQ(whole.events[i].offset, starts[i]) << "event " << i;
    EXPECT_EQ(whole.events[i].bytes, counts[i]) << "event " << i;
    EXPECT_FALSE(whole.events[i].message.empty());
  }
  PaveReader reader;
  reader.feed(stream.data(), stream.size());
  reader.finish();
  EXPECT_EQ(reader.stats().garbage_bytes, g1.size() + g2.size() + g3.size() + g4.size());
  EXPECT_EQ(reader.stats().frames, 4u);
  EXPECT_EQ(reader.stats().bytes_fed, stream.size());

  // Same frames and the same events wherever the stream is cut.
  for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
    const ReadResult r = readSplit(stream, {cut});
    ASSERT_TRUE(sameFrames(expected, r)) << "split at byte " << cut;
    ASSERT_TRUE(sameEvents(whole.events, r.events)) << "split at byte " << cut;
  }
}

TEST(PaveReader, RejectsABadHeaderSizeAndFindsTheFrameHiddenInIt) {
  std::vector<ExpectedFrame> expected;
  std::vector<std::uint8_t> stream;
  std::mt19937 rng(9);
  // A signature whose header_size is 32, cut short after 20 bytes, immediately followed by a real frame: the real
  // frame's signature lies inside the 64 bytes the reader staged for the bad header.
  auto bad_bytes = headerBytes(PaveHeader{});
  storeLE<std::uint16_t>(&bad_bytes[6], 32);
  bad_bytes.resize(20);
  stream.insert(stream.end(), bad_bytes.begin(), bad_bytes.end());
  appendFrame(stream, expected, 64, randomBytes(rng, 10), 0);
  // A second bad one (header_size 1000, above the cap), whole, then a real frame.
  auto big_bytes = headerBytes(PaveHeader{});
  storeLE<std::uint16_t>(&big_bytes[6], 1000);
  const std::uint64_t big_at = stream.size();
  stream.insert(stream.end(), big_bytes.begin(), big_bytes.end());
  appendFrame(stream, expected, 68, randomBytes(rng, 10), 1);

  const ReadResult whole = readSplit(stream, {});
  ASSERT_TRUE(sameFrames(expected, whole));
  ASSERT_EQ(whole.events.size(), 4u);
  EXPECT_EQ(whole.events[0].code, PaveErrorCode::kBadHeaderSize);
  EXPECT_EQ(whole.events[0].offset, 0u);
  EXPECT_NE(whole.events[0].message.find("32"), std::string::npos) << whole.events[0].message;
  EXPECT_EQ(whole.events[1].code, PaveErrorCode::kGarbageSkipped);
  EXPECT_EQ(whole.events[1].offset, 0u);
  EXPECT_EQ(whole.events[1].bytes, 20u);
  EXPECT_EQ(whole.events[2].code, PaveErrorCode::kBadHeaderSize);
  EXPECT_EQ(whole.events[2].offset, big_at);
  EXPECT_EQ(whole.events[3].code, PaveErrorCode::kGarbageSkipped);
  EXPECT_EQ(whole.events[3].offset, big_at);
  EXPECT_EQ(whole.events[3].bytes, 64u);
  for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
    const ReadResult r = readSplit(stream, {cut});
    ASSERT_TRUE(sameFrames(expected, r)) << "split at byte " << cut;
    ASSERT_TRUE(sameEvents(whole.events, r.events)) << "split at byte " << cut;
  }
}

TEST(PaveReader, RejectsAHugePayloadSizeWithBoundedMemory) {
  std::vector<ExpectedFrame> expected;
  std::vector<std::uint8_t> stream;
  std::mt19937 rng(11);
  auto bogus = headerBytes(PaveHeader{});
  storeLE<std::uint32_t>(&bogus[8], 0xFFFFFFF0u);
  stream.insert(stream.end(), bogus.begin(), bogus.end());
  appendFrame(stream, expected, 64, randomBytes(rng, 1000), 0);
  // Just above a small configured cap.
  auto over = headerBytes(PaveHeader{});
  storeLE<std::uint32_t>(&over[8], 4097);
  const std::uint64_t over_at = stream.size();
  stream.insert(stream.end(), over.begin(), over.end());
  appendFrame(stream, expected, 64, randomBytes(rng, 4096), 1);

  PaveReaderConfig config;
  config.limits.max_payload_size = 4096;
  g_largest_allocation = 0;
  g_track_allocations = true;
  PaveReader reader(config);
  reader.feed(stream.data(), stream.size());
  reader.finish();
  g_track_allocations = false;
  EXPECT_LE(g_largest_allocation.load(), 2u * 4096u) << "the reader allocated more than its payload cap";

  ReadResult r;
  drain(reader, r);
  EXPECT_TRUE(sameFrames(expected, r));
  ASSERT_EQ(r.events.size(), 4u);
  EXPECT_EQ(r.events[0].code, PaveErrorCode::kPayloadTooLarge);
  EXPECT_NE(r.events[0].message.find("4294967280"), std::string::npos) << r.events[0].message;
  EXPECT_EQ(r.events[2].code, PaveErrorCode::kPayloadTooLarge);
  EXPECT_EQ(r.events[2].offset, over_at);
  EXPECT_EQ(reader.stats().bad_headers, 2u);

  // With the default 4 MiB cap, the 4 GiB claim never turns into an allocation either.
  g_largest_allocation = 0;
  g_track_allocations = true;
  PaveReader default_reader;
  default_reader.feed(bogus.data(), bogus.size());
  default_reader.finish();
  g_track_allocations = false;
  EXPECT_LT(g_largest_allocation.load(), kPaveDefaultMaxPayloadSize);
}

TEST(PaveReader, TruncatedStreamYieldsNoPartialFrame) {
  std::vector<ExpectedFrame> expected;
  std::mt19937 rng(13);
  std::vector<std::uint8_t> stream;
  appendFrame(stream, expected, 64, randomBytes(rng, 100), 0);
  appendFrame(stream, expected, 68, randomBytes(rng, 100), 1);
  std::vector<ExpectedFrame> third;
  std::vector<std::uint8_t> tail;
  appendFrame(tail, third, 68, randomBytes(rng, 100), 2);
  const std::uint64_t third_at = stream.size();
  // Cut inside the signature, the 64 bytes, the 4 extra header bytes and the payload.
  for (std::size_t keep : {2u, 30u, 66u, 68u, 120u, 167u}) {
    std::vector<std::uint8_t> cut_stream = stream;
    cut_stream.insert(cut_stream.end(), tail.begin(), tail.begin() + keep);
    const ReadResult r = readSplit(cut_stream, {});
    EXPECT_TRUE(sameFrames(expected, r)) << "kept " << keep << " bytes of the last frame";
    ASSERT_EQ(r.events.size(), 1u) << "kept " << keep;
    if (keep < 4) {
      EXPECT_EQ(r.events[0].code, PaveErrorCode::kGarbageSkipped);  // "Pa" is not yet a frame
    } else {
      EXPECT_EQ(r.events[0].code, PaveErrorCode::kTruncated);
    }
    EXPECT_EQ(r.events[0].offset, third_at);
    EXPECT_EQ(r.events[0].bytes, keep);
  }
}

TEST(PaveReader, KeepsCountingOffsetsAcrossFinishAndRestartsOnReset) {
  std::vector<ExpectedFrame> expected;
  std::mt19937 rng(17);
  std::vector<std::uint8_t> stream;
  appendFrame(stream, expected, 64, randomBytes(rng, 10), 0);
  PaveReader reader;
  reader.feed(stream.data(), 30);
  reader.finish();  // connection dropped mid-frame
  reader.feed(stream.data(), stream.size());
  PaveFrame f;
  ASSERT_TRUE(reader.nextFrame(f));
  EXPECT_EQ(f.stream_offset, 30u);
  EXPECT_EQ(f.payload, expected[0].payload);
  EXPECT_EQ(reader.streamOffset(), 30u + stream.size());
  EXPECT_EQ(reader.stats().truncated_frames, 1u);
  reader.reset();
  EXPECT_EQ(reader.streamOffset(), 0u);
  EXPECT_EQ(reader.stats().frames, 0u);
  EXPECT_FALSE(reader.nextFrame(f));
  PaveReaderEvent e;
  EXPECT_FALSE(reader.nextEvent(e));
}

TEST(PaveReader, BoundsItsEventQueue) {
  // Hostile input: nothing but rejected headers.
  auto bad = headerBytes(PaveHeader{});
  storeLE<std::uint16_t>(&bad[6], 0);
  std::vector<std::uint8_t> stream;
  for (int i = 0; i < 100; ++i) stream.insert(stream.end(), bad.begin(), bad.end());
  PaveReaderConfig config;
  config.max_queued_events = 10;
  PaveReader reader(config);
  reader.feed(stream.data(), stream.size());
  std::size_t events = 0;
  PaveReaderEvent e;
  while (reader.nextEvent(e)) ++events;
  EXPECT_EQ(events, 10u);
  EXPECT_GT(reader.stats().events_dropped, 0u);
  EXPECT_EQ(reader.stats().bad_headers, 100u);
  EXPECT_EQ(reader.framesReady(), 0u);
}

TEST(PaveReader, MovesPayloadsOutWithoutCopying) {
  std::vector<ExpectedFrame> expected;
  std::mt19937 rng(19);
  std::vector<std::uint8_t> stream;
  appendFrame(stream, expected, 64, randomBytes(rng, 5000), 0);
  PaveReader reader;
  reader.feed(stream.data(), stream.size());
  // Tracking allocations: moving the frame out must not allocate a payload-sized buffer.
  g_largest_allocation = 0;
  g_track_allocations = true;
  PaveFrame f;
  const bool got = reader.nextFrame(f);
  g_track_allocations = false;
  ASSERT_TRUE(got);
  EXPECT_LT(g_largest_allocation.load(), 5000u);
  EXPECT_EQ(f.payload, expected[0].payload);
}

}  // namespace
}  // namespace core
}  // namespace ardrone_nav
