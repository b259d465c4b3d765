#include "ardrone_nav/core/sim/firmware.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace ardrone_nav {
namespace core {
namespace sim {

namespace {

bool parseBool(const std::string& v, bool& out) {
  std::string u(v);
  std::transform(u.begin(), u.end(), u.begin(), [](unsigned char c) { return std::toupper(c); });
  if (u == "TRUE" || u == "1") {
    out = true;
    return true;
  }
  if (u == "FALSE" || u == "0") {
    out = false;
    return true;
  }
  return false;
}

bool parseLong(const std::string& v, long& out) {
  if (v.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long x = std::strtol(v.c_str(), &end, 0);  // base 0: the SDK writes some values in hex (0x81)
  if (errno != 0 || end == v.c_str() || *end != '\0') return false;
  out = x;
  return true;
}

bool parseDouble(const std::string& v, double& out) {
  if (v.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (errno != 0 || end == v.c_str() || *end != '\0' || !std::isfinite(x)) return false;
  out = x;
  return true;
}

bool isMac(const std::string& v) {
  if (v.size() != 17) return false;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i % 3 == 2 ? v[i] != ':' : !std::isxdigit(static_cast<unsigned char>(v[i]))) return false;
  }
  return true;
}

bool isConfigId(const std::string& v) {
  return v == "-all" ||
         (v.size() == 8 && std::all_of(v.begin(), v.end(), [](unsigned char c) { return std::isxdigit(c) != 0; }));
}

constexpr std::uint32_t bit(NavdataState s) { return static_cast<std::uint32_t>(s); }

}  // namespace

ConfigResult applyConfigKey(FirmwareConfig& c, const std::string& key, const std::string& value) {
  bool b = false;
  long i = 0;
  double d = 0.0;
  if (key == "general:navdata_demo") {
    if (!parseBool(value, b)) return ConfigResult::BadValue;
    c.navdata_demo = b;
  } else if (key == "general:navdata_options") {
    if (!parseLong(value, i) || i < 0 || i > 0xFFFFFFFFL) return ConfigResult::BadValue;
    c.navdata_options = static_cast<std::uint32_t>(i);
  } else if (key == "control:altitude_max") {
    if (!parseLong(value, i) || i <= 0) return ConfigResult::BadValue;
    c.altitude_max = i / 1000.0;
  } else if (key == "control:altitude_min") {
    if (!parseLong(value, i) || i < 0) return ConfigResult::BadValue;
    c.altitude_min = i / 1000.0;
  } else if (key == "control:euler_angle_max") {
    if (!parseDouble(value, d)) return ConfigResult::BadValue;
    c.euler_angle_max = std::clamp(d, 0.0, 0.52);  // SDK: 0 .. 0.52 rad
  } else if (key == "control:control_vz_max") {
    if (!parseDouble(value, d)) return ConfigResult::BadValue;
    c.control_vz_max = std::clamp(d, 200.0, 2000.0) / 1000.0;  // SDK: 200 .. 2000 mm/s
  } else if (key == "control:control_yaw") {
    if (!parseDouble(value, d)) return ConfigResult::BadValue;
    c.control_yaw = std::clamp(d, 0.7, 6.11);  // SDK: 40 .. 350 deg/s
  } else if (key == "control:outdoor") {
    if (!parseBool(value, b)) return ConfigResult::BadValue;
    c.outdoor = b;
  } else if (key == "control:flight_without_shell") {
    if (!parseBool(value, b)) return ConfigResult::BadValue;
    c.flight_without_shell = b;
  } else if (key == "video:video_codec") {
    if (!parseLong(value, i) || (i != 0x81 && i != 0x83)) return ConfigResult::BadValue;  // H.264 360p / 720p
    c.video_codec = static_cast<int>(i);
  } else if (key == "video:codec_fps") {
    if (!parseLong(value, i) || i < 1 || i > 30) return ConfigResult::BadValue;
    c.codec_fps = static_cast<int>(i);
  } else if (key == "video:bitrate" || key == "video:max_bitrate") {
    if (!parseLong(value, i) || i < 50 || i > 20000) return ConfigResult::BadValue;  // kbit/s
    if (key == "video:bitrate") c.bitrate_kbps = static_cast<int>(i);
  } else if (key == "video:bitrate_ctrl_mode") {
    if (!parseLong(value, i) || i < 0 || i > 2) return ConfigResult::BadValue;
  } else if (key == "video:video_channel") {
    if (!parseLong(value, i) || i < 0 || i > 1) return ConfigResult::BadValue;  // AR.Drone 2: front or bottom
    c.video_channel = static_cast<int>(i);
  } else if (key == "network:owner_mac") {
    if (!isMac(value)) return ConfigResult::BadValue;
    c.owner_mac = value == "00:00:00:00:00:00" ? std::string() : value;
  } else if (key == "custom:session_id" || key == "custom:profile_id" || key == "custom:application_id") {
    if (!isConfigId(value)) return ConfigResult::BadValue;
    std::string& slot = key == "custom:session_id" ? c.session_id
                        : key == "custom:profile_id" ? c.profile_id : c.application_id;
    slot = value;
  } else {
    return ConfigResult::UnknownKey;
  }
  return ConfigResult::Applied;
}

Firmware::Firmware(FirmwareConfig config) : config_(std::move(config)) {}

bool Firmware::ownerAccepts(const Endpoint& from) const { return !paired_ || from == owner_; }

void Firmware::onNavdataTrigger(double t, const Endpoint& from) {
  ++counters_.navdata_triggers;
  navdata_client_ = from;
  last_trigger_time_ = t;
  if (navdata_mode_ == NavdataMode::Off) {
    navdata_mode_ = bootstrap_ ? NavdataMode::Bootstrap
                               : (config_.navdata_demo ? NavdataMode::Demo : NavdataMode::Full);
  }
}

void Firmware::onAtDatagram(double t, const Endpoint& from, const char* data, std::size_t size) {
  ++counters_.at_datagrams;
  if (!ownerAccepts(from)) {
    ++counters_.at_not_owner;  // a paired drone ignores everyone else, watchdog included
    return;
  }
  have_at_traffic_ = true;
  last_at_time_ = t;
  com_lost_ = false;
  commands_.clear();
  errors_.clear();
  parseAtDatagram(data, size, commands_, errors_);
  for (const auto& e : errors_) {
    if (e.code == AtParseErrc::UnknownCommand) {
      ++counters_.at_unknown_commands;
    } else {
      ++counters_.at_malformed;
    }
  }
  for (const auto& cmd : commands_) {
    ++counters_.at_commands;
    if (!seq_filter_.accept(cmd.seq)) {
      ++counters_.at_stale_sequence;
      continue;
    }
    handleCommand(t, from, cmd);
  }
}

void Firmware::handleCommand(double /*t*/, const Endpoint& from, const AtCommand& cmd) {
  switch (cmd.type) {
    case AtCommandType::Ref: {
      const bool emergency_bit = cmd.emergency();
      if (emergency_bit && !emergency_bit_) {
        // The 0 -> 1 edge toggles: cuts the motors when flying, clears the emergency when in it.
        emergency_ = !emergency_;
        major_ = emergency_ ? CtrlState::Default : CtrlState::Landed;
        minor_ = 0;
      }
      emergency_bit_ = emergency_bit;
      takeoff_bit_ = cmd.takeoff();
      if (!takeoff_bit_) takeoff_refused_ = false;
      break;
    }
    case AtCommandType::Pcmd:
    case AtCommandType::PcmdMag:
      last_pcmd_ = cmd.pcmd;
      if (cmd.pcmd.flag == 0) ++counters_.pcmd_hover;
      break;
    case AtCommandType::Ftrim:
      if (major_ == CtrlState::Landed) flat_trim_request_ = true;
      break;
    case AtCommandType::Config: {
      const ConfigResult r = applyConfigKey(config_, cmd.key, cmd.value);
      if (r == ConfigResult::UnknownKey) ++counters_.config_unknown_keys;
      if (r == ConfigResult::BadValue) ++counters_.config_bad_values;
      if (r == ConfigResult::Applied && cmd.key == "general:navdata_demo") {
        bootstrap_ = false;
        if (navdata_mode_ != NavdataMode::Off) {
          navdata_mode_ = config_.navdata_demo ? NavdataMode::Demo : NavdataMode::Full;
        }
      }
      if (r == ConfigResult::Applied && cmd.key == "network:owner_mac") {
        // On loopback there is no MAC to see: the client that pairs is recognised by its address and port.
        paired_ = !config_.owner_mac.empty();
        owner_ = from;
      }
      ack_ = true;  // the drone acknowledges every CONFIG it read, even one it could not apply
      break;
    }
    case AtCommandType::ConfigIds:
      break;  // the simulated drone has a single configuration; the IDs only select it
    case AtCommandType::Ctrl:
      if (cmd.ctrl_mode == kCtrlAck) ack_ = false;
      break;
    case AtCommandType::Calib:
      if (cmd.calib_device == 0 && (major_ == CtrlState::Flying || major_ == CtrlState::Hovering)) {
        magneto_calibration_request_ = true;
      }
      break;
    case AtCommandType::Comwdg:
      break;  // its arrival already reset the watchdog
  }
}

void Firmware::update(double t, double /*altitude_above_ground*/, double battery_fraction, bool take_off_complete,
                      bool on_ground) {
  low_battery_ = battery_fraction < low_battery_threshold_;
  const double since_at = have_at_traffic_ ? t - last_at_time_ : t;
  const double since_traffic = t - std::max(have_at_traffic_ ? last_at_time_ : 0.0, last_trigger_time_);
  if (since_traffic > kComLost && navdata_mode_ != NavdataMode::Off) {
    com_lost_ = true;
    navdata_mode_ = NavdataMode::Off;  // navdata stops until the client triggers it again
  }
  const bool airborne_state = major_ == CtrlState::Flying || major_ == CtrlState::Hovering ||
                              major_ == CtrlState::TakingOff || major_ == CtrlState::GoToFixPoint;
  if (emergency_) {
    major_ = CtrlState::Default;
    return;
  }
  if (airborne_state && have_at_traffic_ && since_at > kComLost) {
    major_ = CtrlState::Landing;  // lost com too long: land
    minor_ = 0;
  }
  switch (major_) {
    case CtrlState::Default:
    case CtrlState::Init:
    case CtrlState::Landed:
      major_ = CtrlState::Landed;
      minor_ = 0;
      if (takeoff_bit_) {
        if (low_battery_) {
          if (!takeoff_refused_) ++counters_.takeoffs_refused_low_battery;
          takeoff_refused_ = true;
        } else if (!takeoff_refused_) {
          major_ = CtrlState::TakingOff;
          minor_ = 1;  // TAKEOFF_AUTO
        }
      }
      break;
    case CtrlState::TakingOff:
      if (!takeoff_bit_) {
        major_ = CtrlState::Landing;
        minor_ = 0;
      } else if (take_off_complete) {
        major_ = CtrlState::Hovering;
        minor_ = 0;
      }
      break;
    case CtrlState::Flying:
    case CtrlState::Hovering:
    case CtrlState::GoToFixPoint:
      if (!takeoff_bit_ || battery_fraction < 0.5 * low_battery_threshold_) {
        major_ = CtrlState::Landing;  // asked to, or the battery is critical
        minor_ = 0;
      } else if (have_at_traffic_ && since_at > kComWatchdogHover) {
        major_ = CtrlState::Hovering;
        minor_ = 8;  // HOVERING_LOST_COM
      } else if ((last_pcmd_.flag & kPcmdProgressive) != 0) {
        major_ = CtrlState::Flying;
        minor_ = 0;
      } else {
        major_ = CtrlState::Hovering;
        minor_ = 0;
      }
      break;
    case CtrlState::Landing:
      if (on_ground) {
        major_ = CtrlState::Landed;
        minor_ = 0;
      }
      break;
    case CtrlState::Test:
    case CtrlState::Looping:
      major_ = CtrlState::Hovering;
      minor_ = 0;
      break;
  }
}

FlightDemand Firmware::demand() const {
  FlightDemand d;
  if (emergency_) return d;
  switch (major_) {
    case CtrlState::TakingOff: d.mode = FlightDemand::Mode::TakeOff; break;
    case CtrlState::Landing: d.mode = FlightDemand::Mode::Land; break;
    case CtrlState::Hovering:
    case CtrlState::GoToFixPoint: d.mode = FlightDemand::Mode::Hover; break;
    case CtrlState::Flying:
      d.mode = FlightDemand::Mode::Move;
      d.pcmd = last_pcmd_;
      for (float* f : {&d.pcmd.roll, &d.pcmd.pitch, &d.pcmd.gaz, &d.pcmd.yaw}) {
        *f = std::isfinite(*f) ? std::clamp(*f, -1.0f, 1.0f) : 0.0f;  // a NaN on the wire is no command
      }
      break;
    default: d.mode = FlightDemand::Mode::MotorsOff; break;
  }
  return d;
}

NavdataMode Firmware::navdataMode() const { return navdata_mode_; }

double Firmware::navdataPeriod() const { return navdata_mode_ == NavdataMode::Full ? 0.005 : 1.0 / 15.0; }

std::uint32_t Firmware::stateBits(double t) const {
  std::uint32_t s = bit(NavdataState::VideoEnabled) | bit(NavdataState::VisionEnabled) |
                    bit(NavdataState::CameraReady) | bit(NavdataState::PicVersionOk) |
                    bit(NavdataState::AtCodecThreadOn) | bit(NavdataState::NavdataThreadOn) |
                    bit(NavdataState::VideoThreadOn) | bit(NavdataState::AcquisitionThreadOn);
  const bool flying = major_ == CtrlState::Flying || major_ == CtrlState::Hovering ||
                      major_ == CtrlState::TakingOff || major_ == CtrlState::Landing ||
                      major_ == CtrlState::GoToFixPoint;
  if (flying && !emergency_) s |= bit(NavdataState::Flying);
  s |= bit(NavdataState::AltitudeControl);
  if (ack_) s |= bit(NavdataState::CommandAck);
  if (config_.navdata_demo) s |= bit(NavdataState::NavdataDemo);
  if (bootstrap_) s |= bit(NavdataState::NavdataBootstrap);
  if (com_lost_) s |= bit(NavdataState::CommunicationLost);
  if (low_battery_) s |= bit(NavdataState::BatteryLow);
  if (!have_at_traffic_ || t - last_at_time_ > kComWatchdogFlag) s |= bit(NavdataState::ComWatchdogProblem);
  if (emergency_) s |= bit(NavdataState::Emergency);
  return s;
}

std::uint32_t Firmware::ctrlState() const { return makeNavdataCtrlState(major_, minor_); }

bool Firmware::buildNavdata(double t, double battery_fraction, NavdataPacket& packet, std::vector<std::uint8_t>& out) {
  std::uint32_t mask = 0;
  switch (navdata_mode_) {
    case NavdataMode::Off: return false;
    case NavdataMode::Bootstrap: mask = kNavdataBootstrapMask; break;
    case NavdataMode::Demo: mask = navdataDemoModeMask(config_.navdata_options); break;
    case NavdataMode::Full: mask = kNavdataFullMask; break;
  }
  packet.ardrone_state = stateBits(t);
  packet.sequence = ++navdata_sequence_;
  packet.demo.ctrl_state = ctrlState();
  packet.demo.vbat_flying_percentage =
      static_cast<std::uint32_t>(std::lround(std::clamp(battery_fraction, 0.0, 1.0) * 100.0));
  encodeNavdata(packet, mask, out);
  ++counters_.navdata_packets;
  return true;
}

bool Firmware::takeFlatTrimRequest() {
  const bool r = flat_trim_request_;
  flat_trim_request_ = false;
  return r;
}

bool Firmware::takeMagnetometerCalibrationRequest() {
  const bool r = magneto_calibration_request_;
  magneto_calibration_request_ = false;
  return r;
}

}  // namespace sim
}  // namespace core
}  // namespace ardrone_nav
