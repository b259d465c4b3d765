// Navdata codec: the real bootstrap packet, SDK sizes, byte-exact round trips, fields at their SDK offsets, and
// malformed input (every prefix, bad sizes, random bytes) giving typed errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <random>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "ardrone_nav/core/protocol/navdata.h"
#include "ardrone_nav/core/protocol/units.h"
#include "ardrone_nav/core/util/byte_io.h"

// Counts heap allocations so that the tests can prove the hot paths allocate nothing. The replacements pair
// malloc with free; GCC, seeing free() inlined where `delete` was written, warns of a mismatch that is not one.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
namespace {
std::atomic<std::size_t> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace ardrone_nav {
namespace core {
namespace {

using Bytes = std::vector<std::uint8_t>;

// The 24-byte bootstrap packet of a real drone (protocol notes).
const Bytes kRealBootstrap = {0x88, 0x77, 0x66, 0x55, 0x10, 0x0c, 0x80, 0x4f, 0x01, 0x00, 0x00, 0x00,
                              0x00, 0x00, 0x00, 0x00, 0xff, 0xff, 0x08, 0x00, 0xa6, 0x02, 0x00, 0x00};

// Sizes of a real full-mode packet, written out independently of kNavdataOptionSizes.
const std::array<std::uint16_t, 28> kRealSizes = {148, 8,  52,  46,  16,  12, 88, 16, 24, 76, 56, 16, 44, 92,
                                                  108, 364, 328, 8, 40, 65, 12, 18, 75, 56, 72, 32, 8,  216};

// ----- generic field helpers (through the public visitFields) ------------------------------------------------

template <typename T>
void fillField(T& field, std::uint32_t& counter) {
  if constexpr (std::is_arithmetic<T>::value) {
    ++counter;
    if constexpr (std::is_floating_point<T>::value) {
      field = static_cast<T>(counter) * static_cast<T>(1.25) + static_cast<T>(0.5);  // exact in float
      if (counter % 2 == 0) field = -field;
    } else {
      // Distinct per field and using the high bits, so that a swapped or shifted field cannot compare equal.
      field = static_cast<T>(counter * 2654435761u + 0x1234567u);
    }
  } else {
    for (auto& element : field) fillField(element, counter);
  }
}

struct Filler {
  std::uint32_t counter;
  template <typename T>
  void operator()(const char*, T& field) {
    fillField(field, counter);
  }
};

template <typename T>
bool sameBits(const T& a, const T& b) {
  if constexpr (std::is_arithmetic<T>::value) {
    return std::memcmp(&a, &b, sizeof(T)) == 0;
  } else {
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!sameBits(a[i], b[i])) return false;
    }
    return true;
  }
}

struct Comparer {
  std::vector<std::string>* mismatches;
  template <typename T>
  void operator()(const char* name, const T& a, const T& b) {
    if (!sameBits(a, b)) mismatches->push_back(name);
  }
};

template <typename T>
constexpr std::size_t fieldWireSize() {
  if constexpr (std::is_arithmetic<T>::value) {
    return sizeof(T);
  } else {
    return std::tuple_size<T>::value * fieldWireSize<typename T::value_type>();
  }
}

struct SizeSum {
  std::size_t size = 0;
  template <typename T>
  void operator()(const char*, const T&) {
    size += fieldWireSize<T>();
  }
};

/// Every field of every option set to a distinct value; header fields too.
NavdataPacket makeDistinctPacket() {
  NavdataPacket packet;
  packet.ardrone_state = 0x4f800c10 & ~static_cast<std::uint32_t>(NavdataState::NavdataBootstrap);
  packet.sequence = 4242;
  packet.vision_defined = 1;
  std::uint32_t counter = 0;
  forEachNavdataOption(packet, [&counter](auto& option) {
    using Option = std::decay_t<decltype(option)>;
    Filler filler{counter};
    Option::visitFields(filler, option);
    counter = filler.counter;
  });
  return packet;
}

// ----- hand-built packets --------------------------------------------------------------------------------------

Bytes header(std::uint32_t state = 0, std::uint32_t sequence = 1, std::uint32_t vision = 0) {
  Bytes b(16);
  storeLE(b.data(), kNavdataMagic);
  storeLE(b.data() + 4, state);
  storeLE(b.data() + 8, sequence);
  storeLE(b.data() + 12, vision);
  return b;
}

/// A zeroed option of `size` bytes with its prefix written.
Bytes option(std::uint16_t tag, std::uint16_t size) {
  Bytes b(std::max<std::size_t>(size, 4));
  storeLE(b.data(), tag);
  storeLE(b.data() + 2, size);
  b.resize(size);  // sizes below 4 keep only part of the prefix, as a malformed packet would
  return b;
}

template <typename T>
void put(Bytes& b, std::size_t offset, T value) {
  ASSERT_LE(offset + sizeof(T), b.size());
  storeLE(b.data() + offset, value);
}

void append(Bytes& packet, const Bytes& part) { packet.insert(packet.end(), part.begin(), part.end()); }

/// Appends the checksum option computed the naive way (independent of navdataChecksum).
void finish(Bytes& packet) {
  std::uint32_t sum = 0;
  for (std::uint8_t byte : packet) sum += byte;
  Bytes cks = option(0xFFFF, 8);
  put(cks, 4, sum);
  append(packet, cks);
}

Bytes packetWith(const Bytes& one_option) {
  Bytes p = header();
  append(p, one_option);
  finish(p);
  return p;
}

NavdataPacket decodeOk(const Bytes& bytes, const NavdataDecodeOptions& options = {}) {
  auto result = decodeNavdata(bytes.data(), bytes.size(), options);
  EXPECT_TRUE(result.ok()) << navdataErrcName(result.error().code) << ": " << result.error().message;
  return result.ok() ? result.value() : NavdataPacket{};
}

NavdataErrc decodeErr(const Bytes& bytes, const NavdataDecodeOptions& options = {}) {
  auto result = decodeNavdata(bytes.data(), bytes.size(), options);
  EXPECT_FALSE(result.ok());
  return result.ok() ? NavdataErrc{} : result.error().code;
}

Bytes encode(const NavdataPacket& packet, std::uint32_t mask) {
  Bytes out;
  encodeNavdata(packet, mask, out);
  return out;
}

// ----- the real bootstrap packet -------------------------------------------------------------------------------

TEST(NavdataBootstrap, RealPacketDecodes) {
  NavdataPacket p = decodeOk(kRealBootstrap);
  EXPECT_EQ(p.ardrone_state, 0x4f800c10u);
  EXPECT_EQ(p.sequence, 1u);
  EXPECT_EQ(p.vision_defined, 0u);
  EXPECT_EQ(p.present, 0u);
  EXPECT_EQ(p.checksum, 0x2a6u);
  EXPECT_EQ(p.checksum_offset, 16u);
  EXPECT_EQ(p.trailing_bytes, 0u);
  EXPECT_TRUE(p.state(NavdataState::NavdataBootstrap));
  EXPECT_TRUE(p.state(NavdataState::NavdataDemo));
  EXPECT_TRUE(p.state(NavdataState::ComWatchdogProblem));
  EXPECT_FALSE(p.state(NavdataState::Flying));
  EXPECT_FALSE(p.state(NavdataState::Emergency));
  EXPECT_FALSE(p.has(NavdataTag::Demo));
}

TEST(NavdataBootstrap, ReencodesByteExact) {
  NavdataPacket p = decodeOk(kRealBootstrap);
  EXPECT_EQ(encode(p, kNavdataBootstrapMask), kRealBootstrap);
  EXPECT_EQ(encode(p, p.present), kRealBootstrap);
}

TEST(NavdataBootstrap, EncodedFromStateSequenceVision) {
  NavdataPacket p;
  p.ardrone_state = 0x4f800c10;
  p.sequence = 1;
  p.vision_defined = 0;
  EXPECT_EQ(encode(p, kNavdataBootstrapMask), kRealBootstrap);
}

// ----- sizes -----------------------------------------------------------------------------------------------------

TEST(NavdataSizes, EveryOptionHasItsSdkSize) {
  NavdataPacket packet;
  std::size_t index = 0;
  forEachNavdataOption(packet, [&](auto& option) {
    using Option = std::decay_t<decltype(option)>;
    SCOPED_TRACE(navdataTagName(static_cast<std::uint16_t>(Option::kTag)));
    EXPECT_EQ(static_cast<std::size_t>(Option::kTag), index);
    EXPECT_EQ(Option::kWireSize, kRealSizes[index]);
    EXPECT_EQ(kNavdataOptionSizes[index], kRealSizes[index]);
    EXPECT_EQ(navdataOptionSize(static_cast<std::uint16_t>(index)), kRealSizes[index]);
    SizeSum sum;
    Option::visitFields(sum, option);
    EXPECT_EQ(sum.size + 4, kRealSizes[index]) << "field list does not add up to the SDK size";
    EXPECT_EQ(navdataEncodedSize(navdataOptionBit(Option::kTag)), 16u + kRealSizes[index] + 8u);
    EXPECT_EQ(encode(packet, navdataOptionBit(Option::kTag)).size(), 16u + kRealSizes[index] + 8u);
    ++index;
  });
  EXPECT_EQ(index, 28u);
  EXPECT_EQ(navdataOptionSize(0xFFFF), 8u);
  EXPECT_EQ(navdataOptionSize(28), 0u);
}

TEST(NavdataSizes, PacketSizesPerMode) {
  EXPECT_EQ(navdataEncodedSize(kNavdataFullMask), 2120u);
  EXPECT_EQ(navdataEncodedSize(kNavdataBootstrapMask), 24u);
  EXPECT_EQ(navdataEncodedSize(kNavdataDemoOnlyMask), 172u);
  EXPECT_EQ(navdataEncodedSize(kNavdataDemoDefaultMask), 500u);
  EXPECT_EQ(navdataEncodedSize(0xFFFFFFFFu & ~kNavdataFullMask), 24u) << "bits from 28 up are ignored";
  EXPECT_EQ(kNavdataFullMask, 0x0FFFFFFFu);
  EXPECT_EQ(navdataDemoModeMask(0), kNavdataDemoOnlyMask);
  EXPECT_EQ(navdataDemoModeMask(1u << 16), kNavdataDemoDefaultMask);
  EXPECT_EQ(navdataDemoModeMask(0xFFFFFFFFu), kNavdataFullMask);
}

// ----- round trips -----------------------------------------------------------------------------------------------

TEST(NavdataRoundTrip, FullPacketEveryFieldDistinct) {
  const NavdataPacket original = makeDistinctPacket();
  const Bytes bytes = encode(original, kNavdataFullMask);
  ASSERT_EQ(bytes.size(), 2120u);

  // Options in tag order, each with its SDK size, then the checksum.
  std::size_t at = 16;
  for (std::uint16_t tag = 0; tag < 28; ++tag) {
    EXPECT_EQ(loadLE<std::uint16_t>(bytes.data() + at), tag);
    EXPECT_EQ(loadLE<std::uint16_t>(bytes.data() + at + 2), kRealSizes[tag]);
    at += kRealSizes[tag];
  }
  EXPECT_EQ(at, 2112u);
  EXPECT_EQ(loadLE<std::uint16_t>(bytes.data() + at), 0xFFFFu);
  EXPECT_EQ(loadLE<std::uint16_t>(bytes.data() + at + 2), 8u);

  const NavdataPacket decoded = decodeOk(bytes, NavdataDecodeOptions{true, true, true});
  EXPECT_EQ(decoded.present, kNavdataFullMask);
  EXPECT_EQ(decoded.oversized, 0u);
  EXPECT_EQ(decoded.undersized, 0u);
  EXPECT_EQ(decoded.unknown_options, 0u);
  EXPECT_EQ(decoded.checksum_offset, 2112u);
  EXPECT_EQ(decoded.ardrone_state, original.ardrone_state);
  EXPECT_EQ(decoded.sequence, original.sequence);
  EXPECT_EQ(decoded.vision_defined, original.vision_defined);

  std::vector<std::string> mismatches;
  Comparer comparer{&mismatches};
  NavdataDemo::visitFields(comparer, original.demo, decoded.demo);
  NavdataTime::visitFields(comparer, original.time, decoded.time);
  NavdataRawMeasures::visitFields(comparer, original.raw_measures, decoded.raw_measures);
  NavdataPhysMeasures::visitFields(comparer, original.phys_measures, decoded.phys_measures);
  NavdataGyrosOffsets::visitFields(comparer, original.gyros_offsets, decoded.gyros_offsets);
  NavdataEulerAngles::visitFields(comparer, original.euler_angles, decoded.euler_angles);
  NavdataReferences::visitFields(comparer, original.references, decoded.references);
  NavdataTrims::visitFields(comparer, original.trims, decoded.trims);
  NavdataRcReferences::visitFields(comparer, original.rc_references, decoded.rc_references);
  NavdataPwm::visitFields(comparer, original.pwm, decoded.pwm);
  NavdataAltitude::visitFields(comparer, original.altitude, decoded.altitude);
  NavdataVisionRaw::visitFields(comparer, original.vision_raw, decoded.vision_raw);
  NavdataVisionOf::visitFields(comparer, original.vision_of, decoded.vision_of);
  NavdataVision::visitFields(comparer, original.vision, decoded.vision);
  NavdataVisionPerf::visitFields(comparer, original.vision_perf, decoded.vision_perf);
  NavdataTrackersSend::visitFields(comparer, original.trackers_send, decoded.trackers_send);
  NavdataVisionDetect::visitFields(comparer, original.vision_detect, decoded.vision_detect);
  NavdataWatchdog::visitFields(comparer, original.watchdog, decoded.watchdog);
  NavdataAdcDataFrame::visitFields(comparer, original.adc_data_frame, decoded.adc_data_frame);
  NavdataVideoStream::visitFields(comparer, original.video_stream, decoded.video_stream);
  NavdataGames::visitFields(comparer, original.games, decoded.games);
  NavdataPressureRaw::visitFields(comparer, original.pressure_raw, decoded.pressure_raw);
  NavdataMagneto::visitFields(comparer, original.magneto, decoded.magneto);
  NavdataWindSpeed::visitFields(comparer, original.wind_speed, decoded.wind_speed);
  NavdataKalmanPressure::visitFields(comparer, original.kalman_pressure, decoded.kalman_pressure);
  NavdataHdvideoStream::visitFields(comparer, original.hdvideo_stream, decoded.hdvideo_stream);
  NavdataWifi::visitFields(comparer, original.wifi, decoded.wifi);
  NavdataGps::visitFields(comparer, original.gps, decoded.gps);
  EXPECT_TRUE(mismatches.empty()) << "first mismatch: " << mismatches.front();

  EXPECT_EQ(encode(decoded, decoded.present), bytes) << "re-encode is not byte-exact";
}

TEST(NavdataRoundTrip, DistinctValuesReallyAreDistinct) {
  // Guards the round trip above: a field the filler left at zero would pass unnoticed.
  const NavdataPacket packet = makeDistinctPacket();
  std::set<std::string> seen;
  std::size_t fields = 0;
  forEachNavdataOption(packet, [&](const auto& option) {
    using Option = std::decay_t<decltype(option)>;
    Option::visitFields(
        [&](const char*, const auto& field) {
          Bytes raw(fieldWireSize<std::decay_t<decltype(field)>>());
          std::memcpy(raw.data(), &field, raw.size());  // arrays of arithmetic are contiguous
          EXPECT_NE(std::count(raw.begin(), raw.end(), 0), static_cast<std::ptrdiff_t>(raw.size()));
          seen.insert(std::string(raw.begin(), raw.end()));
          ++fields;
        },
        option);
  });
  EXPECT_EQ(seen.size(), fields);
}

TEST(NavdataRoundTrip, DemoModePacketsInTagOrder) {
  NavdataPacket packet = makeDistinctPacket();
  packet.ardrone_state |= static_cast<std::uint32_t>(NavdataState::NavdataDemo);
  const Bytes bytes = encode(packet, kNavdataDemoDefaultMask);
  ASSERT_EQ(bytes.size(), 500u);
  EXPECT_EQ(loadLE<std::uint16_t>(bytes.data() + 16), 0u);
  EXPECT_EQ(loadLE<std::uint16_t>(bytes.data() + 16 + 148), 16u);
  EXPECT_EQ(loadLE<std::uint16_t>(bytes.data() + 492), 0xFFFFu);
  const NavdataPacket decoded = decodeOk(bytes);
  EXPECT_EQ(decoded.present, kNavdataDemoDefaultMask);
  EXPECT_TRUE(decoded.state(NavdataState::NavdataDemo));
  EXPECT_EQ(decoded.demo.altitude, packet.demo.altitude);
  EXPECT_EQ(decoded.vision_detect.camera_source, packet.vision_detect.camera_source);
  EXPECT_EQ(decoded.time.time, 0u) << "options not sent stay zero";
  EXPECT_EQ(encode(decoded, decoded.present), bytes);
}

TEST(NavdataRoundTrip, EveryMaskOfOneOrTwoOptions) {
  const NavdataPacket packet = makeDistinctPacket();
  Bytes out;
  for (unsigned a = 0; a < 28; ++a) {
    for (unsigned b = a; b < 28; ++b) {
      const std::uint32_t mask = (1u << a) | (1u << b);
      encodeNavdata(packet, mask, out);
      ASSERT_EQ(out.size(), navdataEncodedSize(mask));
      NavdataPacket decoded;
      NavdataError error;
      ASSERT_TRUE(decodeNavdataInto(out.data(), out.size(), decoded, &error)) << error.message;
      EXPECT_EQ(decoded.present, mask);
      Bytes again;
      encodeNavdata(decoded, mask, again);
      EXPECT_EQ(again, out);
    }
  }
}

// ----- fields at their SDK offsets -------------------------------------------------------------------------------

TEST(NavdataOffsets, Demo) {
  Bytes demo = option(0, 148);
  put<std::uint32_t>(demo, 4, (3u << 16) | 2u);
  put<std::uint32_t>(demo, 8, 87);
  put<float>(demo, 12, -1500.5f);
  put<float>(demo, 16, 2500.25f);
  put<float>(demo, 20, -179000.0f);
  put<std::int32_t>(demo, 24, 1234);
  put<float>(demo, 28, 101.5f);
  put<float>(demo, 32, -202.5f);
  put<float>(demo, 36, 303.5f);
  put<std::uint32_t>(demo, 40, 777);
  put<float>(demo, 44, 11.0f);   // detection_camera_rot m11
  put<float>(demo, 76, 19.0f);   // detection_camera_rot m33
  put<std::uint32_t>(demo, 92, 5);
  put<std::uint32_t>(demo, 96, 6);
  put<float>(demo, 144, 42.0f);  // drone_camera_trans z
  const NavdataPacket p = decodeOk(packetWith(demo));
  ASSERT_TRUE(p.has(NavdataTag::Demo));
  EXPECT_EQ(navdataCtrlMajor(p.demo.ctrl_state), static_cast<std::uint16_t>(NavdataCtrlState::Flying));
  EXPECT_EQ(navdataCtrlMinor(p.demo.ctrl_state), 2u);
  EXPECT_EQ(p.demo.vbat_flying_percentage, 87u);
  EXPECT_EQ(p.demo.theta, -1500.5f);
  EXPECT_EQ(p.demo.phi, 2500.25f);
  EXPECT_EQ(p.demo.psi, -179000.0f);
  EXPECT_EQ(p.demo.altitude, 1234);
  EXPECT_EQ(p.demo.vx, 101.5f);
  EXPECT_EQ(p.demo.vy, -202.5f);
  EXPECT_EQ(p.demo.vz, 303.5f);
  EXPECT_EQ(p.demo.num_frames, 777u);
  EXPECT_EQ(p.demo.detection_camera_rot[0], 11.0f);
  EXPECT_EQ(p.demo.detection_camera_rot[8], 19.0f);
  EXPECT_EQ(p.demo.detection_tag_index, 5u);
  EXPECT_EQ(p.demo.detection_camera_type, 6u);
  EXPECT_EQ(p.demo.drone_camera_trans[2], 42.0f);
}

TEST(NavdataOffsets, TimeSplitsElevenAndTwentyOneBits) {
  Bytes time = option(1, 8);
  put<std::uint32_t>(time, 4, (1234u << 21) | 567890u);
  const NavdataPacket p = decodeOk(packetWith(time));
  ASSERT_TRUE(p.has(NavdataTag::Time));
  EXPECT_EQ(navdataTimeSeconds(p.time.time), 1234u);
  EXPECT_EQ(navdataTimeMicroseconds(p.time.time), 567890u);
  EXPECT_DOUBLE_EQ(navdataTimeToSeconds(p.time.time), 1234.567890);
  // The top second and the largest microsecond field do not bleed into each other.
  EXPECT_EQ(navdataTimeSeconds(0xFFFFFFFFu), 2047u);
  EXPECT_EQ(navdataTimeMicroseconds(0xFFFFFFFFu), 0x1FFFFFu);
}

TEST(NavdataOffsets, RawMeasures) {
  Bytes raw = option(2, 52);
  put<std::uint16_t>(raw, 4, 2048);
  put<std::uint16_t>(raw, 8, 4000);
  put<std::int16_t>(raw, 10, -12);
  put<std::int16_t>(raw, 18, -110);
  put<std::uint32_t>(raw, 20, 12345);
  put<std::uint16_t>(raw, 24, 7);
  put<std::uint16_t>(raw, 40, 3);
  put<std::uint32_t>(raw, 42, 0xDEADBEEF);
  put<std::int32_t>(raw, 46, 1850);
  put<std::int16_t>(raw, 50, -3);
  const NavdataPacket p = decodeOk(packetWith(raw));
  EXPECT_EQ(p.raw_measures.raw_accs[0], 2048u);
  EXPECT_EQ(p.raw_measures.raw_accs[2], 4000u);
  EXPECT_EQ(p.raw_measures.raw_gyros[0], -12);
  EXPECT_EQ(p.raw_measures.raw_gyros_110[1], -110);
  EXPECT_EQ(p.raw_measures.vbat_raw, 12345u);
  EXPECT_EQ(p.raw_measures.us_debut_echo, 7u);
  EXPECT_EQ(p.raw_measures.nb_echo, 3u);
  EXPECT_EQ(p.raw_measures.sum_echo, 0xDEADBEEFu);
  EXPECT_EQ(p.raw_measures.alt_temp_raw, 1850);
  EXPECT_EQ(p.raw_measures.gradient, -3);
}

TEST(NavdataOffsets, PhysMeasures) {
  Bytes phys = option(3, 46);
  put<float>(phys, 4, 25.5f);
  put<std::uint16_t>(phys, 8, 301);
  put<float>(phys, 10, 12.5f);
  put<float>(phys, 14, -25.0f);
  put<float>(phys, 18, -1000.0f);
  put<float>(phys, 22, 1.5f);
  put<float>(phys, 26, -2.5f);
  put<float>(phys, 30, 90.0f);
  put<std::uint32_t>(phys, 34, 3300);
  put<std::uint32_t>(phys, 38, 1200);
  put<std::uint32_t>(phys, 42, 1350);
  const NavdataPacket p = decodeOk(packetWith(phys));
  EXPECT_EQ(p.phys_measures.accs_temp, 25.5f);
  EXPECT_EQ(p.phys_measures.gyro_temp, 301u);
  EXPECT_EQ(p.phys_measures.phys_accs, (NavdataVector3f{12.5f, -25.0f, -1000.0f}));
  EXPECT_EQ(p.phys_measures.phys_gyros, (NavdataVector3f{1.5f, -2.5f, 90.0f}));
  EXPECT_EQ(p.phys_measures.alim3v3, 3300u);
  EXPECT_EQ(p.phys_measures.vref_epson, 1200u);
  EXPECT_EQ(p.phys_measures.vref_idg, 1350u);
}

TEST(NavdataOffsets, PwmMagnetoVideoStreamKalman) {
  Bytes pwm = option(9, 76);
  pwm[4] = 10;
  pwm[7] = 40;
  pwm[11] = 200;
  put<std::int32_t>(pwm, 28, -5);
  put<std::uint16_t>(pwm, 60, 111);
  put<std::uint16_t>(pwm, 66, 444);
  put<float>(pwm, 72, 0.75f);
  Bytes magneto = option(22, 75);
  put<std::int16_t>(magneto, 4, -100);
  put<float>(magneto, 10, 1.0f);
  put<float>(magneto, 54, 123.5f);
  magneto[58] = 1;
  put<std::uint32_t>(magneto, 59, 0xA1B2C3D4);  // unaligned, right after the char
  put<float>(magneto, 71, -0.125f);
  Bytes video = option(19, 65);
  video[4] = 17;
  put<std::uint32_t>(video, 5, 0x01020304);
  put<std::int32_t>(video, 53, -9);
  put<std::uint32_t>(video, 61, 0x55AA55AA);
  Bytes kalman = option(24, 72);
  put<std::int32_t>(kalman, 44, 1);
  put<float>(kalman, 48, 3.5f);
  put<std::int32_t>(kalman, 68, -1);

  Bytes bytes = header();
  append(bytes, pwm);
  append(bytes, video);
  append(bytes, magneto);
  append(bytes, kalman);
  finish(bytes);
  const NavdataPacket p = decodeOk(bytes);
  EXPECT_EQ(p.present, navdataOptionBit(NavdataTag::Pwm) | navdataOptionBit(NavdataTag::VideoStream) |
                           navdataOptionBit(NavdataTag::Magneto) | navdataOptionBit(NavdataTag::KalmanPressure));
  EXPECT_EQ(p.pwm.motor[0], 10u);
  EXPECT_EQ(p.pwm.motor[3], 40u);
  EXPECT_EQ(p.pwm.sat_motor[3], 200u);
  EXPECT_EQ(p.pwm.u_pitch, -5);
  EXPECT_EQ(p.pwm.current_motor[0], 111u);
  EXPECT_EQ(p.pwm.current_motor[3], 444u);
  EXPECT_EQ(p.pwm.altitude_der, 0.75f);
  EXPECT_EQ(p.magneto.mx, -100);
  EXPECT_EQ(p.magneto.magneto_raw[0], 1.0f);
  EXPECT_EQ(p.magneto.heading_fusion_unwrapped, 123.5f);
  EXPECT_EQ(p.magneto.magneto_calibration_ok, 1u);
  EXPECT_EQ(p.magneto.magneto_state, 0xA1B2C3D4u);
  EXPECT_EQ(p.magneto.error_var, -0.125f);
  EXPECT_EQ(p.video_stream.quant, 17u);
  EXPECT_EQ(p.video_stream.frame_size, 0x01020304u);
  EXPECT_EQ(p.video_stream.data[4], -9);
  EXPECT_EQ(p.video_stream.fifo_queue_level, 0x55AA55AAu);
  EXPECT_EQ(p.kalman_pressure.bool_effet_sol, 1);
  EXPECT_EQ(p.kalman_pressure.somme_inno, 3.5f);
  EXPECT_EQ(p.kalman_pressure.flag_multisinus_debut, -1);
}

TEST(NavdataOffsets, VisionDetectTrackersVision) {
  Bytes detect = option(16, 328);
  put<std::uint32_t>(detect, 4, 2);
  put<std::uint32_t>(detect, 8, 131072);
  put<std::uint32_t>(detect, 24 + 4, 501);   // xc[1]
  put<std::uint32_t>(detect, 88 + 12, 250);  // dist[3]
  put<float>(detect, 104, 45.0f);
  put<float>(detect, 120 + 36 + 8, -1.0f);   // rotation[1] m13
  put<float>(detect, 264 + 12 * 3 + 8, 9.5f);  // translation[3].z
  put<std::uint32_t>(detect, 324, 7);        // camera_source[3]
  Bytes trackers = option(15, 364);
  put<std::int32_t>(trackers, 4 + 4 * 29, 1);     // locked[29]
  put<std::int32_t>(trackers, 124, 320);          // point[0].x
  put<std::int32_t>(trackers, 128, 180);          // point[0].y
  put<std::int32_t>(trackers, 356 + 4, -7);       // point[29].y
  Bytes vision = option(13, 92);
  put<std::int32_t>(vision, 44, 987);
  put<std::uint32_t>(vision, 48, (2u << 21) | 5u);
  put<float>(vision, 60, 3.25f);  // body_v.z
  put<float>(vision, 88, -8.5f);

  Bytes bytes = header();
  append(bytes, vision);
  append(bytes, trackers);
  append(bytes, detect);
  finish(bytes);
  const NavdataPacket p = decodeOk(bytes);
  EXPECT_EQ(p.vision_detect.nb_detected, 2u);
  EXPECT_EQ(p.vision_detect.type[0], 131072u);
  EXPECT_EQ(p.vision_detect.xc[1], 501u);
  EXPECT_EQ(p.vision_detect.dist[3], 250u);
  EXPECT_EQ(p.vision_detect.orientation_angle[0], 45.0f);
  EXPECT_EQ(p.vision_detect.rotation[1][2], -1.0f);
  EXPECT_EQ(p.vision_detect.translation[3][2], 9.5f);
  EXPECT_EQ(p.vision_detect.camera_source[3], 7u);
  EXPECT_EQ(p.trackers_send.locked[29], 1);
  EXPECT_EQ(p.trackers_send.point[0][0], 320);
  EXPECT_EQ(p.trackers_send.point[0][1], 180);
  EXPECT_EQ(p.trackers_send.point[29][1], -7);
  EXPECT_EQ(p.vision.altitude_capture, 987);
  EXPECT_EQ(navdataTimeSeconds(p.vision.time_capture), 2u);
  EXPECT_EQ(p.vision.body_v[2], 3.25f);
  EXPECT_EQ(p.vision.gold_y, -8.5f);
}

TEST(NavdataOffsets, GpsBlock) {
  Bytes gps = option(27, 216);
  put<double>(gps, 4, 48.8566);
  put<double>(gps, 12, 2.3522);
  put<double>(gps, 20, 35.5);
  put<double>(gps, 28, 0.9);
  put<std::uint32_t>(gps, 36, 1);
  put<std::int32_t>(gps, 44, 1);
  put<double>(gps, 72, -122.25);
  put<std::uint32_t>(gps, 80, 3);
  put<float>(gps, 84, 1.5f);
  put<float>(gps, 120, -0.5f);
  put<double>(gps, 124, 1.25);
  put<double>(gps, 132, 2.5);
  put<float>(gps, 140, 4.75f);
  put<std::uint32_t>(gps, 144, 99999);
  put<float>(gps, 164, 38.0f);
  put<std::uint32_t>(gps, 168, 9);
  gps[172] = 12;  // channels[0].sat
  gps[173] = 40;  // channels[0].c_n0
  gps[194] = 31;  // channels[11].sat
  gps[195] = 22;  // channels[11].c_n0
  put<std::int32_t>(gps, 196, 1);
  put<std::uint32_t>(gps, 200, 0x00030002);
  put<float>(gps, 208, -2.0f);
  put<std::uint32_t>(gps, 212, 0x81);
  const NavdataPacket p = decodeOk(packetWith(gps));
  ASSERT_TRUE(p.has(NavdataTag::Gps));
  EXPECT_EQ(p.gps.latitude, 48.8566);
  EXPECT_EQ(p.gps.longitude, 2.3522);
  EXPECT_EQ(p.gps.elevation, 35.5);
  EXPECT_EQ(p.gps.hdop, 0.9);
  EXPECT_EQ(p.gps.data_available, 1u);
  EXPECT_EQ(p.gps.zero_validated, 0);
  EXPECT_EQ(p.gps.wpt_validated, 1);
  EXPECT_EQ(p.gps.long_fused, -122.25);
  EXPECT_EQ(p.gps.gps_state, 3u);
  EXPECT_EQ(p.gps.x_traj, 1.5f);
  EXPECT_EQ(p.gps.phi_d, -0.5f);
  EXPECT_EQ(p.gps.vdop, 1.25);
  EXPECT_EQ(p.gps.pdop, 2.5);
  EXPECT_EQ(p.gps.speed, 4.75f);
  EXPECT_EQ(p.gps.last_frame_timestamp, 99999u);
  EXPECT_EQ(p.gps.c_n0, 38.0f);
  EXPECT_EQ(p.gps.nbsat, 9u);
  EXPECT_EQ(p.gps.channels[0][0], 12u);
  EXPECT_EQ(p.gps.channels[0][1], 40u);
  EXPECT_EQ(p.gps.channels[11][0], 31u);
  EXPECT_EQ(p.gps.channels[11][1], 22u);
  EXPECT_EQ(p.gps.is_gps_plugged, 1);
  EXPECT_EQ(p.gps.ephemeris_status, 0x00030002u);
  EXPECT_EQ(p.gps.vy_traj, -2.0f);
  EXPECT_EQ(p.gps.firmware_status, 0x81u);
}

TEST(NavdataOffsets, SmallOptions) {
  Bytes bytes = header();
  Bytes altitude = option(10, 56);
  put<std::int32_t>(altitude, 4, 1500);
  put<float>(altitude, 8, -12.5f);
  put<std::uint32_t>(altitude, 40, 0x11);
  put<float>(altitude, 48, 0.25f);  // est_vb.y
  put<std::uint32_t>(altitude, 52, 0x22);
  append(bytes, altitude);
  Bytes pressure = option(21, 18);
  put<std::int32_t>(pressure, 4, 40000);
  put<std::int16_t>(pressure, 8, -30000);
  put<std::int32_t>(pressure, 10, 253);
  put<std::int32_t>(pressure, 14, 101325);
  append(bytes, pressure);
  Bytes wind = option(23, 56);
  put<float>(wind, 4, 3.5f);
  put<float>(wind, 40, 6.0f);   // state_x6
  put<float>(wind, 52, -3.0f);  // magneto_debug3
  append(bytes, wind);
  Bytes wifi = option(26, 8);
  put<std::uint32_t>(wifi, 4, 350);
  append(bytes, wifi);
  finish(bytes);
  const NavdataPacket p = decodeOk(bytes);
  EXPECT_EQ(p.altitude.altitude_vision, 1500);
  EXPECT_EQ(p.altitude.altitude_vz, -12.5f);
  EXPECT_EQ(p.altitude.obs_state, 0x11u);
  EXPECT_EQ(p.altitude.est_vb[1], 0.25f);
  EXPECT_EQ(p.altitude.est_state, 0x22u);
  EXPECT_EQ(p.pressure_raw.up, 40000);
  EXPECT_EQ(p.pressure_raw.ut, -30000);
  EXPECT_EQ(p.pressure_raw.temperature_meas, 253);
  EXPECT_EQ(p.pressure_raw.pression_meas, 101325);
  EXPECT_EQ(p.wind_speed.wind_speed, 3.5f);
  EXPECT_EQ(p.wind_speed.state_x[5], 6.0f);
  EXPECT_EQ(p.wind_speed.magneto_debug[2], -3.0f);
  EXPECT_EQ(p.wifi.link_quality, 350u);
}

TEST(NavdataOffsets, NanFloatsAreValues) {
  Bytes demo = option(0, 148);
  put<std::uint32_t>(demo, 12, 0x7FC00001u);  // a quiet NaN with payload
  put<std::uint32_t>(demo, 16, 0x7F800000u);  // +inf
  const Bytes bytes = packetWith(demo);
  const NavdataPacket p = decodeOk(bytes);
  EXPECT_TRUE(std::isnan(p.demo.theta));
  EXPECT_TRUE(std::isinf(p.demo.phi));
  EXPECT_EQ(encode(p, p.present), bytes) << "NaN payload bits survive the round trip";
}

// ----- skipping, layout deviations and duplicates ------------------------------------------------------------

TEST(NavdataOptions, UnknownTagsAreSkippedBySize) {
  Bytes bytes = header();
  Bytes demo = option(0, 148);
  put<std::int32_t>(demo, 24, 800);
  append(bytes, demo);
  Bytes camera_settings = option(28, 6);
  camera_settings[4] = 0xAB;
  append(bytes, camera_settings);
  append(bytes, option(0x1234, 4));
  Bytes big = option(100, 300);
  std::fill(big.begin() + 4, big.end(), 0xEE);
  append(bytes, big);
  Bytes wifi = option(26, 8);
  put<std::uint32_t>(wifi, 4, 9);
  append(bytes, wifi);
  finish(bytes);
  const NavdataPacket p = decodeOk(bytes);
  EXPECT_EQ(p.unknown_options, 3u);
  EXPECT_EQ(p.present, navdataOptionBit(NavdataTag::Demo) | navdataOptionBit(NavdataTag::Wifi));
  EXPECT_EQ(p.demo.altitude, 800);
  EXPECT_EQ(p.wifi.link_quality, 9u);
}

TEST(NavdataOptions, LongerOptionDecodesItsSdkPrefix) {
  // Later ARDroneLib headers grow pwm to 92 bytes (motorN_status): decode the 76-byte prefix, flag it.
  Bytes pwm = option(9, 92);
  put<float>(pwm, 72, 2.5f);
  put<std::uint32_t>(pwm, 76, 0xFFFFFFFFu);
  const Bytes bytes = packetWith(pwm);
  const NavdataPacket p = decodeOk(bytes);
  EXPECT_TRUE(p.has(NavdataTag::Pwm));
  EXPECT_EQ(p.oversized, navdataOptionBit(NavdataTag::Pwm));
  EXPECT_EQ(p.pwm.altitude_der, 2.5f);
  EXPECT_EQ(decodeErr(bytes, NavdataDecodeOptions{true, true, true}), NavdataErrc::BadOptionLayout);
}

TEST(NavdataOptions, ShorterOptionIsFlaggedNotDecoded) {
  Bytes bytes = header();
  Bytes pwm = option(9, 68);  // an older pwm without altitude_prop/der
  pwm[4] = 99;
  append(bytes, pwm);
  Bytes wifi = option(26, 8);
  put<std::uint32_t>(wifi, 4, 5);
  append(bytes, wifi);
  finish(bytes);
  const NavdataPacket p = decodeOk(bytes);
  EXPECT_FALSE(p.has(NavdataTag::Pwm));
  EXPECT_EQ(p.undersized, navdataOptionBit(NavdataTag::Pwm));
  EXPECT_EQ(p.pwm.motor[0], 0u) << "an undersized option leaves its struct zero";
  EXPECT_EQ(p.wifi.link_quality, 5u) << "the walk continues after an undersized option";

  auto strict = decodeNavdata(bytes.data(), bytes.size(), NavdataDecodeOptions{true, true, true});
  ASSERT_FALSE(strict.ok());
  EXPECT_EQ(strict.error().code, NavdataErrc::BadOptionLayout);
  EXPECT_EQ(strict.error().offset, 16u);
  EXPECT_NE(strict.error().message.find("pwm"), std::string::npos) << strict.error().message;
  EXPECT_NE(strict.error().message.find("byte 16"), std::string::npos) << strict.error().message;
}

TEST(NavdataOptions, RepeatedTagIsAnError) {
  Bytes bytes = header();
  append(bytes, option(26, 8));
  append(bytes, option(1, 8));
  append(bytes, option(26, 8));
  finish(bytes);
  auto result = decodeNavdata(bytes.data(), bytes.size());
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error().code, NavdataErrc::DuplicateOption);
  EXPECT_EQ(result.error().offset, 32u);
  EXPECT_NE(result.error().message.find("wifi"), std::string::npos);
}

TEST(NavdataOptions, BytesAfterTheChecksumAreIgnored) {
  Bytes bytes = kRealBootstrap;
  append(bytes, option(0, 148));  // would be a demo option, but the packet ended at the checksum
  bytes.push_back(0x42);
  const NavdataPacket p = decodeOk(bytes);
  EXPECT_EQ(p.present, 0u);
  EXPECT_EQ(p.trailing_bytes, 149u);
}

// ----- errors ------------------------------------------------------------------------------------------------------

TEST(NavdataErrors, ChecksumMismatch) {
  const Bytes good = encode(makeDistinctPacket(), kNavdataFullMask);
  for (std::size_t at : {std::size_t{0} + 4, std::size_t{100}, std::size_t{2111}, std::size_t{2116}}) {
    Bytes bad = good;
    bad[at] ^= 0x01;
    auto result = decodeNavdata(bad.data(), bad.size());
    ASSERT_FALSE(result.ok()) << at;
    EXPECT_EQ(result.error().code, NavdataErrc::ChecksumMismatch);
    EXPECT_EQ(result.error().offset, 2112u);
    EXPECT_TRUE(decodeNavdata(bad.data(), bad.size(), NavdataDecodeOptions{false, true, false}).ok())
        << "verification off accepts the packet";
  }
}

TEST(NavdataErrors, ChecksumIsSumOfUnsignedBytesWrapping) {
  std::mt19937 rng(7);
  for (std::size_t n = 0; n < 3000; n += 1 + n / 50) {
    Bytes data(n);
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    std::uint32_t naive = 0;
    for (std::uint8_t b : data) naive += b;
    EXPECT_EQ(navdataChecksum(data.data(), data.size()), naive) << n;
  }
  // Enough 0xFF bytes to wrap a uint32 is 16.8 MB; check the lane folding on a long run instead.
  Bytes ones(100000, 0xFF);
  EXPECT_EQ(navdataChecksum(ones.data(), ones.size()), 100000u * 255u);
}

TEST(NavdataErrors, EveryPrefixOfAValidPacketIsATypedError) {
  const Bytes full = encode(makeDistinctPacket(), kNavdataFullMask);
  std::set<NavdataErrc> codes;
  NavdataPacket out;
  NavdataError error;
  for (std::size_t n = 0; n < full.size(); ++n) {
    ASSERT_FALSE(decodeNavdataInto(full.data(), n, out, &error)) << n;
    codes.insert(error.code);
    EXPECT_LE(error.offset, n);
    EXPECT_FALSE(error.message.empty());
    if (n < 16) {
      EXPECT_EQ(error.code, NavdataErrc::TooShort) << n;
    }
  }
  const std::set<NavdataErrc> expected = {NavdataErrc::TooShort, NavdataErrc::OptionOverrun,
                                          NavdataErrc::MissingChecksum};
  EXPECT_EQ(codes, expected);
  for (std::size_t n = 0; n < kRealBootstrap.size(); ++n) {
    EXPECT_FALSE(decodeNavdata(kRealBootstrap.data(), n).ok()) << n;
  }
}

TEST(NavdataErrors, NullOrEmptyInput) {
  EXPECT_EQ(decodeErr(Bytes{}), NavdataErrc::TooShort);
  auto result = decodeNavdata(nullptr, 100);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error().code, NavdataErrc::TooShort);
}

