/**
 * @file navdata.h
 * @brief Decoder and encoder of AR.Drone 2.0 navdata packets (UDP 5554), ROS-free.
 *
 * A packet is a 16-byte header (`0x55667788`, ardrone_state, sequence, vision_defined) followed by options
 * `{uint16 tag, uint16 size, payload}` (size counts the 4-byte prefix); the checksum option (tag 0xFFFF, size 8,
 * the wrapping uint32 sum of every byte before it) comes last. All little-endian, packed.
 *
 * Decoding rules (see docs/navdata.md):
 *  - any byte sequence yields a NavdataPacket or a typed NavdataError; nothing is allocated on success;
 *  - unknown tags (28 and up) are skipped by their size; a size < 4 is BadOptionSize, an option running past the
 *    end is OptionOverrun;
 *  - a known option at least as long as its SDK size is decoded from its SDK prefix (a longer one is flagged in
 *    `oversized`: newer firmware appends fields at the end); a shorter one is not decoded, is flagged in
 *    `undersized` and skipped. With NavdataDecodeOptions::strict_layout both are BadOptionLayout errors;
 *  - a known tag seen twice is DuplicateOption: firmware writes each option once, and silently keeping one copy
 *    would hide a corrupted or forged packet;
 *  - the checksum option must have size 8 (BadOptionLayout otherwise) and match (ChecksumMismatch); a packet
 *    without one is MissingChecksum; bytes after it are ignored (counted in `trailing_bytes`).
 *
 * The encoder writes packets byte-exact as the drone does: header, the options selected by a mask in tag order,
 * each with its SDK size, then the checksum.
 */
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "ardrone_nav/core/protocol/navdata_options.h"
#include "ardrone_nav/core/util/result.h"

