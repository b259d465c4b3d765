/**
 * @file drone_settings.h
 * @brief The configuration the driver sends at connect (AT*CONFIG keys), with the valid range of every value,
 * and the ordered key list built from it.
 *
 * Units are the SDK's (what the keys carry on the wire and what ardrone_autonomy's parameters of the same names
 * take): mm for altitudes, mm/s for the climb rate, rad and rad/s for tilt and yaw rate.
 */
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ardrone_nav {
namespace core {

/// A closed range [min, max] of a numeric setting, with its unit for messages.
struct SettingRange {
  double min;
  double max;
  const char* unit;

  bool contains(double v) const { return v >= min && v <= max; }
};

// Ranges from the SDK's config keys (ARDrone SDK 2.0 Developer Guide, config_keys.h); the firmware clamps outside.
constexpr SettingRange kEulerAngleMaxRange{0.05, 0.52, "rad"};     ///< control:euler_angle_max (12 deg default)
constexpr SettingRange kControlVzMaxRange{200.0, 2000.0, "mm/s"};  ///< control:control_vz_max
constexpr SettingRange kControlYawRange{0.7, 6.11, "rad/s"};       ///< control:control_yaw (40 .. 350 deg/s)
constexpr SettingRange kAltitudeMaxRange{500.0, 100000.0, "mm"};   ///< control:altitude_max (firmware caps 100 m)
constexpr SettingRange kAltitudeMinRange{50.0, 10000.0, "mm"};     ///< control:altitude_min
constexpr SettingRange kCodecFpsRange{1.0, 30.0, "fps"};           ///< video:codec_fps
constexpr SettingRange kBitrateRange{250.0, 4000.0, "kbit/s"};     ///< video:bitrate (0 = leave the drone's)
constexpr SettingRange kVideoChannelRange{0.0, 1.0, ""};           ///< video:video_channel (0 front, 1 bottom)

constexpr int kVideoCodecH264_360p = 0x81;  ///< H264_360P_CODEC: the 640x360 stream
constexpr int kVideoCodecH264_720p = 0x83;  ///< H264_720P_CODEC

/// The options demo mode asks for (general:navdata_options) by default: demo, time, raw and phys measures, pwm,
/// altitude, vision_detect, magneto, pressure_raw, wind_speed: what the driver's messages are built from.
constexpr std::uint32_t kDefaultDemoNavdataOptions =
    (1u << 0) | (1u << 1) | (1u << 2) | (1u << 3) | (1u << 9) | (1u << 10) | (1u << 16) | (1u << 21) | (1u << 22) |
    (1u << 23);

/// The drone's configuration as the driver sets it at connect.
struct DroneSettings {
  bool navdata_demo = false;  ///< false: full mode (every option, ~200 Hz); true: demo mode (~15 Hz)
  std::uint32_t navdata_options = kDefaultDemoNavdataOptions;  ///< demo mode only
  double euler_angle_max = 0.2094;  ///< rad, roll/pitch at PCMD +-1
  double control_vz_max = 700.0;    ///< mm/s, climb rate at gaz +-1
  double control_yaw = 1.745;       ///< rad/s, yaw rate at yaw +-1 (100 deg/s)
  double altitude_max = 3000.0;     ///< mm
  double altitude_min = 50.0;       ///< mm
  bool outdoor = false;             ///< control:outdoor (selects the outdoor set of limits on the drone)
  bool flight_without_shell = false;  ///< control:flight_without_shell (true with the outdoor hull)
  int video_codec = kVideoCodecH264_360p;
  int codec_fps = 30;
  int bitrate = 0;                  ///< kbit/s, 0 = do not send (the drone keeps its own)
  int video_channel = 0;            ///< 0 front, 1 bottom
  std::string owner_mac;            ///< "" = do not pair; "aa:bb:cc:dd:ee:ff" pairs the drone with that MAC
  std::string session_id = "00000000";      ///< CONFIG_IDS session (8 hex digits)
  std::string profile_id = "00000000";      ///< CONFIG_IDS profile
  std::string application_id = "00000000";  ///< CONFIG_IDS application
};

/// A setting that is out of range or malformed: which one, and why (the range, the value).
struct SettingError {
  std::string name;     ///< the setting's name (= the ROS parameter's name)
  std::string message;  ///< e.g. "0.9 rad is outside [0.05, 0.52] rad"
};

/// Checks every value; returns the first problem, or nothing.
std::optional<SettingError> validate(const DroneSettings& settings);

/// True for "aa:bb:cc:dd:ee:ff" (hex digits, either case).
bool isMacAddress(const std::string& text);
/// True for 8 hex digits (a CONFIG_IDS identifier).
bool isConfigId(const std::string& text);

/// One AT*CONFIG key and its value as sent.
struct ConfigItem {
  std::string key;
  std::string value;
};

/**
 * @brief The keys the driver sends at connect, in order.
 *
 * Order matters: general:navdata_demo first (navdata leaves bootstrap), then the custom:* ids when a session of
 * its own is asked for (they select the configuration the rest is written to), then control:outdoor and
 * control:flight_without_shell before the limits (the drone keeps indoor and outdoor sets of limits and writes a
 * limit into the set that outdoor selects, as ardrone_autonomy found), then the limits, the video keys, and the
 * pairing last (once paired, a mistake locks everyone else out).
 */
std::vector<ConfigItem> configurationKeys(const DroneSettings& settings);

/// The harmless key re-sent every few seconds to measure the round trip: altitude_max with its current value.
ConfigItem roundTripProbeKey(const DroneSettings& settings);

/// Formats a float setting as the SDK writes it ("0.2094").
std::string formatConfigFloat(double value);

}  // namespace core
}  // namespace ardrone_nav