TEST(NavdataErrors, BadMagic) {
  Bytes bytes = kRealBootstrap;
  bytes[0] = 0x89;  // 0x55667789, the "differential" quick-ACK header, is not a navdata packet either
  auto result = decodeNavdata(bytes.data(), bytes.size());
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error().code, NavdataErrc::BadMagic);
  EXPECT_EQ(result.error().offset, 0u);
  EXPECT_NE(result.error().message.find("0x55667789"), std::string::npos) << result.error().message;
}

TEST(NavdataErrors, OptionSizeBelowFour) {
  for (std::uint16_t size : {0, 1, 2, 3}) {
    Bytes bytes = header();
    Bytes bad(8, 0);
    storeLE<std::uint16_t>(bad.data(), 26);
    storeLE<std::uint16_t>(bad.data() + 2, size);
    append(bytes, bad);
    finish(bytes);
    auto result = decodeNavdata(bytes.data(), bytes.size());
    ASSERT_FALSE(result.ok()) << size;
    EXPECT_EQ(result.error().code, NavdataErrc::BadOptionSize) << size;
    EXPECT_EQ(result.error().offset, 16u);
    EXPECT_NE(result.error().message.find("wifi"), std::string::npos) << result.error().message;
  }
  // Size 0 on the checksum tag as well: it must not be taken for an empty checksum.
  Bytes bytes = header();
  append(bytes, Bytes{0xff, 0xff, 0x00, 0x00, 0, 0, 0, 0});
  EXPECT_EQ(decodeErr(bytes), NavdataErrc::BadOptionSize);
}