namespace ardrone_nav {
namespace core {

/// First word of every navdata packet (`NAVDATA_HEADER`).
constexpr std::uint32_t kNavdataMagic = 0x55667788;
/// Size of the packet header (magic, ardrone_state, sequence, vision_defined).
constexpr std::size_t kNavdataHeaderSize = 16;
/// Size of an option's {tag, size} prefix, the smallest valid option size.
constexpr std::size_t kNavdataOptionHeaderSize = 4;

/// Option mask of every SDK 2.0 option, 0..27: what full mode (`general:navdata_demo` FALSE) sends.
constexpr std::uint32_t kNavdataFullMask = (std::uint32_t{1} << kNavdataNumTags) - 1;
/// The demo option alone.
constexpr std::uint32_t kNavdataDemoOnlyMask = std::uint32_t{1} << static_cast<unsigned>(NavdataTag::Demo);
/// The firmware's default `general:navdata_options` in demo mode: demo + vision_detect (500-byte packets).
constexpr std::uint32_t kNavdataDemoDefaultMask =
    kNavdataDemoOnlyMask | (std::uint32_t{1} << static_cast<unsigned>(NavdataTag::VisionDetect));
/// Bootstrap mode: header and checksum only.
constexpr std::uint32_t kNavdataBootstrapMask = 0;

/// The option mask a drone sends in demo mode for a given `general:navdata_options` (demo is always sent).
constexpr std::uint32_t navdataDemoModeMask(std::uint32_t navdata_options) {
  return (navdata_options | kNavdataDemoOnlyMask) & kNavdataFullMask;
}

/// Bits of the header's ardrone_state word (`def_ardrone_state_mask_t`); each value is the bit's mask.
enum class NavdataState : std::uint32_t {
  Flying = 1u << 0,                   ///< flying / landed
  VideoEnabled = 1u << 1,             ///< video enabled
  VisionEnabled = 1u << 2,            ///< vision enabled
  AngularSpeedControl = 1u << 3,      ///< control algorithm: 0 Euler angles, 1 angular speed
  AltitudeControl = 1u << 4,          ///< altitude control active
  UserFeedbackStart = 1u << 5,        ///< start button state
  CommandAck = 1u << 6,               ///< configuration command received (the CONFIG handshake)
  CameraReady = 1u << 7,              ///< camera ready
  Travelling = 1u << 8,               ///< travelling mask
  UsbReady = 1u << 9,                 ///< USB key ready
  NavdataDemo = 1u << 10,             ///< navdata demo mode (0: full mode)
  NavdataBootstrap = 1u << 11,        ///< bootstrap: no navdata options sent
  MotorProblem = 1u << 12,            ///< motor problem
  CommunicationLost = 1u << 13,       ///< communication lost
  SoftwareFault = 1u << 14,           ///< software fault detected
  BatteryLow = 1u << 15,              ///< battery too low to fly (blocks takeoff)
  UserEmergencyLanding = 1u << 16,    ///< user emergency landing
  TimerElapsed = 1u << 17,            ///< timer elapsed
  MagnetoNeedsCalibration = 1u << 18, ///< magnetometer needs calibration
  AnglesOutOfRange = 1u << 19,        ///< angles out of range
  TooMuchWind = 1u << 20,             ///< too much wind
  UltrasoundDeaf = 1u << 21,          ///< ultrasonic sensor deaf
  CutoutDetected = 1u << 22,          ///< cutout system detected
  PicVersionOk = 1u << 23,            ///< PIC version number OK
  AtCodecThreadOn = 1u << 24,         ///< ATCodec thread on
  NavdataThreadOn = 1u << 25,         ///< navdata thread on
  VideoThreadOn = 1u << 26,           ///< video thread on
  AcquisitionThreadOn = 1u << 27,     ///< acquisition thread on
  ControlWatchdogDelay = 1u << 28,    ///< control loop delayed (> 5 ms)
  AdcWatchdogDelay = 1u << 29,        ///< ADC data delayed (> 5 ms)
  ComWatchdogProblem = 1u << 30,      ///< no AT traffic for > 50 ms (cleared by AT*COMWDG)
  Emergency = 1u << 31,               ///< emergency: motors cut
};

/// True when `bit` is set in an ardrone_state word.
constexpr bool hasNavdataState(std::uint32_t ardrone_state, NavdataState bit) {
  return (ardrone_state & static_cast<std::uint32_t>(bit)) != 0;
}

/// `ardrone_state` with `bit` set (on) or cleared (off): for the simulator.
constexpr std::uint32_t withNavdataState(std::uint32_t ardrone_state, NavdataState bit, bool on) {
  return on ? (ardrone_state | static_cast<std::uint32_t>(bit)) : (ardrone_state & ~static_cast<std::uint32_t>(bit));
}

/// Name of state bit `index` (0..31), e.g. "command_ack"; "?" for an index out of range.
const char* navdataStateBitName(unsigned index);

/// Major flight states: the high 16 bits of NavdataDemo::ctrl_state (`CTRL_STATES`).
enum class NavdataCtrlState : std::uint16_t {
  Default = 0,
  Init = 1,
  Landed = 2,
  Flying = 3,
  Hovering = 4,
  Test = 5,
  TakingOff = 6,
  GoToFixPoint = 7,
  Landing = 8,
  Looping = 9,
};

/// The major state of a ctrl_state word (ardrone_autonomy's `state`); values above 9 are passed through.
constexpr std::uint16_t navdataCtrlMajor(std::uint32_t ctrl_state) {
  return static_cast<std::uint16_t>(ctrl_state >> 16);
}
/// The minor state of a ctrl_state word.
constexpr std::uint16_t navdataCtrlMinor(std::uint32_t ctrl_state) {
  return static_cast<std::uint16_t>(ctrl_state & 0xFFFFu);
}
/// A ctrl_state word from its major and minor parts (encoder side).
constexpr std::uint32_t makeNavdataCtrlState(NavdataCtrlState major, std::uint16_t minor = 0) {
  return (static_cast<std::uint32_t>(major) << 16) | minor;
}

/// SDK name of an option tag ("demo", "time", ..., "gps", "cks"); "unknown" for other tags.
const char* navdataTagName(std::uint16_t tag);

/// The SDK size of a known tag (0..27, 0xFFFF), 0 for an unknown tag.
constexpr std::uint16_t navdataOptionSize(std::uint16_t tag) {
  return tag < kNavdataNumTags ? kNavdataOptionSizes[tag]
                               : (tag == static_cast<std::uint16_t>(NavdataTag::Checksum) ? kNavdataChecksumSize : 0);
}

/// Encoded size of a packet carrying the options in `option_mask` (bits from 28 up are ignored).
std::size_t navdataEncodedSize(std::uint32_t option_mask);

/// A decoded navdata packet: the header, which options were there, and every option in wire units.
///
/// Only options whose bit is set in `present` hold decoded values; the others are value-initialised (zero).
struct NavdataPacket {
  // Header.
  std::uint32_t ardrone_state = 0;   ///< bit mask of NavdataState
  std::uint32_t sequence = 0;        ///< increments per packet, starts at 1
  std::uint32_t vision_defined = 0;  ///< bool_t: vision data valid

