/**
 * @file navdata.cpp
 * @brief Navdata decoder and encoder: option walk, per-option field codec driven by visitFields, checksum.
 */
#include "ardrone_nav/core/protocol/navdata.h"

#include <array>
#include <cstdarg>
#include <cstdio>
#include <string>
#include <type_traits>

#include "ardrone_nav/core/util/byte_io.h"

namespace ardrone_nav {
namespace core {
namespace {

// ----- field codec ---------------------------------------------------------------------------------------------
// A field is an arithmetic value or a (nested) std::array of them; its wire form is its elements in index order.

template <typename T>
struct FieldTraits {
  static_assert(std::is_arithmetic<T>::value, "navdata fields are arithmetic values or std::arrays of them");
  static_assert(!std::is_same<T, bool>::value, "a wire byte is not a valid bool: store bool_t as an integer");
  static constexpr std::size_t kWireSize = sizeof(T);
};

template <typename T, std::size_t N>
struct FieldTraits<std::array<T, N>> {
  static constexpr std::size_t kWireSize = N * FieldTraits<T>::kWireSize;
};

template <typename T>
inline void readField(const std::uint8_t*& p, T& value) {
  if constexpr (std::is_arithmetic<T>::value) {
    value = loadLE<T>(p);
    p += sizeof(T);
  } else {
    for (auto& element : value) readField(p, element);
  }
}

template <typename T>
inline void writeField(std::uint8_t*& p, const T& value) {
  if constexpr (std::is_arithmetic<T>::value) {
    storeLE(p, value);
    p += sizeof(T);
  } else {
    for (const auto& element : value) writeField(p, element);
  }
}

struct SizeCounter {
  std::size_t size = 0;
  template <typename T>
  constexpr void operator()(const char* /*name*/, const T& /*field*/) {
    size += FieldTraits<T>::kWireSize;
  }
};

// The caller has checked that the option holds at least kWireSize bytes, so field reads need no bounds checks:
// one check per option instead of one per field keeps a full packet well under the 2 us budget.
struct FieldReader {
  const std::uint8_t* p;
  template <typename T>
  void operator()(const char* /*name*/, T& field) {
    readField(p, field);
  }
};

struct FieldWriter {
  std::uint8_t* p;
  template <typename T>
  void operator()(const char* /*name*/, const T& field) {
    writeField(p, field);
  }
};

/// Wire size of an option computed from its field list (prefix included).
template <typename Option>
constexpr std::size_t layoutSize() {
  Option option{};
  SizeCounter counter;
  Option::visitFields(counter, option);
  return kNavdataOptionHeaderSize + counter.size;
}

template <typename Option>
constexpr bool layoutMatchesSdk() {
  return layoutSize<Option>() == Option::kWireSize &&
         Option::kWireSize == kNavdataOptionSizes[static_cast<std::size_t>(Option::kTag)];
}

// Every option's field list adds up to the size the SDK header gives and a real full-mode packet carries.
static_assert(layoutMatchesSdk<NavdataDemo>(), "demo layout");
static_assert(layoutMatchesSdk<NavdataTime>(), "time layout");
static_assert(layoutMatchesSdk<NavdataRawMeasures>(), "raw_measures layout");
static_assert(layoutMatchesSdk<NavdataPhysMeasures>(), "phys_measures layout");
static_assert(layoutMatchesSdk<NavdataGyrosOffsets>(), "gyros_offsets layout");
static_assert(layoutMatchesSdk<NavdataEulerAngles>(), "euler_angles layout");
static_assert(layoutMatchesSdk<NavdataReferences>(), "references layout");
static_assert(layoutMatchesSdk<NavdataTrims>(), "trims layout");
static_assert(layoutMatchesSdk<NavdataRcReferences>(), "rc_references layout");
static_assert(layoutMatchesSdk<NavdataPwm>(), "pwm layout");
static_assert(layoutMatchesSdk<NavdataAltitude>(), "altitude layout");
static_assert(layoutMatchesSdk<NavdataVisionRaw>(), "vision_raw layout");
static_assert(layoutMatchesSdk<NavdataVisionOf>(), "vision_of layout");
static_assert(layoutMatchesSdk<NavdataVision>(), "vision layout");
static_assert(layoutMatchesSdk<NavdataVisionPerf>(), "vision_perf layout");
static_assert(layoutMatchesSdk<NavdataTrackersSend>(), "trackers_send layout");
static_assert(layoutMatchesSdk<NavdataVisionDetect>(), "vision_detect layout");
static_assert(layoutMatchesSdk<NavdataWatchdog>(), "watchdog layout");
static_assert(layoutMatchesSdk<NavdataAdcDataFrame>(), "adc_data_frame layout");
static_assert(layoutMatchesSdk<NavdataVideoStream>(), "video_stream layout");
static_assert(layoutMatchesSdk<NavdataGames>(), "games layout");
static_assert(layoutMatchesSdk<NavdataPressureRaw>(), "pressure_raw layout");
static_assert(layoutMatchesSdk<NavdataMagneto>(), "magneto layout");
static_assert(layoutMatchesSdk<NavdataWindSpeed>(), "wind_speed layout");
static_assert(layoutMatchesSdk<NavdataKalmanPressure>(), "kalman_pressure layout");
static_assert(layoutMatchesSdk<NavdataHdvideoStream>(), "hdvideo_stream layout");
static_assert(layoutMatchesSdk<NavdataWifi>(), "wifi layout");
static_assert(layoutMatchesSdk<NavdataGps>(), "gps layout");

constexpr std::size_t fullPacketSize() {
  std::size_t size = kNavdataHeaderSize + kNavdataChecksumSize;
  for (std::uint16_t option_size : kNavdataOptionSizes) size += option_size;
  return size;
}
static_assert(fullPacketSize() == 2120, "a full-mode packet is 2120 bytes");

/// Calls f(member) for the option member of `packet` that carries `tag` (0..27).
template <typename Packet, typename F>
inline void withOption(Packet& packet, unsigned tag, F&& f) {
  switch (tag) {
    case 0: f(packet.demo); break;
    case 1: f(packet.time); break;
    case 2: f(packet.raw_measures); break;
    case 3: f(packet.phys_measures); break;
    case 4: f(packet.gyros_offsets); break;
    case 5: f(packet.euler_angles); break;
    case 6: f(packet.references); break;
    case 7: f(packet.trims); break;
    case 8: f(packet.rc_references); break;
    case 9: f(packet.pwm); break;
    case 10: f(packet.altitude); break;
    case 11: f(packet.vision_raw); break;
    case 12: f(packet.vision_of); break;
    case 13: f(packet.vision); break;
    case 14: f(packet.vision_perf); break;
    case 15: f(packet.trackers_send); break;
    case 16: f(packet.vision_detect); break;
    case 17: f(packet.watchdog); break;
    case 18: f(packet.adc_data_frame); break;
    case 19: f(packet.video_stream); break;
    case 20: f(packet.games); break;
    case 21: f(packet.pressure_raw); break;
    case 22: f(packet.magneto); break;
    case 23: f(packet.wind_speed); break;
    case 24: f(packet.kalman_pressure); break;
    case 25: f(packet.hdvideo_stream); break;
    case 26: f(packet.wifi); break;
    case 27: f(packet.gps); break;
    default: break;
  }
}

// ----- errors --------------------------------------------------------------------------------------------------

// Formats the message only on the error path, so a successful decode never touches the heap.
__attribute__((format(printf, 4, 5))) bool fail(NavdataError* error, NavdataErrc code, std::size_t offset,
                                                const char* format, ...);

bool fail(NavdataError* error, NavdataErrc code, std::size_t offset, const char* format, ...) {
  if (error != nullptr) {
    char buffer[256];
    va_list args;
    va_start(args, format);
    std::vsnprintf(buffer, sizeof(buffer), format, args);
    va_end(args);
    error->code = code;
    error->offset = offset;
    error->message.assign(buffer);
  }
  return false;
}

}  // namespace

// ----- names ---------------------------------------------------------------------------------------------------

const char* navdataTagName(std::uint16_t tag) {
  static constexpr std::array<const char*, kNavdataNumTags> kNames = {
      "demo",         "time",          "raw_measures",   "phys_measures", "gyros_offsets", "euler_angles",
      "references",   "trims",         "rc_references",  "pwm",           "altitude",      "vision_raw",
      "vision_of",    "vision",        "vision_perf",    "trackers_send", "vision_detect", "watchdog",
      "adc_data_frame", "video_stream", "games",         "pressure_raw",  "magneto",       "wind_speed",
      "kalman_pressure", "hdvideo_stream", "wifi",       "gps"};
  if (tag < kNavdataNumTags) return kNames[tag];
  if (tag == static_cast<std::uint16_t>(NavdataTag::Checksum)) return "cks";
  return "unknown";
}

const char* navdataStateBitName(unsigned index) {
  static constexpr std::array<const char*, 32> kNames = {
      "flying",           "video_enabled",       "vision_enabled",        "angular_speed_control",
      "altitude_control", "user_feedback_start", "command_ack",           "camera_ready",
      "travelling",       "usb_ready",           "navdata_demo",          "navdata_bootstrap",
      "motor_problem",    "communication_lost",  "software_fault",        "battery_low",
      "user_emergency_landing", "timer_elapsed", "magneto_needs_calibration", "angles_out_of_range",
      "too_much_wind",    "ultrasound_deaf",     "cutout_detected",       "pic_version_ok",
      "atcodec_thread_on", "navdata_thread_on",  "video_thread_on",       "acquisition_thread_on",
      "control_watchdog_delay", "adc_watchdog_delay", "com_watchdog_problem", "emergency"};
  return index < kNames.size() ? kNames[index] : "?";
}

const char* navdataErrcName(NavdataErrc code) {
  switch (code) {
    case NavdataErrc::TooShort: return "too_short";
    case NavdataErrc::BadMagic: return "bad_magic";
    case NavdataErrc::BadOptionSize: return "bad_option_size";
    case NavdataErrc::OptionOverrun: return "option_overrun";
    case NavdataErrc::BadOptionLayout: return "bad_option_layout";
    case NavdataErrc::DuplicateOption: return "duplicate_option";
    case NavdataErrc::ChecksumMismatch: return "checksum_mismatch";
    case NavdataErrc::MissingChecksum: return "missing_checksum";
  }
  return "unknown";
}

// ----- checksum ------------------------------------------------------------------------------------------------

std::uint32_t navdataChecksum(const std::uint8_t* data, std::size_t size) {
  // Eight bytes per step: the even and odd bytes of a word are added into four 16-bit lanes at once. A lane
  // grows by at most 2 * 255 per step, so 128 steps (65280) cannot overflow it before the lanes are folded.
  constexpr std::uint64_t kLowBytes = 0x00FF00FF00FF00FFull;
  constexpr std::size_t kStepsPerFold = 128;
  std::uint64_t total = 0;
  std::size_t i = 0;
  while (size - i >= 8) {
    std::uint64_t lanes = 0;
    for (std::size_t step = 0; step < kStepsPerFold && size - i >= 8; ++step, i += 8) {
      const std::uint64_t word = loadLE<std::uint64_t>(data + i);
      lanes += (word & kLowBytes) + ((word >> 8) & kLowBytes);
    }
    total += (lanes & 0xFFFF) + ((lanes >> 16) & 0xFFFF) + ((lanes >> 32) & 0xFFFF) + (lanes >> 48);
  }
  for (; i < size; ++i) total += data[i];
  return static_cast<std::uint32_t>(total);  // the firmware's sum wraps at 2^32
}

// ----- decoder -------------------------------------------------------------------------------------------------

bool decodeNavdataInto(const std::uint8_t* data, std::size_t size, NavdataPacket& out, NavdataError* error,
                       const NavdataDecodeOptions& options) {
  out = NavdataPacket{};
  if (data == nullptr) size = 0;
  if (size < kNavdataHeaderSize) {
    return fail(error, NavdataErrc::TooShort, 0,
                "navdata packet of %zu bytes is shorter than the %zu-byte header", size, kNavdataHeaderSize);
  }
  ByteReader reader(data, size);
  std::uint32_t magic = 0;
  reader.read(magic);
  if (magic != kNavdataMagic) {
    return fail(error, NavdataErrc::BadMagic, 0, "navdata header word is 0x%08x, expected 0x%08x",
                static_cast<unsigned>(magic), static_cast<unsigned>(kNavdataMagic));
  }
  reader.read(out.ardrone_state);
  reader.read(out.sequence);
  reader.read(out.vision_defined);

  std::uint32_t seen = 0;
  while (true) {
    const std::size_t at = reader.offset();
    if (reader.remaining() == 0) {
      if (!options.require_checksum) return true;
      return fail(error, NavdataErrc::MissingChecksum, at,
                  "navdata packet of %zu bytes ends at byte %zu without a checksum option", size, at);
    }
    std::uint16_t tag = 0;
    std::uint16_t option_size = 0;
    if (!reader.read(tag) || !reader.read(option_size)) {
      return fail(error, NavdataErrc::OptionOverrun, at,
                  "option prefix at byte %zu needs 4 bytes, the packet has %zu left", at, size - at);
    }
    if (option_size < kNavdataOptionHeaderSize) {
      return fail(error, NavdataErrc::BadOptionSize, at,
                  "option %u (%s) at byte %zu has size %u, less than its 4-byte prefix", static_cast<unsigned>(tag),
                  navdataTagName(tag), at, static_cast<unsigned>(option_size));
    }
    if (option_size > size - at) {
      return fail(error, NavdataErrc::OptionOverrun, at,
                  "option %u (%s) at byte %zu of size %u runs past the end of the %zu-byte packet",
                  static_cast<unsigned>(tag), navdataTagName(tag), at, static_cast<unsigned>(option_size), size);
    }
    const std::uint8_t* payload = reader.current();  // just past the prefix
    reader.skip(option_size - kNavdataOptionHeaderSize);

    if (tag == static_cast<std::uint16_t>(NavdataTag::Checksum)) {
      if (option_size != kNavdataChecksumSize) {
        return fail(error, NavdataErrc::BadOptionLayout, at,
                    "checksum option at byte %zu has size %u, expected %u", at, static_cast<unsigned>(option_size),
                    static_cast<unsigned>(kNavdataChecksumSize));
      }
      out.checksum = loadLE<std::uint32_t>(payload);
      out.checksum_offset = static_cast<std::uint32_t>(at);
      out.trailing_bytes = static_cast<std::uint32_t>(reader.remaining());
      if (options.verify_checksum) {
        const std::uint32_t computed = navdataChecksum(data, at);
        if (computed != out.checksum) {
          return fail(error, NavdataErrc::ChecksumMismatch, at,
                      "checksum option at byte %zu holds 0x%08x, the preceding bytes sum to 0x%08x", at,
                      static_cast<unsigned>(out.checksum), static_cast<unsigned>(computed));
        }
      }
      return true;  // options after the checksum are not part of the packet
    }

    if (tag >= kNavdataNumTags) {
      ++out.unknown_options;  // newer firmware adds tags: skip by size
      continue;
    }
    const std::uint32_t bit = std::uint32_t{1} << tag;
    if ((seen & bit) != 0) {
      return fail(error, NavdataErrc::DuplicateOption, at, "option %u (%s) at byte %zu appears twice",
                  static_cast<unsigned>(tag), navdataTagName(tag), at);
    }
    seen |= bit;
    const std::uint16_t sdk_size = kNavdataOptionSizes[tag];
    if (option_size != sdk_size && options.strict_layout) {
      return fail(error, NavdataErrc::BadOptionLayout, at,
                  "option %u (%s) at byte %zu has size %u, the SDK size is %u", static_cast<unsigned>(tag),
                  navdataTagName(tag), at, static_cast<unsigned>(option_size), static_cast<unsigned>(sdk_size));
    }
    if (option_size < sdk_size) {
      out.undersized |= bit;  // cannot hold the SDK fields: leave it out rather than decode half of it
      continue;
    }
    if (option_size > sdk_size) out.oversized |= bit;
    withOption(out, tag, [payload](auto& option) {
      using Option = std::decay_t<decltype(option)>;
      Option::visitFields(FieldReader{payload}, option);
    });
    out.present |= bit;
  }
}

Result<NavdataPacket, NavdataError> decodeNavdata(const std::uint8_t* data, std::size_t size,
                                                  const NavdataDecodeOptions& options) {
  NavdataPacket packet;
  NavdataError error;
  if (decodeNavdataInto(data, size, packet, &error, options)) return packet;
  return error;
}

// ----- encoder -------------------------------------------------------------------------------------------------

std::size_t navdataEncodedSize(std::uint32_t option_mask) {
  std::size_t size = kNavdataHeaderSize + kNavdataChecksumSize;
  for (std::size_t tag = 0; tag < kNavdataNumTags; ++tag) {
    if ((option_mask >> tag) & 1u) size += kNavdataOptionSizes[tag];
  }
  return size;
}

void encodeNavdata(const NavdataPacket& packet, std::uint32_t option_mask, std::vector<std::uint8_t>& out) {
  option_mask &= kNavdataFullMask;
  const std::size_t total = navdataEncodedSize(option_mask);
  // Sized once, then written through a pointer: ByteWriter's per-field resize would cost more than the fields.
  out.resize(total);
  std::uint8_t* p = out.data();
  storeLE(p, kNavdataMagic);
  storeLE(p + 4, packet.ardrone_state);
  storeLE(p + 8, packet.sequence);
  storeLE(p + 12, packet.vision_defined);
  p += kNavdataHeaderSize;

  forEachNavdataOption(packet, [&p, option_mask](const auto& option) {
    using Option = std::decay_t<decltype(option)>;
    if ((option_mask & navdataOptionBit(Option::kTag)) == 0) return;
    storeLE(p, static_cast<std::uint16_t>(Option::kTag));
    storeLE(p + 2, Option::kWireSize);
    FieldWriter writer{p + kNavdataOptionHeaderSize};
    Option::visitFields(writer, option);
    p = writer.p;
  });

  const std::size_t checksum_at = static_cast<std::size_t>(p - out.data());
  storeLE(p, static_cast<std::uint16_t>(NavdataTag::Checksum));
  storeLE(p + 2, kNavdataChecksumSize);
  storeLE(p + 4, navdataChecksum(out.data(), checksum_at));
}

}  // namespace core
}  // namespace ardrone_nav