TEST(NavdataErrors, OptionOverrun) {
  Bytes bytes = header();
  Bytes demo = option(0, 148);
  demo.resize(100);  // says 148, has 100
  append(bytes, demo);
  auto result = decodeNavdata(bytes.data(), bytes.size());
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error().code, NavdataErrc::OptionOverrun);
  EXPECT_EQ(result.error().offset, 16u);
  EXPECT_NE(result.error().message.find("demo"), std::string::npos);

  // An unknown tag whose size runs past the end, and a size of 0xFFFF.
  Bytes unknown = header();
  Bytes opt = option(999, 0xFFFF);
  append(unknown, Bytes(opt.begin(), opt.begin() + 4));
  append(unknown, Bytes(20, 0));
  EXPECT_EQ(decodeErr(unknown), NavdataErrc::OptionOverrun);

  // One to three bytes left where an option prefix should be.
  for (std::size_t extra = 1; extra < 4; ++extra) {
    Bytes stub = header();
    append(stub, Bytes(extra, 0));
    EXPECT_EQ(decodeErr(stub), NavdataErrc::OptionOverrun) << extra;
  }
}

TEST(NavdataErrors, ChecksumOptionOfWrongSize) {
  Bytes bytes = header();
  Bytes cks = option(0xFFFF, 12);
  append(bytes, cks);
  EXPECT_EQ(decodeErr(bytes), NavdataErrc::BadOptionLayout);
  Bytes small = header();
  append(small, option(0xFFFF, 6));
  EXPECT_EQ(decodeErr(small), NavdataErrc::BadOptionLayout);
}