  // What the decoder found (ignored by the encoder, which takes an explicit mask).
  std::uint32_t present = 0;         ///< bit 1 << tag for each option decoded
  std::uint32_t oversized = 0;       ///< options longer than their SDK size (SDK prefix decoded, also in present)
  std::uint32_t undersized = 0;      ///< known options shorter than their SDK size (skipped, not in present)
  std::uint32_t unknown_options = 0; ///< number of options with an unknown tag, skipped by size
  std::uint32_t checksum = 0;        ///< the checksum option's value, as received
  std::uint32_t checksum_offset = 0; ///< byte offset of the checksum option (0: none, when not required)
  std::uint32_t trailing_bytes = 0;  ///< bytes after the checksum option, ignored

  NavdataDemo demo;                      ///< tag 0
  NavdataTime time;                      ///< tag 1
  NavdataRawMeasures raw_measures;       ///< tag 2
  NavdataPhysMeasures phys_measures;     ///< tag 3
  NavdataGyrosOffsets gyros_offsets;     ///< tag 4
  NavdataEulerAngles euler_angles;       ///< tag 5
  NavdataReferences references;          ///< tag 6
  NavdataTrims trims;                    ///< tag 7
  NavdataRcReferences rc_references;     ///< tag 8
  NavdataPwm pwm;                        ///< tag 9
  NavdataAltitude altitude;              ///< tag 10
  NavdataVisionRaw vision_raw;           ///< tag 11
  NavdataVisionOf vision_of;             ///< tag 12
  NavdataVision vision;                  ///< tag 13
  NavdataVisionPerf vision_perf;         ///< tag 14
  NavdataTrackersSend trackers_send;     ///< tag 15
  NavdataVisionDetect vision_detect;     ///< tag 16
  NavdataWatchdog watchdog;              ///< tag 17
  NavdataAdcDataFrame adc_data_frame;    ///< tag 18
  NavdataVideoStream video_stream;       ///< tag 19
  NavdataGames games;                    ///< tag 20
  NavdataPressureRaw pressure_raw;       ///< tag 21
  NavdataMagneto magneto;                ///< tag 22
  NavdataWindSpeed wind_speed;           ///< tag 23
  NavdataKalmanPressure kalman_pressure; ///< tag 24
  NavdataHdvideoStream hdvideo_stream;   ///< tag 25
  NavdataWifi wifi;                      ///< tag 26
  NavdataGps gps;                        ///< tag 27

