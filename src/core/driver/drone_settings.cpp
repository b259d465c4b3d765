#include "ardrone_nav/core/driver/drone_settings.h"

#include <cctype>
#include <cmath>
#include <cstdio>

namespace ardrone_nav {
namespace core {

namespace {

std::string formatRange(const SettingRange& r) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%g, %g]%s%s", r.min, r.max, *r.unit ? " " : "", r.unit);
  return buf;
}

std::optional<SettingError> checkRange(const char* name, double value, const SettingRange& range) {
  if (std::isfinite(value) && range.contains(value)) return std::nullopt;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", value);
  return SettingError{name, std::string(buf) + " is outside " + formatRange(range)};
}

bool allHex(const std::string& s, std::size_t from, std::size_t to) {
  for (std::size_t i = from; i < to; ++i) {
    if (!std::isxdigit(static_cast<unsigned char>(s[i]))) return false;
  }
  return true;
}

}  // namespace

bool isMacAddress(const std::string& text) {
  if (text.size() != 17) return false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (i % 3 == 2 ? text[i] != ':' : !std::isxdigit(static_cast<unsigned char>(text[i]))) return false;
  }
  return true;
}

bool isConfigId(const std::string& text) { return text.size() == 8 && allHex(text, 0, 8); }

std::optional<SettingError> validate(const DroneSettings& s) {
  if (auto e = checkRange("euler_angle_max", s.euler_angle_max, kEulerAngleMaxRange)) return e;
  if (auto e = checkRange("control_vz_max", s.control_vz_max, kControlVzMaxRange)) return e;
  if (auto e = checkRange("control_yaw", s.control_yaw, kControlYawRange)) return e;
  if (auto e = checkRange("altitude_max", s.altitude_max, kAltitudeMaxRange)) return e;
  if (auto e = checkRange("altitude_min", s.altitude_min, kAltitudeMinRange)) return e;
  if (s.altitude_min >= s.altitude_max) {
    return SettingError{"altitude_min", "must be below altitude_max (" + formatConfigFloat(s.altitude_min) +
                                            " mm >= " + formatConfigFloat(s.altitude_max) + " mm)"};
  }
  if (auto e = checkRange("codec_fps", s.codec_fps, kCodecFpsRange)) return e;
  if (s.bitrate != 0) {
    if (auto e = checkRange("bitrate", s.bitrate, kBitrateRange)) {
      e->message += " (or 0 to keep the drone's own)";
      return e;
    }
  }
  if (auto e = checkRange("video_channel", s.video_channel, kVideoChannelRange)) return e;
  if (s.video_codec != kVideoCodecH264_360p && s.video_codec != kVideoCodecH264_720p) {
    return SettingError{"video_codec", std::to_string(s.video_codec) +
                                           " is neither 129 (0x81, H.264 640x360) nor 131 (0x83, H.264 1280x720)"};
  }
  if ((s.navdata_options >> 28) != 0) {
    return SettingError{"navdata_options", "has bits above 27 set (tags are 0..27)"};
  }
  if (!s.owner_mac.empty() && !isMacAddress(s.owner_mac)) {
    return SettingError{"owner_mac", "'" + s.owner_mac + "' is not a MAC address like 01:23:45:67:89:ab"};
  }
  if (!isConfigId(s.session_id)) return SettingError{"session_id", "'" + s.session_id + "' is not 8 hex digits"};
  if (!isConfigId(s.profile_id)) return SettingError{"profile_id", "'" + s.profile_id + "' is not 8 hex digits"};
  if (!isConfigId(s.application_id)) {
    return SettingError{"application_id", "'" + s.application_id + "' is not 8 hex digits"};
  }
  return std::nullopt;
}

std::string formatConfigFloat(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", value);
  return buf;
}

std::vector<ConfigItem> configurationKeys(const DroneSettings& s) {
  auto boolean = [](bool b) { return std::string(b ? "TRUE" : "FALSE"); };
  auto integer = [](double v) { return std::to_string(std::llround(v)); };
  std::vector<ConfigItem> keys;
  keys.push_back({"general:navdata_demo", boolean(s.navdata_demo)});
  if (s.navdata_demo) keys.push_back({"general:navdata_options", std::to_string(s.navdata_options)});
  const bool own_session =
      s.session_id != "00000000" || s.profile_id != "00000000" || s.application_id != "00000000";
  if (own_session) {
    keys.push_back({"custom:session_id", s.session_id});
    keys.push_back({"custom:profile_id", s.profile_id});
    keys.push_back({"custom:application_id", s.application_id});
  }
  keys.push_back({"control:outdoor", boolean(s.outdoor)});
  keys.push_back({"control:flight_without_shell", boolean(s.flight_without_shell)});
  keys.push_back({"control:euler_angle_max", formatConfigFloat(s.euler_angle_max)});
  keys.push_back({"control:control_vz_max", formatConfigFloat(s.control_vz_max)});
  keys.push_back({"control:control_yaw", formatConfigFloat(s.control_yaw)});
  keys.push_back({"control:altitude_max", integer(s.altitude_max)});
  keys.push_back({"control:altitude_min", integer(s.altitude_min)});
  keys.push_back({"video:video_codec", std::to_string(s.video_codec)});
  keys.push_back({"video:codec_fps", std::to_string(s.codec_fps)});
  if (s.bitrate != 0) keys.push_back({"video:bitrate", std::to_string(s.bitrate)});
  keys.push_back({"video:video_channel", std::to_string(s.video_channel)});
  if (!s.owner_mac.empty()) keys.push_back({"network:owner_mac", s.owner_mac});
  return keys;
}

ConfigItem roundTripProbeKey(const DroneSettings& s) {
  return {"control:altitude_max", std::to_string(std::llround(s.altitude_max))};
}

}  // namespace core
}  // namespace ardrone_nav