TEST(NavdataErrors, MissingChecksum) {
  Bytes bytes = header();
  append(bytes, option(26, 8));
  auto result = decodeNavdata(bytes.data(), bytes.size());
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.error().code, NavdataErrc::MissingChecksum);
  EXPECT_EQ(result.error().offset, 24u);
  const NavdataPacket p = decodeOk(bytes, NavdataDecodeOptions{true, false, false});
  EXPECT_TRUE(p.has(NavdataTag::Wifi));
  EXPECT_EQ(p.checksum_offset, 0u);
  EXPECT_EQ(decodeErr(header()), NavdataErrc::MissingChecksum);
}

TEST(NavdataErrors, NamesAreDistinct) {
  std::set<std::string> names;
  for (int code = 1; code <= 8; ++code) names.insert(navdataErrcName(static_cast<NavdataErrc>(code)));
  EXPECT_EQ(names.size(), 8u);
  EXPECT_STREQ(navdataErrcName(NavdataErrc::ChecksumMismatch), "checksum_mismatch");
  EXPECT_STREQ(navdataTagName(27), "gps");
  EXPECT_STREQ(navdataTagName(0xFFFF), "cks");
  EXPECT_STREQ(navdataTagName(28), "unknown");
}

// ----- robustness ----------------------------------------------------------------------------------------------