  /// True when the option `tag` was decoded.
  bool has(NavdataTag tag) const {
    return static_cast<unsigned>(tag) < kNavdataNumTags && (present & navdataOptionBit(tag)) != 0;
  }
  /// True when `bit` is set in ardrone_state.
  bool state(NavdataState bit) const { return hasNavdataState(ardrone_state, bit); }
};

/// Calls `f(option)` for each of the 28 option members of `packet` (const or not), in tag order.
template <typename Packet, typename F>
void forEachNavdataOption(Packet& packet, F&& f) {
  f(packet.demo);
  f(packet.time);
  f(packet.raw_measures);
  f(packet.phys_measures);
  f(packet.gyros_offsets);
  f(packet.euler_angles);
  f(packet.references);
  f(packet.trims);
  f(packet.rc_references);
  f(packet.pwm);
  f(packet.altitude);
  f(packet.vision_raw);
  f(packet.vision_of);
  f(packet.vision);
  f(packet.vision_perf);
  f(packet.trackers_send);
  f(packet.vision_detect);
  f(packet.watchdog);
  f(packet.adc_data_frame);
  f(packet.video_stream);
  f(packet.games);
  f(packet.pressure_raw);
  f(packet.magneto);
  f(packet.wind_speed);
  f(packet.kalman_pressure);
  f(packet.hdvideo_stream);
  f(packet.wifi);
  f(packet.gps);
}

/// Why a byte sequence is not a valid navdata packet.
enum class NavdataErrc {
  TooShort = 1,      ///< fewer than 16 bytes: no complete header
  BadMagic,          ///< first word is not 0x55667788
  BadOptionSize,     ///< an option's size is below 4 (it could not even hold its own prefix)
  OptionOverrun,     ///< an option (or its 4-byte prefix) runs past the end of the packet
  BadOptionLayout,   ///< checksum option of size != 8, or (strict_layout) a known option of the wrong size
  DuplicateOption,   ///< a known tag appears twice
  ChecksumMismatch,  ///< the checksum option does not match the sum of the preceding bytes
  MissingChecksum,   ///< the packet ends without a checksum option
};

/// Short name of an error code ("too_short", "bad_magic", ...).
const char* navdataErrcName(NavdataErrc code);

/// The decoder's error: code, byte offset (of the header word or option at fault) and a message naming the
/// tag and offset.
using NavdataError = DecodeError<NavdataErrc>;

/// Decoder switches; the defaults are what a driver talking to a real drone wants.
struct NavdataDecodeOptions {
  bool verify_checksum = true;   ///< false: accept a checksum option whose value does not match
  bool require_checksum = true;  ///< false: accept a packet that ends without a checksum option
  bool strict_layout = false;    ///< true: a known option whose size is not its SDK size is BadOptionLayout
};

/// Decodes one navdata datagram.
Result<NavdataPacket, NavdataError> decodeNavdata(const std::uint8_t* data, std::size_t size,
                                                  const NavdataDecodeOptions& options = {});

/// Decodes one navdata datagram into `out` (reset first), the allocation-free form for the 200 Hz path.
///
/// @return true on success. On failure `out` holds what was decoded before the error, and `*error` (when
///         non-null) is filled; only this error path allocates (the message).
bool decodeNavdataInto(const std::uint8_t* data, std::size_t size, NavdataPacket& out, NavdataError* error = nullptr,
                       const NavdataDecodeOptions& options = {});

/// Encodes `packet` as the drone would send it: the header, then each option whose bit is set in `option_mask`
/// in tag order with its SDK size, then the checksum. Bits from 28 up are ignored. `out` is replaced; nothing
/// is allocated when its capacity is at least navdataEncodedSize(option_mask).
///
/// Use kNavdataBootstrapMask (header + checksum), navdataDemoModeMask(navdata_options) or kNavdataFullMask
/// (2120 bytes). The caller sets ardrone_state (e.g. NavdataBootstrap, NavdataDemo) to match the mode.
void encodeNavdata(const NavdataPacket& packet, std::uint32_t option_mask, std::vector<std::uint8_t>& out);

/// The wrapping uint32 sum of `size` bytes as unsigned: the checksum option's value.
std::uint32_t navdataChecksum(const std::uint8_t* data, std::size_t size);

}  // namespace core
}  // namespace ardrone_nav