TEST(NavdataRobustness, RandomBytesNeverCrash) {
  std::mt19937 rng(20240611);
  NavdataPacket out;
  NavdataError error;
  std::size_t ok = 0;
  for (int i = 0; i < 4000; ++i) {
    Bytes bytes(rng() % 2300);
    for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
    if (i % 2 == 0 && bytes.size() >= 4) storeLE(bytes.data(), kNavdataMagic);  // get past the magic check
    if (decodeNavdataInto(bytes.data(), bytes.size(), out, &error, NavdataDecodeOptions{i % 3 != 0, i % 5 != 0, false})) {
      ++ok;
    } else {
      EXPECT_GE(static_cast<int>(error.code), 1);
      EXPECT_LE(static_cast<int>(error.code), 8);
      EXPECT_LE(error.offset, bytes.size());
    }
  }
  SUCCEED() << ok << " random inputs decoded";
}

TEST(NavdataRobustness, StructuredRandomOptionsNeverCrash) {
  // Plausible options with random tags and sizes, so that the walk gets deep into the packet.
  std::mt19937 rng(99);
  std::size_t decoded = 0;
  for (int i = 0; i < 3000; ++i) {
    Bytes bytes = header(rng(), rng(), rng());
    const int count = static_cast<int>(rng() % 8);
    for (int k = 0; k < count; ++k) {
      const std::uint16_t tag = static_cast<std::uint16_t>(rng() % 4 == 0 ? rng() % 0x10000 : rng() % 30);
      const std::uint16_t size = static_cast<std::uint16_t>(
          rng() % 3 == 0 ? rng() % 400 : (tag < 28 ? kNavdataOptionSizes[tag] + static_cast<int>(rng() % 3) - 1 : 4));
      Bytes opt(std::max<std::size_t>(size, 4));
      for (auto& b : opt) b = static_cast<std::uint8_t>(rng());
      storeLE(opt.data(), tag);
      storeLE(opt.data() + 2, size);
      append(bytes, opt);
    }
    if (rng() % 4 != 0) finish(bytes);
    auto result = decodeNavdata(bytes.data(), bytes.size(), NavdataDecodeOptions{true, true, rng() % 2 == 0});
    if (result.ok()) {
      ++decoded;
      Bytes again;
      encodeNavdata(result.value(), result.value().present, again);  // whatever decoded re-encodes cleanly
      EXPECT_TRUE(decodeNavdata(again.data(), again.size()).ok());
    }
  }
  EXPECT_GT(decoded, 100u) << "the generator should produce valid packets too";
}

TEST(NavdataRobustness, MutatedFullPacketsNeverCrash) {
  const Bytes full = encode(makeDistinctPacket(), kNavdataFullMask);
  std::mt19937 rng(5);
  for (int i = 0; i < 2000; ++i) {
    Bytes bytes = full;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int k = 0; k < flips; ++k) bytes[rng() % bytes.size()] = static_cast<std::uint8_t>(rng());
    bytes.resize(rng() % 3 == 0 ? rng() % bytes.size() : bytes.size());
    (void)decodeNavdata(bytes.data(), bytes.size(), NavdataDecodeOptions{false, rng() % 2 == 0, false});
  }
}

// ----- no allocation on the hot paths ----------------------------------------------------------------------------

TEST(NavdataAllocation, DecodeIntoAndEncodeDoNotAllocate) {
  const NavdataPacket source = makeDistinctPacket();
  Bytes bytes;
  bytes.reserve(navdataEncodedSize(kNavdataFullMask));
  NavdataPacket out;
  NavdataError error;

  const std::size_t before = g_allocations.load();
  encodeNavdata(source, kNavdataFullMask, bytes);
  const bool ok = decodeNavdataInto(bytes.data(), bytes.size(), out, &error);
  encodeNavdata(out, kNavdataDemoDefaultMask, bytes);
  encodeNavdata(out, kNavdataFullMask, bytes);
  const std::size_t after = g_allocations.load();

  EXPECT_TRUE(ok);
  EXPECT_EQ(after - before, 0u);
  EXPECT_EQ(bytes.size(), 2120u);
}

// ----- state bits ----------------------------------------------------------------------------------------------

TEST(NavdataStateBits, MasksAndNames) {
  EXPECT_EQ(static_cast<std::uint32_t>(NavdataState::Flying), 1u << 0);
  EXPECT_EQ(static_cast<std::uint32_t>(NavdataState::CommandAck), 1u << 6);
  EXPECT_EQ(static_cast<std::uint32_t>(NavdataState::NavdataDemo), 1u << 10);
  EXPECT_EQ(static_cast<std::uint32_t>(NavdataState::NavdataBootstrap), 1u << 11);
  EXPECT_EQ(static_cast<std::uint32_t>(NavdataState::CommunicationLost), 1u << 13);
  EXPECT_EQ(static_cast<std::uint32_t>(NavdataState::BatteryLow), 1u << 15);
  EXPECT_EQ(static_cast<std::uint32_t>(NavdataState::MagnetoNeedsCalibration), 1u << 18);
  EXPECT_EQ(static_cast<std::uint32_t>(NavdataState::PicVersionOk), 1u << 23);
  EXPECT_EQ(static_cast<std::uint32_t>(NavdataState::AcquisitionThreadOn), 1u << 27);
  EXPECT_EQ(static_cast<std::uint32_t>(NavdataState::ComWatchdogProblem), 1u << 30);
  EXPECT_EQ(static_cast<std::uint32_t>(NavdataState::Emergency), 1u << 31);
  std::set<std::string> names;
  for (unsigned i = 0; i < 32; ++i) names.insert(navdataStateBitName(i));
  EXPECT_EQ(names.size(), 32u);
  EXPECT_EQ(names.count("?"), 0u);
  EXPECT_STREQ(navdataStateBitName(6), "command_ack");
  EXPECT_STREQ(navdataStateBitName(31), "emergency");
  EXPECT_STREQ(navdataStateBitName(32), "?");

  std::uint32_t state = 0;
  state = withNavdataState(state, NavdataState::CommandAck, true);
  EXPECT_TRUE(hasNavdataState(state, NavdataState::CommandAck));
  state = withNavdataState(state, NavdataState::CommandAck, false);
  EXPECT_EQ(state, 0u);
  EXPECT_EQ(makeNavdataCtrlState(NavdataCtrlState::Hovering, 3), 0x00040003u);
}

}  // namespace
}  // namespace core
}  // namespace ardrone_nav
